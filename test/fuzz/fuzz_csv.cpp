// libFuzzer target: the CSV readers: a scenario's or profile's time series (t_s + a value
// column, read_csv_series) and a run folder's plant.csv as `hil report` and `hil test` read it
// back (read_plant_records). Outcome: the rows, or ConfigError naming file, line and cell.
// Seed corpus: test/fuzz/corpus/csv.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <vector>

#include "fuzz_support.hpp"
#include "hil/bridge/records.hpp"
#include "hil/runtime/csv.hpp"
#include "hil/runtime/toml_reader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto& dir = hil::fuzz::work_dir("csv");
  const auto path = hil::fuzz::write_input(dir, "series.csv", data, size);
  try {
    std::vector<double> t, v;
    hil::runtime::read_csv_series(path, "k", t, v);
    // What the reader promises: as many values as times, times finite and strictly increasing.
    if (t.size() != v.size()) std::abort();
    for (std::size_t i = 0; i < t.size(); ++i) {
      if (!std::isfinite(t[i]) || !std::isfinite(v[i])) std::abort();
      if (i > 0 && !(t[i] > t[i - 1])) std::abort();
    }
  } catch (const hil::runtime::ConfigError&) {
  }
  try {
    (void)hil::bridge::read_plant_records(path);
  } catch (const hil::runtime::ConfigError&) {
  }
  return 0;
}
