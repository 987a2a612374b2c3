// Scenario files (config/scenarios/NAME.toml): duration and the input signals of a run.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "hil/config/toml_reader.hpp"
#include "hil/plant/signal.hpp"

namespace hil::config {

struct Scenario {
  std::string name;            // file stem
  std::string description;
  std::filesystem::path path;
  double duration_s;
  plant::SignalSpec soil_k;    // soil specific resistance, N/m^2
  plant::SignalSpec target_slip;  // 1
};

Scenario load_scenario(const std::filesystem::path& path);

// Reads a two-or-more-column CSV with a header; returns the times (column "t_s", strictly
// increasing) and the named column. Throws ConfigError naming file, line and value.
void read_csv_series(const std::filesystem::path& path, const std::string& column,
                     std::vector<double>& t_s, std::vector<double>& value);

}  // namespace hil::config
