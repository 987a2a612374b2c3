#include "hil/tools/suite.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "hil/plant/scenario.hpp"
#include "hil/runtime/toml_reader.hpp"
#include "hil/tools/paper_config.hpp"

namespace hil::tools {

namespace fs = std::filesystem;
using runtime::ConfigError;
using runtime::TomlReader;

namespace {

constexpr const char* kManifest = "MANIFEST";

bool id_safe(const std::string& s) {
  return !s.empty() && std::all_of(s.begin(), s.end(),
                                   [](char c) { return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_'; });
}

fs::path in_suite(const TomlReader& t, const fs::path& dir, const std::string& key, const std::string& value) {
  fs::path p = (dir / value).lexically_normal();
  const auto rel = p.lexically_relative(dir);
  if (rel.empty() || *rel.begin() == "..") {
    throw ConfigError(t.where(key) + " = " + value + ": a suite reads only files inside its own folder (" +
                      dir.string() + "): copy it there");
  }
  return p;
}

void read_kpi_table(TomlReader& t, KpiValues& v, double max, const std::string& what) {
  for (int k = 0; k < kKpiCount; ++k) {
    const std::string key(kpi_info(k).key);
    if (t.has(key)) v[static_cast<std::size_t>(k)] = t.number(key, std::string(kpi_info(k).unit), 0, max, what + key);
  }
  t.finish();
}

}  // namespace

namespace {
void fnv1a(std::uint64_t& h, const char* data, std::size_t n) noexcept {
  for (std::size_t i = 0; i < n; ++i) {
    h ^= static_cast<unsigned char>(data[i]);
    h *= 0x100000001b3ULL;
  }
}
std::string hex(std::uint64_t h) {
  char out[24];
  std::snprintf(out, sizeof out, "%016llx", static_cast<unsigned long long>(h));
  return out;
}
constexpr std::uint64_t kFnvOffset = 0xcbf29ce484222325ULL;
}  // namespace

std::string file_fingerprint(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw ConfigError(p.string() + ": cannot be read (" + std::strerror(errno) + ")");
  std::uint64_t h = kFnvOffset;
  char buf[65536];
  while (in) {
    in.read(buf, sizeof buf);
    fnv1a(h, buf, static_cast<std::size_t>(in.gcount()));
  }
  return hex(h);
}

std::string bytes_fingerprint(std::string_view bytes) {
  std::uint64_t h = kFnvOffset;
  fnv1a(h, bytes.data(), bytes.size());
  return hex(h);
}

const Suite::Split& Suite::split(const std::string& which) const {
  if (which == "dev") return dev;
  if (which == "test") return test;
  throw ConfigError("split " + which + ": expected dev or test");
}

Suite load_suite(const fs::path& given, bool verify_manifest) {
  Suite s;
  s.file = fs::is_directory(given) ? given / "suite.toml" : given;
  s.file = fs::absolute(s.file).lexically_normal();
  s.dir = s.file.parent_path();
  if (!fs::exists(s.file)) {
    throw ConfigError(given.string() + ": not a benchmark suite (no suite.toml; config/benchmark/v1 is one)");
  }
  std::set<fs::path> files{s.file};
  const auto add_layered = [&](const fs::path& p) {
    for (const auto& f : runtime::layered_files(p)) files.insert(f);
  };
  TomlReader root = TomlReader::open(s.file);
  s.name = root.any_string("name", "the suite's name");
  s.version = static_cast<int>(root.integer("version", 1, 1000, "the suite's version (its folder is vN)"));
  s.description = root.any_string("description", "what the suite is");
  s.plant_config = in_suite(root, s.dir, "plant_config", root.any_string("plant_config", "the plant's parameters"));
  files.insert(s.plant_config);
  {
    auto sp = root.section("splits");
    for (auto [name, split] : {std::pair{"dev", &s.dev}, std::pair{"test", &s.test}}) {
      auto t = sp.section(name);
      split->first = static_cast<std::uint64_t>(t.integer("first", 0, std::int64_t{1} << 53, "the split's first seed"));
      split->count = static_cast<std::uint64_t>(t.integer("count", 1, 100000, "the split's seeds"));
      t.finish();
    }
    sp.finish();
    if (s.dev.first < s.test.first + s.test.count && s.test.first < s.dev.first + s.dev.count) {
      throw ConfigError(sp.where("test") + ": the dev and test seeds overlap: a score on seeds tuned on says nothing");
    }
  }
  {
    auto t = root.section("reference");
    s.reference.label = t.any_string("label", "the reference row's label (its score is 100)");
    if (!id_safe(s.reference.label)) throw ConfigError(t.where("label") + ": lower-case letters, digits and _ only");
    s.reference.controller = row_controller(t, s.file);
    s.reference.ecu_config = in_suite(t, s.dir, "ecu_config", t.any_string("ecu_config", "the reference's ECU file"));
    t.finish();
    files.insert(s.reference.ecu_config);
  }
  {
    auto t = root.section("metrics");
    s.metrics = read_metrics_settings(t);
    t.finish();
  }
  {
    auto sc = root.section("score");
    {
      auto t = sc.section("weights");
      read_kpi_table(t, s.weights, 100, "weight of ");
    }
    {
      auto t = sc.section("floors");
      read_kpi_table(t, s.floors, 1e9, "floor of ");
    }
    s.kpi_score_min = sc.number("kpi_score_min", "1", 0, 100, "lowest score one KPI can give (100: as the reference)");
    s.kpi_score_max = sc.number("kpi_score_max", "1", 100, 1e6, "highest score one KPI can give");
    sc.finish();
    for (int k = 0; k < kKpiCount; ++k) {
      if (s.weights[static_cast<std::size_t>(k)] > 0 && !(s.floors[static_cast<std::size_t>(k)] > 0)) {
        throw ConfigError(sc.where("floors") + ": " + std::string(kpi_info(k).key) +
                          " has a weight and needs a floor > 0 (a KPI of 0 would divide by zero)");
      }
    }
  }
  {
    auto fam = root.section("families");
    for (const auto& key : fam.keys()) {
      if (!id_safe(key)) throw ConfigError(fam.where(key) + ": a family name: lower-case letters, digits and _ only");
      auto t = fam.section(key);
      Suite::Family f;
      f.key = key;
      f.title = t.any_string("title", "the family's title");
      f.reason = t.any_string("reason", "why the family is in the suite");
      f.weight = t.number("weight", "1", 0, 100, "the family's weight in the overall score");
      f.weights = s.weights;
      if (t.has("weights")) {
        auto w = t.section("weights");
        read_kpi_table(w, f.weights, 100, "the family's weight of ");
      }
      const auto scenarios = t.strings("scenarios", "the family's scenario files");
      const auto profiles = t.strings("profiles", "the bench profiles its scenarios run on");
      if (scenarios.empty()) throw ConfigError(t.where("scenarios") + ": no scenario");
      if (profiles.empty()) throw ConfigError(t.where("profiles") + ": no profile");
      for (const auto& sp : scenarios) {
        for (const auto& pp : profiles) {
          Suite::Run r;
          r.scenario = in_suite(t, s.dir, "scenarios", sp);
          r.profile = in_suite(t, s.dir, "profiles", pp);
          r.key = key + "-" + r.scenario.stem().string();
          if (profiles.size() > 1) r.key += "-" + r.profile.stem().string();
          for (char& c : r.key) c = c == '_' ? '-' : c;
          const auto scenario = plant::load_scenario(r.scenario);
          files.insert(scenario.path);
          if (!scenario.base.empty()) files.insert(scenario.base);
          for (const auto& d : plant::scenario_data_files(scenario)) files.insert(d);
          add_layered(r.profile);
          f.runs.push_back(std::move(r));
        }
      }
      t.finish();
      s.families.push_back(std::move(f));
    }
    fam.finish();
    if (s.families.empty()) throw ConfigError(root.where("families") + ": no family");
  }
  root.finish();
  {
    // The reference's tractor file (its calibration) is part of the suite too.
    TomlReader e = TomlReader::open(s.reference.ecu_config);
    auto cal = e.section("calibration");
    files.insert(
        (s.reference.ecu_config.parent_path() / cal.any_string("tractor", "nominal tractor")).lexically_normal());
  }
  for (const auto& f : files) {
    const auto rel = f.lexically_relative(s.dir);
    if (rel.empty() || *rel.begin() == "..") {
      throw ConfigError(f.string() + ": read by the suite " + s.file.string() +
                        " but outside its folder (a base or table file): copy it into the suite");
    }
  }
  s.files.assign(files.begin(), files.end());
  if (!verify_manifest) return s;
  std::ifstream in(s.dir / kManifest);
  if (!in) {
    throw ConfigError((s.dir / kManifest).string() +
                      ": missing: a suite is released with the fingerprints of its files (hil score manifest " +
                      s.dir.string() + " writes them)");
  }
  std::map<std::string, std::string> listed;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    std::string fp, rel;
    ls >> fp >> std::ws;
    std::getline(ls, rel);
    listed[rel] = fp;
  }
  for (const auto& f : s.files) {
    const auto rel = f.lexically_relative(s.dir).generic_string();
    const auto it = listed.find(rel);
    if (it == listed.end()) {
      throw ConfigError(s.file.string() + ": reads " + rel + ", which its MANIFEST does not list: a released suite " +
                        "never changes; put changes in a new version (config/benchmark/v" +
                        std::to_string(s.version + 1) + ")");
    }
    if (it->second != file_fingerprint(f)) {
      throw ConfigError(f.string() + ": changed since suite v" + std::to_string(s.version) +
                        " was released (MANIFEST fingerprint " + it->second + ", now " + file_fingerprint(f) +
                        "): a released suite never changes; put changes in a new version (config/benchmark/v" +
                        std::to_string(s.version + 1) + ")");
    }
  }
  return s;
}

std::string suite_manifest(const Suite& s) {
  std::string out = "# " + s.name + " v" + std::to_string(s.version) +
                    ": the fingerprint (FNV-1a 64) of every file the suite reads. Checked at every load:\n"
                    "# a released suite never changes (docs/benchmark.md).\n";
  for (const auto& f : s.files) out += file_fingerprint(f) + "  " + f.lexically_relative(s.dir).generic_string() + "\n";
  return out;
}

}  // namespace hil::tools
