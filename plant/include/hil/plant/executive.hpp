// The plant executive: the one place where a control period of the plant happens, for every
// mode. Per period: the scenario's target to the ECU (HostCommand), the sensor frames out (the
// measured signals of the I/O models, io.hpp), the answer in, then the ticks of the period with
// zero-order hold: the sensors sampled, command supervision and latency, the valve driver, the
// plant record (series and telemetry), scenario edge events, integration, work counters and step
// status. How it is paced is a policy (NASA Trick's executive, ros2_control's update loop):
//
//   AsFastAsPossible  offline: after the sensors (and the LockstepSync) went out, the peer (the
//                     ECU task in this process) runs on them; its command must answer the period.
//   Lockstep          plantd --lockstep: the same, the answer awaited on the bus (wall-clock
//                     timeout); equal to offline bit for bit.
//   Deadline          plantd in real time: one tick per release of a DeadlinePacer (absolute
//                     CLOCK_MONOTONIC deadlines). Commands are read every tick. After an overrun
//                     the ticks released meanwhile are skipped (counted): the next executed tick
//                     integrates their interval without I/O, so simulated time stays on the wall
//                     clock; a period whose start was skipped sends no frames (counted).
//
// Timeouts run on simulated time in the first two and on CLOCK_MONOTONIC (since the start) in
// real time. Real-time safe after construction: no allocation (the series is reserved), no
// exceptions, no blocking beyond the pacing.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "hil/bridge/can_bus.hpp"
#include "hil/bridge/can_db.hpp"
#include "hil/bridge/host_node.hpp"
#include "hil/bridge/telemetry.hpp"
#include "hil/plant/assembly.hpp"
#include "hil/plant/io.hpp"
#include "hil/plant/io_faults.hpp"
#include "hil/plant/live_faults.hpp"
#include "hil/plant/node.hpp"
#include "hil/runtime/clock.hpp"
#include "hil/runtime/timing.hpp"

namespace hil::plant {

// The ECU's part in a single-process run: runs its task on the frames sent so far, at the
// simulated time `now_ns` of the period they belong to.
class InProcessPeer {
 public:
  virtual ~InProcessPeer() = default;
  virtual void run_pending(std::int64_t now_ns) noexcept = 0;
  // True once the peer's owner wants the run to end early (checked after each tick, as a stop
  // signal is): a step API abandoning an episode.
  [[nodiscard]] virtual bool wants_stop() const noexcept { return false; }
};

struct AsFastAsPossible {
  InProcessPeer* peer;
};
// Lockstep: an ECU that answered the last period, or whose command of an earlier period arrives
// while the plant waits, is alive; a late answer of a live ECU (a loaded host) is waited for at
// least kLiveEcuWait_ns, so the run does not depend on the host's speed; once a period went
// unanswered and nothing comes (the ECU is down: a process fault) each period waits `timeout_ns`.
inline constexpr std::int64_t kLiveEcuWait_ns = 2'000'000'000;
struct Lockstep {
  runtime::Clock* wall;     // for the answer timeout only
  std::int64_t timeout_ns;  // wall time to wait for the answer of one period (see above)
};
struct Deadline {
  runtime::DeadlinePacer* pacer;  // ticks of the plant's tick length
};
using PlantPacing = std::variant<AsFastAsPossible, Lockstep, Deadline>;

struct ExecutiveSettings {
  std::int64_t ticks_per_period = 10;  // the ECU's control period in plant ticks
  std::int64_t periods = 0;            // length of the run
  bool drive_host = true;              // play the scenario's target to the ECU as HostCommand
  bridge::db::ControllerId controller = bridge::db::ControllerId::kSmc;  // what HostCommand selects
  bool enable = true;
  std::string controller_name = "smc";  // for the run-start event
};

struct ExecutiveCounters {
  std::int64_t periods = 0;             // periods whose frames went out
  std::int64_t failed_ticks = 0;        // integrator failures (StepStatus != kOk)
  std::int64_t unanswered_periods = 0;  // lockstep / offline: no matching command arrived
  std::int64_t skipped_ticks = 0;       // real time: integrated without I/O after an overrun
  std::int64_t skipped_periods = 0;     // real time: periods whose start was skipped
};

struct PlantRun {
  std::vector<hil_lcm::plant_state_t> series;  // one record per control period
  std::vector<double> soil_edges, target_edges;
  ExecutiveCounters counters;
  WorkCounters work;
  double simulated_s = 0.0;
  bool stopped_by_policy = false;             // real time: the overrun policy ended the run
  bool stopped_by_signal = false;             // SIGINT / SIGTERM
  bool stopped_by_peer = false;               // offline: the in-process peer asked (wants_stop)
  std::optional<runtime::TickTiming> timing;  // real time only
};

// Number of control periods in `duration_s`.
[[nodiscard]] std::int64_t periods_in(double duration_s, double period_s) noexcept;

class PlantExecutive {
 public:
  // `plant`, `bus` and `telemetry` (may be null) must outlive the executive.
  PlantExecutive(PlantAssembly& plant, bridge::CanBus& bus, const PlantNodeSettings& node_settings,
                 const ExecutiveSettings& settings, bridge::TelemetryPublisher* telemetry);

  // Live I/O faults offered in `slot` (may be null: none) are taken at each tick boundary of
  // run(), applied from that tick on and offered to the telemetry as a FAULT run event. `slot`
  // must outlive the executive.
  void take_live_faults(LiveFaultSlot* slot) noexcept { live_ = slot; }

  // Runs the scenario from the present state to its end (or a stop) with the given pacing.
  [[nodiscard]] PlantRun run(const PlantPacing& pacing);

  // During run(): the newest period's plant record (the series' last row), null before the
  // first. For an in-process peer that looks at the plant's truth between periods.
  [[nodiscard]] const hil_lcm::plant_state_t* latest_record() const noexcept { return latest_; }

  [[nodiscard]] PlantNode& node() noexcept { return node_; }
  [[nodiscard]] const SensorSuite& sensors() const noexcept { return sensors_; }
  [[nodiscard]] const LatencyModel& latency() const noexcept { return latency_; }
  [[nodiscard]] const ExecutiveSettings& settings() const noexcept { return settings_; }

 private:
  struct Period;
  bool await_answer(const PlantPacing& pacing, std::uint8_t echo, std::int64_t now_ns) noexcept;
  void take_live_fault(std::int64_t now_ns) noexcept;

  PlantAssembly& plant_;
  bridge::CanBus& bus_;
  ExecutiveSettings settings_;
  bridge::TelemetryPublisher* telemetry_;
  PlantNode node_;
  std::optional<bridge::HostNode> host_;
  SensorSuite sensors_;
  ValveDriver valve_driver_;
  LatencyModel latency_;
  IoFaults io_faults_;  // the scenario's sensor and valve faults, and the live ones
  LiveFaultSlot* live_ = nullptr;
  const hil_lcm::plant_state_t* latest_ = nullptr;  // into the reserved series of run()
  bool ecu_answered_last_ = true;                   // lockstep: the last period was answered (the ECU is alive)
  // Outside real time, a period's commands and valve voltages, applied ahead at its start (sized
  // at construction): what the integrator holds and for how long.
  std::vector<AppliedCommand> applied_;
  std::vector<double> valve_V_;
  std::vector<std::int64_t> held_until_;  // per tick of the period: the next tick with another voltage
};

}  // namespace hil::plant
