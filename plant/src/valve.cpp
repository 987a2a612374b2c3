#include "hil/plant/valve.hpp"

namespace hil::plant {

// Voltages where each branch of eq. (17) starts and ends:
//   lift:  first branch from lift_open_V up to lift_open_V + break/gain (R = break), then R is held
//          until the second branch reaches the same R at lift_second_offset_V + break/gain.
//   lower: mirrored below lower_open_V.
ValveBranch ValveFlowMap::branch(double U) const noexcept {
  if (U > p_.lift_open_V) {
    const double second_start = p_.lift_second_offset_V + p_.lift_break_ratio / p_.lift_gain;
    return U < second_start ? ValveBranch::kLiftFirst : ValveBranch::kLiftSecond;
  }
  if (U < p_.lower_open_V) {
    const double second_start = p_.lower_second_offset_V - p_.lower_break_ratio / p_.lower_gain;
    return U > second_start ? ValveBranch::kLowerFirst : ValveBranch::kLowerSecond;
  }
  return ValveBranch::kDeadBand;
}

double ValveFlowMap::ratio(double U) const noexcept {
  switch (branch(U)) {
    case ValveBranch::kLiftFirst: {
      const double r = p_.lift_gain * (U - p_.lift_open_V);
      return r < p_.lift_break_ratio ? r : p_.lift_break_ratio;
    }
    case ValveBranch::kLiftSecond:
      return p_.lift_gain * (U - p_.lift_second_offset_V);
    case ValveBranch::kLowerFirst: {
      const double r = p_.lower_gain * (p_.lower_open_V - U);
      return -(r < p_.lower_break_ratio ? r : p_.lower_break_ratio);
    }
    case ValveBranch::kLowerSecond:
      return -p_.lower_gain * (p_.lower_second_offset_V - U);
    case ValveBranch::kDeadBand:
      break;
  }
  return 0.0;
}

}  // namespace hil::plant
