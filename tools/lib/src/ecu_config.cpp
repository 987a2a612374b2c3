#include "hil/config/ecu_config.hpp"

#include <algorithm>

namespace hil::config {
namespace {
float f(double v) { return static_cast<float>(v); }
}  // namespace

EcuConfig load_ecu_config(const std::filesystem::path& path, std::vector<ParamDoc>* docs,
                          const std::vector<std::pair<std::string, double>>* overrides) {
  TomlReader root = TomlReader::open(path, docs, overrides);
  EcuConfig c{};
  {
    auto t = root.section("control");
    c.period_s = t.number("period_s", "s", 1e-3, 0.1, "control period of the ECU task");
    t.finish();
  }
  {
    auto t = root.section("output_stage");
    c.zero_band_V = f(t.number("zero_band_V", "V", 0, 0.5, "|u| below this gives the neutral voltage"));
    t.finish();
  }
  {
    auto t = root.section("smc");
    auto& s = c.smc;
    s.C = f(t.number("sliding_coeff_C", "1", 1e-3, 100, "sliding mode coefficient C"));
    s.epsilon_per_s = f(t.number("epsilon_per_s", "1/s", 0, 100, "constant-rate reaching term eps"));
    s.k_per_s = f(t.number("k_per_s", "1/s", 0, 100, "exponential reaching term k"));
    s.psi = f(t.number("boundary_layer_psi", "1", 1e-5, 1, "boundary layer thickness psi"));
    s.position_gain_per_s = f(t.number("position_gain_per_s", "1/s", 0.1, 100, "inner piston position loop gain K_x"));
    s.depth_min_m = f(t.number("depth_min_m", "m", 0, 0.5, "smallest depth demand"));
    s.depth_max_m = f(t.number("depth_max_m", "m", 0.01, 0.8, "largest depth demand"));
    s.min_depth_for_soil_estimate_m =
        f(t.number("min_depth_for_soil_estimate_m", "m", 0.001, 0.3, "depth below which the soil estimate is held"));
    t.finish();
    if (s.depth_max_m <= s.depth_min_m) {
      throw ConfigError(t.where("depth_max_m") + " must be greater than depth_min_m");
    }
  }
  {
    auto t = root.section("fuzzy_pid");
    auto& z = c.fuzzy;
    z.kp0 = f(t.number("kp0", "V/1", 0, 1000, "initial Kp"));
    z.ki0 = f(t.number("ki0", "V/s", 0, 1000, "initial Ki"));
    z.kd0 = f(t.number("kd0", "V s", 0, 1000, "initial Kd"));
    z.q_p = f(t.number("q_p", "V", 0, 100, "scale of dKp"));
    z.q_i = f(t.number("q_i", "V/s", 0, 100, "scale of dKi"));
    z.q_d = f(t.number("q_d", "V s", 0, 100, "scale of dKd"));
    z.e_scale = f(t.number("e_scale", "1", 1e-3, 1e3, "quantisation factor of e"));
    z.ec_scale = f(t.number("ec_scale", "s", 1e-4, 1e3, "quantisation factor of ec"));
    z.input_half_range = f(t.number("input_half_range", "1", 0.01, 10, "half width of the e/ec universe"));
    z.input_sigma = ecu::crossing_half_sigma(z.input_half_range);
    z.output_half_range = f(t.number("output_half_range", "1", 0.01, 100, "half width of the dK universe"));
    z.output_sigma = ecu::crossing_half_sigma(z.output_half_range);
    z.output_limit_V = f(t.number("output_limit_V", "V", 0.01, 5, "|u| limit beyond the dead band"));
    z.derivative_on_measurement = t.boolean("derivative_on_measurement", "D increment on the slip instead of the error");
    z.tables_use_target_minus_slip = t.boolean("tables_use_target_minus_slip", "feed the rule tables e = target - slip (their convention)");
    t.finish();
  }
  {
    auto t = root.section("pid");
    auto& p = c.pid;
    p.kp = f(t.number("kp", "V/1", 0, 1000, "proportional gain"));
    p.ki = f(t.number("ki", "V/s", 0, 1000, "integral gain"));
    p.kd = f(t.number("kd", "V s", 0, 1000, "derivative gain"));
    p.output_limit_V = f(t.number("output_limit_V", "V", 0.01, 5, "|u| limit beyond the dead band"));
    t.finish();
  }
  root.finish();
  return c;
}

ecu::SmcCoefficients derive_smc_coefficients(const plant::OperatingState& op) {
  const auto& p = op.params;
  const plant::TractorPlant plant(p);
  const auto& o = p.operating_point;
  const double draft = o.soil_k_N_per_m2 * o.depth_m * p.soil.plough_width_m;
  const double vertical = p.soil.vertical_to_horizontal_ratio * draft;
  const auto forces = plant.axle_forces(op.slip, draft, vertical, p.body.draft_depth_fraction * o.depth_m, 0.0);
  // Rolling resistance coefficients at the operating point (secants: X = f Y).
  const double f_r = forces.rear_rolling_N / forces.rear_load_N;
  const double f_f = forces.front_rolling_N / forces.front_load_N;
  const double G = p.hitch.depth_gain;
  const double lambda = p.soil.vertical_to_horizontal_ratio;
  const double kappa = p.hitch.draft_to_cylinder_ratio;
  const double hitch = G * lambda - kappa;  // d(p_L A_L)/d(R_H) through the soil's R_V
  const double mass = p.body.tractor_mass_kg + p.body.plough_mass_kg;
  // p_L A_L* = [G m_p g + G R_V - kappa R_H] + hitch (F_K - f_r Y_K - f_f Y_K1 + M v_t r - R_H):
  // the cylinder force now, plus the change that moves the draft to the value giving slip' = r.
  ecu::SmcCoefficients k{};
  k.k0_N = f(G * p.body.plough_mass_kg * p.body.gravity_mps2);
  k.k1_per_speed_kg = f(hitch * mass);
  k.k2_Ns_per_m = 0.0f;
  k.k3 = f(-kappa - hitch);
  k.k4 = f(G);
  k.k5 = f(hitch);
  k.k6 = f(-hitch * f_r);
  k.k7 = f(-hitch * f_f);
  k.hitch_force_per_draft = f(hitch);
  return k;
}

ecu::ValveCalibration valve_calibration(const plant::ValveParams& v) {
  return {f(v.lift_open_V), f(v.lift_second_offset_V), f(v.lift_gain), f(v.lift_break_ratio),
          f(v.lower_open_V), f(v.lower_second_offset_V), f(v.lower_gain), f(v.lower_break_ratio),
          f(v.min_V), f(v.max_V), f(v.neutral_V)};
}

std::unique_ptr<ecu::SlipController> build_controller(const std::string& name, const EcuConfig& c,
                                                      const plant::OperatingState& op) {
  const auto& v = op.params.valve;
  const ecu::ValveOutputStage stage{f(v.lift_open_V), f(v.lower_open_V), f(v.neutral_V), f(v.min_V),
                                    f(v.max_V), c.zero_band_V};
  if (name == "smc") {
    const auto& p = op.params;
    if (p.hitch.depth_gain * p.soil.vertical_to_horizontal_ratio - p.hitch.draft_to_cylinder_ratio <= 0.0) {
      throw ConfigError("smc: G lambda - kappa_H must be > 0: the cylinder force must rise with draft");
    }
    ecu::SmcParams s{};
    s.sliding_coeff_C = c.smc.C;
    s.epsilon_per_s = c.smc.epsilon_per_s;
    s.k_per_s = c.smc.k_per_s;
    s.boundary_layer_psi = c.smc.psi;
    s.period_s = f(c.period_s);
    s.coeff = derive_smc_coefficients(op);
    s.depth_gain = f(p.hitch.depth_gain);
    s.plough_width_m = f(p.soil.plough_width_m);
    s.piston_area_m2 = f(p.hydraulics.piston_area_m2);
    s.leakage_m3_per_s_Pa = f(p.hydraulics.leakage_m3_per_s_Pa);
    s.lift_pressure_drop_Pa = f(p.hydraulics.lift_pressure_drop_Pa);
    s.return_pressure_Pa = f(p.hydraulics.return_pressure_Pa);
    s.oil_density_kg_per_m3 = f(p.hydraulics.oil_density_kg_per_m3);
    s.flow_unit_m3s = f(v.flow_unit_m3s);
    s.position_gain_per_s = c.smc.position_gain_per_s;
    s.depth_min_m = c.smc.depth_min_m;
    s.depth_max_m = c.smc.depth_max_m;
    s.min_depth_for_soil_estimate_m = c.smc.min_depth_for_soil_estimate_m;
    s.soil_k_initial_N_per_m2 = f(p.operating_point.soil_k_N_per_m2);
    s.valve = valve_calibration(v);
    return std::make_unique<ecu::SlidingModeController>(s);
  }
  if (name == "fuzzy-pid") {
    auto z = c.fuzzy;
    z.period_s = f(c.period_s);
    z.stage = stage;
    return std::make_unique<ecu::FuzzyPidController>(z);
  }
  if (name == "pid") {
    auto q = c.pid;
    q.period_s = f(c.period_s);
    q.stage = stage;
    return std::make_unique<ecu::PidController>(q);
  }
  throw ConfigError("unknown controller \"" + name + "\" (smc, fuzzy-pid, pid)");
}

}  // namespace hil::config
