// Everything a run needs on the plant side, built from config: the calibrated parameters, the
// steady initial state, the model, the scenario's soil signal and the integrator.
#pragma once

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "hil/config/plant_config.hpp"
#include "hil/config/scenario.hpp"
#include "hil/plant/integrator.hpp"
#include "hil/plant/steady_state.hpp"

namespace hil::tools {

class PlantSession {
 public:
  PlantSession(const config::PlantConfig& cfg, const config::Scenario& scenario);
  plant::PlantIntegrator& integrator() { return *integrator_; }
  const plant::PlantIntegrator& integrator() const { return *integrator_; }
  const plant::TractorPlant& model() const { return *plant_; }
  const plant::OperatingState& operating_state() const { return op_; }
  const plant::Signal& soil() const { return soil_; }
  const plant::Signal& target_slip() const { return target_; }
  const config::Scenario& scenario() const { return scenario_; }
  std::int64_t ticks_for(double duration_s) const;

 private:
  config::Scenario scenario_;
  plant::OperatingState op_;
  std::unique_ptr<plant::TractorPlant> plant_;
  plant::Signal soil_;
  plant::Signal target_;
  std::unique_ptr<plant::PlantIntegrator> integrator_;
};

// The plant's time-series columns (name with unit), in CSV order; one implementation for every
// writer of plant samples.
const std::vector<std::string>& plant_columns();
void write_plant_header(std::FILE* f);
void write_plant_row(std::FILE* f, double t_s, const plant::PlantOutputs& o, double valve_V,
                     double soil_k_N_per_m2);

}  // namespace hil::tools
