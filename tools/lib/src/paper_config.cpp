#include "hil/tools/paper_config.hpp"

#include <cmath>
#include <limits>

#include "hil/ecu/controller_abi.hpp"
#include "hil/runtime/toml_reader.hpp"

namespace hil::tools {

using runtime::TomlReader;

namespace {

double paper_value(TomlReader& t, const char* key, const char* unit) {
  const double v = t.number(key, unit, -1, 1e6, "paper's value (-1: not given)");
  return v < 0 ? std::numeric_limits<double>::quiet_NaN() : v;
}

}  // namespace

MetricsSettings read_metrics_settings(TomlReader& t) {
  MetricsSettings m;
  m.band = t.number("settle_band", "1", 1e-4, 0.5, "settling band of the response time");
  m.start_s = t.number("start_s", "s", 0, 1e4, "start of the evaluation");
  m.smoothing_s =
      t.number("settle_smoothing_s", "s", 0, 10, "moving average of the error for response time and overshoot");
  return m;
}

std::string row_controller(runtime::TomlReader& row, const std::filesystem::path& file) {
  const std::string spec =
      row.any_string("controller", "controller of this row: smc | fuzzy-pid | pid | plugin:PATH[#NAME]");
  try {
    return ecu::ControllerType::resolve(spec, file.parent_path()).canonical_spec();
  } catch (const runtime::ConfigError& e) {
    throw runtime::ConfigError(row.where("controller") + ": " + e.what());
  }
}

PaperConfig load_paper_config(const std::filesystem::path& path) {
  TomlReader root = TomlReader::open(path);
  PaperConfig c;
  {
    auto t = root.section("metrics");
    c.metrics = read_metrics_settings(t);
    t.finish();
  }
  {
    auto t = root.section("controllers");
    for (const auto& label : t.keys()) {
      auto r = t.section(label);
      PaperConfig::Row row{label, row_controller(r, path),
                           path.parent_path() / r.any_string("ecu_config", "tuning file, relative to this file")};
      r.finish();
      c.controllers.push_back(std::move(row));
    }
    t.finish();
  }
  {
    auto t = root.section("comparison");
    std::vector<std::string> labels;
    for (const auto& row : c.controllers) labels.push_back(row.label);
    c.compare_a = t.string("a", labels, "the row the paper finds better (its SMC)");
    c.compare_b = t.string("b", labels, "the row it is compared with (its fuzzy PID)");
    t.finish();
  }
  auto paper = root.section("paper");
  {
    auto t = root.section("experiments");
    for (const auto& key : t.keys()) {
      auto e = t.section(key);
      PaperExperiment x;
      x.key = key;
      x.title = e.any_string("title", "title");
      x.figure = e.any_string("figure", "plot file stem");
      x.scenario = path.parent_path() / e.any_string("scenario", "scenario file, relative to this file");
      e.finish();
      if (paper.has(key)) {
        auto pk = paper.section(key);
        for (const auto& label : pk.keys()) {
          auto r = pk.section(label);
          Metrics m{};
          m.mad = paper_value(r, "mad", "1");
          m.variance = paper_value(r, "variance", "1");
          m.max_dev = paper_value(r, "max_dev", "1");
          m.response_time_s = paper_value(r, "response_time_s", "s");
          m.response_time_max_s = m.settling_time_s = m.settling_time_max_s = std::numeric_limits<double>::quiet_NaN();
          m.overshoot = paper_value(r, "overshoot", "1");
          m.overshoot_max = std::numeric_limits<double>::quiet_NaN();
          m.depth_cm_max = paper_value(r, "depth_cm_max", "cm");
          m.depth_cm_min = paper_value(r, "depth_cm_min", "cm");
          m.stroke_cm_max = paper_value(r, "stroke_cm_max", "cm");
          m.stroke_cm_min = paper_value(r, "stroke_cm_min", "cm");
          m.draft_N_max = paper_value(r, "draft_N_max", "N");
          m.draft_N_min = paper_value(r, "draft_N_min", "N");
          r.finish();
          x.paper[label] = m;
        }
        pk.finish();
      }
      c.experiments.push_back(std::move(x));
    }
    t.finish();
  }
  paper.finish();
  root.finish();
  return c;
}

}  // namespace hil::tools
