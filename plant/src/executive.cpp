#include "hil/plant/executive.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "hil/bridge/bus_load.hpp"
#include "hil/bridge/can_db.hpp"
#include "hil/runtime/stop.hpp"

namespace hil::plant {
namespace {

constexpr auto kLockstepPoll = std::chrono::milliseconds(20);

// What crosses the bus between a sample and the valve: the sensor frames and the command.
constexpr double kSampleToValveFrameBits = bridge::worst_case_frame_bits(bridge::db::SpeedSensors::kDlc) +
                                           bridge::worst_case_frame_bits(bridge::db::HitchSensors::kDlc) +
                                           bridge::worst_case_frame_bits(bridge::db::EngineStatus::kDlc) +
                                           bridge::worst_case_frame_bits(bridge::db::ValveCommand::kDlc);

// Offers each scenario edge once, as a run event, when the run reaches it.
class EdgeEvents {
 public:
  EdgeEvents(const std::vector<double>& edges, std::int8_t kind, const Signal& signal) noexcept
      : edges_(edges), kind_(kind), signal_(signal) {}
  // Offers the edges before `t1` not offered yet.
  void offer_until(bridge::TelemetryPublisher& p, double t1) noexcept {
    for (; next_ < edges_.size() && edges_[next_] < t1; ++next_) {
      const double e = edges_[next_];
      (void)p.offer(bridge::EventSample::make(e, kind_, signal_.value(e + 1e-6), ""));
    }
  }

 private:
  const std::vector<double>& edges_;
  std::int8_t kind_;
  const Signal& signal_;
  std::size_t next_ = 0;
};

}  // namespace

std::int64_t periods_in(double duration_s, double period_s) noexcept {
  return static_cast<std::int64_t>(std::llround(duration_s / period_s));
}

PlantExecutive::PlantExecutive(PlantAssembly& plant, bridge::CanBus& bus, const PlantNodeSettings& node_settings,
                               const ExecutiveSettings& settings, bridge::TelemetryPublisher* telemetry)
    : plant_(plant),
      bus_(bus),
      settings_(settings),
      telemetry_(telemetry),
      node_(plant.integrator(), bus, node_settings, 0),
      sensors_(plant.profile(), plant.model().params(), plant.seed()),
      valve_driver_(plant.profile().valve, plant.integrator().settings().tick_s, plant.model().params().valve.neutral_V,
                    plant.seed()),
      latency_(plant.profile().latency, plant.integrator().settings().tick_s, kSampleToValveFrameBits,
               bridge::db::kBusBitrate_bps, plant.seed()),
      io_faults_(plant.scenario().faults, plant.integrator().settings().tick_s, plant.seed()),
      applied_(static_cast<std::size_t>(std::max<std::int64_t>(1, settings.ticks_per_period))),
      valve_V_(applied_.size()),
      held_until_(applied_.size()) {
  if (settings_.drive_host) host_.emplace(bus, settings_.controller, settings_.enable);
}

bool PlantExecutive::await_answer(const PlantPacing& pacing, std::uint8_t echo, std::int64_t now_ns) noexcept {
  if (const auto* fast = std::get_if<AsFastAsPossible>(&pacing)) {
    if (fast->peer != nullptr) fast->peer->run_pending(now_ns);
    return node_.receive(now_ns, echo);
  }
  const auto* lockstep = std::get_if<Lockstep>(&pacing);
  bool answered = node_.receive(now_ns, echo);
  if (lockstep == nullptr || lockstep->wall == nullptr) return answered;
  const std::int64_t live_wait = std::max(lockstep->timeout_ns, kLiveEcuWait_ns);
  const std::int64_t start = lockstep->wall->now_ns();
  std::int64_t give_up = start + (ecu_answered_last_ ? live_wait : lockstep->timeout_ns);
  const auto frames = [this] { return node_.counters().commands_applied + node_.counters().commands_rejected; };
  const std::uint64_t frames_before = frames();
  while (!answered && !runtime::stop_requested() && lockstep->wall->now_ns() < give_up) {
    (void)bus_.wait(kLockstepPoll);
    answered = node_.receive(now_ns, echo);
    // A command of an earlier period came in: the ECU is alive again (a restarted one, behind on
    // a loaded host): its answer to this period is waited for as a live ECU's.
    if (!answered && frames() != frames_before) give_up = std::max(give_up, start + live_wait);
  }
  ecu_answered_last_ = answered;
  return answered;  // unanswered: the command timeout takes over
}

void PlantExecutive::take_live_fault(std::int64_t now_ns) noexcept {
  bridge::FaultSpec* f = live_->take();
  if (f == nullptr) return;
  // Relative times (start_s from now) onto the executive's clock, as the gateway does.
  const std::int64_t length = f->end_ns == bridge::kForever ? -1 : f->end_ns - f->start_ns;
  f->start_ns += now_ns;
  if (length >= 0) f->end_ns = f->start_ns + length;
  if (!io_faults_.add(*f)) {
    live_->done("plantd holds no more live I/O faults in this run (its room is used up)");
    return;
  }
  if (telemetry_ != nullptr) {
    (void)telemetry_->offer(
        bridge::EventSample::make(static_cast<double>(f->start_ns) * 1e-9, hil_lcm::run_event_t::FAULT,
                                  length >= 0 ? static_cast<double>(length) * 1e-9 : NAN, live_->label()));
  }
  live_->done(nullptr);
}

PlantRun PlantExecutive::run(const PlantPacing& pacing) {
  PlantIntegrator& integ = plant_.integrator();
  const std::int64_t P = settings_.ticks_per_period;
  const double tick_s = integ.settings().tick_s;
  const std::int64_t tick_ns = std::llround(tick_s * 1e9);
  const std::int64_t period_ns = P * tick_ns;
  const std::int64_t total_ticks = settings_.periods * P;
  const double duration_s = static_cast<double>(total_ticks) * tick_s;
  runtime::DeadlinePacer* pacer = nullptr;
  if (const auto* d = std::get_if<Deadline>(&pacing)) pacer = d->pacer;
  const bool real_time = pacer != nullptr;
  const InProcessPeer* peer = nullptr;
  if (const auto* fast = std::get_if<AsFastAsPossible>(&pacing)) peer = fast->peer;

  PlantRun r;
  r.series.reserve(static_cast<std::size_t>(settings_.periods) + 1);
  r.soil_edges = signal_edges(plant_.soil(), duration_s);
  {
    // The cone index's edges are disturbance edges too (a wet patch begins): the metrics judge
    // the response to them as to the soil resistance's.
    const auto cone = signal_edges(plant_.cone_index(), duration_s);
    r.soil_edges.insert(r.soil_edges.end(), cone.begin(), cone.end());
    std::sort(r.soil_edges.begin(), r.soil_edges.end());
    r.soil_edges.erase(std::unique(r.soil_edges.begin(), r.soil_edges.end()), r.soil_edges.end());
  }
  r.target_edges = signal_edges(plant_.target_slip(), duration_s);
  EdgeEvents soil_events(r.soil_edges, hil_lcm::run_event_t::SOIL_EDGE, plant_.soil());
  EdgeEvents target_events(r.target_edges, hil_lcm::run_event_t::TARGET_EDGE, plant_.target_slip());
  if (telemetry_ != nullptr) {
    (void)telemetry_->offer(bridge::run_start_event(plant_.scenario().name, settings_.controller_name));
  }
  // Configure time ends here: from now on nothing allocates (the series is reserved).
  if (live_ != nullptr) live_->set_open(true);

  WorkCounters last_work = integ.total_work();
  std::int64_t next_period_tick = integ.tick() - integ.tick() % P;
  double target = plant_.target_slip().value(integ.time_s());
  bool stop = false;
  while (integ.tick() < total_ticks && !stop) {
    std::int64_t now_ns = integ.tick() * tick_ns;
    if (real_time) {
      const runtime::TickSlot slot = pacer->wait();
      now_ns = slot.wake_ns - pacer->start_ns();
      if (slot.index > integ.tick()) {
        // Released while the loop was late: not run as ticks; their interval is integrated with
        // the command held, so simulated time is back on the wall clock.
        const std::int64_t gap = std::min(slot.index, total_ticks) - integ.tick();
        if (node_.step(gap) != StepStatus::kOk) ++r.counters.failed_ticks;
        r.counters.skipped_ticks += gap;
        if (integ.tick() >= total_ticks) {
          (void)pacer->finish();
          break;
        }
      }
    }
    if (live_ != nullptr) take_live_fault(integ.tick() * tick_ns);  // at a tick boundary
    sensors_.advance(integ.time_s(), integ.sensed());
    const bool period_start = integ.tick() >= next_period_tick;
    if (period_start) {
      const std::int64_t k = integ.tick() / P;
      r.counters.skipped_periods += k - next_period_tick / P;
      next_period_tick = (k + 1) * P;
      target = plant_.target_slip().value(integ.time_s());
      if (host_) (void)host_->update(target);
      const std::int64_t latency_ticks = latency_.ticks(k);
      const MeasuredSignals& measured = sensors_.measure();
      (void)node_.send_sensors(
          io_faults_.empty() ? measured : io_faults_.apply_sensors(integ.tick() * tick_ns, measured), latency_ticks);
      ++r.counters.periods;
      if (!real_time) {
        const std::uint8_t echo = node_.send_sync(k, period_ns, latency_ticks);
        if (!await_answer(pacing, echo, now_ns)) ++r.counters.unanswered_periods;
      }
    }
    AppliedCommand applied;
    if (real_time) {
      (void)node_.receive(now_ns);  // commands arrive at any time
      applied = node_.apply(integ.tick(), now_ns);
      const double v = valve_driver_.update(applied.voltage_V);
      integ.set_valve_voltage(io_faults_.has_valve_faults() ? io_faults_.apply_valve(integ.tick() * tick_ns, v) : v);
    } else {
      // Outside real time every command of the period is in at its start: apply its ticks
      // ahead, so that the integrator knows how long each voltage holds and CVODE need not stop
      // at every tick (the same calls in the same order as tick by tick: bit for bit the same).
      const std::int64_t k0 = next_period_tick - P;
      const auto i = static_cast<std::size_t>(integ.tick() - k0);
      if (period_start) {
        const std::int64_t n = std::min(P, total_ticks - k0);
        for (std::int64_t j = 0; j < n; ++j) {
          const auto jj = static_cast<std::size_t>(j);
          applied_[jj] = node_.apply(k0 + j, (k0 + j) * tick_ns);
          valve_V_[jj] = valve_driver_.update(applied_[jj].voltage_V);
          if (io_faults_.has_valve_faults()) valve_V_[jj] = io_faults_.apply_valve((k0 + j) * tick_ns, valve_V_[jj]);
        }
        held_until_[static_cast<std::size_t>(n - 1)] = k0 + n;
        for (std::int64_t j = n - 2; j >= 0; --j) {
          const auto jj = static_cast<std::size_t>(j);
          held_until_[jj] = valve_V_[jj + 1] != valve_V_[jj] ? k0 + j + 1 : held_until_[jj + 1];
        }
      }
      applied = applied_[i];
      integ.set_valve_voltage(valve_V_[i]);
      integ.hold_until(held_until_[i]);
    }
    if (period_start) {
      r.series.push_back(node_.record(target, applied));
      latest_ = &r.series.back();  // reserved: stays valid
      if (telemetry_ != nullptr) {
        (void)telemetry_->offer(r.series.back());
        // Edges up to the middle of this period (the samples are on the period grid).
        const double t_mid = integ.time_s() + 0.5 * static_cast<double>(period_ns) * 1e-9;
        soil_events.offer_until(*telemetry_, t_mid);
        target_events.offer_until(*telemetry_, t_mid);
      }
    }
    if (node_.step() != StepStatus::kOk) ++r.counters.failed_ticks;
    if (real_time && !pacer->finish()) {
      r.stopped_by_policy = true;
      stop = true;
    }
    const bool period_end = integ.tick() >= next_period_tick || integ.tick() >= total_ticks;
    if (period_end && telemetry_ != nullptr) {  // integrator work and timing over the period
      hil_lcm::rt_stats_t st = node_.work_sample(last_work);
      last_work = integ.total_work();
      if (real_time) {
        std::int64_t exec_ns = 0, latency_ns = 0;
        pacer->take_window_max(exec_ns, latency_ns);
        st.execution_us_max = static_cast<float>(static_cast<double>(exec_ns) / 1e3);
        st.latency_us_max = static_cast<float>(static_cast<double>(latency_ns) / 1e3);
        st.overruns = static_cast<std::int64_t>(pacer->timing().overruns);
      }
      st.skipped_ticks = r.counters.skipped_ticks;
      st.unanswered_periods = r.counters.unanswered_periods;
      st.telemetry_dropped = static_cast<std::int64_t>(telemetry_->counters().dropped);
      (void)telemetry_->offer(st);
    }
    if (runtime::stop_requested()) {
      r.stopped_by_signal = true;
      stop = true;
    }
    if (peer != nullptr && peer->wants_stop()) {
      r.stopped_by_peer = true;
      stop = true;
    }
  }
  if (live_ != nullptr) live_->set_open(false);
  latest_ = nullptr;  // r.series moves out
  if (telemetry_ != nullptr) {
    (void)telemetry_->offer(bridge::EventSample::make(integ.time_s(), hil_lcm::run_event_t::RUN_END, 0.0, ""));
  }
  r.work = integ.total_work();
  r.simulated_s = integ.time_s();
  if (real_time) r.timing = pacer->timing();
  return r;
}

}  // namespace hil::plant
