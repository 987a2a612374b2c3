// Plain positional PID slip controller (the baseline the fuzzy PID is tuned from).
//
//   e = slip - target,  u = Kp·e + Ki·∫e dt + Kd·de/dt,  valve_V = output stage(u)
//
// Discretisation at the control period Ts: the integral is a running sum Ki·e·Ts (backward
// Euler, so the current sample counts), the derivative is the backward difference of the error
// (derivative on the error; 0 on the first step after construction or reset()).
// u is limited to ±output_limit_V, narrowed to what the output stage can deliver
// ([min_V - lower_open_V, max_V - lift_open_V]); see command_min_V()/command_max_V().
// Anti-windup: conditional integration (the integral is frozen while the output is saturated
// and the error would drive it further in) plus a clamp of the integral term to that same range.
//
// Real-time contract: construction validates and may throw std::invalid_argument; update(),
// reset(), telemetry() are noexcept, allocation-free, loop-free. A non-finite slip or target is
// rejected: the output is neutral_V, the state is left untouched and non_finite_inputs() counts it.
#pragma once

#include <cstdint>

#include "hil/ecu/controller.hpp"

namespace hil::ecu {

struct PidParams {
  float kp = 12.0f;             // V per unit slip (paper's initial fuzzy-PID gain)
  float ki = 0.5f;              // V/(slip·s)
  float kd = 1.5f;              // V·s/slip
  float period_s = 0.01f;       // s, control period Ts (> 0)
  float output_limit_V = 2.0f;  // V beyond the dead band, |u| limit (> 0)
  ValveOutputStage stage{};
};

class PidController final : public SlipController {
 public:
  PidController() : PidController(PidParams{}) {}
  // Throws std::invalid_argument naming the offending value (negative gain, Ts <= 0, ...).
  explicit PidController(const PidParams& params);

  void reset() noexcept override;
  float update(const SensorSignals& in, float target_slip) noexcept override;
  ControllerTelemetry telemetry() const noexcept override;
  const char* name() const noexcept override { return "pid"; }
  float* tunable(ParamId id) noexcept override {
    switch (id) {
      case ParamId::kPidKp:
        return &params_.kp;
      case ParamId::kPidKi:
        return &params_.ki;
      case ParamId::kPidKd:
        return &params_.kd;
      default:
        return nullptr;
    }
  }

  const PidParams& params() const noexcept { return params_; }
  float command_min_V() const noexcept { return u_min_V_; }  // lower limit of u, V (< 0)
  float command_max_V() const noexcept { return u_max_V_; }  // upper limit of u, V (> 0)
  float integral_V() const noexcept { return integral_V_; }  // Ki·∫e dt, V
  std::uint32_t non_finite_inputs() const noexcept { return non_finite_inputs_; }

 private:
  PidParams params_;
  float inv_period_per_s_;
  float u_min_V_;
  float u_max_V_;

  float integral_V_ = 0.0f;
  float previous_error_ = 0.0f;
  bool has_previous_ = false;
  std::uint32_t non_finite_inputs_ = 0;
  ControllerTelemetry telemetry_{};
};

}  // namespace hil::ecu
