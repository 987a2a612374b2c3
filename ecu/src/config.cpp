#include "hil/ecu/config.hpp"

#include <string>

#include "hil/ecu/params.hpp"

namespace hil::ecu {

using runtime::ConfigError;
using runtime::TomlReader;

namespace {
float f(double v) { return static_cast<float>(v); }

// A gain the operator may also change while the bench runs: its key, unit, range and description
// from the ParamSet table (params.hpp), so the file and the bus accept the same values.
float tunable(TomlReader& t, ParamId id) {
  const ParamInfo* p = find_param(static_cast<std::uint8_t>(id));
  const std::string name = p->name;
  return f(t.number(name.substr(name.find('.') + 1), p->unit, p->min, p->max, p->description));
}
}  // namespace

EcuConfig load_ecu_config(const std::filesystem::path& path, std::vector<runtime::ParamDoc>* docs,
                          const std::vector<std::pair<std::string, double>>* overrides) {
  TomlReader root = TomlReader::open(path, docs, overrides);
  EcuConfig c{};
  {
    auto t = root.section("control");
    c.period_s = t.number("period_s", "s", 1e-3, 0.1, "control period of the ECU task");
    t.finish();
  }
  {
    auto t = root.section("calibration");
    c.tractor_file = path.parent_path() /
                     t.any_string("tractor", "the ECU's nominal tractor (plant.toml format), relative to this file");
    t.finish();
    if (!std::filesystem::is_regular_file(c.tractor_file)) {
      throw ConfigError(t.where("tractor") + ": " + c.tractor_file.string() + ": no such file");
    }
  }
  {
    auto t = root.section("inputs");
    c.slip_filter_time_constant_s =
        f(t.number("slip_filter_time_constant_s", "s", 0, 2, "first-order low-pass of the computed slip (0: none)"));
    c.min_theoretical_speed_mps =
        f(t.number("min_theoretical_speed_mps", "m/s", 0, 5, "below this wheel speed the slip is taken as 0"));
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
    s.C = tunable(t, ParamId::kSmcC);
    s.epsilon_per_s = tunable(t, ParamId::kSmcEpsilon);
    s.k_per_s = tunable(t, ParamId::kSmcK);
    s.psi = tunable(t, ParamId::kSmcPsi);
    s.position_gain_per_s = tunable(t, ParamId::kSmcPositionGain);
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
    z.kp0 = tunable(t, ParamId::kFuzzyKp0);
    z.ki0 = tunable(t, ParamId::kFuzzyKi0);
    z.kd0 = tunable(t, ParamId::kFuzzyKd0);
    z.q_p = tunable(t, ParamId::kFuzzyQp);
    z.q_i = tunable(t, ParamId::kFuzzyQi);
    z.q_d = tunable(t, ParamId::kFuzzyQd);
    z.e_scale = tunable(t, ParamId::kFuzzyEScale);
    z.ec_scale = tunable(t, ParamId::kFuzzyEcScale);
    z.input_half_range = f(t.number("input_half_range", "1", 0.01, 10, "half width of the e/ec universe"));
    z.input_sigma = crossing_half_sigma(z.input_half_range);
    z.output_half_range = f(t.number("output_half_range", "1", 0.01, 100, "half width of the dK universe"));
    z.output_sigma = crossing_half_sigma(z.output_half_range);
    z.output_limit_V = f(t.number("output_limit_V", "V", 0.01, 5, "|u| limit beyond the dead band"));
    z.derivative_on_measurement =
        t.boolean("derivative_on_measurement", "D increment on the slip instead of the error");
    z.tables_use_target_minus_slip =
        t.boolean("tables_use_target_minus_slip", "feed the rule tables e = target - slip (their convention)");
    t.finish();
  }
  {
    auto t = root.section("pid");
    auto& p = c.pid;
    p.kp = tunable(t, ParamId::kPidKp);
    p.ki = tunable(t, ParamId::kPidKi);
    p.kd = tunable(t, ParamId::kPidKd);
    p.output_limit_V = f(t.number("output_limit_V", "V", 0.01, 5, "|u| limit beyond the dead band"));
    t.finish();
  }
  root.finish();
  return c;
}

}  // namespace hil::ecu
