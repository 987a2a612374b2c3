#include "hil/plant/scenario.hpp"

#include <cmath>
#include <limits>

#include "hil/runtime/csv.hpp"
#include "hil/runtime/toml_reader.hpp"

namespace hil::plant {

using runtime::ConfigError;
using runtime::TomlReader;

namespace {

struct Range {
  const char* unit;
  double min, max;
};

SignalSpec read_signal(TomlReader t, const Range& r, const std::filesystem::path& base_dir) {
  using Kind = SignalSpec::Kind;
  SignalSpec s;
  (void)t.string("unit", {r.unit}, std::string("unit of this signal (") + r.unit + ")");  // checked only
  const std::string kind = t.string("kind", {"constant", "step", "ramp", "pulse", "table"}, "signal shape");
  const auto value = [&](const char* key, const char* what) { return t.number(key, r.unit, r.min, r.max, what); };
  const double time_max = 1e6;
  if (kind == "constant") {
    s.kind = Kind::kConstant;
    s.value = value("value", "constant value");
  } else if (kind == "step") {
    s.kind = Kind::kStep;
    s.initial = value("initial", "value before the step");
    s.final_value = value("final", "value after the step");
    s.time_s = t.number("time_s", "s", 0, time_max, "time of the step");
    s.edge_s = t.number("edge_s", "s", 0, 100, "duration of the edge (0 = true step)");
  } else if (kind == "ramp") {
    s.kind = Kind::kRamp;
    s.initial = value("initial", "value before the ramp");
    s.final_value = value("final", "value after the ramp");
    s.start_s = t.number("start_s", "s", 0, time_max, "ramp start");
    s.end_s = t.number("end_s", "s", 0, time_max, "ramp end");
    if (s.end_s <= s.start_s) {
      throw ConfigError(t.where("end_s") + " = " + std::to_string(s.end_s) + " s must be after start_s");
    }
  } else if (kind == "pulse") {
    s.kind = Kind::kPulse;
    s.base = value("base", "value outside the pulses");
    s.amplitude = t.number("amplitude", r.unit, -(r.max - r.min), r.max - r.min, "pulse amplitude, added to base");
    s.period_s = t.number("period_s", "s", 1e-3, time_max, "pulse period");
    s.duty = t.number("duty", "1", 0.001, 0.999, "fraction of the period the pulse is on");
    s.phase_delay_s = t.number("phase_delay_s", "s", 0, time_max, "time of the first rising edge");
    s.edge_s = t.number("edge_s", "s", 0, time_max, "duration of each edge (0 = true step)");
    if (s.base + s.amplitude < r.min || s.base + s.amplitude > r.max) {
      throw ConfigError(t.where("amplitude") + ": base + amplitude = " + std::to_string(s.base + s.amplitude) + " " +
                        r.unit + " is out of range");
    }
    const double shortest = std::min(s.duty, 1.0 - s.duty) * s.period_s;
    if (s.edge_s >= shortest) {
      throw ConfigError(t.where("edge_s") + " = " + std::to_string(s.edge_s) +
                        " s must be shorter than the on and off phases (" + std::to_string(shortest) + " s)");
    }
  } else {
    s.kind = Kind::kTable;
    const std::string file = t.any_string("file", "CSV file, relative to the scenario file");
    const std::string column = t.any_string("column", "CSV column holding the values");
    const std::string interp = t.string("interpolation", {"linear", "previous"}, "between table points");
    s.interpolation = interp == "linear" ? SignalSpec::Interpolation::kLinear : SignalSpec::Interpolation::kPrevious;
    s.table_file = base_dir / file;
    runtime::read_csv_series(s.table_file, column, s.table_t_s, s.table_value);
    for (std::size_t i = 0; i < s.table_value.size(); ++i) {
      if (s.table_value[i] < r.min || s.table_value[i] > r.max) {
        throw ConfigError((base_dir / file).string() + ": row " + std::to_string(i + 1) + ": " + column + " = " +
                          std::to_string(s.table_value[i]) + " " + r.unit + " is out of range [" +
                          std::to_string(r.min) + ", " + std::to_string(r.max) + "]");
      }
    }
  }
  if (t.has("random")) {
    auto rnd = t.section("random");
    s.random_std_dev = rnd.number("std_dev", r.unit, 0, r.max - r.min, "standard deviation of the random variation");
    s.random_spacing_s = rnd.number("spacing_s", "s", 1e-3, 1e4, "time between independent random samples");
    s.random_seed =
        static_cast<std::uint64_t>(rnd.integer("seed", 0, std::numeric_limits<std::int64_t>::max(), "random seed"));
    rnd.finish();
  }
  t.finish();
  return s;
}

}  // namespace

namespace {

Scenario load_scenario_at_depth(const std::filesystem::path& path, int depth) {
  TomlReader root = TomlReader::open(path);
  Scenario s;
  const auto dir = path.parent_path();
  bool have_base = false;
  if (root.has("base")) {
    const std::filesystem::path base = runtime::resolve_base(
        path, root.any_string("base", "the scenario this one is based on (relative to this file)"));
    if (depth >= 8) {
      throw ConfigError(root.where("base") + ": scenarios based on each other more than 8 deep (a cycle?)");
    }
    s = load_scenario_at_depth(base, depth + 1);
    s.base = base;
    have_base = true;
  }
  s.name = path.stem().string();
  s.path = path;
  if (!have_base || root.has("description")) s.description = root.any_string("description", "what this scenario is");
  if (!have_base || root.has("duration_s")) s.duration_s = root.number("duration_s", "s", 1e-3, 1e6, "run duration");
  if (!have_base || root.has("soil_specific_resistance")) {
    s.soil_k = read_signal(root.section("soil_specific_resistance"), Range{"N/m^2", 0.0, 200000.0}, dir);
  }
  if (!have_base || root.has("target_slip")) {
    s.target_slip = read_signal(root.section("target_slip"), Range{"1", 0.0, 0.9}, dir);
  }
  if (!have_base) {
    s.cone_index.kind = SignalSpec::Kind::kConstant;
    s.cone_index.value = 1.0;
  }
  if (root.has("cone_index")) {
    s.cone_index = read_signal(root.section("cone_index"), Range{"1", 0.2, 5.0}, dir);
    const Signal probe(s.cone_index, s.duration_s);
    if (probe.value(0.0) != 1.0) {
      throw ConfigError(root.where("cone_index") +
                        ": the factor must be 1 at t = 0 (the operating point is set on the "
                        "calibrated soil); it is " +
                        std::to_string(probe.value(0.0)));
    }
  }
  for (auto& f : bridge::read_faults(root, s.duration_s)) s.faults.push_back(std::move(f));
  for (const auto& f : s.faults) {
    if (f.start_ns > std::llround(s.duration_s * 1e9)) {
      throw ConfigError(path.string() + ": [[faults]] " + f.label + " starts after the end of the run (" +
                        std::to_string(s.duration_s) + " s)");
    }
  }
  // A test case's own tables (hil test reads them).
  for (const char* k : kTestCaseTables) root.skip(k);
  root.finish();
  return s;
}

}  // namespace

std::filesystem::path scenario_path(const std::filesystem::path& name_or_path) {
  // A bare name (no folder, no .toml) is a scenario of the config folder, as a profile's is.
  if (!name_or_path.has_parent_path() && name_or_path.extension() != ".toml" &&
      !std::filesystem::exists(name_or_path)) {
    return runtime::default_config_dir() / "scenarios" / (name_or_path.string() + ".toml");
  }
  return name_or_path;
}

Scenario load_scenario(const std::filesystem::path& path) { return load_scenario_at_depth(scenario_path(path), 0); }

std::vector<std::filesystem::path> scenario_data_files(const Scenario& s) {
  std::vector<std::filesystem::path> files;
  for (const auto* spec : {&s.soil_k, &s.target_slip, &s.cone_index}) {
    if (spec->kind == SignalSpec::Kind::kTable) files.push_back(spec->table_file);
  }
  return files;
}

}  // namespace hil::plant
