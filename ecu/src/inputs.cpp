#include "hil/ecu/inputs.hpp"

#include <cmath>

namespace hil::ecu {

const SensorSignals& InputProcessing::update(const RawInputs& in, bool speeds_valid) noexcept {
  const auto& c = cal_;
  s_.ground_speed_mps = in.ground_speed_mps;
  s_.theoretical_speed_mps = in.wheel_speed_rad_s * c.rolling_radius_m;
  // Slip from the two measured speeds, 1 - v / v_t, through the ECU's filter, only while both are
  // measured. A speed sensor that reports no measurement (or frames that are not valid) leaves the
  // slip unknown: the ECU is Safe then (node.cpp) and the slip, filtered and unfiltered, holds its
  // last value; no made-up value (a "full slip" of a silent radar) is fed to the filter, and the
  // first valid measurement re-seeds it, so the slip the ECU controls on when it is back in Run is
  // the measured one, not a lag behind a value that never was (docs/reliability.md).
  if (!speeds_valid) {
    started_ = false;
  } else {
    float slip = 0.0f;
    if (s_.theoretical_speed_mps > c.min_theoretical_speed_mps) {
      slip = 1.0f - in.ground_speed_mps / s_.theoretical_speed_mps;
      slip = slip < 0.0f ? 0.0f : (slip > c.max_slip ? c.max_slip : slip);
    }
    raw_slip_ = slip;
    if (!started_ || !(c.slip_filter_time_constant_s > 0.0f)) {
      s_.slip = slip;
    } else {
      const float alpha = 1.0f - std::exp(-c.period_s / c.slip_filter_time_constant_s);
      s_.slip += alpha * (slip - s_.slip);
    }
    started_ = true;
  }
  // Hitch: the stroke as measured; depth through the nominal linkage map.
  s_.stroke_m = in.stroke_m;
  const float depth = c.nominal_depth_m - c.depth_gain * (in.stroke_m - c.nominal_stroke_m);
  s_.depth_m = depth > 0.0f ? depth : 0.0f;
  s_.pressure_Pa = in.pressure_Pa;
  // Soil forces: the draft as the pins measure it, R_V from the nominal ratio.
  s_.draft_N = in.draft_N;
  s_.vertical_force_N = c.vertical_ratio * in.draft_N;
  // Drive force from the engine controller's torque (quasi-static driveline).
  const float torque = in.engine_torque_pct * 0.01f * c.reference_torque_Nm;
  const float drive = (torque - c.accessory_torque_Nm) * c.overall_ratio * c.driveline_efficiency / c.rolling_radius_m;
  s_.drive_force_N = drive > 0.0f ? drive : 0.0f;
  // Axle loads from the static load model.
  const float front =
      (c.cg_ahead_of_rear_axle_m * c.tractor_weight_N - c.plough_cg_behind_rear_axle_m * c.plough_weight_N -
       c.draft_point_behind_rear_axle_m * s_.vertical_force_N + c.draft_depth_fraction * s_.depth_m * s_.draft_N) /
      c.wheelbase_m;
  s_.front_axle_load_N = front;
  s_.rear_axle_load_N = c.tractor_weight_N + c.plough_weight_N + s_.vertical_force_N - front;
  return s_;
}

}  // namespace hil::ecu
