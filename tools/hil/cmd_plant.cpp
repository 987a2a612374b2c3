// `hil plant`: the plant alone, open loop, valve voltage constant or from a CSV profile.
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>

#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "hil/bridge/records.hpp"
#include "hil/runtime/cli.hpp"
#include "hil/runtime/csv.hpp"
#include "hil/tools/open_loop.hpp"

namespace hil::cli {
namespace {

struct PlantOptions {
  std::string config;
  std::string scenario;
  std::optional<double> valve_V;
  std::string valve_profile;
  std::optional<double> duration_s;
  std::string csv;
  double every_s = 0.01;
  BenchOptions bench;
};

int run_plant(const PlantOptions& o) {
  const auto cfg = plant::load_plant_config(o.config);
  const auto scenario = plant::load_scenario(o.scenario);
  const double duration = o.duration_s.value_or(scenario.duration_s);
  // The plant alone: the profile's field and perturbation act; its I/O models need an ECU.
  const auto profile_of_run = load_bench_profile(o.bench);
  const auto& valve = cfg.params.valve;

  std::optional<plant::Signal> profile;
  if (!o.valve_profile.empty()) {
    plant::SignalSpec spec;
    spec.kind = plant::SignalSpec::Kind::kTable;
    spec.interpolation = plant::SignalSpec::Interpolation::kPrevious;
    runtime::read_csv_series(o.valve_profile, "valve_V", spec.table_t_s, spec.table_value);
    for (double v : spec.table_value) {
      if (v < valve.min_V || v > valve.max_V) {
        throw runtime::ConfigError(o.valve_profile + ": valve_V = " + std::to_string(v) + " V is outside [" +
                                   std::to_string(valve.min_V) + ", " + std::to_string(valve.max_V) + "] V");
      }
    }
    profile.emplace(std::move(spec), duration);
  }
  if (o.valve_V && (*o.valve_V < valve.min_V || *o.valve_V > valve.max_V)) {
    throw runtime::ConfigError("--valve-voltage " + std::to_string(*o.valve_V) + " V is outside [" +
                               std::to_string(valve.min_V) + ", " + std::to_string(valve.max_V) + "] V");
  }
  const auto voltage_at = [&](double t) {
    if (profile) return profile->value(t);
    return o.valve_V.value_or(valve.neutral_V);
  };

  const auto every = std::llround(o.every_s / cfg.integrator.tick_s);
  const auto r = tools::run_open_loop(cfg, scenario, profile_of_run, o.bench.seed, duration, voltage_at, every);
  bridge::write_plant_records(o.csv, r.series);
  const auto& w = r.work;
  std::fprintf(stderr,
               "hil plant: %s, %.3f s simulated in %.3f s CPU (%.0fx real time); CVODE: %lld steps, "
               "%lld RHS, %lld Jacobians, %lld re-inits; cone index %.1f kPa; wrote %s\n",
               scenario.name.c_str(), r.simulated_s, r.cpu_s, r.simulated_s / std::max(r.cpu_s, 1e-9),
               static_cast<long long>(w.steps), static_cast<long long>(w.rhs_evals),
               static_cast<long long>(w.jacobian_evals), static_cast<long long>(w.reinits), r.cone_index_kPa,
               o.csv.c_str());
  const int failures = r.failed_ticks;
  if (failures > 0) {
    std::fprintf(stderr, "hil plant: %d tick(s) failed to integrate (see CVODE status)\n", failures);
    return 3;
  }
  return 0;
}

}  // namespace

void add_plant_command(CLI::App& app) {
  auto o = std::make_shared<PlantOptions>();
  o->config = (runtime::default_config_dir() / "plant.toml").string();
  auto* cmd = app.add_subcommand("plant", "Run the plant alone (open loop) and write a CSV time series");
  cmd->add_option("--config", o->config, "plant parameter file")->capture_default_str();
  cmd->add_option("--scenario", o->scenario, "scenario file, or the name of one in config/scenarios (steady)")
      ->required();
  auto* v = cmd->add_option("--valve-voltage", o->valve_V, "constant valve drive voltage [V] (default: neutral)");
  cmd->add_option("--valve-profile", o->valve_profile, "CSV with columns t_s,valve_V (held between rows)")->excludes(v);
  cmd->add_option("--duration", o->duration_s, "simulated time [s] (default: the scenario's)")
      ->check(runtime::float_range(1e-3, 1e6));  // a scenario's duration_s
  cmd->add_option("--csv", o->csv, "output CSV file")->required();
  cmd->add_option("--every", o->every_s, "output sample interval [s] (below the plant's tick: every tick)")
      ->check(runtime::float_range(0.0, 1e6, true))
      ->capture_default_str();
  add_bench_options(cmd, o->bench);
  cmd->callback([o] { throw CommandResult{run_plant(*o)}; });
}

}  // namespace hil::cli
