// `hil paper`: the main job. The paper's two experiments with every controller row, offline, over
// `--seeds` seeds of the bench profile (each seed: its own field, sensor noise and plant): Table 1
// and the response/overshoot figures as mean +- standard deviation beside the paper's values, the
// paired comparison of the paper's two controllers (share of seeds, bootstrap interval, Wilcoxon),
// the series and LCM log of the first seed, the bands over seeds, metrics.json, and the plots
// (tools/plots/plot_paper.py: Fig. 7-10 with the band of the seeds; --no-plots skips them).
// A batch (docs/scale.md): its runs go to every local core (-j) or to Slurm (--slurm), its folder
// (--out) resumes, and `hil merge` makes the same table from it (tools/lib batch_report.cpp).
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "hil/runtime/cli.hpp"
#include "hil/runtime/process.hpp"
#include "hil/tools/batch.hpp"

namespace hil::cli {

void add_paper_command(CLI::App& app) {
  struct Options {
    std::string paper, plant, out = "results";
    double duration_s = 0.0;
    int seeds = 20;
    bool json = false, plots = true;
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
  cmd->add_flag("!--no-plots", o->plots, "skip the PNG figures (Fig. 7-10 style)");
  add_bench_options(cmd, o->bench);
  add_batch_exec_options(cmd, o->exec);
  cmd->callback([o] {
    const auto spec = tools::paper_batch(o->paper, o->plant, o->bench.profile, o->bench.seed,
                                         static_cast<std::uint64_t>(o->seeds), o->duration_s);
    const auto dir = make_run_folder(o->out, "paper");
    const int rc = execute_batch(spec, dir, o->exec, o->json);
    if (rc != 0 || !o->plots || o->exec.slurm || o->exec.slurm_print) throw CommandResult{rc};
    bool plots_ok = false;
    try {  // (its output to our stderr: stdout may be the JSON)
      auto plot = runtime::ChildProcess::spawn({"/usr/bin/python3", HIL_PLOT_SCRIPT, dir.string()}, {{}, {}, {}, true});
      plots_ok = plot.wait() == 0;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "hil paper: %s\n", e.what());
    }
    if (!plots_ok) {
      std::fprintf(stderr, "hil paper: error: the plot script (%s) failed; the tables and series are written\n",
                   HIL_PLOT_SCRIPT);
      throw CommandResult{1};
    }
    std::fprintf(stderr, "hil paper: the figures are in %s (*.png)\n", dir.c_str());
    throw CommandResult{0};
  });
}

}  // namespace hil::cli
