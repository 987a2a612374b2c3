#include "hil/tools/plant_session.hpp"

#include <cmath>
#include <numbers>

namespace hil::tools {

PlantSession::PlantSession(const config::PlantConfig& cfg, const config::Scenario& scenario)
    : scenario_(scenario),
      op_(plant::solve_operating_point(cfg.params)),
      plant_(std::make_unique<plant::TractorPlant>(op_.params)),
      soil_(scenario.soil_k, scenario.duration_s),
      target_(scenario.target_slip, scenario.duration_s) {
  integrator_ = std::make_unique<plant::PlantIntegrator>(*plant_, soil_, cfg.integrator, op_.x0,
                                                         op_.params.valve.neutral_V);
}

std::int64_t PlantSession::ticks_for(double duration_s) const {
  return static_cast<std::int64_t>(std::llround(duration_s / integrator_->settings().tick_s));
}

const std::vector<std::string>& plant_columns() {
  static const std::vector<std::string> c = {
      "t_s", "slip", "ground_speed_mps", "theoretical_speed_mps", "engine_speed_rpm", "depth_m",
      "stroke_m", "piston_velocity_mps", "pressure_Pa", "valve_ratio", "valve_ratio_command",
      "valve_flow_m3_s", "valve_V", "soil_k_N_per_m2", "draft_N", "vertical_force_N",
      "drive_force_N", "rear_rolling_resistance_N", "front_rolling_resistance_N",
      "rear_axle_load_N", "front_axle_load_N", "acceleration_mps2", "engine_torque_Nm",
      "rear_mobility_number", "front_mobility_number", "tractive_efficiency", "drawbar_power_W",
      "rear_axle_drop_m", "front_axle_drop_m", "end_stop_force_N", "front_wheels_unloaded"};
  return c;
}

void write_plant_header(std::FILE* f) {
  const auto& c = plant_columns();
  for (std::size_t i = 0; i < c.size(); ++i) std::fprintf(f, "%s%s", i ? "," : "", c[i].c_str());
  std::fputc('\n', f);
}

void write_plant_row(std::FILE* f, double t, const plant::PlantOutputs& o, double valve_V,
                     double soil_k) {
  std::fprintf(f,
               "%.4f,%.7g,%.7g,%.7g,%.7g,%.7g,%.7g,%.7g,%.7g,%.7g,%.7g,%.7g,%.5g,%.7g,%.7g,%.7g,"
               "%.7g,%.7g,%.7g,%.7g,%.7g,%.7g,%.7g,%.7g,%.7g,%.7g,%.7g,%.7g,%.7g,%.7g,%d\n",
               t, o.slip, o.ground_speed_mps, o.theoretical_speed_mps,
               o.engine_speed_rad_s * 30.0 / std::numbers::pi, o.depth_m, o.stroke_m,
               o.piston_velocity_mps, o.pressure_Pa, o.valve_ratio, o.valve_ratio_command,
               o.valve_flow_m3_s, valve_V, soil_k, o.draft_N, o.vertical_force_N, o.drive_force_N,
               o.rear_rolling_resistance_N, o.front_rolling_resistance_N, o.rear_axle_load_N,
               o.front_axle_load_N, o.acceleration_mps2, o.engine_torque_Nm,
               o.rear_mobility_number, o.front_mobility_number, o.tractive_efficiency,
               o.drawbar_power_W, o.rear_axle_drop_m, o.front_axle_drop_m, o.end_stop_force_N,
               o.front_wheels_unloaded ? 1 : 0);
}

}  // namespace hil::tools
