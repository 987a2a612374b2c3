#include "hil/tools/closed_loop.hpp"

#include <array>
#include <cmath>
#include <optional>

#include "hil/bridge/in_memory_can_bus.hpp"
#include "hil/ecu/node.hpp"
#include "hil/plant/node.hpp"
#include "hil/tools/host_node.hpp"
#include "hil/tools/plant_session.hpp"
#include "hil/tools/realtime.hpp"
#include "hil/tools/telemetry_log.hpp"

namespace hil::tools {
namespace {

}  // namespace

EcuControllers::EcuControllers(const config::EcuConfig& ecu, const plant::OperatingState& op) {
  for (std::size_t i = 0; i < owned.size(); ++i) {
    owned[i] = config::build_controller(config::controller_names()[i], ecu, op);
    raw[i] = owned[i].get();
  }
}

ecu::EcuNodeSettings ecu_node_settings(const config::EcuConfig& ecu, const plant::OperatingState& op,
                                       const std::string& controller, double initial_target) {
  ecu::EcuNodeSettings s;
  s.period_ns = std::llround(ecu.period_s * 1e9);
  s.neutral_V = static_cast<float>(op.params.valve.neutral_V);
  s.target_slip_initial = static_cast<float>(initial_target);
  s.controller_initial = controller_id(controller);
  return s;
}

void EdgeEvents::offer_until(bridge::TelemetryPublisher& p, double t1) {
  for (; next_ < edges_.size() && edges_[next_] < t1; ++next_) {
    const double e = edges_[next_];
    p.offer(bridge::EventSample::make(e, kind_, signal_.value(e + 1e-6), ""));
  }
}

ClosedLoopResult run_offline(const config::PlantConfig& plant_cfg, const config::EcuConfig& ecu_cfg,
                             const config::Scenario& scenario, const std::string& controller,
                             const ProgressFn& progress, bridge::TelemetrySink* telemetry) {
  PlantSession session(plant_cfg, scenario);
  auto& integ = session.integrator();
  const double tick_s = integ.settings().tick_s;
  const auto ticks_per_period = std::llround(ecu_cfg.period_s / tick_s);
  if (ticks_per_period < 1 || std::abs(static_cast<double>(ticks_per_period) * tick_s - ecu_cfg.period_s) > 1e-12) {
    throw config::ConfigError("control period " + std::to_string(ecu_cfg.period_s) +
                              " s is not a whole number of plant ticks (" + std::to_string(tick_s) + " s)");
  }
  const auto tick_ns = std::llround(tick_s * 1e9);

  // The three nodes of the bench on one in-memory CAN bus: every signal crosses the DBC codec.
  bridge::InMemoryCanBus bus(3);
  plant::PlantNodeSettings ps;
  ps.sensor_period_ticks = ticks_per_period;
  plant::PlantNode plant_node(integ, bus.endpoint(0), ps, 0);
  EcuControllers controllers(ecu_cfg, session.operating_state());
  ecu::EcuNode ecu_node(bus.endpoint(1), controllers.raw,
                        ecu_node_settings(ecu_cfg, session.operating_state(), controller,
                                          session.target_slip().value(0.0)),
                        0);
  HostNode host(bus.endpoint(2), controller_id(controller), true);

  ClosedLoopResult r;
  r.controller = controller;
  r.scenario = scenario.name;
  r.soil_edges = signal_edges(session.soil(), scenario.duration_s);
  r.target_edges = signal_edges(session.target_slip(), scenario.duration_s);
  const auto periods = std::llround(scenario.duration_s / ecu_cfg.period_s);
  r.samples.reserve(static_cast<std::size_t>(periods));
  // Offline there is no deadline: the hand-off waits instead of dropping, so the log is complete.
  std::optional<bridge::TelemetryPublisher> pub;
  EdgeEvents soil_events(r.soil_edges, hil_lcm::run_event_t::SOIL_EDGE, session.soil());
  EdgeEvents target_events(r.target_edges, hil_lcm::run_event_t::TARGET_EDGE, session.target_slip());
  if (telemetry != nullptr) {
    pub.emplace(*telemetry, 8192, bridge::TelemetryPublisher::WhenFull::kWait);
    offer_run_start(*pub, scenario.name, controller);
  }
  const double cpu0 = process_cpu_seconds();
  for (long long k = 0; k < periods; ++k) {
    const std::int64_t now_ns = integ.tick() * tick_ns;
    const double t = integ.time_s();
    const double target = session.target_slip().value(t);
    host.update(target);
    const auto out = integ.outputs();
    const std::uint8_t echo = plant_node.send_sensors();
    ecu_node.receive(now_ns);
    ecu_node.run_period(now_ns);
    if (!plant_node.receive(now_ns, echo)) ++r.unanswered_periods;  // lockstep: must be answered
    const auto work_before = integ.total_work();
    for (long long i = 0; i < ticks_per_period; ++i) {
      plant_node.apply(integ.tick() * tick_ns);
      if (i == 0) {
        r.samples.push_back({t, out.slip, target, out.depth_m, out.stroke_m, out.draft_N, out.pressure_Pa,
                             integ.soil_k_N_per_m2(), integ.valve_voltage_V()});
        if (pub) {
          pub->offer(plant_node.telemetry_sample(target));
          pub->offer(ecu_node.telemetry_sample(now_ns));
          // Edges up to the middle of this period (the samples are on the period grid).
          const double t_mid = t + 0.5 * ecu_cfg.period_s;
          soil_events.offer_until(*pub, t_mid);
          target_events.offer_until(*pub, t_mid);
        }
      }
      if (plant_node.step() != plant::StepStatus::kOk) ++r.failed_ticks;
    }
    if (pub) pub->offer(plant_node.work_sample(work_before));
    if (progress && k % 100 == 0) progress(static_cast<double>(k) / static_cast<double>(periods));
  }
  if (pub) {
    pub->offer(bridge::EventSample::make(integ.time_s(), hil_lcm::run_event_t::RUN_END, 0.0, ""));
    pub->stop();
  }
  r.cpu_s = process_cpu_seconds() - cpu0;
  r.simulated_s = integ.time_s();
  r.work = integ.total_work();
  r.ecu_periods_in_safe = ecu_node.counters().periods_in_safe;
  r.plant_neutral_ticks = plant_node.counters().neutral_ticks;
  return r;
}

}  // namespace hil::tools
