// The ECU's side of the bus (the MC9S12XS128's CAN task): sensor frames in with end-to-end checks
// and timeout, host commands (target slip, controller select, enable), the controller, the valve
// command and the ECU status out, and the safe state. Firmware-style: no heap after construction,
// no exceptions, bounded loops. The same code runs offline (in-memory bus) and in ecud.
#pragma once

#include <array>
#include <cstdint>

#include "hil/bridge/can_bus.hpp"
#include "hil/bridge/can_db.hpp"
#include "hil/bridge/e2e.hpp"
#include "hil/bridge/telemetry.hpp"
#include "hil/ecu/controller.hpp"

namespace hil::ecu {

struct EcuNodeSettings {
  std::int64_t period_ns = 10'000'000;            // the 10 ms task
  std::int64_t sensor_timeout_ns = 100'000'000;   // 10 periods without valid sensors -> safe
  std::uint16_t recovery_frames = 10;             // a run of valid frames before leaving safe
  std::uint16_t status_every_periods = 10;        // EcuStatus on its 100 ms cycle
  float neutral_V = 2.8f;
  float target_slip_initial = 0.2f;
  bool enabled_initial = true;
  bridge::db::ControllerId controller_initial = bridge::db::ControllerId::kSmc;
};

struct EcuNodeCounters {
  std::uint64_t periods = 0;
  std::uint64_t periods_in_safe = 0;
  std::uint64_t sensor_frames_ok = 0;
  std::uint64_t sensor_frames_rejected = 0;
  std::uint64_t host_commands = 0;
  std::uint64_t host_commands_rejected = 0;
  std::uint64_t param_requests = 0;
  std::uint64_t tx_dropped = 0;
  std::uint64_t safe_entries = 0;
};

// The ECU's tunable parameters reachable over ParamSet/ParamAck (ids in docs/can-protocol.md).
enum class EcuParam : std::uint8_t { kTargetSlip = 1, kEnable = 2, kControllerSelect = 3 };

class EcuNode {
 public:
  // One controller per ControllerId (smc, fuzzy-pid, pid); any may be null (not selectable).
  EcuNode(bridge::CanBus& bus, const std::array<SlipController*, 3>& controllers,
          const EcuNodeSettings& settings, std::int64_t start_ns);

  // Reads every pending frame. Returns true once a complete new set of the four sensor frames
  // has arrived since the last run_period() (what lockstep waits for).
  bool receive(std::int64_t now_ns) noexcept;
  // One 10 ms task: validity, state machine, controller, ValveCommand (+ EcuStatus on its cycle).
  void run_period(std::int64_t now_ns) noexcept;

  // The ECU's state after the last period as a telemetry sample (fixed size, real-time safe).
  hil_lcm::ecu_state_t telemetry_sample(std::int64_t now_ns) const noexcept;

  bridge::db::EcuState state() const noexcept { return state_; }
  float target_slip() const noexcept { return target_; }
  bool enabled() const noexcept { return enabled_; }
  bridge::db::ControllerId controller_id() const noexcept { return selected_; }
  float last_valve_V() const noexcept { return last_valve_V_; }
  std::uint8_t fault_flags() const noexcept { return fault_flags_; }
  const SensorSignals& sensors() const noexcept { return signals_; }
  const ControllerTelemetry& telemetry() const noexcept { return telemetry_; }
  const EcuNodeCounters& counters() const noexcept { return counters_; }

 private:
  void handle_host(const bridge::CanFrame& f, std::int64_t now_ns) noexcept;
  void handle_param(const bridge::CanFrame& f, std::int64_t now_ns) noexcept;
  void send(const bridge::CanFrame& f) noexcept;
  SlipController* active() const noexcept;

  bridge::CanBus& bus_;
  std::array<SlipController*, 3> controllers_;
  EcuNodeSettings settings_;
  bridge::e2e::E2eChecker checker_;
  bridge::e2e::AliveCounter valve_counter_, status_counter_, ack_counter_;
  SensorSignals signals_{};
  ControllerTelemetry telemetry_{};
  std::uint8_t fresh_ = 0;        // bit per sensor frame received since the last period
  std::uint8_t slip_counter_ = 0; // alive counter of the newest WheelSlip (echoed)
  bridge::db::EcuState state_ = bridge::db::EcuState::kInit;
  bridge::db::ControllerId selected_;
  float target_;
  bool enabled_;
  bool controller_needs_reset_ = true;
  float last_valve_V_;
  std::uint8_t fault_flags_ = 0;
  EcuNodeCounters counters_{};
};

}  // namespace hil::ecu
