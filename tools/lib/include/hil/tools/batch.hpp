// Studies of many offline runs (a tuning sweep, a Monte Carlo over seeds, the paper's
// experiments): one description of a batch (scenarios x controller rows x a grid of tuning values
// x seeds), expanded into independent runs with stable ids. Each run writes its result into a
// folder of its own, committed last by an atomic rename, and keyed by everything it depends on
// (the hil binary, the bytes of every config file, the controller, the grid point, the seed): so a
// batch runs on every local core (run_pool: one process per run), resumes where it stopped, runs
// unchanged as the tasks of a Slurm array job (write_slurm_job), and merges into the same table
// whatever ran it and in whatever order (batch_report.hpp). docs/scale.md.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "hil/ecu/config.hpp"
#include "hil/plant/config.hpp"
#include "hil/plant/profile.hpp"
#include "hil/plant/scenario.hpp"
#include "hil/runtime/json.hpp"
#include "hil/tools/kpis.hpp"
#include "hil/tools/metrics.hpp"

namespace hil::tools {

enum class BatchReport {
  Sweep,  // per controller row, grid point and scenario: metrics as means over the seeds
  Paper,  // Table 1 beside the paper's values, paired comparison, bands (config/paper.toml)
  Score,  // the benchmark: a suite's families, KPIs and scores against its reference (suite.hpp)
};

struct BatchSpec {
  BatchReport report = BatchReport::Sweep;
  std::filesystem::path paper_config;  // Paper: the experiments, rows, metric settings, paper values
  std::filesystem::path suite;         // Score: the suite's folder (its families, weights, reference)
  std::string split;                   // Score: dev | test
  std::filesystem::path plant_config;
  std::string profile = "bench";  // a profile name (config/profiles) or file
  std::uint64_t seed_first = 1;
  std::uint64_t seeds = 1;
  double duration_s = 0.0;  // > 0: every scenario's duration [s]
  MetricsSettings metrics;
  struct Scenario {
    std::string key;  // part of the run ids
    std::filesystem::path file;
    std::filesystem::path profile{};  // Score: this scenario's profile file (else the batch's profile)
    std::size_t family = 0;           // Score: its family in the suite
  };
  struct Row {
    std::string label;  // part of the run ids
    std::string controller;
    std::filesystem::path ecu_config;
  };
  struct Axis {
    std::string key;  // an ecu.toml key, section.key
    std::vector<double> values;
  };
  std::vector<Scenario> scenarios;
  std::vector<Row> rows;
  // The grid: the product of the axes. An axis of the ECU's own sections (inputs.*, ...) applies
  // to every row, one of a controller's section (smc.*) to the rows of that controller only; a
  // row that no axis applies to runs once.
  std::vector<Axis> grid;
  std::string grid_origin = "--set";  // where the grid was given, for errors ("FILE: [grid]")
};

// A batch file (docs/scale.md); relative paths are relative to its folder. Throws ConfigError
// naming the file, the key and the value.
[[nodiscard]] BatchSpec load_batch(const std::filesystem::path& path);
// The paper's experiments and rows (config/paper.toml) as a batch.
[[nodiscard]] BatchSpec paper_batch(const std::filesystem::path& paper_config,
                                    const std::filesystem::path& plant_config, const std::string& profile,
                                    std::uint64_t seed_first, std::uint64_t seeds, double duration_s);
// The benchmark's batch: every run of `suite`'s families on the seeds of `split` (`seeds` > 0: only
// the split's first `seeds`), for the reference row and `rows` (labels must differ from it).
[[nodiscard]] BatchSpec score_batch(const std::filesystem::path& suite, const std::string& split, std::uint64_t seeds,
                                    std::vector<BatchSpec::Row> rows);
// The batch file a batch folder keeps: absolute paths; load_batch reads it back to the same spec.
[[nodiscard]] std::string batch_text(const BatchSpec& spec);

struct BatchRun {
  std::size_t index = 0;  // position in the expansion: the order of every merged table
  std::string id;         // stable: <scenario>.<row>[.g<point>].s<seed>
  std::size_t scenario = 0, row = 0, point = 0;
  std::uint64_t seed = 0;
  std::vector<std::pair<std::string, double>> overrides;  // the grid point
  bool keep_telemetry = false;  // Paper: each row's first seed keeps its series CSV and LCM log
};

// A run's result as its folder holds it. `series` (Paper only): per control period t_s,
// target_slip, slip, depth_m, stroke_m and draft_N, bit for bit (the other fields are zero).
struct RunResult {
  std::string id;
  Metrics metrics;             // the scalar metrics (edges are not kept)
  runtime::Json metrics_json;  // as metrics_json() wrote them
  std::vector<double> soil_edges, target_edges;
  double cpu_s = 0.0;  // not part of any merged table (it varies from run to run)
  double simulated_s = 0.0;
  std::int64_t failed_ticks = 0;
  std::vector<hil_lcm::plant_state_t> series;
  KpiValues kpis{};               // Score: the run's KPIs (kpis.hpp)
  double step_time_p99_us = 0.0;  // Score: measured, varies (not in score.json)
  double step_time_max_us = 0.0;
};

// A batch with its inputs loaded and checked once per process (every config file parsed, every
// grid key tried): a bad input is a ConfigError before the first run starts.
class BatchContext {
 public:
  explicit BatchContext(BatchSpec spec);

  [[nodiscard]] const BatchSpec& spec() const noexcept { return spec_; }
  [[nodiscard]] const std::vector<BatchRun>& runs() const noexcept { return runs_; }
  // The grid points of row `row` (1: no axis applies to it).
  [[nodiscard]] std::size_t points(std::size_t row) const { return row_points_.at(row); }
  // The index in runs() of (scenario, row, grid point, seed index).
  [[nodiscard]] std::size_t run_index(std::size_t scenario, std::size_t row, std::size_t point,
                                      std::size_t seed_index) const;
  [[nodiscard]] const plant::Scenario& scenario(std::size_t i) const { return scenarios_.at(i); }
  [[nodiscard]] const plant::Profile& profile() const noexcept { return profile_; }
  // The profile scenario `i` runs on (Score: its own; else the batch's).
  [[nodiscard]] const plant::Profile& profile(std::size_t scenario) const { return profiles_.at(scenario); }
  // What a run depends on, hashed: a result with another key is stale and is run again.
  [[nodiscard]] const std::string& key(const BatchRun& run) const { return keys_.at(run.index); }

  // Runs `run` here and now and writes its folder under `dir`/runs (result.json last, by rename).
  // Throws what the run throws (nothing is committed then).
  void execute(const BatchRun& run, const std::filesystem::path& dir) const;
  enum class State { ToDo, Stale, Done };
  // Done: committed with this run's key. Stale: committed by another hil binary or from other
  // inputs (a config file changed): it is run again. ToDo: never committed.
  [[nodiscard]] State state(const BatchRun& run, const std::filesystem::path& dir) const;
  // The committed result of `run` under `dir`, if there is one with this run's key; the series
  // is read only if asked.
  [[nodiscard]] std::optional<RunResult> result(const BatchRun& run, const std::filesystem::path& dir,
                                                bool with_series = false) const;

 private:
  [[nodiscard]] const ecu::EcuConfig& ecu_config(const BatchRun& run) const;
  BatchSpec spec_;
  std::vector<BatchRun> runs_;
  std::vector<std::size_t> row_points_, row_first_;  // per row: its grid points, its first point in ecu_
  std::size_t runs_per_scenario_ = 0;
  plant::PlantConfig plant_;
  plant::Profile profile_;
  std::vector<plant::Profile> profiles_;  // per scenario
  std::vector<plant::Scenario> scenarios_;
  std::vector<ecu::EcuConfig> ecu_;  // [row * points + point]
  std::vector<std::string> keys_;
};

// The binary whose bytes are part of every run key: by default this program's executable; a
// host that carries the batch code in a library (the Python package's module) names that file.
void use_build_identity(const std::filesystem::path& binary);

// The folder of a run's outputs.
[[nodiscard]] std::filesystem::path run_folder(const std::filesystem::path& dir, const BatchRun& run);

// A batch folder: batch.toml (batch_text) and runs/. Writes or replaces batch.toml; results
// already there stay (those whose key still matches are reused).
void init_batch_folder(const std::filesystem::path& dir, const BatchSpec& spec);
// Reads a batch folder's batch.toml (ConfigError if it is not a batch folder).
[[nodiscard]] BatchSpec load_batch_folder(const std::filesystem::path& dir);

// The runs of shard `shard` of `shards` (run i belongs to shard i mod shards: every shard gets
// a like share of each scenario and row).
[[nodiscard]] std::vector<std::size_t> shard_runs(std::size_t runs, std::size_t shard, std::size_t shards);

struct PoolReport {
  std::size_t total = 0;              // runs asked for
  std::size_t reused = 0;             // already committed with the same key
  std::size_t ran = 0;                // run now and committed
  std::vector<std::string> failures;  // "<id>: <cause>", in run order
  bool interrupted = false;           // SIGINT / SIGTERM: the unfinished runs were stopped
  double wall_s = 0.0;
  double cpu_s = 0.0;  // of the runs run now (their own measure)
};

enum class ProgressStyle { Auto, Bar, Lines, None };

// Runs `subset` (indices into ctx.runs()) that have no committed result, `jobs` at a time, each
// in a child process of its own (fork: a crash or an exception ends that run only, recorded as a
// failure with its cause). A progress bar on stderr (Auto: a bar on a terminal, else a line per
// tenth). SIGINT / SIGTERM stop the children; what was committed stays and the next call resumes.
[[nodiscard]] PoolReport run_pool(const BatchContext& ctx, const std::filesystem::path& dir,
                                  std::span<const std::size_t> subset, int jobs,
                                  ProgressStyle progress = ProgressStyle::Auto);

// The CPUs this process may run on (its affinity mask: taskset, cgroups, a Slurm allocation).
[[nodiscard]] int available_cpus() noexcept;

struct SlurmJob {
  std::size_t shards = 1;                   // array tasks 0 .. shards-1
  int cpus_per_task = 1;                    // each task runs its shard this many at a time
  std::vector<std::string> sbatch_options;  // extra #SBATCH lines, e.g. "--partition=short"
  std::filesystem::path hil;                // the hil binary the tasks run (absolute)
  std::string job_name = "hil-batch";
};
// Writes `dir`/slurm/array.sbatch: a Slurm array job of `shards` tasks, each running `hil batch
// run DIR --shard $SLURM_ARRAY_TASK_ID --shards N`; task logs in `dir`/slurm. Returns its path.
[[nodiscard]] std::filesystem::path write_slurm_job(const std::filesystem::path& dir, const SlurmJob& job);

}  // namespace hil::tools
