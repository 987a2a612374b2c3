// The paper's incremental fuzzy PID slip controller (the comparison baseline for the SMC).
//
// Each control period Ts:
//   e  = slip - target,  ec = de/dt (backward difference, slip/s; 0 on the first step)
//   E  = clamp(e_scale·e, ±input_half_range),  EC = clamp(ec_scale·ec, ±input_half_range)
//   (ΔKp, ΔKi, ΔKd) = infer(E, EC)       Mamdani min–max over the 49 rules, centroid
//   Kp = max(0, kp0 + q_p·ΔKp),  Ki = max(0, ki0 + q_i·ΔKi),  Kd = max(0, kd0 + q_d·ΔKd)
//   Δu = Kp·(e_k − e_k−1) + Ki·Ts·e_k + (Kd/Ts)·(e_k − 2·e_k−1 + e_k−2)      (velocity form)
//        (optionally slip instead of e in the last term: derivative_on_measurement)
//   u  = clamp(u_prev + Δu, command range),  valve_V = output stage(u)
// On the first samples after construction or reset() e_k−1 = e_k−2 = e_k, and u_prev = 0: the
// controller starts bumplessly at u = 0, so the error present at start is acted on only through
// the integral term (the proportional term acts on changes of e).
// Anti-windup: u itself is the accumulator and is clamped, so it cannot wind up.
// The command range is ±output_limit_V narrowed to what the output stage can deliver, as in
// PidController.
//
// Fuzzy sets: seven Gaussians NB..PB per variable, centres at k·half_range/3 (k = −3..3). With the
// default sigmas, neighbouring sets cross at μ = 0.5: σ = spacing / (2·sqrt(2·ln 2)).
// Centroid: trapezoidal rule over kCentroidGridPoints points spanning the output universe.
//
// Real-time contract: construction validates (may throw std::invalid_argument) and tabulates the
// output membership functions; update(), reset(), telemetry(), infer() are noexcept,
// allocation-free and run bounded loops (49 rules, 7×kCentroidGridPoints grid cells per output).
// A non-finite slip or target is rejected: neutral_V out, state untouched, counted.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "hil/ecu/controller.hpp"

namespace hil::ecu {

// Linguistic terms; the value is the signed index of the set's centre in units of spacing.
enum class FuzzyTerm : std::int8_t { NB = -3, NM = -2, NS = -1, ZO = 0, PS = 1, PM = 2, PB = 3 };

inline constexpr std::size_t kFuzzyTermCount = 7;
inline constexpr std::size_t kCentroidGridPoints = 201;

// 0..6 index (NB = 0) of a term, for table look-up.
constexpr std::size_t term_index(FuzzyTerm t) noexcept {
  const int index = static_cast<int>(t) + 3;
  return static_cast<std::size_t>(index);
}

// Rows e = NB..PB, columns ec = NB..PB: table[term_index(e)][term_index(ec)].
using FuzzyRuleTable = std::array<std::array<FuzzyTerm, kFuzzyTermCount>, kFuzzyTermCount>;

// The standard self-tuning tables (Liu Jinkun style) from docs/model-research.md §5; the paper
// itself does not print its tables.
namespace fuzzy_rules {
using enum FuzzyTerm;
// clang-format off
inline constexpr FuzzyRuleTable kDeltaKp = {{
    {PB, PB, PM, PM, PS, ZO, ZO},
    {PB, PB, PM, PS, PS, ZO, NS},
    {PM, PM, PM, PS, ZO, NS, NS},
    {PM, PM, PS, ZO, NS, NM, NM},
    {PS, PS, ZO, NS, NS, NM, NM},
    {PS, ZO, NS, NM, NM, NM, NB},
    {ZO, ZO, NM, NM, NM, NB, NB},
}};
inline constexpr FuzzyRuleTable kDeltaKi = {{
    {NB, NB, NM, NM, NS, ZO, ZO},
    {NB, NB, NM, NS, NS, ZO, ZO},
    {NB, NM, NS, NS, ZO, PS, PS},
    {NM, NM, NS, ZO, PS, PM, PM},
    {NM, NS, ZO, PS, PS, PM, PB},
    {ZO, ZO, PS, PS, PM, PB, PB},
    {ZO, ZO, PS, PM, PM, PB, PB},
}};
inline constexpr FuzzyRuleTable kDeltaKd = {{
    {PS, NS, NB, NB, NB, NM, PS},
    {PS, NS, NB, NM, NM, NS, ZO},
    {ZO, NS, NM, NM, NS, NS, ZO},
    {ZO, NS, NS, NS, NS, NS, ZO},
    {ZO, ZO, ZO, ZO, ZO, ZO, ZO},
    {PB, NS, PS, PS, PS, PS, PB},
    {PB, PM, PM, PM, PS, PS, PB},
}};
// clang-format on
}  // namespace fuzzy_rules

// σ for seven sets on ±half_range whose neighbours cross at μ = 0.5.
constexpr float crossing_half_sigma(float half_range) noexcept {
  constexpr float kTwoSqrtTwoLn2 = 2.35482004503f;  // 2·sqrt(2·ln 2)
  return (half_range / 3.0f) / kTwoSqrtTwoLn2;
}

struct FuzzyPidParams {
  // Fuzzy inputs e (1) and ec (1/s) after quantisation: universe [−input_half_range, +...].
  float input_half_range = 0.6f;
  float input_sigma = crossing_half_sigma(0.6f);  // ≈ 0.0849, same units as the universe
  // Outputs ΔKp, ΔKi, ΔKd: universe [−output_half_range, +...] (dimensionless corrections).
  float output_half_range = 5.0f;
  float output_sigma = crossing_half_sigma(5.0f);  // ≈ 0.708
  float e_scale = 1.0f;                            // quantisation factor of e, 1 per unit slip (> 0)
  float ec_scale = 1.0f;                           // quantisation factor of ec, s per unit slip (> 0)
  float kp0 = 12.0f;                               // V per unit slip, initial Kp (paper)
  float ki0 = 0.5f;                                // V/(slip·s), initial Ki (paper)
  float kd0 = 1.5f;                                // V·s/slip, initial Kd (paper)
  float q_p = 1.0f;                                // V per unit slip per unit ΔKp (>= 0; not given by the paper)
  float q_i = 0.1f;                                // V/(slip·s) per unit ΔKi (>= 0; not given by the paper)
  float q_d = 0.3f;                                // V·s/slip per unit ΔKd (>= 0; not given by the paper)
  float period_s = 0.01f;                          // s, control period Ts (> 0)
  float output_limit_V = 2.0f;                     // V beyond the dead band, |u| limit (> 0)
  // false: the D increment uses the error, (Kd/Ts)·(e_k − 2e_k−1 + e_k−2), as specified.
  // true: it uses the measured slip instead (target changes do not reach the D term). With the
  // clamped accumulator, a target step otherwise gives a D doublet whose first half is clipped
  // and whose second half drives the valve to the opposite limit (test/ecu/fuzzy_pid_test.cpp,
  // TargetStepDoubletWithDerivativeOnErrorAndNotOnMeasurement).
  bool derivative_on_measurement = false;
  // The rule tables (model-research 5, Liu Jinkun's) are written for the usual e = target - output:
  // row NB ("output far above target") gives PB for dKp. true feeds them (target - slip) and its
  // rate, so that a slip excursion above target (the anti-slip case) raises Kp as the paper's
  // tuning principle (1) says; false feeds slip - target unchanged.
  bool tables_use_target_minus_slip = true;
  ValveOutputStage stage{};
};

// Defuzzified gain corrections, each on [−output_half_range, output_half_range].
struct FuzzyGains {
  float delta_kp;
  float delta_ki;
  float delta_kd;
};

class FuzzyPidController final : public SlipController {
 public:
  FuzzyPidController() : FuzzyPidController(FuzzyPidParams{}) {}
  // Throws std::invalid_argument naming the offending value.
  explicit FuzzyPidController(const FuzzyPidParams& params);

  void reset() noexcept override;
  float update(const SensorSignals& in, float target_slip) noexcept override;
  ControllerTelemetry telemetry() const noexcept override;
  const char* name() const noexcept override { return "fuzzy-pid"; }
  float* tunable(ParamId id) noexcept override {
    switch (id) {
      case ParamId::kFuzzyKp0:
        return &params_.kp0;
      case ParamId::kFuzzyKi0:
        return &params_.ki0;
      case ParamId::kFuzzyKd0:
        return &params_.kd0;
      case ParamId::kFuzzyQp:
        return &params_.q_p;
      case ParamId::kFuzzyQi:
        return &params_.q_i;
      case ParamId::kFuzzyQd:
        return &params_.q_d;
      case ParamId::kFuzzyEScale:
        return &params_.e_scale;
      case ParamId::kFuzzyEcScale:
        return &params_.ec_scale;
      default:
        return nullptr;
    }
  }

  // Pure fuzzy inference on quantised inputs (e_scale/ec_scale already applied); the inputs are
  // clamped to the input universe here.
  FuzzyGains infer(float e_q, float ec_q) const noexcept;
  // Membership degree (0..1) of x in an input set / of y in an output set.
  float input_membership(FuzzyTerm set, float x) const noexcept;
  float output_membership(FuzzyTerm set, float y) const noexcept;

  const FuzzyPidParams& params() const noexcept { return params_; }
  float command_min_V() const noexcept { return u_min_V_; }
  float command_max_V() const noexcept { return u_max_V_; }
  std::uint32_t non_finite_inputs() const noexcept { return non_finite_inputs_; }

 private:
  using Strengths = std::array<float, kFuzzyTermCount>;
  float centroid(const Strengths& strength_by_output_set) const noexcept;

  FuzzyPidParams params_;
  float inv_period_per_s_;
  float u_min_V_;
  float u_max_V_;
  // Output membership functions tabulated on the centroid grid at construction.
  std::array<float, kCentroidGridPoints> grid_y_{};
  std::array<std::array<float, kCentroidGridPoints>, kFuzzyTermCount> output_mu_{};

  float u_prev_V_ = 0.0f;
  float e_prev_ = 0.0f;      // e_k−1
  float e_prev2_ = 0.0f;     // e_k−2
  float slip_prev_ = 0.0f;   // slip_k−1 (derivative on measurement)
  float slip_prev2_ = 0.0f;  // slip_k−2
  bool has_previous_ = false;
  std::uint32_t non_finite_inputs_ = 0;
  ControllerTelemetry telemetry_{};
};

}  // namespace hil::ecu
