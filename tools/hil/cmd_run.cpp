// `hil run`: the HIL proper. Starts ecud and plantd as separate processes on a CAN bus (a SocketCAN
// interface, or the UDP multicast bus), each keeping its own record of the run (--record), captures
// the live telemetry (lcm-logger) and the bus (candump -l; `hil can-log` on the UDP bus, the same
// format), runs the scenario, assembles telemetry.lcm from the records, stops
// everything cleanly (also on Ctrl-C), and prints the same metrics as the offline mode. Leaves a
// run folder with the series, the logs, both daemons' summaries and copies of the inputs.
// Every child is started from an argument vector (no shell): any folder name works.
//
// Exit codes: 0 ok; 1 a daemon failed; 2 configuration error; 3 no such CAN interface; 5 the run's
// own record is incomplete, or a recorder failed to start or died during the run; 130 interrupted.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <thread>

#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "hil/bridge/fault_bus.hpp"
#include "hil/bridge/open_bus.hpp"
#include "hil/bridge/records.hpp"
#include "hil/bridge/telemetry.hpp"
#include "hil/ecu/config.hpp"
#include "hil/ecu/design.hpp"
#include "hil/plant/config.hpp"
#include "hil/plant/scenario.hpp"
#include "hil/runtime/cli.hpp"
#include "hil/runtime/control_socket.hpp"
#include "hil/runtime/json.hpp"
#include "hil/runtime/output.hpp"
#include "hil/runtime/process.hpp"
#include "hil/runtime/stop.hpp"
#include "hil/tools/metrics.hpp"
#include "hil/tools/report.hpp"
#include "hil/tools/run_recording.hpp"
#include "hil/tools/telemetry_log.hpp"

namespace hil::cli {
namespace {

namespace fs = std::filesystem;
using runtime::ChildProcess;

constexpr int kExitRecorderFailed = 5;
constexpr int kExitInterrupted = 130;
constexpr auto kPoll = std::chrono::milliseconds(20);

void print_tail(const fs::path& log, std::FILE* out) {
  std::ifstream in(log);
  std::string line;
  while (std::getline(in, line)) std::fprintf(out, "  | %s\n", line.c_str());
}

// A recorder: what it is for, its process, its log, and whether it ended before it was stopped.
struct Recorder {
  std::string what;
  ChildProcess process;
  fs::path log;
  bool died = false;
  int status = 0;
};

// Notes (once) every recorder that has ended on its own.
void check_recorders(std::vector<Recorder>& recorders) {
  for (auto& r : recorders) {
    if (r.died) continue;
    if (const auto st = r.process.poll()) {
      r.died = true;
      r.status = *st;
      std::fprintf(stderr, "hil run: error: %s (%s) ended during the run with status %d; its log:\n", r.what.c_str(),
                   r.process.name().c_str(), *st);
      print_tail(r.log, stderr);
    }
  }
}

// Copies the run's inputs into the run folder: the scenario (with the CSV tables it reads, at the
// same relative place) and both configs.
void copy_inputs(const plant::Scenario& scenario, const fs::path& plant_cfg, const fs::path& ecu_cfg,
                 const fs::path& dir) {
  const auto copy = [&](const fs::path& from, const fs::path& to) {
    fs::create_directories(to.parent_path());
    fs::copy_file(from, to, fs::copy_options::overwrite_existing);
  };
  copy(scenario.path, dir / "scenario.toml");
  copy(plant_cfg, dir / "plant.toml");
  copy(ecu_cfg, dir / "ecu.toml");
  for (const auto& data : plant::scenario_data_files(scenario)) {
    const auto rel = fs::relative(data, scenario.path.parent_path());
    if (rel.empty() || *rel.begin() == "..") {
      std::fprintf(stderr, "hil run: warning: %s is outside the scenario's folder: not copied into the run folder\n",
                   data.c_str());
      continue;
    }
    copy(data, dir / rel);
  }
}

// recording.json: each record's counts, whether it was closed, and what the live capture lost.
void write_recording_summary(const tools::RecordingSummary& r, const fs::path& path) {
  runtime::Json sources = runtime::Json::array();
  for (const auto& s : r.sources) {
    sources.push_back(runtime::Json{{"file", fs::path(s.file).filename().string()},
                                    {"who", s.who},
                                    {"plant_records", s.plant},
                                    {"ecu_records", s.ecu},
                                    {"timing_records", s.rt},
                                    {"events", s.events},
                                    {"closed", s.closed},
                                    {"killed_by_scenario", s.killed_by_scenario},
                                    {"overflowed", s.overflowed}});
  }
  runtime::Json live = nullptr;
  if (r.have_live) {
    live = runtime::Json::object();
    for (const auto& [channel, n] : r.recorded) {
      const auto it = r.live.find(channel);
      live[channel] = runtime::Json{{"recorded", n}, {"live", it == r.live.end() ? 0 : it->second}};
    }
  }
  runtime::write_json_file(path, runtime::Json{{"complete", r.complete()},
                                               {"problems", r.problems},
                                               {"sources", sources},
                                               {"operator_actions", r.operator_actions},
                                               {"live_capture", live}});
}

// The process faults on the bench's clock, from a listener on the plant's bus: in lockstep the
// simulated time of the plant's LockstepSync frames, in real time the wall clock since the
// plant's first frame (its time 0; as the fault gateway counts it). The scenario's, and the live
// ones (`hil fault`) from the moment they are taken.
class ProcessFaults {
 public:
  struct Action {
    bool kill;  // else: start ecud again
    bridge::ProcessTarget target;
    double at_s;
    std::string label;
    bool live = false;
    double length_s = NAN;      // live: the fault's duration (NaN: to the end)
    double restart_at_s = NAN;  // the kill of a restart: when the process starts again
  };
  ProcessFaults(const std::vector<bridge::FaultSpec>& faults, bool lockstep, const std::string& bus)
      : listener_(bridge::open_can_bus(bus, 4 << 20)), lockstep_(lockstep) {
    for (const auto& f : faults) {
      if (f.layer() == bridge::FaultLayer::kProcess) schedule(f, 0.0, false);
    }
  }
  // Waits up to `poll` and returns the actions now due, in order.
  std::vector<Action> due(std::chrono::milliseconds poll) {
    if (listener_->wait(poll)) {
      bridge::CanFrame f{};
      bridge::RxTimestamp ts{};
      while (listener_->receive(f, ts) == bridge::BusStatus::kOk) {
        (void)clock_.observe(f);
        if (!first_frame_) first_frame_ = std::chrono::steady_clock::now();
      }
    }
    if (lockstep_) {
      now_s_ = static_cast<double>(clock_.last_sync_ns()) * 1e-9;
    } else if (first_frame_) {
      now_s_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - *first_frame_).count();
    }
    std::vector<Action> out;
    while (next_ < pending_.size() && pending_[next_].at_s <= now_s_ + 1e-9) out.push_back(pending_[next_++]);
    return out;
  }
  // The bench's time at the last due() [s] (-1 before the plant's first frame).
  [[nodiscard]] double now_s() const noexcept { return now_s_; }
  // A live process fault (start_s from now), given whether each daemon runs; the answer to its
  // sender. ConfigError when it cannot be done.
  std::string add_live(bridge::FaultSpec f, bool ecud_running, bool plantd_running) {
    if (lockstep_ ? !clock_.synced() : !first_frame_) {
      throw runtime::ConfigError("live fault: " + f.label +
                                 ": the bench's clock has not started (no frame from plantd yet)");
    }
    const bool ecud = f.process == bridge::ProcessTarget::kEcud;
    if (!(ecud ? ecud_running : plantd_running)) {
      throw runtime::ConfigError("live fault: " + f.label + ": " + bridge::to_string(f.process) +
                                 " is not running (killed earlier in this run): nothing to " +
                                 bridge::to_string(f.kind));
    }
    for (std::size_t i = next_; i < pending_.size(); ++i) {
      if (pending_[i].kill && pending_[i].target == f.process) {
        char b[96];
        std::snprintf(b, sizeof b, " has a kill pending at %.3f s (%s)", pending_[i].at_s, pending_[i].label.c_str());
        throw runtime::ConfigError("live fault: " + f.label + ": " + bridge::to_string(f.process) + b);
      }
    }
    f.label = bridge::live_label(f.label, " process", ++added_);
    const double t0 = now_s_;
    schedule(f, t0, true);
    const auto ns = [&](std::int64_t rel) { return rel == bridge::kForever ? rel : rel + std::llround(t0 * 1e9); };
    return bridge::live_answer(f.label, ns(f.start_ns), ns(f.end_ns));
  }

 private:
  void schedule(const bridge::FaultSpec& f, double t0, bool live) {
    const double length = f.end_ns == bridge::kForever ? NAN : static_cast<double>(f.end_ns - f.start_ns) * 1e-9;
    const double start = t0 + static_cast<double>(f.start_ns) * 1e-9;
    const double restart = t0 + static_cast<double>(f.end_ns) * 1e-9;
    insert({true, f.process, start, f.label, live, length, f.kind == bridge::FaultKind::kRestart ? restart : NAN});
    if (f.kind == bridge::FaultKind::kRestart) insert({false, f.process, restart, f.label, live, length});
  }
  // Into the pending actions in time order (after those due at the same time).
  void insert(Action a) {
    const auto at = std::upper_bound(pending_.begin() + static_cast<std::ptrdiff_t>(next_), pending_.end(), a.at_s,
                                     [](double t, const Action& b) { return t < b.at_s; });
    pending_.insert(at, std::move(a));
  }

  std::vector<Action> pending_;
  std::size_t next_ = 0;
  std::unique_ptr<bridge::CanBus> listener_;
  bridge::SyncClock clock_;
  bool lockstep_ = false;
  std::optional<std::chrono::steady_clock::time_point> first_frame_;
  double now_s_ = -1.0;  // before the plant's first frame
  int added_ = 0;
};

// A live fault's run event: its start on the bench's clock, its duration (NaN: to the end).
hil_lcm::run_event_t fault_event(double t_s, double length_s, const std::string& label) {
  hil_lcm::run_event_t e{};
  e.t_s = t_s;
  e.utime = std::llround(t_s * 1e6);
  e.kind = hil_lcm::run_event_t::FAULT;
  e.value = length_s;
  e.text = label;
  return e;
}

}  // namespace

void add_run_command(CLI::App& app) {
  struct Options {
    std::string can = "vcan0", ecu_can, scenario, controller = "smc", plant, ecu, out, overrun = "log";
    std::string plantd = bench_part(HIL_PLANTD_REL, "plantd").string();
    std::string ecud = bench_part(HIL_ECUD_REL, "ecud").string();
    std::string gatewayd = bench_part(HIL_GATEWAYD_REL, "hil-gatewayd").string();
    std::string lcm_url = bridge::kDefaultLcmUrl;
    bool lockstep = false, json = false, mlock = false, record = true;
    double duration_s = 0.0, lockstep_timeout_s = 2.0, memory_every_s = 0.0;
    int priority = 0;
    BenchOptions bench;
  };
  auto o = std::make_shared<Options>();
  o->plant = (runtime::default_config_dir() / "plant.toml").string();
  o->ecu = (runtime::default_config_dir() / "ecu.toml").string();
  auto* cmd = app.add_subcommand("run", "HIL run: plantd and ecud as separate processes on a CAN bus");
  cmd->add_option("--can", o->can, std::string(bridge::kBusSpecHelp) + "; can0 with a real ECU")->capture_default_str();
  cmd->add_option("--scenario", o->scenario, "scenario file, or the name of one in config/scenarios (steady)")
      ->required();
  cmd->add_option("--controller", o->controller, kControllerHelp)->capture_default_str();
  cmd->add_option("--ecu-can", o->ecu_can,
                  "run ecud on this bus and join it to --can through the fault gateway (hil-gatewayd), which applies "
                  "the scenario's bus faults; needed when the scenario has any");
  cmd->add_flag("--lockstep", o->lockstep, "deterministic: the plant advances a period only when the ECU has answered");
  cmd->add_option("--lockstep-timeout", o->lockstep_timeout_s,
                  "lockstep: wall time the plant waits for the ECU's answer per period [s]")
      ->check(runtime::float_range(1e-3, 3600.0))
      ->capture_default_str();
  cmd->add_flag("--json", o->json, "print the metrics as JSON");
  cmd->add_option("--duration", o->duration_s, "override the scenario's duration [s] (0: the scenario's)")
      ->check(runtime::float_range_or(1e-3, 1e6, 0.0));  // a scenario's duration_s
  cmd->add_option("--config", o->plant, "plant parameter file")->capture_default_str();
  cmd->add_option("--ecu-config", o->ecu, "control period and controller tuning file")->capture_default_str();
  cmd->add_option("--out", o->out, "run folder (default: runs/<scenario>-<controller>-<time>)");
  cmd->add_option("--overrun-policy", o->overrun, "real time: abort | log | tolerate:N")->capture_default_str();
  cmd->add_flag("--mlockall", o->mlock, "lock the daemons' memory");
  cmd->add_option("--rt-priority", o->priority, "SCHED_FIFO priority of the daemons (0: normal)")
      ->check(CLI::Range(0, 99));
  cmd->add_option("--plantd", o->plantd, "plantd binary")->capture_default_str();
  cmd->add_option("--ecud", o->ecud, "ecud binary")->capture_default_str();
  cmd->add_option("--gatewayd", o->gatewayd, "hil-gatewayd binary")->capture_default_str();
  cmd->add_option("--lcm-url", o->lcm_url, "LCM URL of the telemetry (recorded by lcm-logger)")->capture_default_str();
  cmd->add_flag("!--no-record", o->record, "do not start lcm-logger and candump");
  cmd->add_option("--memory-every", o->memory_every_s,
                  "sample the daemons' resident and locked memory this often into memory.csv [s] (0: never)")
      ->check(runtime::float_range(0.0, 3600.0));
  add_bench_options(cmd, o->bench);
  cmd->callback([o] {
    // Fail early, before anything starts: a bad input, a period mismatch, no interface.
    auto scenario = plant::load_scenario(o->scenario);
    const auto plant_cfg = plant::load_plant_config(o->plant);
    const auto ecu_cfg = ecu::load_ecu_config(o->ecu);
    // The controller, its library and parameters checked (and created once) before a daemon starts;
    // the daemons get its canonical name (an absolute library path).
    const auto type = ecu::ControllerType::resolve(o->controller);
    (void)ecu::EcuControllers(ecu_cfg, ecu::nominal_tractor(ecu_cfg), type.is_plugin() ? &type : nullptr);
    o->controller = type.canonical_spec();
    const std::string controller_name(type.name());
    (void)plant::ticks_per_period(ecu_cfg.period_s, plant_cfg.integrator.tick_s);
    (void)runtime::parse_overrun_policy(o->overrun);
    const auto profile = load_bench_profile(o->bench);
    if (o->duration_s > 0) scenario.duration_s = o->duration_s;
    const bool bus_faults = !bridge::faults_of(scenario.faults, bridge::FaultLayer::kBus).empty();
    if (bus_faults && o->ecu_can.empty()) {
      throw runtime::ConfigError(o->scenario +
                                 ": the scenario has bus faults ([[faults]]): give the ECU its own bus with --ecu-can "
                                 "(e.g. vcan1); the fault gateway joins it to " +
                                 o->can);
    }
    if (!o->ecu_can.empty() && o->ecu_can == o->can) {
      throw runtime::ConfigError("--ecu-can " + o->ecu_can + " is the plant's bus (--can): it must be another one");
    }
    // The daemons: beside this hil (commands.hpp: bench_part) unless an option names others.
    for (const auto& [option, path] : {std::pair<const char*, const std::string*>{"--plantd", &o->plantd},
                                       {"--ecud", &o->ecud},
                                       {"--gatewayd", o->ecu_can.empty() ? nullptr : &o->gatewayd}}) {
      if (path != nullptr && access(path->c_str(), X_OK) != 0) {
        throw runtime::ConfigError(std::string(option) + " " + *path +
                                   ": no such program (the default is the one beside this hil, in its build tree)");
      }
    }
    std::fprintf(stderr, "hil run: plantd %s, ecud %s%s%s\n", o->plantd.c_str(), o->ecud.c_str(),
                 o->ecu_can.empty() ? "" : ", hil-gatewayd ", o->ecu_can.empty() ? "" : o->gatewayd.c_str());
    std::string reason;
    if (!o->ecu_can.empty() && !bridge::can_bus_available(o->ecu_can, &reason)) {
      std::fprintf(stderr, "hil run: CAN bus %s (--ecu-can) is not usable: %s\n%s", o->ecu_can.c_str(), reason.c_str(),
                   bridge::bus_setup_hint(o->ecu_can).c_str());
      throw CommandResult{3};
    }
    if (!bridge::can_bus_available(o->can, &reason)) {
      std::fprintf(stderr,
                   "hil run: CAN bus %s is not usable: %s\n%s"
                   "  or run offline, without CAN: hil offline --scenario %s --controller %s\n",
                   o->can.c_str(), reason.c_str(), bridge::bus_setup_hint(o->can).c_str(), o->scenario.c_str(),
                   o->controller.c_str());
      throw CommandResult{3};
    }
    const fs::path dir = make_run_folder(o->out, scenario.name + "-" + controller_name);
    copy_inputs(scenario, o->plant, o->ecu, dir);
    fs::copy_file(profile.path, dir / "profile.toml", fs::copy_options::overwrite_existing);
    if (fs::weakly_canonical(ecu_cfg.tractor_file) != fs::weakly_canonical(o->plant)) {
      fs::copy_file(ecu_cfg.tractor_file, dir / ecu_cfg.tractor_file.filename(), fs::copy_options::overwrite_existing);
    }

    runtime::install_stop_handlers();
    const std::string& ecu_bus = o->ecu_can.empty() ? o->can : o->ecu_can;
    // Each ecud instance (a restart is a new one) keeps its own record of the run; room for the
    // run and the start-up and shut-down around it.
    const std::string record_s = std::to_string(scenario.duration_s + 120.0);
    std::vector<std::string> ecud = {o->ecud,
                                     "--can",
                                     ecu_bus,
                                     "--ecu-config",
                                     o->ecu,
                                     "--controller",
                                     o->controller,
                                     "--overrun-policy",
                                     o->overrun,
                                     "--summary-json",
                                     (dir / "ecud_summary.json").string(),
                                     "--ready-file",
                                     (dir / "ecud.ready").string(),
                                     "--record-seconds",
                                     record_s};
    std::vector<tools::RecordSource> records = {{dir / "plantd.rec", false}};
    const auto ecud_instance = [&](std::vector<std::string> argv, const fs::path& record) {
      argv.insert(argv.end(), {"--record", record.string()});
      records.push_back({record, false});
      return argv;
    };
    std::vector<std::string> plantd = {o->plantd,
                                       "--can",
                                       o->can,
                                       "--config",
                                       o->plant,
                                       "--ecu-config",
                                       o->ecu,
                                       "--scenario",
                                       o->scenario,
                                       "--controller",
                                       o->controller,
                                       "--overrun-policy",
                                       o->overrun,
                                       "--csv",
                                       (dir / "plant.csv").string(),
                                       "--summary-json",
                                       (dir / "plantd_summary.json").string(),
                                       "--duration",
                                       std::to_string(scenario.duration_s),
                                       "--profile",
                                       profile.path.string(),
                                       "--seed",
                                       std::to_string(o->bench.seed),
                                       "--record",
                                       (dir / "plantd.rec").string()};
    if (o->lockstep) plantd.insert(plantd.end(), {"--lockstep-timeout", std::to_string(o->lockstep_timeout_s)});
    // Live faults (hil fault RUN_FOLDER ...): hil run's own socket, named in the run folder
    // (fault.control), routes each by its layer: bus faults to the gateway's socket, I/O faults to
    // plantd's, process faults to this loop. Socket paths short enough for any run folder.
    const std::string socket_stem = "/tmp/hil-" + std::to_string(::getpid());
    const std::string plant_control = socket_stem + "-plantd.sock";
    const std::string gateway_control = o->ecu_can.empty() ? "" : socket_stem + "-gateway.sock";
    plantd.insert(plantd.end(), {"--control-socket", plant_control});
    std::vector<std::string> gateway;
    if (!o->ecu_can.empty()) {
      gateway = {o->gatewayd,
                 "--plant-can",
                 o->can,
                 "--ecu-can",
                 o->ecu_can,
                 "--scenario",
                 o->scenario,
                 "--seed",
                 std::to_string(o->bench.seed),
                 "--summary-json",
                 (dir / "gateway_summary.json").string(),
                 "--ready-file",
                 (dir / "gateway.ready").string()};
      if (o->lockstep) gateway.push_back("--lockstep");
      gateway.insert(gateway.end(), {"--control-socket", gateway_control});
    }
    for (auto* v : {&ecud, &plantd}) {
      v->insert(v->end(), {"--lcm-url", o->lcm_url});
      if (o->lockstep) v->push_back("--lockstep");
      if (o->mlock) v->push_back("--mlockall");
      if (o->priority > 0) v->insert(v->end(), {"--rt-priority", std::to_string(o->priority)});
    }
    std::fprintf(stderr, "hil run: %s with %s on %s (%s), run folder %s\n", scenario.name.c_str(),
                 o->controller.c_str(), o->can.c_str(), o->lockstep ? "lockstep" : "real time", dir.c_str());

    // The recorders: lcm-logger (the telemetry) and candump -l (the bus), into the run folder.
    std::vector<Recorder> recorders;
    bool recorder_failed = false;
    if (o->record) {
      const auto start = [&](const std::string& what, const std::string& program, const char* package,
                             std::vector<std::string> args, const fs::path& log, const fs::path& cwd) {
        const auto exe = runtime::find_program(program);
        if (!exe) {
          std::fprintf(stderr, "hil run: error: %s not found (apt-get install %s): no %s\n", program.c_str(), package,
                       what.c_str());
          recorder_failed = true;
          return;
        }
        args.insert(args.begin(), exe->string());
        try {
          recorders.push_back({what, ChildProcess::spawn(args, {cwd, {}, log, false}), log});
        } catch (const std::exception& e) {
          std::fprintf(stderr, "hil run: error: %s: %s\n", what.c_str(), e.what());
          recorder_failed = true;
        }
      };
      // A large receive buffer for the logger (capped by net.core.rmem_max): a lockstep run
      // publishes as fast as it runs.
      const std::string url =
          o->lcm_url + (o->lcm_url.find('?') == std::string::npos ? "?" : "&") + "recv_buf_size=16777216";
      // The live stream, beside the daemons' own records (telemetry.lcm is assembled from those).
      start("live telemetry capture", "lcm-logger", "liblcm-bin",
            {"-f", "--lcm-url=" + url, (dir / "telemetry-live.lcm").string()}, dir / "lcm-logger.log", {});
      if (bridge::is_udp_bus_spec(o->can)) {
        start("CAN log", runtime::self_executable().string(), "", {"can-log", "--can", o->can, "--dir", dir.string()},
              dir / "candump.stderr", dir);
        if (!o->ecu_can.empty()) {  // the ECU's side of the gateway, in its own folder
          fs::create_directories(dir / "ecu_bus");
          start("CAN log (ECU side)", runtime::self_executable().string(), "",
                {"can-log", "--can", o->ecu_can, "--dir", (dir / "ecu_bus").string()}, dir / "candump-ecu.stderr", dir);
        }
      } else {
        std::vector<std::string> args = {"-l", "-r", "4194304", o->can};
        if (!o->ecu_can.empty()) args.push_back(o->ecu_can);  // one log, each line names its interface
        start("CAN log", "candump", "can-utils", args, dir / "candump.stderr", dir);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(300));  // let them subscribe
      check_recorders(recorders);
    }
    const auto stop_recorders = [&] {
      std::this_thread::sleep_for(std::chrono::milliseconds(500));  // the last messages in flight
      check_recorders(recorders);
      for (auto& r : recorders) r.process.signal(SIGINT);
      for (auto& r : recorders) (void)r.process.wait();
      for (const auto& r : recorders) recorder_failed = recorder_failed || r.died;
    };
    const auto any_died = [&] {
      for (const auto& r : recorders) {
        if (r.died) return true;
      }
      return false;
    };
    if (recorder_failed || any_died()) {
      stop_recorders();
      std::fprintf(stderr, "hil run: a recorder could not start: the run was not started\n");
      throw CommandResult{kExitRecorderFailed};
    }

    // A daemon that must be up (its ready file) before the next one starts.
    const auto start_ready = [&](const std::vector<std::string>& argv, const std::string& name,
                                 const fs::path& log) -> ChildProcess {
      const fs::path ready = dir / (name + ".ready");
      fs::remove(ready);
      ChildProcess p = ChildProcess::spawn(argv, {{}, {}, log, false});
      const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
      while (!fs::exists(ready)) {
        if (p.poll() || runtime::stop_requested() || std::chrono::steady_clock::now() > deadline) {
          p.signal(SIGTERM);
          (void)p.wait();
          stop_recorders();
          std::fprintf(stderr, "hil run: %s did not come up; its log:\n", name.c_str());
          print_tail(log, stderr);
          throw CommandResult{runtime::stop_requested() ? kExitInterrupted : 1};
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
      return p;
    };
    std::optional<ChildProcess> gw;
    if (!gateway.empty()) gw = start_ready(gateway, "gateway", dir / "gateway.log");
    // The plant starts once the ECU listens (else the first sensor frames go unanswered).
    // Lockstep: ecud itself dies at the scheduled period (the orchestrator's kill -9 would land a
    // period or two late, as fast as lockstep runs); the kill -9 follows all the same.
    std::vector<std::string> ecud_first = ecud;
    if (o->lockstep) {
      for (const auto& f : scenario.faults) {
        if (f.layer() == bridge::FaultLayer::kProcess && f.process == bridge::ProcessTarget::kEcud) {
          ecud_first.insert(ecud_first.end(), {"--kill-at", std::to_string(static_cast<double>(f.start_ns) * 1e-9)});
          break;
        }
      }
    }
    ChildProcess ecu = start_ready(ecud_instance(ecud_first, dir / "ecud.rec"), "ecud", dir / "ecud.log");
    ProcessFaults process_faults(scenario.faults, o->lockstep, o->can);  // listens before the plant's first frame
    ChildProcess plant = ChildProcess::spawn(plantd, {{}, {}, dir / "plantd.log", false});
    int ecu_restarts = 0;
    bool plant_killed = false, ecu_killed = false;
    std::optional<runtime::ControlSocket> fault_socket(std::in_place, socket_stem + "-fault.sock");
    runtime::write_text_file(dir / "fault.control", fault_socket->path() + "\n");
    std::vector<hil_lcm::run_event_t> live_fault_events;  // hil run's own: the live bus and process faults
    int bus_faults_taken = 0;
    // A live fault's request -> the answer to its sender ("ok: ..." or "error: <why>").
    const auto route_live_fault = [&](const std::string& text) -> std::string {
      try {
        const auto faults = bridge::read_live_faults(text);
        const bridge::FaultLayer layer = faults.front().layer();
        for (const auto& f : faults) {
          if (f.layer() != layer) {
            throw runtime::ConfigError("live fault: " + f.label +
                                       ": one request, one layer (send bus, I/O and process faults apart)");
          }
        }
        if (layer == bridge::FaultLayer::kProcess) {
          std::string answer;
          for (const auto& f : faults) {
            answer += (answer.empty() ? "" : "\n") +
                      process_faults.add_live(f, !ecu_killed && ecu.running(), !plant_killed && plant.running());
          }
          return answer;
        }
        const bool bus = layer == bridge::FaultLayer::kBus;
        if (bus && gateway_control.empty()) {
          throw runtime::ConfigError("live fault: " + faults.front().label +
                                     ": bus faults need the fault gateway, and this run has none (hil run --ecu-can "
                                     "BUS gives the ECU its own bus)");
        }
        if (!bus && plant_killed) {
          throw runtime::ConfigError("live fault: " + faults.front().label +
                                     ": plantd is not running (killed earlier in this run)");
        }
        const auto a = runtime::control_request(bus ? gateway_control : plant_control, text, 1.5,
                                                bus ? "the fault gateway" : "plantd");
        if (bus && a.code == 0) {
          // The gateway records nothing: its faults are run events from here, on this loop's
          // bench clock (the gateway's counts the same way: the wall clock since the plant's first
          // frame), numbered as the gateway numbers them.
          for (const auto& f : faults) {
            live_fault_events.push_back(
                fault_event(process_faults.now_s() + static_cast<double>(f.start_ns) * 1e-9,
                            f.end_ns == bridge::kForever ? NAN : static_cast<double>(f.end_ns - f.start_ns) * 1e-9,
                            bridge::live_label(f.label, "", ++bus_faults_taken)));
          }
        }
        return a.code == 0 || a.code == 2 ? a.text : "error: " + a.text;
      } catch (const std::exception& e) {
        return std::string("error: ") + e.what();
      }
    };
    // --memory-every: the daemons' memory over the run (hil soak reads it).
    std::string memory_csv = "t_s,plantd_rss_kB,plantd_locked_kB,ecud_rss_kB,ecud_locked_kB,gateway_rss_kB\n";
    const auto run_start = std::chrono::steady_clock::now();
    auto next_sample = run_start;
    const auto sample_memory = [&] {
      if (o->memory_every_s <= 0.0 || std::chrono::steady_clock::now() < next_sample) return;
      next_sample += std::chrono::microseconds(std::llround(o->memory_every_s * 1e6));
      const auto p = runtime::process_memory(plant.pid());
      const auto e = runtime::process_memory(ecu.pid());
      const auto g = gw ? runtime::process_memory(gw->pid()) : std::nullopt;
      if (!p || !e) return;
      char row[160];
      std::snprintf(row, sizeof row, "%.3f,%lld,%lld,%lld,%lld,%lld\n",
                    std::chrono::duration<double>(std::chrono::steady_clock::now() - run_start).count(),
                    static_cast<long long>(p->rss_kB), static_cast<long long>(p->locked_kB),
                    static_cast<long long>(e->rss_kB), static_cast<long long>(e->locked_kB),
                    static_cast<long long>(g ? g->rss_kB : 0));
      memory_csv += row;
    };
    bool started_early = false;  // lockstep: the restarted ecud is already running
    // A new ecud instance: its own log and record (ecud-restart-N).
    const auto restart_ecud = [&](const std::vector<std::string>& argv) {
      const std::string instance = "ecud-restart-" + std::to_string(++ecu_restarts);
      ecu = start_ready(ecud_instance(argv, dir / (instance + ".rec")), "ecud", dir / (instance + ".log"));
      ecu_killed = false;
    };
    const int plant_rc = [&] {
      bool forwarded = false;
      while (true) {
        if (const auto st = plant.poll()) return *st;
        sample_memory();
        if (runtime::stop_requested() && !forwarded) {
          plant.signal(SIGTERM);
          ecu.signal(SIGTERM);
          forwarded = true;
        }
        check_recorders(recorders);
        while (const auto request = fault_socket->receive(0)) {
          const std::string answer = route_live_fault(request->text);
          std::fprintf(stderr, "hil run: live fault: %s\n", answer.c_str());
          fault_socket->answer(*request, answer);
        }
        // The process faults, at their time on the bench's clock.
        for (const auto& action : process_faults.due(kPoll)) {
          if (action.kill) {
            ChildProcess& victim = action.target == bridge::ProcessTarget::kEcud ? ecu : plant;
            std::fprintf(stderr, "hil run: fault %s: kill -9 %s at %.3f s\n", action.label.c_str(),
                         victim.name().c_str(), process_faults.now_s());
            if (action.live) {  // recorded when it acts, on the bench's clock
              live_fault_events.push_back(fault_event(process_faults.now_s(), action.length_s, action.label));
            }
            victim.signal(SIGKILL);
            (void)victim.wait();
            (action.target == bridge::ProcessTarget::kEcud ? ecu_killed : plant_killed) = true;
            // The victim's record ends where it died: meant, not a loss.
            if (action.target == bridge::ProcessTarget::kEcud) {
              records.back().killed_by_scenario = true;
            } else {
              records.front().killed_by_scenario = true;
            }
            // Lockstep: the restart is exact, as the kill is: the new ecud starts now, during the
            // fault, and begins at the sync of its restart time (ecud --start-at), however long
            // its start takes on this host. In real time it starts when the restart is due.
            if (o->lockstep && !std::isnan(action.restart_at_s)) {
              std::fprintf(stderr, "hil run: fault %s: ecud starts now, to begin at %.3f s (bench time)\n",
                           action.label.c_str(), action.restart_at_s);
              std::vector<std::string> argv = ecud;
              argv.insert(argv.end(), {"--start-at", std::to_string(action.restart_at_s)});
              restart_ecud(argv);
              started_early = true;
            }
          } else if (started_early) {
            started_early = false;  // started at the kill (lockstep)
          } else {
            std::fprintf(stderr, "hil run: fault %s: ecud starts again at %.3f s\n", action.label.c_str(),
                         process_faults.now_s());
            restart_ecud(ecud);
          }
        }
      }
    }();
    fs::remove(dir / "fault.control");  // no live faults after the run
    fault_socket.reset();
    if (o->memory_every_s > 0.0) runtime::write_text_file(dir / "memory.csv", memory_csv);
    if (plant_killed) {  // the ECU's reaction to the lost plant, on its own clock
      std::this_thread::sleep_for(std::chrono::seconds(1));
    }
    ecu.signal(SIGTERM);
    const int ecu_rc = ecu.wait();
    int gw_rc = 0;
    if (gw) {
      gw->signal(SIGTERM);
      gw_rc = gw->wait();
    }
    stop_recorders();
    std::fprintf(stderr, "hil run: plantd exited %d, ecud exited %d%s\n", plant_rc, ecu_rc,
                 gw ? (", hil-gatewayd exited " + std::to_string(gw_rc)).c_str() : "");
    std::fprintf(stderr, "plantd log:\n");
    print_tail(dir / "plantd.log", stderr);
    std::fprintf(stderr, "ecud log:\n");
    print_tail(dir / "ecud.log", stderr);
    if (gw) {
      std::fprintf(stderr, "hil-gatewayd log:\n");
      print_tail(dir / "gateway.log", stderr);
    }
    if (o->record && !recorder_failed) {
      bool can_log = false;
      for (const auto& e : fs::directory_iterator(dir)) {
        can_log = can_log || e.path().filename().string().rfind("candump-", 0) == 0;
      }
      if (!can_log) {
        std::fprintf(stderr, "hil run: error: candump wrote no log into %s; its messages:\n", dir.c_str());
        print_tail(dir / "candump.stderr", stderr);
        recorder_failed = true;
      }
    }

    // The run's recording: telemetry.lcm assembled from the daemons' own records (complete by
    // construction), with what the live capture lost stated; then the metrics from it (the same
    // code as `hil report`).
    const auto recording = tools::assemble_run_recording(records, live_fault_events, dir / "telemetry-live.lcm",
                                                         o->lockstep, dir / "telemetry.lcm");
    write_recording_summary(recording, dir / "recording.json");
    for (const auto& src : recording.sources) {
      if (!src.describe.empty()) std::fprintf(stderr, "hil run: record %s\n", src.describe.c_str());
    }
    if (recording.have_live) {
      const std::string lost = recording.live_losses();
      std::fprintf(stderr, "hil run: the live capture (telemetry-live.lcm) %s\n",
                   lost.empty() ? "lost nothing" : ("lost messages: " + lost).c_str());
    }
    for (const auto& p : recording.problems) std::fprintf(stderr, "hil run: error: the run's record: %s\n", p.c_str());
    const auto log = tools::read_telemetry_log((dir / "telemetry.lcm").string());
    std::fprintf(stderr, "hil run: telemetry.lcm: %s\n", log.describe().c_str());
    if (log.plant.empty()) {
      std::fprintf(stderr, "hil run: plantd recorded no period (see %s)\n", (dir / "plantd.log").c_str());
      throw CommandResult{plant_rc != 0 ? plant_rc : 1};
    }
    // A plantd killed by the scenario has no run end: the record, up to the kill, is all there is.
    if (plant_killed) std::fprintf(stderr, "hil run: metrics up to the scheduled kill of plantd\n");
    const tools::Metrics m =
        tools::compute_metrics(log.plant, log.soil_edges, log.target_edges, tools::MetricsSettings{});
    auto json = tools::metrics_json(m, controller_name, scenario.name);
    json["profile"] = profile.name;  // as hil offline --json: what a re-run needs besides the scenario
    json["seed"] = o->bench.seed;
    runtime::write_json_file(dir / "metrics.json", json);
    if (o->json) {
      std::printf("%s\n", json.dump().c_str());
    } else {
      tools::print_metrics_table(stdout,
                                 {{controller_name + (o->lockstep ? " (HIL lockstep)" : " (HIL real time)"), m}});
    }
    if (runtime::stop_requested()) throw CommandResult{kExitInterrupted};
    // A daemon the scenario killed ends with SIGKILL; that is the test, not a failure.
    const bool plant_ok = plant_rc == 0 || (plant_killed && plant_rc == 128 + SIGKILL);
    const bool ecu_ok = ecu_rc == 0 || ecu_rc == 128 + SIGTERM || (ecu_killed && ecu_rc == 128 + SIGKILL);
    const bool daemons_ok = plant_ok && ecu_ok && gw_rc == 0;
    if (!daemons_ok) throw CommandResult{1};
    if (!recording.complete()) {
      std::fprintf(stderr, "hil run: the run's own record is incomplete (see above)\n");
      throw CommandResult{kExitRecorderFailed};
    }
    if (recorder_failed) {
      std::fprintf(stderr, "hil run: a recorder failed (see above): the live capture or the CAN log is incomplete\n");
      throw CommandResult{kExitRecorderFailed};
    }
    throw CommandResult{0};
  });
}

}  // namespace hil::cli
