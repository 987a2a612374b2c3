// Plant assembly: everything a run needs on the plant side, built from config: the calibrated
// parameters (perturbed per seed where the profile says so), the field of the run, the steady
// initial state, the model, the scenario's soil and target signals, and the integrator; and the
// profile and seed its I/O models (io.hpp) draw from. Configure-time (allocates, throws); what it
// holds is then used real-time safe.
#pragma once

#include <cstdint>
#include <memory>

#include "hil/plant/config.hpp"
#include "hil/plant/field.hpp"
#include "hil/plant/integrator.hpp"
#include "hil/plant/profile.hpp"
#include "hil/plant/scenario.hpp"
#include "hil/plant/steady_state.hpp"

namespace hil::plant {

// How the seed perturbed the plant (MismatchSpec), for the record.
struct Perturbation {
  double cone_index_factor = 1.0;
  double vertical_ratio = 0.0;
  double depth_gain_factor = 1.0;
  double valve_lag_factor = 1.0;
};

class PlantAssembly {
 public:
  // `profile`: the bench's realism (ideal: none); `seed`: the run's seed (its field, perturbation
  // and every I/O model's noise).
  PlantAssembly(const PlantConfig& cfg, const Scenario& scenario, const Profile& profile, std::uint64_t seed);
  [[nodiscard]] PlantIntegrator& integrator() { return *integrator_; }
  [[nodiscard]] const PlantIntegrator& integrator() const { return *integrator_; }
  [[nodiscard]] const TractorPlant& model() const { return *plant_; }
  // The plant's own operating state (after the perturbation): what the ECU must NOT calibrate from.
  [[nodiscard]] const OperatingState& operating_state() const { return op_; }
  [[nodiscard]] const Signal& soil() const { return soil_; }
  [[nodiscard]] const Signal& cone_index() const { return cone_; }
  [[nodiscard]] const Signal& target_slip() const { return target_; }
  [[nodiscard]] const Scenario& scenario() const { return scenario_; }
  [[nodiscard]] const Profile& profile() const { return profile_; }
  [[nodiscard]] const Field& field() const { return *field_; }
  [[nodiscard]] const Perturbation& perturbation() const { return perturbation_; }
  [[nodiscard]] std::uint64_t seed() const { return seed_; }
  [[nodiscard]] std::int64_t ticks_for(double duration_s) const;

 private:
  Scenario scenario_;
  Profile profile_;
  std::uint64_t seed_;
  Perturbation perturbation_;
  std::unique_ptr<Field> field_;
  OperatingState op_;
  std::unique_ptr<TractorPlant> plant_;
  Signal soil_;
  Signal cone_;
  Signal target_;
  std::unique_ptr<PlantIntegrator> integrator_;
};

}  // namespace hil::plant
