#include "hil/tools/realtime_run.hpp"

#include <sched.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <thread>

#include <sys/mman.h>

#include "hil/bridge/in_memory_can_bus.hpp"
#include "hil/ecu/design.hpp"
#include "hil/ecu/task.hpp"
#include "hil/plant/assembly.hpp"
#include "hil/plant/executive.hpp"
#include "hil/runtime/clock.hpp"

namespace hil::tools {
namespace {

bool set_fifo(int priority) noexcept {
  if (priority <= 0) return true;
  sched_param p{};
  p.sched_priority = priority;
  return sched_setscheduler(0, SCHED_FIFO, &p) == 0;  // this thread
}

}  // namespace

RealtimeRun run_realtime_in_process(const plant::PlantConfig& plant_cfg, const ecu::EcuConfig& ecu_cfg,
                                    const plant::Scenario& scenario_in, const std::string& controller,
                                    const plant::Profile& profile, std::uint64_t seed, double duration_s,
                                    const runtime::RealtimeSetup& setup) {
  plant::Scenario scenario = scenario_in;
  scenario.duration_s = duration_s;
  plant::PlantAssembly assembly(plant_cfg, scenario, profile, seed);
  const plant::OperatingState ecu_tractor = ecu::nominal_tractor(ecu_cfg);
  plant::ExecutiveSettings es;
  es.ticks_per_period = plant::ticks_per_period(ecu_cfg.period_s, plant_cfg.integrator.tick_s);
  es.periods = plant::periods_in(duration_s, ecu_cfg.period_s);
  const auto type = ecu::ControllerType::resolve(controller);
  es.controller = ecu::controller_slot(type);
  es.controller_name = std::string(type.name());

  bridge::InMemoryCanBus bus(2, bridge::InMemoryCanBus::kDefaultQueueCapacity,
                             bridge::InMemoryCanBus::TimeSource::kMonotonic);
  ecu::EcuControllers controllers(ecu_cfg, ecu_tractor, type.is_plugin() ? &type : nullptr);
  ecu::EcuNode ecu_node(bus.endpoint(1), controllers.raw, controllers.params,
                        ecu::ecu_node_settings(ecu_cfg, ecu_tractor, es.controller, assembly.target_slip().value(0.0)),
                        0);
  const std::int64_t ecu_period_ns = std::llround(ecu_cfg.period_s * 1e9);
  ecu::EcuTask ecu_task(ecu_node, bus.endpoint(1), ecu_period_ns, nullptr);
  plant::PlantExecutive exec(assembly, bus.endpoint(0), plant::PlantNodeSettings{}, es, nullptr);

  // Memory lock and PM QoS for the process here; SCHED_FIFO in each thread below.
  const bool locked = setup.lock_memory && ::mlockall(MCL_CURRENT | MCL_FUTURE) == 0;
  const bool no_idle = setup.fifo_priority > 0 && runtime::request_zero_cpu_latency();
  std::fprintf(stderr, "hil bench: real-time run: memory %s, %s, CPU idle latency %s\n",
               locked ? "locked" : "not locked",
               setup.fifo_priority > 0
                   ? ("SCHED_FIFO " + std::to_string(setup.fifo_priority) + " in the plant and ECU threads").c_str()
                   : "normal scheduler",
               no_idle ? "0 (PM QoS)" : "default");
  runtime::MonotonicClock clock;
  const std::int64_t start = clock.now_ns() + 50'000'000;  // both threads ready before the first release
  runtime::DeadlinePacer plant_pacer(clock, std::llround(plant_cfg.integrator.tick_s * 1e9),
                                     runtime::OverrunSettings{runtime::OverrunPolicy::kLog, 0}, start);
  runtime::DeadlinePacer ecu_pacer(clock, ecu_period_ns, runtime::OverrunSettings{runtime::OverrunPolicy::kLog, 0},
                                   start);
  RealtimeRun r;
  bool plant_fifo = true, ecu_fifo = true;
  ecu::EcuRun ecu_run;
  std::thread ecu_thread([&] {
    ecu_fifo = set_fifo(setup.fifo_priority);
    ecu_run = ecu_task.run_deadline(ecu_pacer, std::llround(duration_s * 1e9));
  });
  plant::PlantRun plant_run;
  std::thread plant_thread([&] {
    plant_fifo = set_fifo(setup.fifo_priority);
    plant_run = exec.run(plant::Deadline{&plant_pacer});
  });
  plant_thread.join();
  ecu_thread.join();
  if (plant_run.timing) r.plant = *plant_run.timing;
  r.ecu = ecu_run.timing;
  r.simulated_s = plant_run.simulated_s;
  r.failed_ticks = plant_run.counters.failed_ticks;
  r.ecu_periods_in_safe = ecu_node.counters().periods_in_safe;
  r.realtime_setup_applied = plant_fifo && ecu_fifo;
  return r;
}

}  // namespace hil::tools
