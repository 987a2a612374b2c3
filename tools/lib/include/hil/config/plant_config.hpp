// Loads config/plant.toml (plant parameters + integrator settings) into plain structs.
#pragma once

#include <filesystem>
#include <vector>

#include "hil/config/toml_reader.hpp"
#include "hil/plant/integrator.hpp"
#include "hil/plant/params.hpp"

namespace hil::config {

struct PlantConfig {
  plant::PlantParams params;
  plant::IntegratorSettings integrator;
};

// Throws ConfigError naming the key and value on a missing, unknown, mistyped or out-of-range key.
PlantConfig load_plant_config(const std::filesystem::path& path, std::vector<ParamDoc>* docs = nullptr);

// The config/ folder of this source tree: $HIL_CONFIG_DIR if set, else the compiled-in one.
std::filesystem::path default_config_dir();

}  // namespace hil::config
