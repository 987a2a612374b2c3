/* Test plugins for the ECU's handling of bad controllers (test/ecu/test_plugins.cpp and
 * test/tools/test_plugins_cli.py). One source, built into several libraries by FAULT:
 *   FAULT_NONE          a valid library of misbehaving controllers, each a P law on the slip until
 *                       parameter fault_time_s of bench time, then its fault:
 *                         "nan"          valve voltage NaN
 *                         "out-of-range" 7 V (the drive range is 0..5 V)
 *                         "fails"        step() returns 1
 *                         "slow"         spins 5 ms of CPU time in step() (the budget is 2 ms)
 *                         "segfault"     writes through a null pointer (SIGSEGV)
 *                         "well"         never (the control case)
 *   FAULT_NO_GET        exports hil_controller_abi_version only
 *   FAULT_ABI_VERSION   reports ABI version 999
 *   FAULT_MIN_MAX       a parameter with min > max
 *   FAULT_DEFAULT       a parameter whose default is outside its range
 *   FAULT_DUPLICATE     two parameters of one name
 *   FAULT_CREATE        create() fails with a message */
#include <hil/controller_abi.h>

#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#define FAULT_NONE 0
#define FAULT_NO_GET 1
#define FAULT_ABI_VERSION 2
#define FAULT_MIN_MAX 3
#define FAULT_DEFAULT 4
#define FAULT_DUPLICATE 5
#define FAULT_CREATE 6
#ifndef FAULT
#define FAULT FAULT_NONE
#endif

enum kind { WELL, NAN_OUT, OUT_OF_RANGE, FAILS, SLOW, SEGFAULT };

typedef struct {
  enum kind kind;
  double gain_V, fault_time_s;
  hil_calibration cal;
} faulty;

static const hil_param_desc params[] = {
    {"gain_V", "V/1", 0.0, 100.0, 10.0, "P gain on slip - target", HIL_PARAM_LIVE},
#if FAULT == FAULT_MIN_MAX
    {"fault_time_s", "s", 10.0, 1.0, 2.0, "bench time of the fault", 0},
#elif FAULT == FAULT_DEFAULT
    {"fault_time_s", "s", 0.0, 100.0, 200.0, "bench time of the fault", 0},
#elif FAULT == FAULT_DUPLICATE
    {"gain_V", "s", 0.0, 100.0, 2.0, "bench time of the fault", 0},
#else
    {"fault_time_s", "s", 0.0, 1000.0, 2.0, "bench time of the fault", 0},
#endif
};

static hil_controller* create(const double* p, const hil_calibration* cal, char* error, size_t size, enum kind k) {
  faulty* f;
  if (FAULT == FAULT_CREATE) {
    snprintf(error, size, "this controller refuses to be created (test)");
    return NULL;
  }
  f = (faulty*)calloc(1, sizeof *f);
  if (f == NULL) {
    snprintf(error, size, "out of memory");
    return NULL;
  }
  f->kind = k;
  f->gain_V = p[0];
  f->fault_time_s = p[1];
  f->cal = *cal;
  return (hil_controller*)f;
}

#define CREATE(name, k)                                                                                    \
  static hil_controller* create_##name(const double* p, const hil_calibration* c, char* e, size_t n) { \
    return create(p, c, e, n, k);                                                                          \
  }
CREATE(well, WELL)
CREATE(nan, NAN_OUT)
CREATE(range, OUT_OF_RANGE)
CREATE(fails, FAILS)
CREATE(slow, SLOW)
CREATE(segv, SEGFAULT)

static void destroy(hil_controller* self) { free(self); }
static void reset(hil_controller* self) { (void)self; }

static double cpu_s(void) {
  struct timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int32_t step(hil_controller* self, const hil_controller_inputs* in, hil_controller_outputs* out) {
  faulty* f = (faulty*)self;
  const double e = in->slip - in->target_slip;
  double u = f->gain_V * e; /* volts beyond the dead band: > 0 lifts */
  double v = u > 0 ? f->cal.lift_open_V + u : u < 0 ? f->cal.lower_open_V + u : f->cal.valve_neutral_V;
  if (v < f->cal.valve_min_V) v = f->cal.valve_min_V;
  if (v > f->cal.valve_max_V) v = f->cal.valve_max_V;
  out->valve_V = (float)v;
  out->telemetry[HIL_TEL_ERROR] = (float)e;
  out->telemetry[HIL_TEL_COMMAND] = (float)u;
  if (in->time_s < f->fault_time_s) return 0;
  switch (f->kind) {
    case WELL:
      return 0;
    case NAN_OUT:
      out->valve_V = (float)NAN;
      return 0;
    case OUT_OF_RANGE:
      out->valve_V = 7.0f;
      return 0;
    case FAILS:
      return 1;
    case SLOW: {
      const double t0 = cpu_s();
      while (cpu_s() - t0 < 0.005) {
      }
      return 0;
    }
    case SEGFAULT: {
      volatile int* p = NULL;
      *p = 1;
      return 0;
    }
  }
  return 0;
}

static int32_t get_param(const hil_controller* self, uint32_t i, double* value) {
  const faulty* f = (const faulty*)self;
  if (i == 0) *value = f->gain_V;
  else if (i == 1) *value = f->fault_time_s;
  else return 1;
  return 0;
}

static int32_t set_param(hil_controller* self, uint32_t i, double value) {
  faulty* f = (faulty*)self;
  if (i != 0) return 1;
  f->gain_V = value;
  return 0;
}

#define DESCRIPTOR(id, label, what)                                                                       \
  {HIL_CONTROLLER_ABI_VERSION, sizeof(hil_controller_descriptor), label, what, params, 2, 0,             \
   {NULL, NULL, NULL, NULL}, {NULL, NULL, NULL, NULL}, "V", create_##id, destroy, reset, step, get_param, \
   set_param}

static const hil_controller_descriptor descriptors[] = {
    DESCRIPTOR(well, "well", "a P law that never misbehaves"),
    DESCRIPTOR(nan, "nan", "a P law whose output turns NaN at fault_time_s"),
    DESCRIPTOR(range, "out-of-range", "a P law that commands 7 V from fault_time_s"),
    DESCRIPTOR(fails, "fails", "a P law whose step fails from fault_time_s"),
    DESCRIPTOR(slow, "slow", "a P law whose step takes 5 ms of CPU from fault_time_s"),
    DESCRIPTOR(segv, "segfault", "a P law that dereferences NULL at fault_time_s"),
};

HIL_CONTROLLER_EXPORT uint32_t hil_controller_abi_version(void) {
  return FAULT == FAULT_ABI_VERSION ? 999u : HIL_CONTROLLER_ABI_VERSION;
}

#if FAULT != FAULT_NO_GET
HIL_CONTROLLER_EXPORT const hil_controller_descriptor* hil_controller_get(uint32_t index) {
  return index < sizeof descriptors / sizeof descriptors[0] ? &descriptors[index] : NULL;
}
#endif
