#include "hil/bridge/records.hpp"

namespace hil::bridge {
namespace {

using P = hil_lcm::plant_state_t;
using E = hil_lcm::ecu_state_t;

// Every field of the LCM types, in their order (test/bridge/records_test.cpp checks it against the
// .lcm files).
const runtime::CsvColumn<P> kPlantColumns[] = {
    {"t_s", &P::t_s},
    {"tick", &P::tick},
    {"utime", &P::utime},
    {"slip", &P::slip},
    {"target_slip", &P::target_slip},
    {"ground_speed_mps", &P::ground_speed_mps},
    {"theoretical_speed_mps", &P::theoretical_speed_mps},
    {"engine_speed_rad_s", &P::engine_speed_rad_s},
    {"depth_m", &P::depth_m},
    {"stroke_m", &P::stroke_m},
    {"piston_velocity_mps", &P::piston_velocity_mps},
    {"pressure_Pa", &P::pressure_Pa},
    {"valve_ratio", &P::valve_ratio},
    {"valve_ratio_command", &P::valve_ratio_command},
    {"valve_flow_m3_s", &P::valve_flow_m3_s},
    {"valve_V", &P::valve_V},
    {"valve_command_V", &P::valve_command_V},
    {"soil_k_N_per_m2", &P::soil_k_N_per_m2},
    {"draft_N", &P::draft_N},
    {"vertical_force_N", &P::vertical_force_N},
    {"drive_force_N", &P::drive_force_N},
    {"rear_rolling_resistance_N", &P::rear_rolling_resistance_N},
    {"front_rolling_resistance_N", &P::front_rolling_resistance_N},
    {"rear_axle_load_N", &P::rear_axle_load_N},
    {"front_axle_load_N", &P::front_axle_load_N},
    {"acceleration_mps2", &P::acceleration_mps2},
    {"engine_torque_Nm", &P::engine_torque_Nm},
    {"rear_mobility_number", &P::rear_mobility_number},
    {"front_mobility_number", &P::front_mobility_number},
    {"tractive_efficiency", &P::tractive_efficiency},
    {"drawbar_power_W", &P::drawbar_power_W},
    {"rear_axle_drop_m", &P::rear_axle_drop_m},
    {"front_axle_drop_m", &P::front_axle_drop_m},
    {"end_stop_force_N", &P::end_stop_force_N},
    {"relief_flow_m3_s", &P::relief_flow_m3_s},
    {"distance_m", &P::distance_m},
    {"heave_m", &P::heave_m},
    {"pitch_rad", &P::pitch_rad},
    {"rear_dynamic_load_N", &P::rear_dynamic_load_N},
    {"front_dynamic_load_N", &P::front_dynamic_load_N},
    {"road_rear_m", &P::road_rear_m},
    {"road_front_m", &P::road_front_m},
    {"soil_factor", &P::soil_factor},
    {"valve_forced_neutral", &P::valve_forced_neutral},
    {"front_wheels_unloaded", &P::front_wheels_unloaded},
    {"integrator_fault", &P::integrator_fault},
};

const runtime::CsvColumn<E> kEcuColumns[] = {
    {"utime", &E::utime},
    {"period", &E::period},
    {"target_slip", &E::target_slip},
    {"slip", &E::slip},
    {"slip_unfiltered", &E::slip_unfiltered},
    {"ground_speed_mps", &E::ground_speed_mps},
    {"theoretical_speed_mps", &E::theoretical_speed_mps},
    {"depth_estimate_m", &E::depth_estimate_m},
    {"stroke_m", &E::stroke_m},
    {"draft_N", &E::draft_N},
    {"drive_force_estimate_N", &E::drive_force_estimate_N},
    {"error", &E::error},
    {"sliding_variable", &E::sliding_variable},
    {"kp", &E::kp},
    {"ki", &E::ki},
    {"kd", &E::kd},
    {"command", &E::command},
    {"valve_V", &E::valve_V},
    {"state", &E::state},
    {"controller_id", &E::controller_id},
    {"enabled", &E::enabled},
    {"fault_flags", &E::fault_flags},
    {"periods_in_safe", &E::periods_in_safe},
    {"sensor_frames_rejected", &E::sensor_frames_rejected},
    {"host_commands", &E::host_commands},
    {"aux0", &E::aux0},
    {"aux1", &E::aux1},
    {"aux2", &E::aux2},
    {"aux3", &E::aux3},
    {"controller_fault", &E::controller_fault},
    {"controller_faults", &E::controller_faults},
    {"step_time_ns", &E::step_time_ns},
};

}  // namespace

runtime::CsvTable<P> plant_record_columns() noexcept { return kPlantColumns; }
runtime::CsvTable<E> ecu_record_columns() noexcept { return kEcuColumns; }

void write_plant_records(const std::filesystem::path& path, std::span<const P> records) {
  runtime::write_csv(path, plant_record_columns(), records);
}

void write_ecu_records(const std::filesystem::path& path, std::span<const E> records) {
  runtime::write_csv(path, ecu_record_columns(), records);
}

std::vector<P> read_plant_records(const std::filesystem::path& path) {
  return runtime::read_csv(path, plant_record_columns());
}

}  // namespace hil::bridge
