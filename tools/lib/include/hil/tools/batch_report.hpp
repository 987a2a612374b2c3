// The merge of a batch (batch.hpp): every run's committed result, read in the expansion's order,
// made into the batch's table and files. Its output depends on the results only, never on who
// ran them, where, in which order or how many at a time: a batch run with -j 1, -j 2 or as a Slurm
// array job merges to the same bytes. `hil sweep`, `hil paper` and `hil merge` print it.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "hil/runtime/json.hpp"
#include "hil/tools/batch.hpp"

namespace hil::tools {

struct MergedBatch {
  std::vector<std::string> missing;  // runs without a committed result: nothing was written
  std::size_t stale = 0;             // of them, with a stale one (BatchContext::State::Stale)
  std::string table;                 // the table (also written to table.txt / sweep.txt)
  runtime::Json summary;             // Paper: metrics.json's summary; Sweep: sweep.json
  double cpu_s = 0.0;                // the runs' own CPU time (not in any output file: it varies)
  double simulated_s = 0.0;
  std::int64_t failed_ticks = 0;
};

// Paper: table.txt, metrics.json, per experiment and row the band over the seeds
// (<x>_<row>_band.csv) and the first seed's series and LCM log (<x>_<row>.csv, .lcm), into `dir`.
// Sweep: sweep.txt and sweep.json (means over the seeds per row, grid point and scenario; the
// best point of each row by the sum over the scenarios of the mean MAD). Throws OutputError.
[[nodiscard]] MergedBatch merge_batch(const BatchContext& ctx, const std::filesystem::path& dir);

}  // namespace hil::tools
