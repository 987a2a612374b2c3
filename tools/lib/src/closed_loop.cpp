#include "hil/tools/closed_loop.hpp"

#include <cmath>
#include <ctime>

#include "hil/tools/plant_session.hpp"

namespace hil::tools {
namespace {

double cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

ecu::SensorSignals sensors_of(const plant::PlantOutputs& o) {
  const auto f = [](double v) { return static_cast<float>(v); };
  return {f(o.slip), f(o.ground_speed_mps), f(o.theoretical_speed_mps), f(o.depth_m), f(o.stroke_m),
          f(o.pressure_Pa), f(o.draft_N), f(o.vertical_force_N), f(o.drive_force_N),
          f(o.rear_axle_load_N), f(o.front_axle_load_N)};
}

}  // namespace

ClosedLoopResult run_offline(const config::PlantConfig& plant_cfg, const config::EcuConfig& ecu_cfg,
                             const config::Scenario& scenario, const std::string& controller,
                             const ProgressFn& progress) {
  PlantSession session(plant_cfg, scenario);
  auto ctrl = config::build_controller(controller, ecu_cfg, session.operating_state());
  auto& integ = session.integrator();
  const auto ticks_per_period = std::llround(ecu_cfg.period_s / integ.settings().tick_s);
  if (ticks_per_period < 1 ||
      std::abs(static_cast<double>(ticks_per_period) * integ.settings().tick_s - ecu_cfg.period_s) > 1e-12) {
    throw config::ConfigError("control period " + std::to_string(ecu_cfg.period_s) +
                              " s is not a whole number of plant ticks (" +
                              std::to_string(integ.settings().tick_s) + " s)");
  }
  ClosedLoopResult r;
  r.controller = controller;
  r.scenario = scenario.name;
  r.soil_edges = signal_edges(session.soil(), scenario.duration_s);
  r.target_edges = signal_edges(session.target_slip(), scenario.duration_s);
  const auto periods = std::llround(scenario.duration_s / ecu_cfg.period_s);
  r.samples.reserve(static_cast<std::size_t>(periods));
  const double cpu0 = cpu_seconds();
  for (long long k = 0; k < periods; ++k) {
    const double t = integ.time_s();
    const auto out = integ.outputs();
    const double target = session.target_slip().value(t);
    const float u = ctrl->update(sensors_of(out), static_cast<float>(target));
    integ.set_valve_voltage(u);
    r.samples.push_back({t, out.slip, target, out.depth_m, out.stroke_m, out.draft_N, out.pressure_Pa,
                         integ.soil_k_N_per_m2(), static_cast<double>(u)});
    for (long long i = 0; i < ticks_per_period; ++i) {
      if (integ.step_tick() != plant::StepStatus::kOk) ++r.failed_ticks;
    }
    if (progress && k % 100 == 0) progress(static_cast<double>(k) / static_cast<double>(periods));
  }
  r.cpu_s = cpu_seconds() - cpu0;
  r.simulated_s = integ.time_s();
  r.work = integ.total_work();
  return r;
}

}  // namespace hil::tools
