#include "hil/ecu/valve_map.hpp"

namespace hil::ecu {

float valve_voltage_for_ratio(float r, const ValveCalibration& c) noexcept {
  float u = c.neutral_V;
  if (r > 0.0f) {
    u = r <= c.lift_break_ratio ? r / c.lift_gain_per_V + c.lift_open_V
                                : r / c.lift_gain_per_V + c.lift_second_offset_V;
  } else if (r < 0.0f) {
    const float m = -r;
    u = m <= c.lower_break_ratio ? c.lower_open_V - m / c.lower_gain_per_V
                                 : c.lower_second_offset_V - m / c.lower_gain_per_V;
  }
  if (u < c.min_V) u = c.min_V;
  if (u > c.max_V) u = c.max_V;
  return u;
}

}  // namespace hil::ecu
