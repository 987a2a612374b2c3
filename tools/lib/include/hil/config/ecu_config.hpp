// Loads config/ecu.toml and builds the ECU's controllers with their calibration derived from the
// plant parameters (valve map, SMC coefficients).
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "hil/config/toml_reader.hpp"
#include "hil/ecu/controller.hpp"
#include "hil/ecu/fuzzy_pid.hpp"
#include "hil/ecu/pid.hpp"
#include "hil/ecu/smc.hpp"
#include "hil/plant/model.hpp"
#include "hil/plant/steady_state.hpp"

namespace hil::config {

struct SmcTuning {
  float C, epsilon_per_s, k_per_s, psi, position_gain_per_s, depth_min_m, depth_max_m,
      min_depth_for_soil_estimate_m;
};

struct EcuConfig {
  double period_s;
  float zero_band_V;
  SmcTuning smc;
  ecu::FuzzyPidParams fuzzy;  // stage and period filled in by build_controller
  ecu::PidParams pid;
};

// `overrides`: ("section.key", value) pairs applied over the file (for sweeps).
EcuConfig load_ecu_config(const std::filesystem::path& path, std::vector<ParamDoc>* docs = nullptr,
                          const std::vector<std::pair<std::string, double>>* overrides = nullptr);

inline const std::vector<std::string>& controller_names() {
  static const std::vector<std::string> names = {"smc", "fuzzy-pid", "pid"};
  return names;
}

// The coefficients of eq. (12) for this tractor at its operating point (model-research 7.7).
ecu::SmcCoefficients derive_smc_coefficients(const plant::OperatingState& op);

ecu::ValveCalibration valve_calibration(const plant::ValveParams& v);

// Throws ConfigError for an unknown name.
std::unique_ptr<ecu::SlipController> build_controller(const std::string& name, const EcuConfig& ecu,
                                                      const plant::OperatingState& op);

}  // namespace hil::config
