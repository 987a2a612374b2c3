// `hil bench`: the numbers of docs/performance.md in one invocation, as a table or JSON.
//   1. offline throughput (simulated s per CPU s) of the paper's closed loop (experiment a, 50 s,
//      SMC) on the ideal and the bench profile, and of the open-loop reference case
//      (shared/reference/plant_refsim.py's: valve at neutral, soil pulses, 25 s, ideal profile,
//      the reference's G = 15); median, min and max over --repeat runs;
//   2. the open-loop case through the reference's pure-Python RK4 and SciPy's LSODA
//      (tools/bench/refsim_bench.py), in the same invocation: our speed as a ratio of theirs;
//   3. allocations per control period in the closed loop (a run of 110 s minus one of 10 s);
//   4. per-tick execution and wake-up latency of the closed loop in real time, in this process
//      (plant 1 ms and ECU 10 ms threads on an in-memory bus), --rt-seconds long.
// Exit codes: 0 ok; 1 a run failed (an integration failure, a Python error); 2 bad input.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <vector>

#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "hil/runtime/alloc_counter.hpp"
#include "hil/runtime/cli.hpp"
#include "hil/runtime/clock.hpp"
#include "hil/runtime/json.hpp"
#include "hil/runtime/process.hpp"
#include "hil/tools/offline.hpp"
#include "hil/tools/open_loop.hpp"
#include "hil/tools/realtime_run.hpp"

namespace hil::cli {
namespace {

namespace fs = std::filesystem;
using runtime::Json;

struct Spread {
  double median = 0.0, min = 0.0, max = 0.0;
};

Spread spread(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return {n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]), v.front(), v.back()};
}

Json to_json(const Spread& s) { return Json{{"median", s.median}, {"min", s.min}, {"max", s.max}}; }

struct Throughput {
  std::string name;
  double simulated_s = 0.0;
  Spread speed;  // simulated s per CPU s
  std::int64_t steps = 0, rhs = 0;
};

// Takes every record, keeps none (the allocation count of the loop alone).
class NullSink final : public bridge::TelemetrySink {
 public:
  void write(const bridge::TelemetryItem& /*item*/) override {}
  [[nodiscard]] std::string where() const override { return "null"; }
};

// Runs `python script args...` and returns its last stdout line as JSON (its stderr passes through).
std::optional<Json> run_python(const std::string& python, const std::vector<std::string>& args, std::string& why) {
  const auto exe = runtime::find_program(python);
  if (!exe) {
    why = python + " not found";
    return std::nullopt;
  }
  std::vector<std::string> argv{exe->string()};
  argv.insert(argv.end(), args.begin(), args.end());
  const fs::path out = fs::temp_directory_path() / ("hil-bench-" + std::to_string(::getpid()) + ".json");
  auto child = runtime::ChildProcess::spawn(argv, {{}, out, {}, false});
  const int rc = child.wait();
  std::ifstream in(out);
  std::string line, last;
  while (std::getline(in, line)) {
    if (!line.empty()) last = line;
  }
  fs::remove(out);
  try {
    Json j = Json::parse(last);
    if (rc != 0 || j.contains("error")) {
      why = j.contains("error") ? j["error"].get<std::string>() : "exit " + std::to_string(rc);
      return std::nullopt;
    }
    return j;
  } catch (const std::exception&) {
    why = "exit " + std::to_string(rc) + ", no JSON on stdout";
    return std::nullopt;
  }
}

}  // namespace

void add_bench_command(CLI::App& app) {
  struct Options {
    std::string plant, ecu, refsim_dir, python = "/usr/bin/python3", controller = "smc";
    int repeat = 3, rt_priority = 0;
    double rt_seconds = 10.0;
    bool json = false, mlock = false, no_python = false;
  };
  auto o = std::make_shared<Options>();
  o->plant = (runtime::default_config_dir() / "plant.toml").string();
  o->ecu = (runtime::default_config_dir() / "ecu.toml").string();
  o->refsim_dir = (runtime::default_config_dir().parent_path().parent_path() / "shared" / "reference").string();
  if (!fs::exists(o->python)) o->python = "python3";
  auto* cmd =
      app.add_subcommand("bench", "Throughput, Python baselines, allocations and real-time timing in one table");
  cmd->add_option("--config", o->plant, "plant parameter file")->capture_default_str();
  cmd->add_option("--ecu-config", o->ecu, "control period and controller tuning file")->capture_default_str();
  cmd->add_option("--repeat", o->repeat, "runs per throughput figure (median, min, max)")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  cmd->add_option("--refsim-dir", o->refsim_dir, "folder of plant_refsim.py")->capture_default_str();
  cmd->add_option("--python", o->python, "Python with SciPy for the baselines")->capture_default_str();
  cmd->add_flag("--no-python", o->no_python, "skip the Python baselines");
  cmd->add_option("--rt-seconds", o->rt_seconds, "length of the real-time run [s] (0: skip it)")
      ->check(runtime::float_range(0.0, 3600.0))
      ->capture_default_str();
  cmd->add_option("--rt-priority", o->rt_priority, "SCHED_FIFO priority of the real-time threads (0: normal)")
      ->check(CLI::Range(0, 99));
  cmd->add_flag("--mlockall", o->mlock, "lock the process's memory for the real-time run");
  cmd->add_flag("--json", o->json, "print one JSON object instead of the table");
  cmd->add_option("--controller", o->controller, std::string("the closed loops' controller: ") + kControllerHelp)
      ->capture_default_str();
  cmd->callback([o] {
    const auto plant_cfg = plant::load_plant_config(o->plant);
    const auto ecu_cfg = ecu::load_ecu_config(o->ecu);
    const auto controller = ecu::ControllerType::resolve(o->controller);
    const std::string spec = controller.canonical_spec();
    const auto dir = runtime::default_config_dir();
    const auto paper = plant::load_scenario(dir / "scenarios" / "paper_a_soil_pulse_50s.toml");
    const auto refsim = plant::load_scenario(dir / "scenarios" / "refsim_open_loop.toml");
    const auto steady = plant::load_scenario(dir / "scenarios" / "steady.toml");
    const auto ideal = plant::load_profile(plant::profile_path("ideal"));
    const auto bench = plant::load_profile(plant::profile_path("bench"));
    bool failed = false;

    // 1. Throughput; the controller's step cost as the ECU measures it (CPU time of its thread).
    std::vector<Throughput> rows;
    ecu::ControllerStepTiming step;
    for (const auto* profile : {&ideal, &bench}) {
      Throughput t{
          "closed loop, paper exp. a 50 s, " + std::string(controller.name()) + ", " + profile->name + " profile",
          paper.duration_s,
          {},
          0,
          0};
      std::vector<double> speeds;
      for (int k = 0; k < o->repeat; ++k) {
        const auto r = tools::run_offline(plant_cfg, ecu_cfg, paper, spec, *profile, 1);
        step.steps += r.ecu_step_timing.steps;
        step.total_ns += r.ecu_step_timing.total_ns;
        step.max_ns = std::max(step.max_ns, r.ecu_step_timing.max_ns);
        failed = failed || r.plant.counters.failed_ticks != 0;
        speeds.push_back(r.plant.simulated_s / std::max(r.cpu_s, 1e-9));
        t.steps = r.plant.work.steps;
        t.rhs = r.plant.work.rhs_evals;
      }
      t.speed = spread(speeds);
      rows.push_back(t);
    }
    auto ref_cfg = plant_cfg;
    ref_cfg.params.hitch.depth_gain = 15.0;  // the reference's G
    Throughput open{
        "open loop, reference case 25 s (valve neutral, soil pulses), ideal profile", refsim.duration_s, {}, 0, 0};
    {
      std::vector<double> speeds;
      const double neutral = ref_cfg.params.valve.neutral_V;
      for (int k = 0; k < o->repeat; ++k) {
        const auto r = tools::run_open_loop(
            ref_cfg, refsim, ideal, 1, refsim.duration_s, [neutral](double) { return neutral; }, 10);
        failed = failed || r.failed_ticks != 0;
        speeds.push_back(r.simulated_s / std::max(r.cpu_s, 1e-9));
        open.steps = r.work.steps;
        open.rhs = r.work.rhs_evals;
      }
      open.speed = spread(speeds);
    }
    rows.push_back(open);

    // 2. The Python baselines on the same case, in this invocation.
    std::optional<Json> py;
    std::string py_why = "--no-python";
    if (!o->no_python) {
      const auto script = runtime::default_config_dir().parent_path() / "tools" / "bench" / "refsim_bench.py";
      py = run_python(o->python, {script.string(), o->refsim_dir, "--repeat", std::to_string(o->repeat)}, py_why);
    }

    // 3. Allocations per control period, the whole closed loop (the test's measurement).
    std::optional<double> allocs_per_period;
    if (runtime::allocation_counting_available()) {
      const auto count = [&](double duration) {
        auto s = steady;
        s.duration_s = duration;
        NullSink sink;
        const auto before = runtime::allocation_count();
        (void)tools::run_offline(plant_cfg, ecu_cfg, s, spec, bench, 3, &sink);
        return runtime::allocation_count() - before;
      };
      (void)count(1.0);
      const double extra_periods = 100.0 / ecu_cfg.period_s;
      allocs_per_period = static_cast<double>(count(110.0) - count(10.0)) / extra_periods;
    }

    // 4. Real time in this process.
    std::optional<tools::RealtimeRun> rt;
    if (o->rt_seconds > 0) {
      rt = tools::run_realtime_in_process(plant_cfg, ecu_cfg, paper, spec, bench, 1, o->rt_seconds,
                                          {o->mlock, o->rt_priority, -1});
      failed = failed || rt->failed_ticks != 0;
    }

    const auto lsoda_speed = [&]() -> std::optional<double> {
      if (py && (*py).contains("lsoda") && !(*py)["lsoda"].is_null()) return (*py)["lsoda"]["speed"].get<double>();
      return std::nullopt;
    }();
    const auto rk4_speed = [&]() -> std::optional<double> {
      if (py && (*py).contains("rk4")) return (*py)["rk4"]["speed"].get<double>();
      return std::nullopt;
    }();

    const double step_mean_us =
        step.steps > 0 ? static_cast<double>(step.total_ns) * 1e-3 / static_cast<double>(step.steps) : 0.0;
    // The step's figure includes the two reads of the thread's CPU clock around it (a system call):
    // their own cost, measured here, is the floor under it.
    const double clock_floor_us = [] {
      std::vector<std::int64_t> d(2001);
      for (auto& x : d) {
        const std::int64_t t0 = runtime::thread_cpu_ns();
        x = runtime::thread_cpu_ns() - t0;
      }
      std::nth_element(d.begin(), d.begin() + 1000, d.end());
      return static_cast<double>(d[1000]) * 1e-3;
    }();
    if (o->json) {
      Json j;
      Json th = Json::array();
      for (const auto& r : rows) {
        th.push_back(Json{{"case", r.name},
                          {"simulated_s", r.simulated_s},
                          {"speed", to_json(r.speed)},
                          {"cvode_steps", r.steps},
                          {"rhs_evals", r.rhs}});
      }
      j["throughput"] = th;
      j["python"] = py ? *py : Json{{"skipped", py_why}};
      j["ratio_vs_lsoda"] = lsoda_speed ? Json(open.speed.median / *lsoda_speed) : Json(nullptr);
      j["ratio_vs_python_rk4"] = rk4_speed ? Json(open.speed.median / *rk4_speed) : Json(nullptr);
      j["allocations_per_period"] = allocs_per_period ? Json(*allocs_per_period) : Json(nullptr);
      j["controller_step"] = Json{{"controller", controller.origin()},
                                  {"steps", step.steps},
                                  {"mean_us", step_mean_us},
                                  {"max_us", static_cast<double>(step.max_ns) * 1e-3},
                                  {"clock_read_floor_us", clock_floor_us}};
      if (rt) {
        j["realtime"] = Json{{"seconds", o->rt_seconds},
                             {"fifo_priority", o->rt_priority},
                             {"fifo_granted", rt->realtime_setup_applied},
                             {"plant", runtime::to_json(rt->plant)},
                             {"ecu", runtime::to_json(rt->ecu)}};
      }
      std::printf("%s\n", j.dump().c_str());
    } else {
      std::printf("Offline throughput (simulated s per CPU s, %d runs: median [min, max])\n", o->repeat);
      for (const auto& r : rows) {
        std::printf("  %-78s %8.0fx [%6.0f, %6.0f]  %6lld CVODE steps, %7lld RHS\n", r.name.c_str(), r.speed.median,
                    r.speed.min, r.speed.max, static_cast<long long>(r.steps), static_cast<long long>(r.rhs));
      }
      if (py) {
        std::printf("Same open-loop case in Python, this invocation\n");
        if (rk4_speed) {
          std::printf("  %-78s %8.1fx   ours / it: %.0fx\n", "plant_refsim.py RK4 0.5 ms (pure Python)", *rk4_speed,
                      open.speed.median / *rk4_speed);
        }
        if (lsoda_speed) {
          std::printf("  %-78s %8.1fx   ours / it: %.1fx (target >= 70x)\n",
                      "SciPy LSODA on the reference's RHS (rtol 1e-6, our atol)", *lsoda_speed,
                      open.speed.median / *lsoda_speed);
        } else {
          std::printf("  SciPy LSODA: skipped (%s)\n", (*py).value("lsoda_missing", std::string("not run")).c_str());
        }
      } else {
        std::printf("Python baselines: skipped (%s)\n", py_why.c_str());
      }
      if (allocs_per_period) {
        std::printf("Allocations per control period, whole closed loop (110 s run minus 10 s run): %.4f\n",
                    *allocs_per_period);
      } else {
        std::printf("Allocations per control period: not counted in this build (sanitizers)\n");
      }
      std::printf(
          "Controller step, %s (CPU time of the ECU's thread, %llu steps): mean %.2f us, worst %.2f us "
          "(of which the clock reads: %.2f us; hil_micro_bench times the bare step)\n",
          controller.origin().c_str(), static_cast<unsigned long long>(step.steps), step_mean_us,
          static_cast<double>(step.max_ns) * 1e-3, clock_floor_us);
      if (rt) {
        std::printf("Real time in this process, %.0f s, plant tick %.1f ms + ECU %.0f ms threads, %s%s:\n",
                    o->rt_seconds, plant_cfg.integrator.tick_s * 1e3, ecu_cfg.period_s * 1e3,
                    o->rt_priority > 0 ? ("SCHED_FIFO " + std::to_string(o->rt_priority)).c_str() : "normal scheduler",
                    o->rt_priority > 0 && !rt->realtime_setup_applied ? " (refused)" : "");
        const auto row = [](const char* what, const runtime::DurationStats& s) {
          std::printf("  %-22s p50 %7.1f  p99 %7.1f  max %8.1f us\n", what, s.percentile_us(50.0),
                      s.percentile_us(99.0), s.max_us());
        };
        row("plant tick execution", rt->plant.execution);
        row("plant wake-up latency", rt->plant.latency);
        row("ECU period execution", rt->ecu.execution);
        row("ECU wake-up latency", rt->ecu.latency);
        std::printf(
            "  overruns: plant %llu (skipped ticks %llu), ECU %llu; targets p99 tick <= 20 us, wake-up <= 200 us\n",
            static_cast<unsigned long long>(rt->plant.overruns), static_cast<unsigned long long>(rt->plant.skipped),
            static_cast<unsigned long long>(rt->ecu.overruns));
      }
    }
    if (!o->no_python && !py) {
      std::fprintf(stderr, "hil bench: warning: Python baselines not run: %s\n", py_why.c_str());
    }
    throw CommandResult{failed ? 1 : 0};
  });
}

}  // namespace hil::cli
