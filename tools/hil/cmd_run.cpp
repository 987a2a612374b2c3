// `hil run`: the HIL proper. Starts ecud and plantd as separate processes on a SocketCAN
// interface, runs the scenario, stops them cleanly (also on Ctrl-C), and prints the same metrics
// as the offline mode. Leaves a run folder with the series, both daemons' logs and summaries.
#include <CLI/CLI.hpp>
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <csignal>
#include <cstdlib>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <memory>
#include <thread>

#include "commands.hpp"
#include "hil/bridge/socket_can_bus.hpp"
#include "hil/config/ecu_config.hpp"
#include "hil/bridge/telemetry.hpp"
#include "hil/tools/report.hpp"
#include "hil/tools/telemetry_log.hpp"

extern char** environ;

namespace hil::cli {
namespace {

volatile std::sig_atomic_t g_interrupted = 0;
void on_signal(int) { g_interrupted = 1; }

pid_t spawn(const std::vector<std::string>& args, const std::filesystem::path& log) {
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, STDERR_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) throw std::runtime_error("cannot start " + args[0] + ": " + std::strerror(rc));
  return pid;
}

// Waits for `pid`; on Ctrl-C forwards SIGTERM once. Returns the exit code (128 + signal if killed).
int wait_child(pid_t pid, const std::vector<pid_t>& also_stop) {
  bool forwarded = false;
  while (true) {
    int status = 0;
    const pid_t r = waitpid(pid, &status, WNOHANG);
    if (r == pid) return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    if (r < 0) return -1;
    if (g_interrupted && !forwarded) {
      kill(pid, SIGTERM);
      for (pid_t p : also_stop) kill(p, SIGTERM);
      forwarded = true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

void print_tail(const std::filesystem::path& log, std::FILE* out) {
  std::ifstream in(log);
  std::string line;
  while (std::getline(in, line)) std::fprintf(out, "  | %s\n", line.c_str());
}

}  // namespace

void add_run_command(CLI::App& app) {
  struct Options {
    std::string can = "vcan0", scenario, controller = "smc", plant, ecu, out, overrun = "log";
    std::string plantd = HIL_PLANTD_PATH, ecud = HIL_ECUD_PATH, lcm_url = bridge::kDefaultLcmUrl;
    bool lockstep = false, json = false, mlock = false, record = true;
    double duration_s = 0.0;
    int priority = 0;
  };
  auto o = std::make_shared<Options>();
  o->plant = (config::default_config_dir() / "plant.toml").string();
  o->ecu = (config::default_config_dir() / "ecu.toml").string();
  auto* cmd = app.add_subcommand("run", "HIL run: plantd and ecud as separate processes on a SocketCAN interface");
  cmd->add_option("--can", o->can, "CAN interface (vcan0, or can0 with a real ECU)")->capture_default_str();
  cmd->add_option("--scenario", o->scenario, "scenario file")->required();
  cmd->add_option("--controller", o->controller, "smc | fuzzy-pid | pid")
      ->check(CLI::IsMember(config::controller_names()))->capture_default_str();
  cmd->add_flag("--lockstep", o->lockstep, "deterministic: the plant advances a period only when the ECU has answered");
  cmd->add_flag("--json", o->json, "print the metrics as JSON");
  cmd->add_option("--duration", o->duration_s, "override the scenario's duration [s]");
  cmd->add_option("--config", o->plant, "plant parameter file")->capture_default_str();
  cmd->add_option("--ecu-config", o->ecu, "controller tuning file")->capture_default_str();
  cmd->add_option("--out", o->out, "run folder (default: runs/<scenario>-<controller>-<time>)");
  cmd->add_option("--overrun-policy", o->overrun, "real time: abort | log | tolerate:N")->capture_default_str();
  cmd->add_flag("--mlockall", o->mlock, "lock the daemons' memory");
  cmd->add_option("--rt-priority", o->priority, "SCHED_FIFO priority of the daemons (0: normal)");
  cmd->add_option("--plantd", o->plantd, "plantd binary")->capture_default_str();
  cmd->add_option("--ecud", o->ecud, "ecud binary")->capture_default_str();
  cmd->add_option("--lcm-url", o->lcm_url, "LCM URL of the telemetry (recorded by lcm-logger)")->capture_default_str();
  cmd->add_flag("!--no-record", o->record, "do not start lcm-logger and candump");
  cmd->callback([o] {
    std::string reason;
    if (!bridge::SocketCanBus::is_available(o->can, &reason)) {
      std::fprintf(stderr,
                   "hil run: CAN interface %s is not usable: %s\n"
                   "  create a virtual one (as root):\n"
                   "    modprobe vcan\n    ip link add dev %s type vcan\n    ip link set up %s\n"
                   "  or run offline, without CAN: hil offline --scenario %s --controller %s\n",
                   o->can.c_str(), reason.c_str(), o->can.c_str(), o->can.c_str(), o->scenario.c_str(),
                   o->controller.c_str());
      throw CommandResult(3);
    }
    auto scenario = config::load_scenario(o->scenario);  // fail early on a bad scenario
    (void)config::load_plant_config(o->plant);
    (void)config::load_ecu_config(o->ecu);
    if (o->duration_s > 0) scenario.duration_s = o->duration_s;
    std::filesystem::path dir = o->out;
    if (dir.empty()) {
      char stamp[32];
      const std::time_t now = std::time(nullptr);
      std::strftime(stamp, sizeof stamp, "%Y%m%d-%H%M%S", std::localtime(&now));
      dir = std::filesystem::path("runs") / (scenario.name + "-" + o->controller + "-" + stamp);
    }
    std::filesystem::create_directories(dir);
    std::filesystem::copy_file(o->scenario, dir / "scenario.toml", std::filesystem::copy_options::overwrite_existing);
    std::filesystem::copy_file(o->plant, dir / "plant.toml", std::filesystem::copy_options::overwrite_existing);
    std::filesystem::copy_file(o->ecu, dir / "ecu.toml", std::filesystem::copy_options::overwrite_existing);

    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    std::vector<std::string> ecud = {o->ecud, "--can", o->can, "--config", o->plant, "--ecu-config", o->ecu,
                                     "--controller", o->controller, "--overrun-policy", o->overrun,
                                     "--summary-json", (dir / "ecud_summary.json").string(),
                                     "--ready-file", (dir / "ecud.ready").string()};
    std::vector<std::string> plantd = {o->plantd, "--can", o->can, "--config", o->plant, "--scenario", o->scenario,
                                       "--controller", o->controller, "--overrun-policy", o->overrun,
                                       "--csv", (dir / "plant.csv").string(),
                                       "--summary-json", (dir / "plantd_summary.json").string(),
                                       "--duration", std::to_string(scenario.duration_s)};
    for (auto* v : {&ecud, &plantd}) {
      v->push_back("--lcm-url");
      v->push_back(o->lcm_url);
      if (o->lockstep) v->push_back("--lockstep");
      if (o->mlock) v->push_back("--mlockall");
      if (o->priority > 0) {
        v->push_back("--rt-priority");
        v->push_back(std::to_string(o->priority));
      }
    }
    std::fprintf(stderr, "hil run: %s with %s on %s (%s), run folder %s\n", scenario.name.c_str(), o->controller.c_str(),
                 o->can.c_str(), o->lockstep ? "lockstep" : "real time", dir.c_str());
    // The recorders: lcm-logger (the telemetry) and candump -l (the bus), both into the run folder.
    std::vector<pid_t> recorders;
    if (o->record) {
      const auto which = [](const char* prog) { return std::system((std::string("command -v ") + prog + " >/dev/null 2>&1").c_str()) == 0; };
      if (which("lcm-logger")) {
        // A large receive buffer for the logger (capped by net.core.rmem_max): a lockstep run
        // publishes as fast as it runs.
        const std::string url = o->lcm_url + (o->lcm_url.find('?') == std::string::npos ? "?" : "&") +
                                "recv_buf_size=16777216";
        recorders.push_back(spawn({"/usr/bin/env", "lcm-logger", "-f", "--lcm-url=" + url,
                                   (dir / "telemetry.lcm").string()}, dir / "lcm-logger.log"));
      } else {
        std::fprintf(stderr, "hil run: warning: lcm-logger not found (apt-get install liblcm-bin): no telemetry log\n");
      }
      if (which("candump")) {
        recorders.push_back(spawn({"/bin/sh", "-c", "cd '" + dir.string() + "' && exec candump -l -r 4194304 " + o->can},
                                  dir / "candump.stderr"));
      } else {
        std::fprintf(stderr, "hil run: warning: candump not found (apt-get install can-utils): no CAN log\n");
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(300));  // let them subscribe
    }
    const auto stop_recorders = [&] {
      std::this_thread::sleep_for(std::chrono::milliseconds(500));  // the last messages in flight
      for (pid_t p : recorders) kill(p, SIGINT);
      for (pid_t p : recorders) wait_child(p, {});
    };
    std::filesystem::remove(dir / "ecud.ready");
    const pid_t ecu_pid = spawn(ecud, dir / "ecud.log");
    // The plant starts once the ECU listens (else the first sensor frames go unanswered).
    const auto ready_deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    while (!std::filesystem::exists(dir / "ecud.ready")) {
      int status = 0;
      if (waitpid(ecu_pid, &status, WNOHANG) == ecu_pid || g_interrupted ||
          std::chrono::steady_clock::now() > ready_deadline) {
        kill(ecu_pid, SIGTERM);
        stop_recorders();
        std::fprintf(stderr, "hil run: ecud did not come up; its log:\n");
        print_tail(dir / "ecud.log", stderr);
        throw CommandResult(1);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    const pid_t plant_pid = spawn(plantd, dir / "plantd.log");
    const int plant_rc = wait_child(plant_pid, {ecu_pid});
    kill(ecu_pid, SIGTERM);
    const int ecu_rc = wait_child(ecu_pid, {});
    stop_recorders();
    std::fprintf(stderr, "hil run: plantd exited %d, ecud exited %d\n", plant_rc, ecu_rc);
    std::fprintf(stderr, "plantd log:\n");
    print_tail(dir / "plantd.log", stderr);
    std::fprintf(stderr, "ecud log:\n");
    print_tail(dir / "ecud.log", stderr);
    // Metrics from the recorded telemetry (the same code as `hil report`); plantd's own series is
    // the fallback where multicast was not available.
    tools::Metrics m{};
    bool from_log = false;
    if (std::filesystem::exists(dir / "telemetry.lcm")) {
      try {
        const auto log = tools::read_telemetry_log((dir / "telemetry.lcm").string());
        std::fprintf(stderr, "hil run: telemetry.lcm: %s\n", log.describe().c_str());
        if (!log.samples.empty() && log.complete()) {
          m = tools::compute_metrics(log.samples, log.soil_edges, log.target_edges, tools::MetricsSettings{});
          from_log = true;
        } else if (!log.samples.empty()) {
          std::fprintf(stderr, "hil run: warning: the telemetry log is incomplete (see above; raise "
                               "net.core.rmem_max for lcm-logger): metrics from plantd's own series\n");
        }
      } catch (const std::exception& e) {
        std::fprintf(stderr, "hil run: telemetry.lcm unreadable: %s\n", e.what());
      }
    }
    if (!from_log) {
      if (!std::filesystem::exists(dir / "plant.csv")) {
        std::fprintf(stderr, "hil run: plantd wrote no series (see %s)\n", (dir / "plantd.log").c_str());
        throw CommandResult(plant_rc != 0 ? plant_rc : 1);
      }
      std::fprintf(stderr, "hil run: metrics from plantd's series (plant.csv)\n");
      const auto samples = tools::read_run_csv((dir / "plant.csv").string());
      const plant::Signal soil(scenario.soil_k, scenario.duration_s), target(scenario.target_slip, scenario.duration_s);
      m = tools::compute_metrics(samples, tools::signal_edges(soil, scenario.duration_s),
                                 tools::signal_edges(target, scenario.duration_s), tools::MetricsSettings{});
    }
    const std::string json = tools::metrics_json(m, o->controller, scenario.name);
    std::ofstream(dir / "metrics.json") << json << "\n";
    if (o->json) {
      std::printf("%s\n", json.c_str());
    } else {
      tools::print_metrics_table(stdout, {{o->controller + (o->lockstep ? " (HIL lockstep)" : " (HIL real time)"), m}});
    }
    const bool ok = plant_rc == 0 && (ecu_rc == 0 || ecu_rc == 128 + SIGTERM) && !g_interrupted;
    throw CommandResult(ok ? 0 : (g_interrupted ? 130 : 1));
  });
}

}  // namespace hil::cli
