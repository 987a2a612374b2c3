// Scenario files (config/scenarios/NAME.toml): the duration and the input signals of a run (soil
// specific resistance, target slip), and its fault schedule ([[faults]], bridge/faults.hpp).
// `base = "other.toml"` (relative to the file) takes the duration, the signals and the faults of
// another scenario; what the file gives itself replaces them (faults are added). A test case
// (`hil test`) is a scenario with [test] and [[expect]] tables, which only hil test reads.
// Configure-time code: allocates, throws runtime::ConfigError.
#pragma once

#include <filesystem>
#include <string>

#include "hil/bridge/faults.hpp"
#include "hil/plant/signal.hpp"

namespace hil::plant {

struct Scenario {
  std::string name;  // file stem
  std::string description;
  std::filesystem::path path;
  double duration_s = 0.0;
  SignalSpec soil_k;       // soil specific resistance, N/m^2
  SignalSpec target_slip;  // 1
  // Factor on the soil's cone index (1: the calibrated soil; a wet patch < 1, a dry headland > 1).
  // Optional in the file ([cone_index]); it must be 1 at t = 0, where the operating point is set.
  SignalSpec cone_index;
  std::vector<bridge::FaultSpec> faults;
  std::filesystem::path base;  // the scenario it is based on, if any
};

// The top-level keys of a scenario file, and the tables of a test case that only hil test reads
// (each reader skips the other's).
inline constexpr const char* kScenarioKeys[] = {"description", "base",       "duration_s", "soil_specific_resistance",
                                                "target_slip", "cone_index", "faults"};
inline constexpr const char* kTestCaseTables[] = {"test", "expect"};

// A scenario file as given, or for a bare name (no folder, no .toml: `steady`) the config folder's
// scenarios/steady.toml.
[[nodiscard]] std::filesystem::path scenario_path(const std::filesystem::path& name_or_path);
// `path`: a scenario file or a bare name (scenario_path).
[[nodiscard]] Scenario load_scenario(const std::filesystem::path& path);

// The files a scenario reads besides itself (CSV tables), for copying a run's inputs.
[[nodiscard]] std::vector<std::filesystem::path> scenario_data_files(const Scenario& s);

}  // namespace hil::plant
