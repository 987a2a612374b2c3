// ecud: the MC9S12XS128 stand-in. A 10 ms task on SocketCAN: decode and check the sensor frames,
// run the selected slip controller, send ValveCommand and EcuStatus; safe state on lost or invalid
// input. Takes HostCommand / ParamSet from anyone on the bus (cansend works). Thin: the node and
// the controllers are libraries.
//   real time : the task is paced by clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME)
//   lockstep  : the task runs when a complete set of sensor frames has arrived
#include <CLI/CLI.hpp>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <unistd.h>

#include <memory>

#include "hil/bridge/socket_can_bus.hpp"
#include "hil/config/ecu_config.hpp"
#include "hil/ecu/node.hpp"
#include "hil/tools/closed_loop.hpp"
#include "hil/tools/daemon.hpp"
#include "hil/tools/host_node.hpp"
#include "hil/tools/realtime.hpp"

namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

struct Options : hil::tools::DaemonOptions {
  std::string plant, ecu, controller = "smc", ready_file;
  double target = 0.2, max_run_s = 0.0;
  bool disabled = false;
};

int run(const Options& o) {
  using namespace hil;
  const auto plant_cfg = config::load_plant_config(o.plant);
  const auto ecu_cfg = config::load_ecu_config(o.ecu);
  const auto overrun = tools::parse_overrun_policy(o.overrun);
  // The ECU's calibration (valve map, eq. 12 coefficients) from the tractor parameters.
  const auto op = plant::solve_operating_point(plant_cfg.params);
  tools::EcuControllers controllers(ecu_cfg, op);
  auto settings = tools::ecu_node_settings(ecu_cfg, op, o.controller, o.target);
  settings.enabled_initial = !o.disabled;
  bridge::SocketCanBus bus(o.can, {});
  ecu::EcuNode node(bus, controllers.raw, settings, 0);

  tools::DaemonTelemetry telemetry(o, "ecud");
  bridge::TelemetryPublisher* pub = telemetry.publisher.get();
  tools::apply_realtime_setup({o.mlock, o.priority, o.cpu}, "ecud", stderr);
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  std::fprintf(stderr, "ecud: %s on %s, %s, period %.1f ms\n", o.controller.c_str(), o.can.c_str(),
               o.lockstep ? "lockstep" : "real time", ecu_cfg.period_s * 1e3);
  if (!o.ready_file.empty()) std::ofstream(o.ready_file) << getpid() << "\n";  // socket open: ready

  tools::TickTiming timing;
  const std::int64_t period_ns = settings.period_ns;
  const std::int64_t t0 = tools::monotonic_ns();
  const std::int64_t end = o.max_run_s > 0 ? t0 + std::llround(o.max_run_s * 1e9) : INT64_MAX;
  std::int64_t deadline = t0;
  std::int64_t lockstep_periods = 0;
  bool stopped_by_policy = false;
  while (!g_stop && tools::monotonic_ns() < end) {
    if (o.lockstep) {
      // Time is the count of sensor sets: deterministic, like the plant's simulated time.
      if (!bus.wait(std::chrono::milliseconds(50))) {
        // No frames: in lockstep time stands still with the plant (nothing to answer).
        continue;
      }
      if (node.receive(lockstep_periods * period_ns)) {
        node.run_period(lockstep_periods * period_ns);
        if (pub) pub->offer(node.telemetry_sample(lockstep_periods * period_ns));
        ++lockstep_periods;
      }
      continue;
    }
    tools::sleep_until_ns(deadline);
    const std::int64_t wake = tools::monotonic_ns();
    node.receive(wake - t0);
    node.run_period(wake - t0);
    const std::int64_t done = tools::monotonic_ns();
    if (pub) {
      pub->offer(node.telemetry_sample(wake - t0));
      hil_lcm::rt_stats_t st{};
      st.utime = (wake - t0) / 1000;
      st.source = 1;
      st.ticks = static_cast<std::int64_t>(timing.execution.count()) + 1;
      st.execution_us_max = static_cast<float>(static_cast<double>(done - wake) / 1e3);
      st.latency_us_max = static_cast<float>(static_cast<double>(wake - deadline) / 1e3);
      st.overruns = static_cast<std::int64_t>(timing.overruns);
      st.telemetry_dropped = static_cast<std::int64_t>(pub->counters().dropped);
      pub->offer(st);
    }
    if (!timing.record(deadline, wake, done, period_ns, overrun)) {
      stopped_by_policy = true;
      break;
    }
    deadline += period_ns;
  }
  telemetry.finish("ecud", o.lcm_url);
  const auto& c = node.counters();
  if (!o.lockstep) timing.print(stderr, "ecud", ecu_cfg.period_s * 1e3);
  std::fprintf(stderr,
               "ecud: %llu periods, %llu in safe state (%llu entries); sensor frames ok %llu, rejected %llu; host "
               "commands %llu (rejected %llu); param requests %llu; tx dropped %llu; final state %d, target %.4f\n",
               static_cast<unsigned long long>(c.periods), static_cast<unsigned long long>(c.periods_in_safe),
               static_cast<unsigned long long>(c.safe_entries), static_cast<unsigned long long>(c.sensor_frames_ok),
               static_cast<unsigned long long>(c.sensor_frames_rejected), static_cast<unsigned long long>(c.host_commands),
               static_cast<unsigned long long>(c.host_commands_rejected), static_cast<unsigned long long>(c.param_requests),
               static_cast<unsigned long long>(c.tx_dropped), static_cast<int>(node.state()),
               static_cast<double>(node.target_slip()));
  if (!o.summary.empty()) {
    std::ofstream s(o.summary);
    s << "{\"mode\": \"" << (o.lockstep ? "lockstep" : "realtime") << "\", \"periods\": " << c.periods
      << ", \"periods_in_safe\": " << c.periods_in_safe << ", \"safe_entries\": " << c.safe_entries
      << ", \"sensor_frames_ok\": " << c.sensor_frames_ok << ", \"sensor_frames_rejected\": " << c.sensor_frames_rejected
      << ", \"host_commands\": " << c.host_commands << ", \"target_slip\": " << node.target_slip()
      << ", \"final_state\": " << static_cast<int>(node.state())
      << ", \"timing\": " << (o.lockstep ? std::string("null") : timing.json()) << "}\n";
  }
  return stopped_by_policy ? 4 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  o.plant = (hil::config::default_config_dir() / "plant.toml").string();
  o.ecu = (hil::config::default_config_dir() / "ecu.toml").string();
  CLI::App app{"ecud: slip-control ECU on SocketCAN (MC9S12XS128 stand-in)"};
  hil::tools::add_daemon_options(app, o, "run the task on each complete set of sensor frames");
  app.add_option("--config", o.plant, "tractor parameters (for the ECU's calibration)")->capture_default_str();
  app.add_option("--ecu-config", o.ecu, "controller tuning")->capture_default_str();
  app.add_option("--controller", o.controller, "initial controller: smc | fuzzy-pid | pid")
      ->check(CLI::IsMember(hil::config::controller_names()))->capture_default_str();
  app.add_option("--target", o.target, "initial target slip")->capture_default_str();
  app.add_flag("--disabled", o.disabled, "start with slip control disabled (valve neutral) until a HostCommand enables it");
  app.add_option("--max-run", o.max_run_s, "stop after this many seconds of wall time (0: until SIGTERM)");
  app.add_option("--ready-file", o.ready_file, "write this file once the bus is open (for orchestration)");
  CLI11_PARSE(app, argc, argv);
  return hil::tools::run_daemon("ecud", [&] { return run(o); });
}
