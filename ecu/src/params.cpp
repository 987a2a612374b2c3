#include "hil/ecu/params.hpp"

#include <array>
#include <cmath>

namespace hil::ecu {
namespace {

constexpr std::uint8_t kSmc = 0, kFuzzy = 1, kPid = 2;

constexpr std::array<ParamInfo, 19> kParams{{
    {ParamId::kTargetSlip, "target_slip", "1", 0.0, 0.9, "target slip", kNodeOwner},
    {ParamId::kEnable, "enable", "0/1", 0.0, 1.0, "slip control enabled (0/1)", kNodeOwner},
    {ParamId::kControllerSelect, "controller", "id", 0.0, 2.0, "controller: 0 smc, 1 fuzzy PID, 2 PID", kNodeOwner},
    {ParamId::kSmcC, "smc.sliding_coeff_C", "1", 1e-3, 100.0, "sliding mode coefficient C", kSmc},
    {ParamId::kSmcEpsilon, "smc.epsilon_per_s", "1/s", 0.0, 100.0, "constant-rate reaching term eps", kSmc},
    {ParamId::kSmcK, "smc.k_per_s", "1/s", 0.0, 100.0, "exponential reaching term k", kSmc},
    {ParamId::kSmcPsi, "smc.boundary_layer_psi", "1", 1e-5, 1.0, "boundary layer thickness psi", kSmc},
    {ParamId::kSmcPositionGain, "smc.position_gain_per_s", "1/s", 0.1, 100.0, "inner piston position loop gain K_x",
     kSmc},
    {ParamId::kFuzzyKp0, "fuzzy_pid.kp0", "V/1", 0.0, 1000.0, "initial Kp", kFuzzy},
    {ParamId::kFuzzyKi0, "fuzzy_pid.ki0", "V/s", 0.0, 1000.0, "initial Ki", kFuzzy},
    {ParamId::kFuzzyKd0, "fuzzy_pid.kd0", "V s", 0.0, 1000.0, "initial Kd", kFuzzy},
    {ParamId::kFuzzyQp, "fuzzy_pid.q_p", "V", 0.0, 100.0, "scale of dKp", kFuzzy},
    {ParamId::kFuzzyQi, "fuzzy_pid.q_i", "V/s", 0.0, 100.0, "scale of dKi", kFuzzy},
    {ParamId::kFuzzyQd, "fuzzy_pid.q_d", "V s", 0.0, 100.0, "scale of dKd", kFuzzy},
    {ParamId::kFuzzyEScale, "fuzzy_pid.e_scale", "1", 1e-3, 1e3, "quantisation factor of e", kFuzzy},
    {ParamId::kFuzzyEcScale, "fuzzy_pid.ec_scale", "s", 1e-4, 1e3, "quantisation factor of ec", kFuzzy},
    {ParamId::kPidKp, "pid.kp", "V/1", 0.0, 1000.0, "proportional gain", kPid},
    {ParamId::kPidKi, "pid.ki", "V/s", 0.0, 1000.0, "integral gain", kPid},
    {ParamId::kPidKd, "pid.kd", "V s", 0.0, 1000.0, "derivative gain", kPid},
}};

}  // namespace

std::span<const ParamInfo> ecu_params() noexcept { return kParams; }

const ParamInfo* find_param(std::uint8_t id) noexcept {
  for (const auto& p : kParams) {
    if (static_cast<std::uint8_t>(p.id) == id) return &p;
  }
  return nullptr;
}

const ParamInfo* find_param(std::string_view name) noexcept {
  for (const auto& p : kParams) {
    if (name == p.name) return &p;
  }
  return nullptr;
}

bool in_range(const ParamInfo& p, float v) noexcept {
  const double d = v;
  return std::isfinite(d) && d >= p.min && d <= p.max;
}

}  // namespace hil::ecu
