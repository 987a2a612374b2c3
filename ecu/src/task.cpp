#include "hil/ecu/task.hpp"

#include <chrono>

#include "hil/bridge/frame_codec.hpp"
#include "hil/runtime/stop.hpp"

namespace hil::ecu {
namespace {

namespace db = bridge::db;
constexpr auto kLockstepIdleWait = std::chrono::milliseconds(50);

}  // namespace

EcuTask::EcuTask(EcuNode& node, bridge::CanBus& bus, std::int64_t period_ns,
                 bridge::TelemetryPublisher* telemetry) noexcept
    : node_(node), bus_(bus), period_ns_(period_ns), telemetry_(telemetry) {}

void EcuTask::start_at(std::int64_t at_ns) noexcept {
  start_at_ns_ = at_ns;
  started_ = at_ns <= 0;
}

void EcuTask::period(std::int64_t now_ns, std::uint8_t echo) noexcept {
  node_.run_period(now_ns, echo);
  ++counters_.periods;
  if (telemetry_ != nullptr) (void)telemetry_->offer(node_.telemetry_sample(now_ns));
}

int EcuTask::run_pending() noexcept {
  int periods = 0;
  bridge::CanFrame fr{};
  bridge::RxTimestamp ts{};
  while (bus_.receive(fr, ts) == bridge::BusStatus::kOk) {
    if (!started_ && fr.id != db::LockstepSync::kId) continue;  // not there yet
    if (fr.id != db::LockstepSync::kId) {
      node_.handle(fr, next_index_ * period_ns_);
      continue;
    }
    db::LockstepSync sync;
    if (!bridge::e2e::crc_ok(fr) || bridge::decode_frame(fr, sync).status != bridge::codec::DecodeStatus::kOk) {
      ++counters_.syncs_rejected;
      continue;
    }
    ++counters_.syncs;
    if (static_cast<std::int64_t>(sync.period_us) * 1000 != period_ns_) {
      ++counters_.sync_period_mismatch;
      plant_period_ns_ = static_cast<std::int64_t>(sync.period_us) * 1000;
      continue;  // not our clock: no period runs on it
    }
    const auto index = static_cast<std::int64_t>(sync.period_index);
    if (!started_) {
      if (index * period_ns_ < start_at_ns_) continue;
      started_ = true;
    }
    if (first_period_ns_ < 0) first_period_ns_ = index * period_ns_;
    if (index * period_ns_ >= kill_at_ns_) {
      killed_ = true;  // this period is never answered
      return periods;
    }
    period(index * period_ns_, sync.alive_counter);
    next_index_ = index + 1;
    ++periods;
  }
  return periods;
}

EcuRun EcuTask::run_lockstep(runtime::Clock& wall, std::int64_t max_run_ns) noexcept {
  const std::int64_t end = max_run_ns > 0 ? wall.now_ns() + max_run_ns : INT64_MAX;
  while (!runtime::stop_requested() && counters_.sync_period_mismatch == 0 && wall.now_ns() < end && !killed_) {
    // No frames: in lockstep time stands still with the plant (nothing to answer).
    if (bus_.wait(kLockstepIdleWait)) (void)run_pending();
  }
  return {counters_, false, killed_, {}};
}

EcuRun EcuTask::run_deadline(runtime::DeadlinePacer& pacer, std::int64_t max_run_ns) noexcept {
  EcuRun r;
  const std::int64_t end = max_run_ns > 0 ? pacer.start_ns() + max_run_ns : INT64_MAX;
  while (!runtime::stop_requested() && pacer.clock().now_ns() < end) {
    const runtime::TickSlot slot = pacer.wait();
    counters_.skipped_periods += static_cast<std::uint64_t>(slot.skipped);
    const std::int64_t now = slot.wake_ns - pacer.start_ns();
    node_.receive(now);
    node_.run_period(now);
    ++counters_.periods;
    const bool go_on = pacer.finish();
    if (telemetry_ != nullptr) {
      (void)telemetry_->offer(node_.telemetry_sample(now));
      std::int64_t exec_ns = 0, latency_ns = 0;
      pacer.take_window_max(exec_ns, latency_ns);
      hil_lcm::rt_stats_t st{};
      st.utime = now / 1000;
      st.source = 1;
      st.ticks = static_cast<std::int64_t>(pacer.timing().execution.count());
      st.execution_us_max = static_cast<float>(static_cast<double>(exec_ns) / 1e3);
      st.latency_us_max = static_cast<float>(static_cast<double>(latency_ns) / 1e3);
      st.overruns = static_cast<std::int64_t>(pacer.timing().overruns);
      st.skipped_ticks = static_cast<std::int64_t>(pacer.timing().skipped);
      st.telemetry_dropped = static_cast<std::int64_t>(telemetry_->counters().dropped);
      (void)telemetry_->offer(st);
    }
    if (!go_on) {
      r.stopped_by_policy = true;
      break;
    }
  }
  r.counters = counters_;
  r.timing = pacer.timing();
  return r;
}

}  // namespace hil::ecu
