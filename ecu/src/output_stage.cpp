#include <cmath>

#include "detail.hpp"
#include "hil/ecu/controller.hpp"

namespace hil::ecu {

float voltage_beyond_dead_band(float u_V, const ValveOutputStage& stage) noexcept {
  if (!std::isfinite(u_V) || std::fabs(u_V) <= stage.zero_band_V) return stage.neutral_V;
  const float v = u_V > 0.0f ? stage.lift_open_V + u_V : stage.lower_open_V + u_V;
  return detail::clamp(v, stage.min_V, stage.max_V);
}

}  // namespace hil::ecu
