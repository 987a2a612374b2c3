// config/paper.toml: the paper's experiments, the controllers compared, metric settings and the
// paper's published values.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "hil/runtime/toml_reader.hpp"
#include "hil/tools/metrics.hpp"

namespace hil::tools {

struct PaperExperiment {
  std::string key;  // "a", "b"
  std::string title;
  std::string figure;  // file stem of the plot
  std::filesystem::path scenario;
  // Paper values per controller label; NaN where the paper gives none.
  std::map<std::string, Metrics> paper;
};

struct PaperConfig {
  MetricsSettings metrics;
  struct Row {
    std::string label, controller;
    std::filesystem::path ecu_config;
  };
  std::vector<Row> controllers;
  std::vector<PaperExperiment> experiments;
  // The paired comparison over seeds: row `a` against row `b` (the paper's claim: a beats b).
  std::string compare_a, compare_b;
};

// A [metrics] table (settle_band, start_s, settle_smoothing_s), as paper.toml and batch files give it.
[[nodiscard]] MetricsSettings read_metrics_settings(runtime::TomlReader& t);

[[nodiscard]] PaperConfig load_paper_config(const std::filesystem::path& path);

// A row's `controller` key: a built-in's name or plugin:PATH[#NAME] (a relative PATH from `file`'s
// folder), resolved and checked now; its canonical spec (an absolute library path).
[[nodiscard]] std::string row_controller(runtime::TomlReader& row, const std::filesystem::path& file);

}  // namespace hil::tools
