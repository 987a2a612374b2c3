// Shared set-up for the plant tests: the repository's own config, loaded the way `hil` loads it.
#pragma once

#include <filesystem>
#include <string>

#include "hil/config/plant_config.hpp"
#include "hil/config/scenario.hpp"
#include "hil/plant/steady_state.hpp"

namespace hil::test {

inline std::filesystem::path config_dir() { return std::filesystem::path(HIL_SOURCE_DIR) / "config"; }

inline config::PlantConfig plant_config() { return config::load_plant_config(config_dir() / "plant.toml"); }

inline config::Scenario scenario(const std::string& name) {
  return config::load_scenario(config_dir() / "scenarios" / (name + ".toml"));
}

}  // namespace hil::test
