// The slip-control benchmark's suite (config/benchmark/vN/suite.toml, docs/benchmark.md):
// families of scenarios on bench profiles, each with its reason; the seeds of its two splits
// (dev for tuning, test for the reported score); the reference controller (= 100); the KPIs'
// weights and floors. A released suite never changes: its MANIFEST holds the fingerprint of every
// file it reads, checked at every load (a new version is a new folder).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "hil/tools/kpis.hpp"
#include "hil/tools/metrics.hpp"

namespace hil::tools {

struct Suite {
  std::filesystem::path dir, file;
  std::string name, description;
  int version = 0;
  std::filesystem::path plant_config;
  struct Split {
    std::uint64_t first = 1, count = 1;
  };
  Split dev, test;
  struct Reference {
    std::string label, controller;
    std::filesystem::path ecu_config;
  } reference;
  MetricsSettings metrics;
  KpiValues weights{}, floors{};                       // the defaults of every family
  double kpi_score_min = 50.0, kpi_score_max = 200.0;  // a KPI's score is clipped to these
  struct Run {
    std::string key;  // family-scenario[-profile]: part of the run ids
    std::filesystem::path scenario, profile;
  };
  struct Family {
    std::string key, title, reason;
    double weight = 1.0;
    KpiValues weights{};    // the suite's, with the family's own where it gives them
    std::vector<Run> runs;  // its scenarios x its profiles
  };
  std::vector<Family> families;
  std::vector<std::filesystem::path> files;  // every file it reads (the manifest's)
  [[nodiscard]] const Split& split(const std::string& which) const;
};

// `path`: a suite folder or its suite.toml. Checks every file against the MANIFEST (ConfigError
// naming the file that changed). `verify_manifest` false: only to write a new version's manifest.
[[nodiscard]] Suite load_suite(const std::filesystem::path& path, bool verify_manifest = true);

// The MANIFEST text of a suite (its files' fingerprints); `hil score manifest` writes it.
[[nodiscard]] std::string suite_manifest(const Suite& s);

// FNV-1a 64 of a file's bytes, as 16 hex digits (a fingerprint, not a security measure).
[[nodiscard]] std::string file_fingerprint(const std::filesystem::path& p);
// The same of bytes in memory (file_fingerprint(p) == bytes_fingerprint(p's bytes)).
[[nodiscard]] std::string bytes_fingerprint(std::string_view bytes);

}  // namespace hil::tools
