// `hil sweep`: controller rows over a grid of tuning values and a Monte Carlo of seeds, for fair
// tuning of every controller by the same procedure (docs/results.md). A batch (docs/scale.md):
// from the command line or a batch file, run on every local core or as a Slurm array job.
#include <cstdio>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "hil/ecu/controller_abi.hpp"
#include "hil/plant/scenario.hpp"
#include "hil/runtime/cli.hpp"
#include "hil/runtime/toml_reader.hpp"
#include "hil/tools/batch.hpp"

namespace hil::cli {
namespace {

tools::BatchSpec::Axis parse_sweep_axis(const std::string& spec) {
  const auto eq = spec.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw runtime::ConfigError("--set " + spec + ": expected section.key=v1,v2,...");
  }
  tools::BatchSpec::Axis a{spec.substr(0, eq), {}};
  std::stringstream ss(spec.substr(eq + 1));
  std::string item;
  while (std::getline(ss, item, ',')) {
    try {
      std::size_t used = 0;
      a.values.push_back(std::stod(item, &used));
      if (used != item.size()) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      throw runtime::ConfigError("--set " + spec + ": \"" + item + "\" is not a number");
    }
  }
  if (a.values.empty()) throw runtime::ConfigError("--set " + spec + ": no values");
  return a;
}

// A scenario's key in the run ids: its file stem, with anything but letters, digits, _ and - as _.
std::string scenario_key(const std::string& file, std::set<std::string>& taken) {
  std::string key = std::filesystem::path(file).stem().string();
  for (char& c : key) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
    if (!ok) c = '_';
  }
  if (key.empty()) key = "scenario";
  std::string k = key;
  for (int i = 2; taken.count(k) != 0; ++i) k = key + "-" + std::to_string(i);
  taken.insert(k);
  return k;
}

}  // namespace

void add_sweep_command(CLI::App& app) {
  struct Options {
    std::string plant, ecu, batch, out;
    std::vector<std::string> controllers{"smc"}, scenarios, sets;
    BenchOptions bench;
    std::uint64_t seeds = 1;
    double duration_s = 0.0;
    bool json = false;
    BatchExecOptions exec;
  };
  auto o = std::make_shared<Options>();
  o->plant = (runtime::default_config_dir() / "plant.toml").string();
  o->ecu = (runtime::default_config_dir() / "ecu.toml").string();
  auto* cmd = app.add_subcommand(
      "sweep", "Metrics of controllers over a grid of ecu.toml values and seeds, on every core or on Slurm");
  cmd->add_option("--batch", o->batch, "a batch file (docs/scale.md) instead of the options below");
  cmd->add_option("--config", o->plant, "plant parameter file")->capture_default_str();
  cmd->add_option("--ecu-config", o->ecu, "controller tuning file")->capture_default_str();
  cmd->add_option("--scenario", o->scenarios, "scenario file(s), or names of config/scenarios (steady)");
  cmd->add_option("--controller", o->controllers, std::string(kControllerHelp) + " (repeatable: one row each)")
      ->capture_default_str();
  cmd->add_option("--set", o->sets, "section.key=v1,v2,... (repeatable: the grid is their product)");
  add_bench_options(cmd, o->bench);
  cmd->add_option("--seeds", o->seeds, "seeds per point (--seed, --seed + 1, ...): metrics are their means")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  cmd->add_option("--duration", o->duration_s, "override every scenario's duration [s] (0: each its own)")
      ->check(runtime::float_range(0.0, 1e5));  // a batch file's duration_s
  cmd->add_option("--out", o->out, "batch folder (default runs/sweep-<date>-<time>); the same folder resumes");
  cmd->add_flag("--json", o->json, "print the summary as JSON (instead of the table)");
  add_batch_exec_options(cmd, o->exec);
  cmd->callback([o] {
    tools::BatchSpec spec;
    if (!o->batch.empty()) {
      spec = tools::load_batch(o->batch);
    } else {
      if (o->scenarios.empty()) throw runtime::ConfigError("hil sweep: --scenario (or --batch FILE) is required");
      spec.plant_config = std::filesystem::absolute(o->plant);
      const std::filesystem::path given(o->bench.profile);
      spec.profile = (given.has_parent_path() || given.extension() == ".toml")
                         ? std::filesystem::absolute(given).string()
                         : o->bench.profile;
      spec.seed_first = o->bench.seed;
      spec.seeds = o->seeds;
      spec.duration_s = o->duration_s;
      std::set<std::string> taken;
      for (const auto& s : o->scenarios) {
        spec.scenarios.push_back({scenario_key(s, taken), std::filesystem::absolute(plant::scenario_path(s))});
      }
      std::set<std::string> rows;
      for (const auto& c : o->controllers) {
        // A row per controller, labelled with its name (a plugin's: its descriptor's).
        const auto type = ecu::ControllerType::resolve(c);
        const std::string label(type.name());
        if (!rows.insert(label).second) {
          for (const auto& r : spec.rows) {
            if (r.label == label && r.controller != type.canonical_spec()) {
              throw runtime::ConfigError("--controller " + c + ": a row named " + label + " is " + r.controller +
                                         " already (use a batch file to name the rows)");
            }
          }
          continue;
        }
        spec.rows.push_back({label, type.canonical_spec(), std::filesystem::absolute(o->ecu)});
      }
      for (const auto& s : o->sets) spec.grid.push_back(parse_sweep_axis(s));
    }
    throw CommandResult{execute_batch(spec, make_run_folder(o->out, "sweep"), o->exec, o->json)};
  });
}

}  // namespace hil::cli
