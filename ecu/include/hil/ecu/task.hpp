// The ECU task: when the ECU's 10 ms period runs. Written once for every mode; only the pacing
// differs:
//   lockstep / offline : one period per LockstepSync frame from the plant, on simulated time
//                        (PeriodIndex * period); frames that arrive after sync k are stamped
//                        (k + 1) * period, the time of the period they belong to. The answer
//                        echoes the sync's alive counter. Offline, the plant's executive calls
//                        run_pending() in the same thread; ecud's lockstep loop waits on the bus.
//   real time          : one period per release of an absolute-deadline pacer (CLOCK_MONOTONIC,
//                        TIMER_ABSTIME); missed releases are skipped, not run late.
// Each period's ECU record (and, in real time, its timing) is offered to the telemetry.
// Real-time safe after construction.
#pragma once

#include <cstdint>

#include "hil/bridge/can_bus.hpp"
#include "hil/bridge/telemetry.hpp"
#include "hil/ecu/node.hpp"
#include "hil/runtime/timing.hpp"

namespace hil::ecu {

struct EcuTaskCounters {
  std::uint64_t periods = 0;
  std::uint64_t syncs = 0;                 // LockstepSync frames accepted
  std::uint64_t syncs_rejected = 0;        // with a bad CRC or DLC
  std::uint64_t sync_period_mismatch = 0;  // the plant's period differs from ours
  std::uint64_t skipped_periods = 0;       // real time: releases missed during an overrun
};

struct EcuRun {
  EcuTaskCounters counters;
  bool stopped_by_policy = false;
  bool reached_kill_time = false;  // lockstep: the sync of kill_at() came (ecud then dies by SIGKILL)
  runtime::TickTiming timing;      // real time only
};

class EcuTask {
 public:
  // `node`, `bus` (the node's bus) and `telemetry` (may be null) must outlive the task.
  EcuTask(EcuNode& node, bridge::CanBus& bus, std::int64_t period_ns, bridge::TelemetryPublisher* telemetry) noexcept;

  // Lockstep / offline: handles every pending frame; runs one period per LockstepSync. Returns
  // the number of periods run.
  int run_pending() noexcept;
  // ecud in lockstep: waits on the bus and runs periods until a stop signal, `max_run_ns` of
  // wall time (0: no limit) or a period mismatch with the plant.
  [[nodiscard]] EcuRun run_lockstep(runtime::Clock& wall, std::int64_t max_run_ns) noexcept;
  // ecud in real time: one period per release until a stop signal, the end time (0: none) or
  // the overrun policy.
  [[nodiscard]] EcuRun run_deadline(runtime::DeadlinePacer& pacer, std::int64_t max_run_ns) noexcept;

  // Lockstep: a scheduled kill (a process fault) at bench time `at_ns`: the sync of that period
  // is not answered and run_lockstep() returns with reached_kill_time, so that the process dies at
  // exactly that period however late the orchestrator's kill -9 arrives.
  void kill_at(std::int64_t at_ns) noexcept { kill_at_ns_ = at_ns; }
  // Lockstep: a restart at bench time `at_ns` (a process fault's end): every frame and sync before
  // that period is ignored, as if the process were not there yet, so that the ECU's first period
  // is exactly that one however long the process took to start (it is started early, during the
  // fault). The first period run is `first_period_ns()`.
  void start_at(std::int64_t at_ns) noexcept;
  [[nodiscard]] std::int64_t first_period_ns() const noexcept { return first_period_ns_; }
  [[nodiscard]] const EcuTaskCounters& counters() const noexcept { return counters_; }
  // The plant's period as the last mismatching LockstepSync gave it [ns] (0: none).
  [[nodiscard]] std::int64_t plant_period_ns() const noexcept { return plant_period_ns_; }
  [[nodiscard]] std::int64_t period_ns() const noexcept { return period_ns_; }

 private:
  void period(std::int64_t now_ns, std::uint8_t echo) noexcept;

  EcuNode& node_;
  bridge::CanBus& bus_;
  std::int64_t period_ns_;
  bridge::TelemetryPublisher* telemetry_;
  std::int64_t next_index_ = 0;  // period the frames received now belong to
  std::int64_t plant_period_ns_ = 0;
  std::int64_t kill_at_ns_ = INT64_MAX;
  std::int64_t start_at_ns_ = 0;
  std::int64_t first_period_ns_ = -1;  // not run yet
  bool started_ = true;                // false until the sync of start_at
  bool killed_ = false;
  EcuTaskCounters counters_{};
};

}  // namespace hil::ecu
