// plantd: the DS1007 stand-in. Integrates the tractor-hitch model on a fixed tick and exchanges
// frames with the ECU over SocketCAN. Thin: the model, node, config and timing live in libraries.
//   real time : the tick is paced by clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME)
//   lockstep  : a control period is integrated only when the ECU's command for it has arrived
#include <CLI/CLI.hpp>
#include <csignal>
#include <cstdio>
#include <algorithm>
#include <fstream>
#include <memory>
#include <optional>

#include "hil/bridge/socket_can_bus.hpp"
#include "hil/config/ecu_config.hpp"
#include "hil/plant/node.hpp"
#include "hil/tools/closed_loop.hpp"
#include "hil/tools/daemon.hpp"
#include "hil/tools/host_node.hpp"
#include "hil/tools/telemetry_log.hpp"
#include "hil/tools/metrics.hpp"
#include "hil/tools/plant_session.hpp"
#include "hil/tools/realtime.hpp"
#include "hil/tools/report.hpp"

namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

struct Options : hil::tools::DaemonOptions {
  std::string plant, scenario, csv, controller = "smc";
  double duration_s = 0.0, control_period_s = 0.01, lockstep_timeout_s = 2.0, telemetry_hz = 100.0;
  bool drive_target = true;
};

int run(const Options& o) {
  using namespace hil;
  const auto cfg = config::load_plant_config(o.plant);
  auto scenario = config::load_scenario(o.scenario);
  if (o.duration_s > 0.0) scenario.duration_s = o.duration_s;
  const auto overrun = tools::parse_overrun_policy(o.overrun);
  tools::PlantSession session(cfg, scenario);
  auto& integ = session.integrator();
  const double tick_s = integ.settings().tick_s;
  const auto tick_ns = std::llround(tick_s * 1e9);
  const auto ticks_per_period = std::llround(o.control_period_s / tick_s);
  if (ticks_per_period < 1) throw config::ConfigError("--control-period shorter than the plant tick");

  bridge::SocketCanBus bus(o.can, {});
  plant::PlantNodeSettings ps;
  ps.sensor_period_ticks = ticks_per_period;
  const std::int64_t periods = std::llround(scenario.duration_s / o.control_period_s);
  std::vector<tools::RunSample> samples;
  samples.reserve(static_cast<std::size_t>(periods) + 1);

  // Telemetry through a non-real-time publisher thread; without multicast the run goes on unrecorded.
  tools::DaemonTelemetry telemetry(o, "plantd");
  bridge::TelemetryPublisher* pub = telemetry.publisher.get();
  const auto telemetry_every = std::max<std::int64_t>(1, std::llround(1.0 / (o.telemetry_hz * tick_s)));
  tools::EdgeEvents soil_events(tools::signal_edges(session.soil(), scenario.duration_s),
                                hil_lcm::run_event_t::SOIL_EDGE, session.soil());
  tools::EdgeEvents target_events(tools::signal_edges(session.target_slip(), scenario.duration_s),
                                  hil_lcm::run_event_t::TARGET_EDGE, session.target_slip());
  if (pub) tools::offer_run_start(*pub, scenario.name, o.controller);
  std::int64_t period_exec_max_ns = 0, period_latency_max_ns = 0;  // over the current period
  plant::WorkCounters last_work{};
  tools::apply_realtime_setup({o.mlock, o.priority, o.cpu}, "plantd", stderr);
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);

  std::optional<tools::HostNode> host;
  if (o.drive_target) host.emplace(bus, tools::controller_id(o.controller), true);
  tools::TickTiming timing;
  std::uint64_t lockstep_misses = 0;
  const std::int64_t t0 = tools::monotonic_ns();
  // Timeouts run on simulated time in lockstep (deterministic) and on the wall clock in real time.
  const auto now_for = [&](std::int64_t wall) { return o.lockstep ? integ.tick() * tick_ns : wall - t0; };
  plant::PlantNode node(integ, bus, ps, 0);
  std::fprintf(stderr, "plantd: %s on %s, %s, tick %.3f ms, %lld periods\n", scenario.name.c_str(), o.can.c_str(),
               o.lockstep ? "lockstep" : "real time", tick_s * 1e3, static_cast<long long>(periods));

  std::int64_t deadline = tools::monotonic_ns();
  bool stopped_by_policy = false;
  for (std::int64_t k = 0; k < periods && !g_stop; ++k) {
    const double t = integ.time_s();
    const double target = session.target_slip().value(t);
    if (host) host->update(target);
    const auto out = integ.outputs();
    const std::uint8_t echo = node.send_sensors();
    if (o.lockstep) {
      const std::int64_t give_up = tools::monotonic_ns() + std::llround(o.lockstep_timeout_s * 1e9);
      bool answered = node.receive(now_for(0), echo);
      while (!answered && !g_stop && tools::monotonic_ns() < give_up) {
        bus.wait(std::chrono::milliseconds(20));
        answered = node.receive(now_for(0), echo);
      }
      if (!answered) ++lockstep_misses;  // the ECU is silent: the command timeout takes over
    }
    for (std::int64_t i = 0; i < ticks_per_period && !g_stop; ++i) {
      std::int64_t wake = 0;
      if (!o.lockstep) {
        tools::sleep_until_ns(deadline);
        wake = tools::monotonic_ns();
        node.receive(now_for(wake));
      }
      node.apply(now_for(wake));
      if (i == 0) {
        samples.push_back({t, out.slip, target, out.depth_m, out.stroke_m, out.draft_N, out.pressure_Pa,
                           integ.soil_k_N_per_m2(), integ.valve_voltage_V()});
      }
      if (pub && integ.tick() % telemetry_every == 0) {
        pub->offer(node.telemetry_sample(session.target_slip().value(integ.time_s())));
        const double t_mid = integ.time_s() + 0.5 * tick_s * static_cast<double>(telemetry_every);
        soil_events.offer_until(*pub, t_mid);
        target_events.offer_until(*pub, t_mid);
      }
      node.step();
      if (!o.lockstep) {
        const std::int64_t end = tools::monotonic_ns();
        period_exec_max_ns = std::max(period_exec_max_ns, end - wake);
        period_latency_max_ns = std::max(period_latency_max_ns, wake - deadline);
        if (!timing.record(deadline, wake, end, tick_ns, overrun)) {
          stopped_by_policy = true;
          g_stop = 1;
        }
        deadline += tick_ns;
      }
    }
    if (pub) {  // per period: integrator work and timing since the last one
      hil_lcm::rt_stats_t st = node.work_sample(last_work);
      st.execution_us_max = static_cast<float>(static_cast<double>(period_exec_max_ns) / 1e3);
      st.latency_us_max = static_cast<float>(static_cast<double>(period_latency_max_ns) / 1e3);
      st.overruns = static_cast<std::int64_t>(timing.overruns);
      st.telemetry_dropped = static_cast<std::int64_t>(pub->counters().dropped);
      last_work = integ.total_work();
      pub->offer(st);
      period_exec_max_ns = period_latency_max_ns = 0;
    }
  }
  if (pub) {
    pub->offer(bridge::EventSample::make(integ.time_s(), hil_lcm::run_event_t::RUN_END, 0.0, ""));
  }
  telemetry.finish("plantd", o.lcm_url);
  const auto& c = node.counters();
  if (!o.lockstep) timing.print(stderr, "plantd", tick_s * 1e3);
  std::fprintf(stderr,
               "plantd: %.3f s simulated; commands applied %llu, rejected %llu; valve forced neutral for %llu ticks; "
               "sensor frames sent %llu, dropped %llu; integrator failures %llu; lockstep periods without answer %llu\n",
               integ.time_s(), static_cast<unsigned long long>(c.commands_applied),
               static_cast<unsigned long long>(c.commands_rejected), static_cast<unsigned long long>(c.neutral_ticks),
               static_cast<unsigned long long>(c.sensor_frames_sent), static_cast<unsigned long long>(c.sensor_frames_dropped),
               static_cast<unsigned long long>(c.integrator_failures), static_cast<unsigned long long>(lockstep_misses));
  if (!o.csv.empty()) {
    tools::ClosedLoopResult r;
    r.samples = std::move(samples);
    tools::write_run_csv(o.csv, r);
  }
  if (!o.summary.empty()) {
    std::ofstream s(o.summary);
    s << "{\"mode\": \"" << (o.lockstep ? "lockstep" : "realtime") << "\", \"simulated_s\": " << integ.time_s()
      << ", \"tick_ms\": " << tick_s * 1e3 << ", \"commands_applied\": " << c.commands_applied
      << ", \"commands_rejected\": " << c.commands_rejected << ", \"neutral_ticks\": " << c.neutral_ticks
      << ", \"sensor_frames_sent\": " << c.sensor_frames_sent << ", \"sensor_frames_dropped\": " << c.sensor_frames_dropped
      << ", \"integrator_failures\": " << c.integrator_failures << ", \"lockstep_misses\": " << lockstep_misses
      << ", \"stopped_by_overrun_policy\": " << (stopped_by_policy ? "true" : "false")
      << ", \"timing\": " << (o.lockstep ? std::string("null") : timing.json()) << "}\n";
  }
  if (stopped_by_policy) {
    std::fprintf(stderr, "plantd: stopped by the overrun policy (%s) after %llu overruns\n", o.overrun.c_str(),
                 static_cast<unsigned long long>(timing.overruns));
    return 4;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  o.plant = (hil::config::default_config_dir() / "plant.toml").string();
  CLI::App app{"plantd: real-time tractor-hitch plant on SocketCAN (DS1007 stand-in)"};
  hil::tools::add_daemon_options(app, o, "advance a period only when the ECU's command for it has arrived");
  app.add_option("--config", o.plant, "plant parameter file")->capture_default_str();
  app.add_option("--scenario", o.scenario, "scenario file")->required();
  app.add_option("--duration", o.duration_s, "simulated time [s] (default: the scenario's)");
  app.add_option("--control-period", o.control_period_s, "sensor frame cycle / lockstep period [s]")->capture_default_str();
  app.add_option("--lockstep-timeout", o.lockstep_timeout_s, "wall time to wait for the ECU per period [s]")->capture_default_str();
  app.add_option("--controller", o.controller, "controller the host commands select")->capture_default_str();
  app.add_flag("!--no-host", o.drive_target, "do not send HostCommand (target from cansend or another host)");
  app.add_option("--csv", o.csv, "write the control-period series here at exit");
  app.add_option("--telemetry-rate", o.telemetry_hz, "plant samples per second")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  return hil::tools::run_daemon("plantd", [&] { return run(o); });
}
