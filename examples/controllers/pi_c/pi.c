/* pi-c: a PI slip controller as a tractor-slip-hil plugin, in plain C99.
 *
 * The law (e = slip - target; slip above target means the plough bites too deep, so lift it):
 *
 *   u = kp e + I,        I <- I + ki e Ts        (u and I in volts beyond the valve's dead band)
 *
 * Anti-windup: u may only use what the valve can deliver,
 *   [u_min, u_max] = [valve_min_V - lower_open_V, valve_max_V - lift_open_V] intersected with
 *   [-output_limit_V, +output_limit_V],
 * and the integrator takes a step only if that does not push a saturated u further into its limit
 * (conditional integration), and is itself clamped to [u_min, u_max]. Without this the integral
 * keeps growing while the hitch is at its stop (a soil pulse that the valve cannot follow) and
 * overshoots for seconds after the pulse.
 *
 * Output stage (the same as the bench's built-in PID's, docs/controllers.md):
 *   u >  zero_band_V -> lift_open_V  + u
 *   u < -zero_band_V -> lower_open_V + u
 *   otherwise        -> valve_neutral_V          then clamped to [valve_min_V, valve_max_V].
 *
 * I is kept in volts, not as the integral of e: a live change of ki (hil set pi_c.ki=...) then
 * changes only the future slope, the output does not jump.
 *
 * Defaults kp = 12 V, ki = 0.5 V/s: the bench's PID's P and I (its kd = 1.5 is what this law
 * lacks). The valve drives a flow, so the hitch already integrates the command into a depth: a
 * large ki (the fuzzy PID's 40, whose incremental form acts differently) adds a second integrator
 * and the loop swings between the depth stops. `hil sweep` on paper experiment (a), bench profile,
 * 4 seeds: MAD 0.036 at kp 8-12 with ki <= 0.5 (flat), 0.050 at ki 5, 0.12 at ki 20, 0.10 at 12/40.
 *
 * Real-time rules of the ABI (hil/controller_abi.h): step() allocates nothing, has bounded work,
 * no I/O; all memory is taken in create().
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include <hil/controller_abi.h>

enum { PARAM_KP = 0, PARAM_KI = 1, PARAM_OUTPUT_LIMIT = 2, PARAM_COUNT = 3 };

static const hil_param_desc pi_params[PARAM_COUNT] = {
    {"kp", "V/1", 0.0, 200.0, 12.0, "proportional gain, V of valve command per unit of slip error", HIL_PARAM_LIVE},
    {"ki", "V/s", 0.0, 2000.0, 0.5, "integral gain, V per (unit slip * s)", HIL_PARAM_LIVE},
    {"output_limit_V", "V", 0.01, 5.0, 2.0, "|u| limit beyond the dead band (narrowed to the valve's range)", 0u},
};

struct hil_controller {
  /* Parameters in effect. */
  double kp_V;
  double ki_V_per_s;
  double output_limit_V;
  /* From the calibration, fixed at create(). */
  double period_s;
  double valve_min_V, valve_max_V, valve_neutral_V;
  double lift_open_V, lower_open_V, zero_band_V;
  double u_min_V, u_max_V; /* what the valve can deliver, within +-output_limit_V */
  /* State (reset() zeroes it). */
  double integral_V;
};

static double clamp(double x, double lo, double hi) { return x < lo ? lo : (x > hi ? hi : x); }

/* A message into create()'s error buffer; the buffer may be absent (a caller that does not care). */
static void set_error(char* error, size_t error_size, const char* what, double value) {
  if (error != NULL && error_size > 0u) (void)snprintf(error, error_size, "pi-c: %s (got %g)", what, value);
}

/* The end of the last calibration field this controller reads: a bench whose hil_calibration is
 * shorter (an older bench) does not have them, and is refused rather than read past. */
#define PI_CALIBRATION_NEEDED (offsetof(hil_calibration, zero_band_V) + sizeof(double))

static hil_controller* pi_create(const double* params, const hil_calibration* cal, char* error, size_t error_size) {
  hil_controller* self;
  int i;
  if (params == NULL || cal == NULL) {
    set_error(error, error_size, "create() needs the parameter values and the calibration", 0.0);
    return NULL;
  }
  if (cal->struct_size < PI_CALIBRATION_NEEDED) {
    set_error(error, error_size, "the bench's hil_calibration is too short (struct_size, bytes)",
              (double)cal->struct_size);
    return NULL;
  }
  for (i = 0; i < PARAM_COUNT; ++i) {
    if (!isfinite(params[i]) || params[i] < pi_params[i].min || params[i] > pi_params[i].max) {
      set_error(error, error_size, pi_params[i].name, params[i]);
      return NULL;
    }
  }
  if (!(isfinite(cal->period_s) && cal->period_s > 0.0)) {
    set_error(error, error_size, "calibration period_s must be > 0 s", cal->period_s);
    return NULL;
  }
  if (!(isfinite(cal->valve_min_V) && isfinite(cal->valve_max_V) && isfinite(cal->valve_neutral_V) &&
        isfinite(cal->lift_open_V) && isfinite(cal->lower_open_V))) {
    set_error(error, error_size, "calibration valve voltages must be finite", cal->valve_neutral_V);
    return NULL;
  }
  /* The output stage needs min < lower_open <= neutral <= lift_open < max: otherwise one direction
   * has no range at all and the anti-windup limits below would be empty. */
  if (!(cal->valve_min_V < cal->lower_open_V)) {
    set_error(error, error_size, "calibration lower_open_V must be > valve_min_V", cal->lower_open_V);
    return NULL;
  }
  if (!(cal->lower_open_V <= cal->valve_neutral_V && cal->valve_neutral_V <= cal->lift_open_V)) {
    set_error(error, error_size, "calibration valve_neutral_V must lie in [lower_open_V, lift_open_V]",
              cal->valve_neutral_V);
    return NULL;
  }
  if (!(cal->lift_open_V < cal->valve_max_V)) {
    set_error(error, error_size, "calibration lift_open_V must be < valve_max_V", cal->lift_open_V);
    return NULL;
  }
  if (!(isfinite(cal->zero_band_V) && cal->zero_band_V >= 0.0)) {
    set_error(error, error_size, "calibration zero_band_V must be >= 0 V", cal->zero_band_V);
    return NULL;
  }

  self = (hil_controller*)malloc(sizeof *self);
  if (self == NULL) {
    set_error(error, error_size, "out of memory (bytes)", (double)sizeof *self);
    return NULL;
  }
  self->kp_V = params[PARAM_KP];
  self->ki_V_per_s = params[PARAM_KI];
  self->output_limit_V = params[PARAM_OUTPUT_LIMIT];
  self->period_s = cal->period_s;
  self->valve_min_V = cal->valve_min_V;
  self->valve_max_V = cal->valve_max_V;
  self->valve_neutral_V = cal->valve_neutral_V;
  self->lift_open_V = cal->lift_open_V;
  self->lower_open_V = cal->lower_open_V;
  self->zero_band_V = cal->zero_band_V;
  self->u_min_V = cal->valve_min_V - cal->lower_open_V;
  if (self->u_min_V < -self->output_limit_V) self->u_min_V = -self->output_limit_V;
  self->u_max_V = cal->valve_max_V - cal->lift_open_V;
  if (self->u_max_V > self->output_limit_V) self->u_max_V = self->output_limit_V;
  self->integral_V = 0.0;
  return self;
}

static void pi_destroy(hil_controller* self) { free(self); }

static void pi_reset(hil_controller* self) { self->integral_V = 0.0; }

static double valve_voltage_V(const hil_controller* self, double u_V) {
  double v;
  if (u_V > self->zero_band_V) {
    v = self->lift_open_V + u_V;
  } else if (u_V < -self->zero_band_V) {
    v = self->lower_open_V + u_V;
  } else {
    v = self->valve_neutral_V;
  }
  return clamp(v, self->valve_min_V, self->valve_max_V);
}

static void fill_gains(const hil_controller* self, hil_controller_outputs* out) {
  out->telemetry[HIL_TEL_KP] = (float)self->kp_V;
  out->telemetry[HIL_TEL_KI] = (float)self->ki_V_per_s;
  out->telemetry[HIL_TEL_AUX0] = (float)self->integral_V;
}

static int32_t pi_step(hil_controller* self, const hil_controller_inputs* in, hil_controller_outputs* out) {
  const double slip = (double)in->slip;
  const double target = (double)in->target_slip;
  double e, p_V, increment_V, trial_V, u_V;

  /* A non-finite input is the input processing's to flag; the law holds the valve neutral and
   * keeps its integral for when the input is back (the ECU's own checks decide on a safe state). */
  if (!isfinite(slip) || !isfinite(target)) {
    out->valve_V = (float)self->valve_neutral_V;
    fill_gains(self, out);
    return 0;
  }

  e = slip - target;
  p_V = self->kp_V * e;
  increment_V = self->ki_V_per_s * e * self->period_s;
  trial_V = p_V + self->integral_V + increment_V;
  /* Conditional integration: skip the step when u is beyond a limit and the step pushes further. */
  if (!((trial_V > self->u_max_V && increment_V > 0.0) || (trial_V < self->u_min_V && increment_V < 0.0))) {
    self->integral_V = clamp(self->integral_V + increment_V, self->u_min_V, self->u_max_V);
  }
  u_V = clamp(p_V + self->integral_V, self->u_min_V, self->u_max_V);

  out->valve_V = (float)valve_voltage_V(self, u_V);
  out->telemetry[HIL_TEL_ERROR] = (float)e;
  out->telemetry[HIL_TEL_COMMAND] = (float)u_V;
  fill_gains(self, out);
  return 0;
}

static int32_t pi_get_param(const hil_controller* self, uint32_t index, double* value) {
  switch (index) {
    case PARAM_KP:
      *value = self->kp_V;
      return 0;
    case PARAM_KI:
      *value = self->ki_V_per_s;
      return 0;
    case PARAM_OUTPUT_LIMIT:
      *value = self->output_limit_V;
      return 0;
    default:
      return 1;
  }
}

static int32_t pi_set_param(hil_controller* self, uint32_t index, double value) {
  /* The bench has checked the range; a non-finite value is still refused (defence in depth). */
  if (!isfinite(value) || value < 0.0) return 1;
  switch (index) {
    case PARAM_KP:
      self->kp_V = value;
      return 0;
    case PARAM_KI:
      self->ki_V_per_s = value;
      return 0;
    default:
      return 1; /* output_limit_V shapes the anti-windup range: configure time only */
  }
}

static const hil_controller_descriptor pi_descriptor = {
    HIL_CONTROLLER_ABI_VERSION,
    (uint32_t)sizeof(hil_controller_descriptor),
    "pi-c",
    "PI on slip with conditional-integration anti-windup on the valve's range (C99 example)",
    pi_params,
    PARAM_COUNT,
    0u,
    {"integral", NULL, NULL, NULL},
    {"V", NULL, NULL, NULL},
    "V",
    pi_create,
    pi_destroy,
    pi_reset,
    pi_step,
    pi_get_param,
    pi_set_param,
};

/* The two entry points (the header names only their types; declared here for -Wmissing-prototypes). */
HIL_CONTROLLER_EXPORT uint32_t hil_controller_abi_version(void);
HIL_CONTROLLER_EXPORT const hil_controller_descriptor* hil_controller_get(uint32_t index);

HIL_CONTROLLER_EXPORT uint32_t hil_controller_abi_version(void) { return HIL_CONTROLLER_ABI_VERSION; }

HIL_CONTROLLER_EXPORT const hil_controller_descriptor* hil_controller_get(uint32_t index) {
  return index == 0u ? &pi_descriptor : NULL;
}
