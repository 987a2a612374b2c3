// `hil test CASE.toml ...`: closed-loop test cases with faults and assertions (tools/lib
// test_case.hpp, docs/testing.md). Each case runs in each of its modes (or the one --mode names):
//   offline   plant and ECU in this process; the telemetry written to an LCM log, the bus (as the
//             receivers got it, after the faults) to a candump -l log, both in the case's folder
//   lockstep  `hil run --lockstep`: plantd and ecud as processes; with bus faults through the
//             fault gateway between two buses (--can for the plant, --ecu-can for the ECU)
// (Real time is not offered yet: the two daemons' clocks start apart.)
// then the assertions on the recorded telemetry. Prints a table (every assertion's measured value
// beside its bound), writes --junit FILE, exits 0 only if every assertion of every case passed
// (1 otherwise; 2 a broken case file; 3 no CAN bus for a HIL mode).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>

#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "hil/bridge/candump.hpp"
#include "hil/bridge/open_bus.hpp"
#include "hil/bridge/records.hpp"
#include "hil/ecu/config.hpp"
#include "hil/ecu/controller_abi.hpp"
#include "hil/plant/config.hpp"
#include "hil/runtime/output.hpp"
#include "hil/runtime/process.hpp"
#include "hil/runtime/toml_reader.hpp"
#include "hil/tools/offline.hpp"
#include "hil/tools/test_case.hpp"

namespace hil::cli {
namespace {

namespace fs = std::filesystem;

struct Options {
  std::vector<std::string> cases;
  std::string mode, junit, out = "test-results", plant, ecu;
  std::string can = "vcan0", ecu_can;
  std::string plantd, ecud, gatewayd;  // (empty: hil run's, beside this hil)
  bool quiet = false;
  std::string controller;  // --controller: every case's
};

void write_candump(const fs::path& path, const std::vector<bridge::TappedFrame>& tap) {
  runtime::OutputFile f(path);
  for (const auto& t : tap) {
    const char* iface = t.to == bridge::Side::kToEcu     ? "ecu_side"
                        : t.to == bridge::Side::kToPlant ? "plant_side"
                                                         : "both";
    f.write(bridge::candump_log_line(t.t_ns, iface, t.frame));
  }
  f.close();
}

tools::CaseRecording record_offline(const tools::TestCase& c, const Options& o, const fs::path& dir) {
  const auto plant_cfg = plant::load_plant_config(o.plant);
  const auto ecu_cfg = ecu::load_ecu_config(o.ecu);
  const auto profile = plant::load_profile(plant::profile_path(c.profile));
  std::vector<bridge::TappedFrame> tap;
  tap.reserve(static_cast<std::size_t>(c.scenario.duration_s / ecu_cfg.period_s) * 8 + 1024);
  {
    bridge::LcmLogSink sink((dir / "telemetry.lcm").string());
    const auto r = tools::run_offline(plant_cfg, ecu_cfg, c.scenario, c.controller, profile, c.seed, &sink, &tap);
    sink.flush();
    if (r.plant.counters.failed_ticks != 0) {
      std::fprintf(stderr, "hil test: %s: %lld integrator failures\n", c.name.c_str(),
                   static_cast<long long>(r.plant.counters.failed_ticks));
    }
  }
  write_candump(dir / "candump-offline.log", tap);
  tools::CaseRecording rec;
  rec.log = tools::read_telemetry_log((dir / "telemetry.lcm").string());
  rec.duration_s = c.scenario.duration_s;
  rec.period_s = ecu_cfg.period_s;
  return rec;
}

tools::CaseRecording record_hil(const tools::TestCase& c, tools::TestMode mode, const Options& o, const fs::path& dir,
                                std::string& error) {
  const auto ecu_cfg = ecu::load_ecu_config(o.ecu);
  std::vector<std::string> argv = {runtime::self_executable().string(),
                                   "run",
                                   "--can",
                                   o.can,
                                   "--scenario",
                                   c.path.string(),
                                   "--controller",
                                   c.controller,
                                   "--profile",
                                   c.profile,
                                   "--seed",
                                   std::to_string(c.seed),
                                   "--config",
                                   o.plant,
                                   "--ecu-config",
                                   o.ecu,
                                   "--out",
                                   dir.string(),
                                   "--json"};
  if (!o.ecu_can.empty()) argv.insert(argv.end(), {"--ecu-can", o.ecu_can});
  if (!o.plantd.empty()) argv.insert(argv.end(), {"--plantd", o.plantd});
  if (!o.ecud.empty()) argv.insert(argv.end(), {"--ecud", o.ecud});
  if (!o.gatewayd.empty()) argv.insert(argv.end(), {"--gatewayd", o.gatewayd});
  if (mode == tools::TestMode::kLockstep) {
    argv.insert(argv.end(), {"--lockstep", "--lockstep-timeout", std::to_string(c.lockstep_timeout_s)});
  }
  auto run = runtime::ChildProcess::spawn(argv, {{}, dir / "hil-run.stdout", dir / "hil-run.log", false});
  const int rc = run.wait();
  tools::CaseRecording rec;
  rec.duration_s = c.scenario.duration_s;
  rec.period_s = ecu_cfg.period_s;
  if (rc != 0) {
    error = "hil run exited " + std::to_string(rc) + " (see " + (dir / "hil-run.log").string() + ")";
    if (rc == 3) throw CommandResult{3};
  }
  if (!fs::exists(dir / "telemetry.lcm")) {
    if (error.empty()) error = "no telemetry.lcm in " + dir.string();
    return rec;
  }
  rec.log = tools::read_telemetry_log((dir / "telemetry.lcm").string());
  if (mode == tools::TestMode::kRealtime) {
    // Each daemon's clock starts with it: the ECU's records onto the plant's time (the recorder's
    // receive times are on one clock).
    const double shift = tools::rebase_ecu_onto_plant_time(rec.log);
    std::fprintf(stderr, "hil test: %s (realtime): the ECU's records moved by %+.1f ms onto the plant's time\n",
                 c.name.c_str(), shift * 1e3);
  }
  // telemetry.lcm is assembled from the daemons' own records: nothing of it depends on a receiver
  // keeping up (hil run fails, exit 5, if a record is incomplete).
  return rec;
}

void print_result(const tools::CaseResult& r) {
  std::printf("%s %s (%s) %.1f s  %s\n", r.passed() ? "PASS" : "FAIL", r.case_name.c_str(), r.mode.c_str(), r.seconds,
              r.folder.c_str());
  if (!r.error.empty()) std::printf("  ERROR %s\n", r.error.c_str());
  for (const auto& a : r.assertions) {
    std::printf("  %-4s %s\n       measured %s | bound %s%s%s\n", a.passed ? "ok" : "FAIL", a.name.c_str(),
                a.measured.c_str(), a.bound.c_str(), a.detail.empty() ? "" : " | ", a.detail.c_str());
  }
}

}  // namespace

void add_test_command(CLI::App& app) {
  auto o = std::make_shared<Options>();
  o->plant = (runtime::default_config_dir() / "plant.toml").string();
  o->ecu = (runtime::default_config_dir() / "ecu.toml").string();
  auto* cmd = app.add_subcommand("test", "Run closed-loop test cases (faults + assertions); JUnit report");
  cmd->add_option("cases", o->cases, "test case files (docs/testing.md)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--mode", o->mode, "run every case in this mode only: offline | lockstep | realtime")
      ->check(CLI::IsMember({"offline", "lockstep", "realtime"}));
  cmd->add_option("--junit", o->junit, "write a JUnit XML report here");
  cmd->add_option("--out", o->out, "folder for the runs' recordings (one per case and mode)")->capture_default_str();
  cmd->add_option("--can", o->can, std::string(bridge::kBusSpecHelp) + " (HIL modes; the plant's side)")
      ->capture_default_str();
  cmd->add_option("--ecu-can", o->ecu_can,
                  "the ECU's bus for cases with bus faults: the fault gateway joins the two (e.g. vcan1)");
  cmd->add_option("--plantd", o->plantd, "plantd binary for the HIL modes (default: the one beside this hil)");
  cmd->add_option("--ecud", o->ecud, "ecud binary for the HIL modes (default: the one beside this hil)");
  cmd->add_option("--gatewayd", o->gatewayd, "hil-gatewayd binary (default: the one beside this hil)");
  cmd->add_option("--config", o->plant, "plant parameter file")->capture_default_str();
  cmd->add_option("--ecu-config", o->ecu, "controller tuning file")->capture_default_str();
  cmd->add_option("--controller", o->controller,
                  std::string("run every case with this controller instead of its own: ") + kControllerHelp);
  cmd->callback([o] {
    // Every case is read first: a broken one fails the command before anything runs.
    std::vector<tools::TestCase> cases;
    for (const auto& p : o->cases) cases.push_back(tools::load_test_case(p));
    if (!o->controller.empty()) {
      const std::string spec = ecu::ControllerType::resolve(o->controller).canonical_spec();
      for (auto& c : cases) c.controller = spec;
    }
    std::vector<tools::CaseResult> results;
    for (const auto& c : cases) {
      std::vector<tools::TestMode> modes = c.modes;
      if (!o->mode.empty()) {
        // --mode runs each case in that mode if the case can run in it (its [test] modes).
        const auto only = o->mode == "offline"    ? tools::TestMode::kOffline
                          : o->mode == "lockstep" ? tools::TestMode::kLockstep
                                                  : tools::TestMode::kRealtime;
        modes.clear();
        if (std::find(c.modes.begin(), c.modes.end(), only) != c.modes.end()) {
          modes.push_back(only);
        } else {
          std::printf("SKIP %s: runs in %s, not %s\n", c.name.c_str(), tools::modes_text(c.modes).c_str(),
                      o->mode.c_str());
        }
      }
      for (const auto mode : modes) {
        tools::CaseResult r;
        r.case_name = c.name;
        r.mode = tools::to_string(mode);
        r.folder = fs::absolute(fs::path(o->out) / c.name / r.mode);
        fs::create_directories(r.folder);
        const auto t0 = std::chrono::steady_clock::now();
        try {
          tools::CaseRecording rec;
          if (mode == tools::TestMode::kOffline) {
            rec = record_offline(c, *o, r.folder);
          } else {
            const bool bus_faults = !bridge::faults_of(c.scenario.faults, bridge::FaultLayer::kBus).empty();
            if (bus_faults && o->ecu_can.empty()) {
              throw runtime::ConfigError(c.path.string() +
                                         ": the case has bus faults: a HIL mode needs --ecu-can (the ECU's bus; the "
                                         "fault gateway joins it to --can)");
            }
            rec = record_hil(c, mode, *o, r.folder, r.error);
          }
          if (!rec.log.plant.empty()) r.assertions = tools::evaluate(c, rec);
          if (rec.log.plant.empty() && r.error.empty()) r.error = "the run recorded no plant telemetry";
        } catch (const runtime::ConfigError&) {
          throw;
        } catch (const CommandResult&) {
          throw;
        } catch (const std::exception& e) {
          r.error = e.what();
        }
        r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        print_result(r);
        std::fflush(stdout);
        results.push_back(std::move(r));
      }
    }
    std::size_t passed = 0, assertions = 0, failed_assertions = 0;
    for (const auto& r : results) {
      passed += r.passed() ? 1U : 0U;
      assertions += r.assertions.size();
      for (const auto& a : r.assertions) failed_assertions += a.passed ? 0 : 1;
    }
    std::printf("hil test: %zu of %zu case runs passed; %zu of %zu assertions failed\n", passed, results.size(),
                failed_assertions, assertions);
    if (!o->junit.empty()) {
      runtime::write_text_file(o->junit, tools::junit_xml(results));
      std::printf("hil test: JUnit report %s\n", o->junit.c_str());
    }
    throw CommandResult{passed == results.size() ? 0 : 1};
  });
}

}  // namespace hil::cli
