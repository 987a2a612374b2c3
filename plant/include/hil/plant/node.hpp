// The plant's side of the bus (the DS1007's CAN I/O): sensor frames out on their DBC cycle, valve
// commands in with end-to-end checks, zero-order hold, and the command-timeout safe state.
// One implementation for every mode: offline (in-memory bus, same thread as the ECU), lockstep
// and real-time daemons (SocketCAN). Real-time safe after construction: no allocation, no
// exceptions, no blocking (the daemon decides when to wait).
#pragma once

#include <cstdint>

#include "hil/bridge/can_bus.hpp"
#include "hil/bridge/e2e.hpp"
#include "hil/bridge/telemetry.hpp"
#include "hil/plant/integrator.hpp"

namespace hil::plant {

struct PlantNodeSettings {
  std::int64_t sensor_period_ticks = 10;          // 10 ms at a 1 ms tick (the DBC cycle)
  std::int64_t command_timeout_ns = 100'000'000;  // no valid ValveCommand for this long -> neutral
  std::uint16_t recovery_frames = 3;              // valid frames before commands are used again
};

struct PlantNodeCounters {
  std::uint64_t commands_applied = 0;
  std::uint64_t commands_rejected = 0;   // CRC, counter, length, out-of-range voltage
  std::uint64_t neutral_ticks = 0;       // ticks spent in the command-timeout safe state
  std::uint64_t sensor_frames_sent = 0;
  std::uint64_t sensor_frames_dropped = 0;  // bus refused (full queue, interface down)
  std::uint64_t integrator_failures = 0;
  std::uint64_t foreign_frames = 0;      // other ids seen on the bus (ignored)
};

class PlantNode {
 public:
  // `integrator` and `bus` must outlive the node. `now_ns` is the time base of the timeouts: the
  // simulated time in offline/lockstep runs, CLOCK_MONOTONIC in real time.
  PlantNode(PlantIntegrator& integrator, bridge::CanBus& bus, const PlantNodeSettings& settings,
            std::int64_t start_ns);

  // Reads every pending frame; applies the newest valid ValveCommand (zero-order hold). Returns
  // true if a valid command answering sensor counter `answering` arrived (lockstep pairing;
  // pass -1 to ignore).
  bool receive(std::int64_t now_ns, int answering = -1) noexcept;
  // Command timeout supervision and the valve voltage for the next tick.
  void apply(std::int64_t now_ns) noexcept;
  // Integrates one tick.
  StepStatus step() noexcept;
  // True when the current tick starts a sensor period.
  bool sensor_due() const noexcept;
  // Sends the four sensor frames from the present plant outputs. Returns the WheelSlip alive
  // counter used (what the ECU echoes).
  std::uint8_t send_sensors() noexcept;

  // The present plant state as a telemetry sample (fixed size, real-time safe).
  hil_lcm::plant_state_t telemetry_sample(double target_slip) const noexcept;
  // The integrator's work since `since` (CVODE steps, RHS and Jacobian evaluations) as a
  // real-time statistics sample stamped now; the caller adds its timing figures.
  hil_lcm::rt_stats_t work_sample(const WorkCounters& since) const noexcept;

  bool valve_forced_neutral() const noexcept { return forced_neutral_; }
  double commanded_voltage_V() const noexcept { return command_V_; }
  std::uint8_t last_command_echo() const noexcept { return last_echo_; }
  const PlantNodeCounters& counters() const noexcept { return counters_; }
  const PlantIntegrator& integrator() const noexcept { return integ_; }

 private:
  PlantIntegrator& integ_;
  bridge::CanBus& bus_;
  PlantNodeSettings settings_;
  bridge::e2e::E2eChecker checker_;
  bridge::e2e::AliveCounter slip_counter_, hitch_counter_, forces_counter_, loads_counter_;
  double command_V_;
  bool forced_neutral_ = true;
  bool last_step_failed_ = false;
  std::uint8_t last_echo_ = 0;
  PlantNodeCounters counters_{};
};

}  // namespace hil::plant
