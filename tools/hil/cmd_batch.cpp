// Batches of offline runs (tools/lib batch.hpp, docs/scale.md): how `hil sweep` and `hil paper`
// execute theirs (every local core, or a Slurm array job), and the commands on a batch folder:
//
//   hil batch run DIR [--shard K --shards N] [-j J]   run (a shard of) the batch: what a Slurm task does
//   hil batch status DIR [--list]                      runs done, to do and failed
//   hil merge DIR [--json]                             the batch's table from its runs' results
//
// Exit codes: 0 ok; 1 runs failed or have no result (each named with its cause); 2 a bad batch
// description; 3 a run's integrator failed (the table is written); 130 interrupted (the runs
// committed stay: the same command resumes).
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "hil/runtime/json.hpp"
#include "hil/runtime/output.hpp"
#include "hil/runtime/process.hpp"
#include "hil/tools/batch.hpp"
#include "hil/tools/batch_report.hpp"

namespace hil::cli {
namespace {

namespace fs = std::filesystem;

tools::ProgressStyle progress_style(const std::string& s) {
  if (s == "bar") return tools::ProgressStyle::Bar;
  if (s == "lines") return tools::ProgressStyle::Lines;
  if (s == "none") return tools::ProgressStyle::None;
  return tools::ProgressStyle::Auto;
}

void add_progress_option(CLI::App* cmd, std::string& progress) {
  cmd->add_option("--progress", progress, "auto (a bar on a terminal, else a line per tenth) | bar | lines | none")
      ->check(CLI::IsMember({"auto", "bar", "lines", "none"}))
      ->capture_default_str();
}

// The runs that failed, named with their causes; the exit code of a pool.
int report_pool(const tools::PoolReport& p, const fs::path& dir, const char* again) {
  if (p.interrupted) {
    std::fprintf(stderr,
                 "batch: interrupted: %zu of %zu runs have their result (%zu reused, %zu now); %s resumes where "
                 "it stopped\n",
                 p.reused + p.ran, p.total, p.reused, p.ran, again);
    return 130;
  }
  if (!p.failures.empty()) {
    std::size_t shown = 0;
    for (const auto& f : p.failures) {
      if (++shown > 10) break;
      std::fprintf(stderr, "batch: run failed: %s\n", f.c_str());
    }
    std::fprintf(stderr,
                 "batch: %zu of %zu runs failed (causes in %s/runs/<id>/error.txt); %s runs them again, keeping the "
                 "%zu done\n",
                 p.failures.size(), p.total, dir.c_str(), again, p.reused + p.ran);
    return 1;
  }
  return 0;
}

// Prints a merged batch; its exit code.
int print_merged(const tools::MergedBatch& m, const fs::path& dir, bool json) {
  if (!m.missing.empty()) {
    std::fprintf(stderr, "hil merge: %zu runs of the batch in %s have no result yet, e.g.", m.missing.size(),
                 dir.c_str());
    for (std::size_t i = 0; i < m.missing.size() && i < 5; ++i) std::fprintf(stderr, " %s", m.missing[i].c_str());
    if (m.stale > 0) {
      std::fprintf(stderr,
                   "\nhil merge: %zu of them have a result made by another hil binary or from other inputs (a config "
                   "file changed since): hil batch run %s runs them again",
                   m.stale, dir.c_str());
    }
    std::fprintf(stderr,
                 "\nhil merge: is the job still running (squeue)? A task that failed: submit the job again or run "
                 "hil batch run %s; hil batch status %s --list names each run\n",
                 dir.c_str(), dir.c_str());
    return 1;
  }
  if (json) {
    std::printf("%s\n", m.summary.dump().c_str());
  } else {
    std::printf("%s", m.table.c_str());
  }
  std::fflush(stdout);
  if (m.failed_ticks > 0) {
    std::fprintf(stderr, "batch: the integrator failed on %lld ticks over the runs (metrics.json names the runs)\n",
                 static_cast<long long>(m.failed_ticks));
    return 3;
  }
  return 0;
}

int submit_slurm(const tools::BatchContext& ctx, const fs::path& dir, const BatchExecOptions& o, bool json) {
  tools::SlurmJob job;
  const auto runs = ctx.runs().size();
  job.shards = o.slurm_shards > 0 ? std::min<std::size_t>(o.slurm_shards, runs) : std::min<std::size_t>(runs, 100);
  job.cpus_per_task = o.slurm_cpus;
  job.sbatch_options = o.slurm_options;
  job.hil = runtime::self_executable();
  job.job_name = "hil-" + dir.filename().string();
  const auto script = tools::write_slurm_job(dir, job);
  if (o.slurm_print) {
    std::ifstream in(script);
    std::printf("%s", std::string(std::istreambuf_iterator<char>(in), {}).c_str());
    std::fprintf(stderr,
                 "hil: wrote %s (%zu runs in %zu array tasks); submit it with sbatch from its folder, then: hil merge "
                 "%s\n",
                 script.c_str(), runs, job.shards, dir.c_str());
    return 0;
  }
  if (!runtime::find_program("sbatch")) {
    std::fprintf(stderr,
                 "hil: error: sbatch not found: Slurm is not installed here (Debian: slurm-client). The job is written "
                 "to %s; --slurm-print prints it for a machine that has Slurm\n",
                 script.c_str());
    return 1;
  }
  std::vector<std::string> argv{"sbatch", "--parsable"};
  if (o.slurm_wait) argv.emplace_back("--wait");
  argv.push_back(script.filename().string());
  const auto out = script.parent_path() / "sbatch.out";
  auto p = runtime::ChildProcess::spawn(argv, {script.parent_path(), out, script.parent_path() / "sbatch.err"});
  std::fprintf(stderr, "hil: submitting %s (%zu runs in %zu array tasks)%s\n", script.c_str(), runs, job.shards,
               o.slurm_wait ? ", waiting for the job to end" : "");
  const int rc = p.wait();
  std::string id;
  {
    std::ifstream in(out);
    std::getline(in, id);
  }
  if (rc != 0 && id.empty()) {
    std::ifstream in(script.parent_path() / "sbatch.err");
    std::fprintf(stderr, "hil: error: sbatch failed (exit %d): %s\n", rc,
                 std::string(std::istreambuf_iterator<char>(in), {}).c_str());
    return 1;
  }
  std::fprintf(stderr, "hil: Slurm job %s: task logs in %s\n", id.c_str(), script.parent_path().c_str());
  if (!o.slurm_wait) {
    std::fprintf(stderr, "hil: when it has ended: hil merge %s\n", dir.c_str());
    return 0;
  }
  if (rc != 0) std::fprintf(stderr, "hil: the job ended with failed tasks (sbatch --wait: exit %d)\n", rc);
  return print_merged(tools::merge_batch(ctx, dir), dir, json);
}

}  // namespace

void add_batch_exec_options(CLI::App* cmd, BatchExecOptions& o) {
  cmd->add_option("-j,--jobs", o.jobs, "runs at a time, each in its own process (default: the CPUs available)")
      ->check(CLI::Range(1, 4096));
  add_progress_option(cmd, o.progress);
  cmd->add_flag("--slurm", o.slurm, "submit the batch as a Slurm array job (sbatch) instead of running it here");
  cmd->add_flag("--slurm-print", o.slurm_print, "write the Slurm array job and print it, without submitting");
  cmd->add_flag("--slurm-wait", o.slurm_wait, "with --slurm: wait for the job (sbatch --wait), then merge");
  cmd->add_option("--slurm-shards", o.slurm_shards, "array tasks (default: one per run, at most 100)")
      ->check(CLI::Range(1, 100000));
  cmd->add_option("--slurm-cpus", o.slurm_cpus, "CPUs per array task (its runs go that many at a time)")
      ->check(CLI::Range(1, 1024))
      ->capture_default_str();
  cmd->add_option("--slurm-option", o.slurm_options, "an extra #SBATCH option, e.g. --partition=short (repeatable)");
}

int execute_batch(const tools::BatchSpec& spec, const fs::path& dir, const BatchExecOptions& o, bool json) {
  const tools::BatchContext ctx(spec);  // every input checked before anything runs
  tools::init_batch_folder(dir, spec);
  if (o.slurm || o.slurm_print) return submit_slurm(ctx, dir, o, json);
  const int jobs = o.jobs > 0 ? o.jobs : tools::available_cpus();
  std::vector<std::size_t> all(ctx.runs().size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = i;
  std::fprintf(stderr, "batch: %zu runs in %s, %zu at a time\n", all.size(), dir.c_str(),
               std::min(all.size(), static_cast<std::size_t>(jobs)));
  const auto pool = tools::run_pool(ctx, dir, all, jobs, progress_style(o.progress));
  if (const int rc = report_pool(pool, dir, "the same command"); rc != 0) return rc;
  const auto merged = tools::merge_batch(ctx, dir);
  const int rc = print_merged(merged, dir, json);
  runtime::write_json_file(dir / "timing.json", runtime::Json{{"runs", pool.total},
                                                              {"reused", pool.reused},
                                                              {"ran", pool.ran},
                                                              {"jobs", jobs},
                                                              {"wall_s", pool.wall_s},
                                                              {"cpu_s_of_runs_ran", pool.cpu_s},
                                                              {"simulated_s", merged.simulated_s}});
  std::fprintf(json ? stderr : stdout,
               "\n%zu runs (%zu run now, %zu reused) in %.1f s wall, %d at a time: %.0f runs per hour here; the runs "
               "run now took %.1f s CPU (%.0f runs per core-hour); %.0f s simulated.\nResults in %s (timing.json)\n",
               pool.total, pool.ran, pool.reused, pool.wall_s, jobs,
               pool.wall_s > 0 ? 3600.0 * static_cast<double>(pool.ran) / pool.wall_s : 0.0, pool.cpu_s,
               pool.cpu_s > 0 ? 3600.0 * static_cast<double>(pool.ran) / pool.cpu_s : 0.0, merged.simulated_s,
               dir.c_str());
  return rc;
}

void add_batch_commands(CLI::App& app) {
  auto* batch = app.add_subcommand("batch", "A batch folder's runs: run (a shard of) them, their status");
  batch->require_subcommand(1);
  {
    struct Options {
      std::string dir, progress = "auto";
      std::size_t shard = 0, shards = 1;
      int jobs = 0;
    };
    auto o = std::make_shared<Options>();
    auto* cmd = batch->add_subcommand("run", "Run the batch in DIR, or one shard of it (a Slurm array task)");
    cmd->add_option("dir", o->dir, "batch folder")->required();
    cmd->add_option("--shard", o->shard, "this shard (0-based): runs i with i mod shards == shard")
        ->capture_default_str();
    cmd->add_option("--shards", o->shards, "number of shards")->check(CLI::Range(1, 1000000))->capture_default_str();
    cmd->add_option("-j,--jobs", o->jobs, "runs at a time (default: the CPUs available)")->check(CLI::Range(1, 4096));
    add_progress_option(cmd, o->progress);
    cmd->callback([o] {
      if (o->shard >= o->shards) {
        throw runtime::ConfigError("--shard " + std::to_string(o->shard) + " is not below --shards " +
                                   std::to_string(o->shards));
      }
      const fs::path dir = fs::absolute(o->dir);
      const tools::BatchContext ctx(tools::load_batch_folder(dir));
      const auto mine = tools::shard_runs(ctx.runs().size(), o->shard, o->shards);
      const int jobs = o->jobs > 0 ? o->jobs : tools::available_cpus();
      std::fprintf(stderr, "batch: shard %zu of %zu: %zu of %zu runs, %d at a time\n", o->shard, o->shards, mine.size(),
                   ctx.runs().size(), jobs);
      const auto pool = tools::run_pool(ctx, dir, mine, jobs, progress_style(o->progress));
      const int rc = report_pool(pool, dir, "this command");
      if (rc == 0) {
        std::fprintf(stderr, "batch: shard %zu: %zu runs done (%zu now, %zu reused) in %.1f s\n", o->shard, pool.total,
                     pool.ran, pool.reused, pool.wall_s);
      }
      throw CommandResult{rc};
    });
  }
  {
    struct Options {
      std::string dir;
      bool list = false;
    };
    auto o = std::make_shared<Options>();
    auto* cmd = batch->add_subcommand("status", "Runs of the batch in DIR: done, to do, failed");
    cmd->add_option("dir", o->dir, "batch folder")->required();
    cmd->add_flag("--list", o->list, "one line per run: id, state, cause");
    cmd->callback([o] {
      const fs::path dir = fs::absolute(o->dir);
      const tools::BatchContext ctx(tools::load_batch_folder(dir));
      std::size_t done = 0, failed = 0, stale = 0;
      for (const auto& run : ctx.runs()) {
        const auto st = ctx.state(run, dir);
        std::string state = "done", cause;
        if (st == tools::BatchContext::State::Done) {
          ++done;
        } else if (st == tools::BatchContext::State::Stale) {
          ++stale;
          state = "stale (made by another hil binary or from other inputs)";
        } else {
          std::ifstream in(tools::run_folder(dir, run) / "error.txt");
          if (in) std::getline(in, cause);
          state = cause.empty() ? "to do" : "failed: " + cause;
          if (!cause.empty()) ++failed;
        }
        if (o->list) std::printf("%-40s %s\n", run.id.c_str(), state.c_str());
      }
      std::printf("%zu runs: %zu done, %zu to do (%zu failed last time, %zu stale)\n", ctx.runs().size(), done,
                  ctx.runs().size() - done, failed, stale);
      throw CommandResult{done == ctx.runs().size() ? 0 : 1};
    });
  }
}

void add_merge_command(CLI::App& app) {
  struct Options {
    std::string dir;
    bool json = false;
  };
  auto o = std::make_shared<Options>();
  auto* cmd = app.add_subcommand("merge", "The table of a batch (hil sweep, hil paper, a Slurm job) from its results");
  cmd->add_option("dir", o->dir, "batch folder")->required();
  cmd->add_flag("--json", o->json, "print the summary as JSON (instead of the table)");
  cmd->callback([o] {
    const fs::path dir = fs::absolute(o->dir);
    const tools::BatchContext ctx(tools::load_batch_folder(dir));
    throw CommandResult{print_merged(tools::merge_batch(ctx, dir), dir, o->json)};
  });
}

}  // namespace hil::cli
