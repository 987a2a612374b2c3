// gain-scheduled, gain-scheduled-pid: a slip controller whose gains follow the soil and the speed,
// as a tractor-slip-hil plugin in C++17. One library, two descriptors: select the second with
// `--controller "plugin:PATH#gain-scheduled-pid"`.
//
// Why schedule, and on what. The slip moves with the traction balance,
//   d(slip)/dt ~ -(F_K - X_K - X_K1 - R_H) / (M v_t),        R_H = k b_w a     (docs/controllers.md)
// so one metre of depth a changes the slip rate by ~ k b_w / (M v_t): in heavier soil (a larger
// specific resistance k, seen as more draft per depth) the slip answers the hitch faster, at a
// higher speed slower. A fixed-gain PI tuned at the operating point is then too aggressive in
// heavy soil (it rings during a soil pulse) and sluggish in light soil. The schedule keeps the
// loop gain (controller x plant) near the one it was tuned for:
//
//   sigma = clamp( (k_ref / k_hat) * (v_hat / v_ref), schedule_min, schedule_max )
//   kp = sigma kp_ref,  ki = sigma ki_ref,  kd = sigma kd_ref            (kd: the -pid variant only)
//
//   k_hat: draft_N / (depth_m b_w), low-pass filtered (soil_filter_time_constant_s), held while the
//          plough is out of the soil (depth < 2 cm) or the estimate is not finite;
//          k_ref = the calibration's soil_k_N_per_m2 (the operating point the gains are tuned at).
//   v_hat: ground speed, filtered the same way, at least 0.1 m/s; v_ref = operating_speed_mps.
//          (The ground-speed ratio equals the theoretical-speed ratio at the target slip.)
//
// The law, e = slip - target (slip above target: lift, valve above lift_open_V):
//   u = kp e + I + kd s_dot,     I <- I + ki e Ts      (volts beyond the valve's dead band)
//   s_dot: the slip's derivative, on the measurement (a target step gives no derivative kick),
//          low-pass filtered (derivative_filter_tau_s).
//   I is in volts, so a gain change (the schedule every period, or hil set) moves only the
//   future slope of the integral, never the output by a jump.
// Anti-windup: u is limited to what the valve can deliver, [valve_min_V - lower_open_V,
// valve_max_V - lift_open_V] within +-output_limit_V; the integrator skips a step that would push
// a saturated u further, and is clamped to the same range.
// Output stage (as the bench's PID): u > zero_band_V -> lift_open_V + u; u < -zero_band_V ->
// lower_open_V + u; else valve_neutral_V; clamped to [valve_min_V, valve_max_V].
//
// Defaults (hil sweep, paper experiments (a) and (b), bench profile, 8 seeds): kp_ref 12 V, ki_ref
// 0.25 V/s (the hitch integrates the valve's flow already: a large ki swings the loop between the
// depth stops), kd_ref 5 V s with a 0.1 s derivative filter (flat optimum over kd 3-8, 0.05-0.1 s;
// the derivative is what lifts this law above the plain PI: MAD (a) 0.022 against 0.036), and a
// 2 s soil filter (a faster schedule cuts the gain at the very moment a soil step needs it).
// Measured honestly: on these scenarios the schedule does not beat the same law with it pinned
// (schedule_min = schedule_max = 1: MAD (a) 0.0211 against 0.0217 scheduled; the soil estimate
// moves with the disturbance it is meant to follow). It is here as the pattern of a scheduled law:
// estimate an operating condition from the inputs, scale the gains, keep the integral bumpless.
//
// ABI rules kept here (hil/controller_abi.h): create() may allocate and throw internally, but no
// exception crosses the C boundary (caught and written into the error buffer); step() is noexcept,
// allocates nothing and has a fixed amount of work.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <exception>
#include <memory>
#include <new>
#include <stdexcept>
#include <string>

#include <hil/controller_abi.h>

namespace {

// Parameter indices, in table order. The -pid variant's table is the PI table plus two rows.
enum Param : uint32_t {
  kKpRef = 0,
  kKiRef,
  kScheduleMin,
  kScheduleMax,
  kSoilFilterTau,
  kOutputLimit,
  kPiParamCount,
  kKdRef = kPiParamCount,
  kDerivativeFilterTau,
  kPidParamCount
};

// clang-format off
constexpr hil_param_desc kPidParams[kPidParamCount] = {
  {"kp_ref", "V/1", 0.0, 200.0, 12.0, "proportional gain at the operating point (sigma = 1)", HIL_PARAM_LIVE},
  {"ki_ref", "V/s", 0.0, 2000.0, 0.25, "integral gain at the operating point, V per (slip s)", HIL_PARAM_LIVE},
  {"schedule_min", "1", 0.05, 1.0, 0.4, "lower limit of the schedule factor sigma", 0u},
  {"schedule_max", "1", 1.0, 10.0, 2.5, "upper limit of the schedule factor sigma", 0u},
  {"soil_filter_time_constant_s", "s", 0.01, 10.0, 2.0, "low-pass of the soil and speed estimates", 0u},
  {"output_limit_V", "V", 0.01, 5.0, 2.0, "|u| limit beyond the dead band (narrowed to the valve's range)", 0u},
  {"kd_ref", "V s", 0.0, 50.0, 5.0, "derivative gain on the slip at the operating point", HIL_PARAM_LIVE},
  {"derivative_filter_tau_s", "s", 0.005, 1.0, 0.1, "low-pass of the slip derivative", 0u},
};
// clang-format on

constexpr double kMinDepthForSoilEstimate_m = 0.02;  // below it the plough is out: hold k_hat
constexpr double kMinSpeed_mps = 0.1;                // standing: keep v_hat away from zero

// The last calibration field read here: an older bench with a shorter struct is refused.
constexpr std::size_t kCalibrationNeeded = offsetof(hil_calibration, operating_speed_mps) + sizeof(double);

[[noreturn]] void fail(const std::string& what, double value) {
  throw std::invalid_argument(what + " (got " + std::to_string(value) + ")");
}

void require_finite(const char* what, double v) {
  if (!std::isfinite(v)) fail(std::string(what) + " must be finite", v);
}

void require_positive(const char* what, double v) {
  if (!(std::isfinite(v) && v > 0.0)) fail(std::string(what) + " must be > 0", v);
}

// The gain of a first-order low-pass with time constant tau_s sampled at ts_s (exact for an
// input held over the period): y <- y + alpha (x - y). Computed at create(), not in step().
double low_pass_alpha(double tau_s, double ts_s) { return 1.0 - std::exp(-ts_s / tau_s); }

class GainScheduledPid {
 public:
  GainScheduledPid(const double* params, const hil_calibration& cal, bool with_derivative)
      : with_derivative_(with_derivative) {
    const uint32_t count = with_derivative ? kPidParamCount : kPiParamCount;
    for (uint32_t i = 0; i < count; ++i) {
      const double v = params[i];
      if (!(std::isfinite(v) && v >= kPidParams[i].min && v <= kPidParams[i].max)) {
        fail(std::string("parameter ") + kPidParams[i].name + " outside [" + std::to_string(kPidParams[i].min) + ", " +
                 std::to_string(kPidParams[i].max) + "]",
             v);
      }
    }
    if (cal.struct_size < kCalibrationNeeded) {
      fail("the bench's hil_calibration is too short (struct_size, bytes)", cal.struct_size);
    }
    kp_ref_V_ = params[kKpRef];
    ki_ref_V_per_s_ = params[kKiRef];
    schedule_min_ = params[kScheduleMin];
    schedule_max_ = params[kScheduleMax];
    soil_tau_s_ = params[kSoilFilterTau];
    output_limit_V_ = params[kOutputLimit];
    if (with_derivative) {
      kd_ref_Vs_ = params[kKdRef];
      derivative_tau_s_ = params[kDerivativeFilterTau];
    }

    require_positive("calibration period_s [s]", cal.period_s);
    period_s_ = cal.period_s;
    for (const double v : {cal.valve_min_V, cal.valve_max_V, cal.valve_neutral_V, cal.lift_open_V, cal.lower_open_V}) {
      require_finite("calibration valve voltages [V]", v);
    }
    if (!(cal.valve_min_V < cal.lower_open_V)) fail("calibration lower_open_V must be > valve_min_V", cal.lower_open_V);
    if (!(cal.lower_open_V <= cal.valve_neutral_V && cal.valve_neutral_V <= cal.lift_open_V)) {
      fail("calibration valve_neutral_V must lie in [lower_open_V, lift_open_V]", cal.valve_neutral_V);
    }
    if (!(cal.lift_open_V < cal.valve_max_V)) fail("calibration lift_open_V must be < valve_max_V", cal.lift_open_V);
    if (!(std::isfinite(cal.zero_band_V) && cal.zero_band_V >= 0.0)) {
      fail("calibration zero_band_V must be >= 0 V", cal.zero_band_V);
    }
    require_positive("calibration plough_width_m [m]", cal.plough_width_m);
    require_positive("calibration soil_k_N_per_m2 [N/m^2]", cal.soil_k_N_per_m2);
    require_positive("calibration operating_speed_mps [m/s]", cal.operating_speed_mps);

    soil_alpha_ = low_pass_alpha(soil_tau_s_, period_s_);
    derivative_alpha_ = low_pass_alpha(derivative_tau_s_, period_s_);
    valve_min_V_ = cal.valve_min_V;
    valve_max_V_ = cal.valve_max_V;
    neutral_V_ = cal.valve_neutral_V;
    lift_open_V_ = cal.lift_open_V;
    lower_open_V_ = cal.lower_open_V;
    zero_band_V_ = cal.zero_band_V;
    plough_width_m_ = cal.plough_width_m;
    soil_k_ref_N_per_m2_ = cal.soil_k_N_per_m2;
    speed_ref_mps_ = cal.operating_speed_mps;
    u_min_V_ = std::max(cal.valve_min_V - cal.lower_open_V, -output_limit_V_);
    u_max_V_ = std::min(cal.valve_max_V - cal.lift_open_V, output_limit_V_);
    reset();
  }

  void reset() noexcept {
    integral_V_ = 0.0;
    soil_k_hat_N_per_m2_ = soil_k_ref_N_per_m2_;
    speed_hat_mps_ = speed_ref_mps_;
    slip_rate_per_s_ = 0.0;
    previous_slip_ = 0.0;
    has_previous_ = false;
  }

  int32_t step(const hil_controller_inputs& in, hil_controller_outputs& out) noexcept {
    const double slip = in.slip;
    const double target = in.target_slip;
    // A non-finite slip or target: valve neutral, state kept for when the input is back (the
    // ECU's own input checks decide on its safe state).
    if (!std::isfinite(slip) || !std::isfinite(target)) {
      out.valve_V = static_cast<float>(neutral_V_);
      fill_state(out, 1.0);
      return 0;
    }

    update_schedule_inputs(in);
    const double sigma = schedule();
    const double kp = sigma * kp_ref_V_;
    const double ki = sigma * ki_ref_V_per_s_;
    const double kd = sigma * kd_ref_Vs_;

    if (with_derivative_) {
      const double raw_rate = has_previous_ ? (slip - previous_slip_) / period_s_ : 0.0;
      slip_rate_per_s_ += derivative_alpha_ * (raw_rate - slip_rate_per_s_);
      previous_slip_ = slip;
      has_previous_ = true;
    }

    const double e = slip - target;
    const double pd_V = kp * e + (with_derivative_ ? kd * slip_rate_per_s_ : 0.0);
    const double increment_V = ki * e * period_s_;
    const double trial_V = pd_V + integral_V_ + increment_V;
    const bool winds_up = (trial_V > u_max_V_ && increment_V > 0.0) || (trial_V < u_min_V_ && increment_V < 0.0);
    if (!winds_up) integral_V_ = std::clamp(integral_V_ + increment_V, u_min_V_, u_max_V_);
    const double u_V = std::clamp(pd_V + integral_V_, u_min_V_, u_max_V_);

    out.valve_V = static_cast<float>(valve_voltage_V(u_V));
    out.telemetry[HIL_TEL_ERROR] = static_cast<float>(e);
    out.telemetry[HIL_TEL_COMMAND] = static_cast<float>(u_V);
    fill_state(out, sigma);
    return 0;
  }

  [[nodiscard]] uint32_t param_count() const noexcept { return with_derivative_ ? kPidParamCount : kPiParamCount; }

  int32_t get_param(uint32_t index, double& value) const noexcept {
    if (index >= param_count()) return 1;
    switch (index) {
      case kKpRef:
        value = kp_ref_V_;
        break;
      case kKiRef:
        value = ki_ref_V_per_s_;
        break;
      case kScheduleMin:
        value = schedule_min_;
        break;
      case kScheduleMax:
        value = schedule_max_;
        break;
      case kSoilFilterTau:
        value = soil_tau_s_;
        break;
      case kOutputLimit:
        value = output_limit_V_;
        break;
      case kKdRef:
        value = kd_ref_Vs_;
        break;
      case kDerivativeFilterTau:
        value = derivative_tau_s_;
        break;
      default:
        return 1;
    }
    return 0;
  }

  // Live: the three reference gains (checked against the table by the bench; refused if not
  // finite anyway). The rest shapes limits and filters: configure time only.
  int32_t set_param(uint32_t index, double value) noexcept {
    if (index >= param_count() || !std::isfinite(value) || value < 0.0) return 1;
    switch (index) {
      case kKpRef:
        kp_ref_V_ = value;
        return 0;
      case kKiRef:
        ki_ref_V_per_s_ = value;
        return 0;
      case kKdRef:
        kd_ref_Vs_ = value;
        return 0;
      default:
        return 1;
    }
  }

 private:
  void update_schedule_inputs(const hil_controller_inputs& in) noexcept {
    const double depth_m = in.depth_m;
    const double draft_N = in.draft_N;
    if (std::isfinite(depth_m) && std::isfinite(draft_N) && depth_m >= kMinDepthForSoilEstimate_m && draft_N > 0.0) {
      // A single wild draft reading (a pin spike) must not swing the gains: bound the raw value to a
      // decade around the reference before it enters the filter.
      const double raw =
          std::clamp(draft_N / (depth_m * plough_width_m_), 0.1 * soil_k_ref_N_per_m2_, 10.0 * soil_k_ref_N_per_m2_);
      soil_k_hat_N_per_m2_ += soil_alpha_ * (raw - soil_k_hat_N_per_m2_);
    }
    const double speed_mps = in.ground_speed_mps;
    if (std::isfinite(speed_mps)) {
      speed_hat_mps_ += soil_alpha_ * (std::max(speed_mps, kMinSpeed_mps) - speed_hat_mps_);
    }
  }

  [[nodiscard]] double schedule() const noexcept {
    const double sigma = (soil_k_ref_N_per_m2_ / soil_k_hat_N_per_m2_) * (speed_hat_mps_ / speed_ref_mps_);
    return std::clamp(sigma, schedule_min_, schedule_max_);
  }

  [[nodiscard]] double valve_voltage_V(double u_V) const noexcept {
    double v = neutral_V_;
    if (u_V > zero_band_V_) {
      v = lift_open_V_ + u_V;
    } else if (u_V < -zero_band_V_) {
      v = lower_open_V_ + u_V;
    }
    return std::clamp(v, valve_min_V_, valve_max_V_);
  }

  void fill_state(hil_controller_outputs& out, double sigma) const noexcept {
    out.telemetry[HIL_TEL_KP] = static_cast<float>(sigma * kp_ref_V_);
    out.telemetry[HIL_TEL_KI] = static_cast<float>(sigma * ki_ref_V_per_s_);
    out.telemetry[HIL_TEL_KD] = static_cast<float>(with_derivative_ ? sigma * kd_ref_Vs_ : 0.0);
    out.telemetry[HIL_TEL_AUX0] = static_cast<float>(integral_V_);
    out.telemetry[HIL_TEL_AUX1] = static_cast<float>(sigma);
    out.telemetry[HIL_TEL_AUX2] = static_cast<float>(soil_k_hat_N_per_m2_);
    out.telemetry[HIL_TEL_AUX3] = static_cast<float>(speed_hat_mps_);
  }

  bool with_derivative_;
  // Parameters in effect.
  double kp_ref_V_ = 0.0, ki_ref_V_per_s_ = 0.0, kd_ref_Vs_ = 0.0;
  double schedule_min_ = 1.0, schedule_max_ = 1.0, soil_tau_s_ = 1.0, output_limit_V_ = 0.0;
  double derivative_tau_s_ = 1.0;
  // Calibration.
  double period_s_ = 0.0;
  double valve_min_V_ = 0.0, valve_max_V_ = 0.0, neutral_V_ = 0.0, lift_open_V_ = 0.0, lower_open_V_ = 0.0;
  double zero_band_V_ = 0.0, plough_width_m_ = 0.0, soil_k_ref_N_per_m2_ = 0.0, speed_ref_mps_ = 0.0;
  double u_min_V_ = 0.0, u_max_V_ = 0.0;
  double soil_alpha_ = 1.0, derivative_alpha_ = 1.0;
  // State.
  double integral_V_ = 0.0, soil_k_hat_N_per_m2_ = 0.0, speed_hat_mps_ = 0.0;
  double slip_rate_per_s_ = 0.0, previous_slip_ = 0.0;
  bool has_previous_ = false;
};

void write_error(char* error, std::size_t error_size, const char* name, const char* what) noexcept {
  if (error != nullptr && error_size > 0) (void)std::snprintf(error, error_size, "%s: %s", name, what);
}

}  // namespace

// The opaque instance of the ABI.
struct hil_controller {
  GainScheduledPid law;
};

namespace {

template <bool WithDerivative>
hil_controller* create_instance(const double* params, const hil_calibration* cal, char* error,
                                std::size_t error_size) noexcept {
  const char* name = WithDerivative ? "gain-scheduled-pid" : "gain-scheduled";
  try {
    if (params == nullptr || cal == nullptr)
      throw std::invalid_argument("create() needs the parameters and the calibration");
    return new hil_controller{GainScheduledPid(params, *cal, WithDerivative)};
  } catch (const std::exception& ex) {
    write_error(error, error_size, name, ex.what());
  } catch (...) {
    write_error(error, error_size, name, "unknown exception in create()");
  }
  return nullptr;
}

}  // namespace

// The descriptor's function pointers have C language linkage (the struct is declared extern "C"):
// the functions they point to are given it too.
extern "C" {

static hil_controller* create_pi(const double* params, const hil_calibration* cal, char* error, size_t error_size) {
  return create_instance<false>(params, cal, error, error_size);
}

static hil_controller* create_pid(const double* params, const hil_calibration* cal, char* error, size_t error_size) {
  return create_instance<true>(params, cal, error, error_size);
}

static void destroy(hil_controller* self) { delete self; }

static void reset(hil_controller* self) { self->law.reset(); }

static int32_t step(hil_controller* self, const hil_controller_inputs* in, hil_controller_outputs* out) {
  return self->law.step(*in, *out);
}

static int32_t get_param(const hil_controller* self, uint32_t index, double* value) {
  return self->law.get_param(index, *value);
}

static int32_t set_param(hil_controller* self, uint32_t index, double value) {
  return self->law.set_param(index, value);
}

static const hil_controller_descriptor kDescriptors[] = {
    {HIL_CONTROLLER_ABI_VERSION,
     static_cast<uint32_t>(sizeof(hil_controller_descriptor)),
     "gain-scheduled",
     "PI with gains scheduled on the estimated soil resistance and the ground speed (C++17 example)",
     kPidParams,
     kPiParamCount,
     0u,
     {"integral", "schedule", "soil_k_hat", "ground_speed"},
     {"V", "1", "N/m^2", "m/s"},
     "V",
     create_pi,
     destroy,
     reset,
     step,
     get_param,
     set_param},
    {HIL_CONTROLLER_ABI_VERSION,
     static_cast<uint32_t>(sizeof(hil_controller_descriptor)),
     "gain-scheduled-pid",
     "the same schedule, plus a filtered derivative on the slip (C++17 example)",
     kPidParams,
     kPidParamCount,
     0u,
     {"integral", "schedule", "soil_k_hat", "ground_speed"},
     {"V", "1", "N/m^2", "m/s"},
     "V",
     create_pid,
     destroy,
     reset,
     step,
     get_param,
     set_param},
};

HIL_CONTROLLER_EXPORT uint32_t hil_controller_abi_version(void) { return HIL_CONTROLLER_ABI_VERSION; }

HIL_CONTROLLER_EXPORT const hil_controller_descriptor* hil_controller_get(uint32_t index) {
  return index < sizeof(kDescriptors) / sizeof(kDescriptors[0]) ? &kDescriptors[index] : nullptr;
}

}  // extern "C"
