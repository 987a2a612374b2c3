// The benchmark's scorecard (docs/benchmark.md): a Score batch's runs merged into score.json
// (schema "hil-score/1", docs/benchmark.md), score.md and score.html; `hil score compare`.
// score.json and score.md depend on the runs' results only (the same bytes whether the batch ran
// with -j 1, -j 2 or on Slurm); the controllers' measured step times go to compute.json.
#pragma once

#include <filesystem>
#include <string>

#include "hil/runtime/json.hpp"
#include "hil/tools/batch.hpp"
#include "hil/tools/batch_report.hpp"

namespace hil::tools {

inline constexpr const char* kScoreSchema = "hil-score/1";

// Writes score.json, score.md, score.html and compute.json into `dir`; out.table is the text
// scorecard, out.summary score.json's object.
void merge_score(const BatchContext& ctx, const std::filesystem::path& dir, MergedBatch& out);

// The differences of two scorecards of one suite version (B - A per row both have, overall and
// per family, with both intervals); ConfigError if they are not score files of one suite.
[[nodiscard]] std::string compare_scores(const runtime::Json& a, const std::string& a_name, const runtime::Json& b,
                                         const std::string& b_name);

}  // namespace hil::tools
