#include "hil/plant/assembly.hpp"

#include <cmath>
#include <random>

#include "hil/plant/seed.hpp"

namespace hil::plant {
namespace {

// The fastest the tractor can travel in a ploughing gear, for the length of the generated field.
constexpr double kFieldSpeedBound_mps = 3.5;
constexpr double kFieldMargin_m = 10.0;

// The plant of this seed: the nominal tractor with the profile's perturbations drawn.
PlantParams perturbed(const PlantParams& nominal, const MismatchSpec& m, std::uint64_t seed, Perturbation& out) {
  PlantParams p = nominal;
  out.vertical_ratio = nominal.soil.vertical_to_horizontal_ratio;
  if (!m.enabled) return p;
  std::mt19937_64 rng(derive_seed(seed, SeedStream::kMismatch));
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  if (m.fixed) {
    out.cone_index_factor = m.fixed_cone_index_factor;
    out.vertical_ratio = m.fixed_vertical_ratio;
    out.depth_gain_factor = m.fixed_depth_gain_factor;
    out.valve_lag_factor = m.fixed_valve_lag_factor;
  } else {
    out.cone_index_factor = std::exp(m.cone_index_sd * normal(rng));
    out.vertical_ratio = m.vertical_ratio_min + (m.vertical_ratio_max - m.vertical_ratio_min) * uniform(rng);
    out.depth_gain_factor = std::max(0.5, 1.0 + m.depth_gain_sd * normal(rng));
    out.valve_lag_factor = std::max(0.2, 1.0 + m.valve_lag_sd * normal(rng));
  }
  p.soil.cone_index_kPa *= out.cone_index_factor;
  p.soil.vertical_to_horizontal_ratio = out.vertical_ratio;
  p.hitch.depth_gain *= out.depth_gain_factor;
  p.hydraulics.valve_time_constant_s *= out.valve_lag_factor;
  return p;
}

}  // namespace

PlantAssembly::PlantAssembly(const PlantConfig& cfg, const Scenario& scenario, const Profile& profile,
                             std::uint64_t seed)
    : scenario_(scenario),
      profile_(profile),
      seed_(seed),
      soil_(scenario.soil_k, scenario.duration_s),
      cone_(scenario.cone_index, scenario.duration_s),
      target_(scenario.target_slip, scenario.duration_s) {
  const auto& body = cfg.params.body;
  // The field of this run: from behind the plough at the start to beyond the front axle at the end.
  FieldSpec fs = profile.field;
  fs.seed = seed;
  fs.start_m = -(body.draft_point_behind_rear_axle_m + kFieldMargin_m);
  fs.length_m = scenario.duration_s * kFieldSpeedBound_mps + body.wheelbase_m - fs.start_m + kFieldMargin_m;
  field_ = std::make_unique<Field>(fs);

  // The nominal tractor, calibrated as config/plant.toml says (cone index for the slip, ...).
  const OperatingState nominal = solve_operating_point(cfg.params);
  const bool realistic = profile.mismatch.enabled || field_->has_road() || field_->has_soil_variation();
  if (!realistic) {
    op_ = nominal;
  } else {
    // A real field and a real tractor: the operator set the working depth so that the slip was at
    // the target when slip control began, on this seed's plant, soil and ground.
    PlantParams p = perturbed(nominal.params, profile.mismatch, seed, perturbation_);
    p.operating_point.unknown = OperatingPoint::Unknown::kDepth;
    p.operating_point.slip = target_.value(0.0);
    p.operating_point.soil_k_N_per_m2 = soil_.value(0.0) * field_->soil_factor(-body.draft_point_behind_rear_axle_m);
    op_ = solve_operating_point(p);
  }
  plant_ = std::make_unique<TractorPlant>(op_.params, field_.get());
  // The body starts resting on the ground profile (no tyre force transient); the stroke makes up
  // for the hitch point's height, so the plough starts at the solved depth.
  if (field_->has_road()) {
    const double L = body.wheelbase_m, a = body.cg_ahead_of_rear_axle_m,
                 lever = body.draft_point_behind_rear_axle_m / L;
    const double z_r = field_->road_m(0.0), z_f = field_->road_m(L);
    const double pitch = (z_f - z_r) / L;
    op_.x0[kPitch] = pitch;
    op_.x0[kHeave] = z_r + a * pitch;
    const double depth = op_.params.operating_point.depth_m;
    op_.x0[kStroke] = plant_->stroke_for_depth_m(depth + z_r * (1.0 + lever) - z_f * lever);
  }
  integrator_ =
      std::make_unique<PlantIntegrator>(*plant_, soil_, cone_, cfg.integrator, op_.x0, op_.params.valve.neutral_V);
}

std::int64_t PlantAssembly::ticks_for(double duration_s) const {
  return static_cast<std::int64_t>(std::llround(duration_s / integrator_->settings().tick_s));
}

}  // namespace hil::plant
