// The ECU's parameters an operator reads and writes over ParamSet / ParamAck while the bench runs
// (`hil set`, `hil get`; docs/can-protocol.md): the node's target, enable and controller, and every
// controller gain, each with its id on the bus, its name (ecu.toml's section.key, as `hil sweep
// --set` gives it), its unit and the range the ECU accepts, which is the range load_ecu_config
// checks (one table for both). The ECU applies a write between two periods. Firmware-style: a
// constant table, no allocation.
#pragma once

#include <cstdint>
#include <span>
#include <string_view>

namespace hil::ecu {

// ParamSet.ParamId: 1-3 the node, 16- the SMC, 32- the fuzzy PID, 48- the PID.
enum class ParamId : std::uint8_t {
  kTargetSlip = 1,
  kEnable = 2,
  kControllerSelect = 3,
  kSmcC = 16,
  kSmcEpsilon = 17,
  kSmcK = 18,
  kSmcPsi = 19,
  kSmcPositionGain = 20,
  kFuzzyKp0 = 32,
  kFuzzyKi0 = 33,
  kFuzzyKd0 = 34,
  kFuzzyQp = 35,
  kFuzzyQi = 36,
  kFuzzyQd = 37,
  kFuzzyEScale = 38,
  kFuzzyEcScale = 39,
  kPidKp = 48,
  kPidKi = 49,
  kPidKd = 50,
};

inline constexpr std::uint8_t kNodeOwner = 0xFF;  // ParamInfo::owner of the node's own parameters

struct ParamInfo {
  ParamId id;
  const char* name;  // "smc.boundary_layer_psi"; the node's own: "target_slip", "enable", "controller"
  const char* unit;
  double min, max;  // accepted values, inclusive
  const char* description;
  std::uint8_t owner;  // the ControllerId whose gain it is (0 smc, 1 fuzzy PID, 2 PID), or kNodeOwner
};

// Every parameter, in id order.
[[nodiscard]] std::span<const ParamInfo> ecu_params() noexcept;
// nullptr if there is none.
[[nodiscard]] const ParamInfo* find_param(std::uint8_t id) noexcept;
[[nodiscard]] const ParamInfo* find_param(std::string_view name) noexcept;
// A value the ECU accepts for `p` (finite, in [min, max]).
[[nodiscard]] bool in_range(const ParamInfo& p, float v) noexcept;

}  // namespace hil::ecu
