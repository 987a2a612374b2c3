// `hil paper`: the main job. The paper's two experiments with every controller row, offline, over
// `--seeds` seeds of the bench profile (each seed: its own field, sensor noise and plant): Table 1
// and the response/overshoot figures as mean +- standard deviation beside the paper's values, the
// paired comparison of the paper's two controllers (share of seeds, bootstrap interval, Wilcoxon),
// the series and LCM log of the first seed, the bands over seeds for the plots, metrics.json.
// A batch (docs/scale.md): its runs go to every local core (-j) or to Slurm (--slurm), its folder
// (--out) resumes, and `hil merge` makes the same table from it (tools/lib batch_report.cpp).
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "hil/runtime/cli.hpp"
#include "hil/tools/batch.hpp"

namespace hil::cli {

void add_paper_command(CLI::App& app) {
  struct Options {
    std::string paper, plant, out = "results";
    double duration_s = 0.0;
    int seeds = 20;
    bool json = false;
    BenchOptions bench;
    BatchExecOptions exec;
  };
  auto o = std::make_shared<Options>();
  o->paper = (runtime::default_config_dir() / "paper.toml").string();
  o->plant = (runtime::default_config_dir() / "plant.toml").string();
  auto* cmd = app.add_subcommand("paper", "The paper's experiments offline with every controller over seeds; Table 1");
  cmd->add_option("--paper-config", o->paper, "experiments, controllers, paper values")->capture_default_str();
  cmd->add_option("--config", o->plant, "plant parameter file")->capture_default_str();
  cmd->add_option("--out", o->out, "results folder (also the batch folder: the same folder resumes)")
      ->capture_default_str();
  cmd->add_option("--duration", o->duration_s, "override every scenario's duration [s] (0: each its own)")
      ->check(runtime::float_range(0.0, 1e5));  // a batch file's duration_s
  cmd->add_option("--seeds", o->seeds, "seeds per controller and experiment (--seed, --seed + 1, ...)")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  cmd->add_flag("--json", o->json, "print the summary as JSON (instead of the tables)");
  add_bench_options(cmd, o->bench);
  add_batch_exec_options(cmd, o->exec);
  cmd->callback([o] {
    const auto spec = tools::paper_batch(o->paper, o->plant, o->bench.profile, o->bench.seed,
                                         static_cast<std::uint64_t>(o->seeds), o->duration_s);
    throw CommandResult{execute_batch(spec, make_run_folder(o->out, "paper"), o->exec, o->json)};
  });
}

}  // namespace hil::cli
