// Output of closed-loop runs: CSV time series and the metrics table (Table 1 layout).
#pragma once

#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "hil/tools/closed_loop.hpp"
#include "hil/tools/metrics.hpp"

namespace hil::tools {

void write_run_csv(const std::string& path, const ClosedLoopResult& r);
// Reads what write_run_csv wrote; throws ConfigError naming the line on a malformed row.
std::vector<RunSample> read_run_csv(const std::string& path);

// Rows: (label, metrics). Columns as the paper's Table 1 plus max deviation, response time and
// overshoot.
void print_metrics_table(std::FILE* out, const std::vector<std::pair<std::string, Metrics>>& rows);

}  // namespace hil::tools
