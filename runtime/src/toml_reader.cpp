#include "hil/runtime/toml_reader.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

#include <toml++/toml.h>

namespace hil::runtime {
namespace {

std::string fmt_number(double v) {
  std::ostringstream s;
  s.precision(10);
  s << v;
  return s.str();
}

std::string describe(const toml::node& n) {
  std::ostringstream s;
  switch (n.type()) {
    case toml::node_type::string:
      s << "string \"" << *n.value<std::string>() << "\"";
      break;
    case toml::node_type::integer:
      s << "integer " << *n.value<std::int64_t>();
      break;
    case toml::node_type::floating_point:
      s << "number " << *n.value<double>();
      break;
    case toml::node_type::boolean:
      s << "boolean " << (*n.value<bool>() ? "true" : "false");
      break;
    case toml::node_type::table:
      s << "a table";
      break;
    case toml::node_type::array:
      s << "an array";
      break;
    default:
      s << "a date/time";
      break;
  }
  return s.str();
}

}  // namespace

namespace {
std::filesystem::path& host_config_dir() {
  static std::filesystem::path p;
  return p;
}
}  // namespace

std::filesystem::path default_config_dir() {
  if (const char* env = std::getenv("HIL_CONFIG_DIR"); env != nullptr && *env != '\0') return env;
  if (!host_config_dir().empty()) return host_config_dir();
  return std::filesystem::path(HIL_SOURCE_DIR) / "config";
}

void use_config_dir(const std::filesystem::path& dir) { host_config_dir() = dir; }

std::string file_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path.string() + ": cannot be read (" + std::strerror(errno) + ")");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TomlReader::TomlReader(std::shared_ptr<const toml::table> root, const toml::table* table,
                       std::shared_ptr<const std::filesystem::path> path, std::string prefix,
                       std::vector<ParamDoc>* docs)
    : root_(std::move(root)), table_(table), path_(std::move(path)), prefix_(std::move(prefix)), docs_(docs) {}

TomlReader::~TomlReader() = default;
TomlReader::TomlReader(TomlReader&&) noexcept = default;

TomlReader TomlReader::open(const std::filesystem::path& path, std::vector<ParamDoc>* docs,
                            const std::vector<std::pair<std::string, double>>* overrides) {
  auto p = std::make_shared<const std::filesystem::path>(path);
  if (!std::filesystem::exists(path)) throw ConfigError(path.string() + ": no such file");
  try {
    auto parsed = toml::parse_file(path.string());
    // Overrides "section.key" = number replace existing numbers only (typos are errors).
    for (const auto& [dotted, value] : overrides ? *overrides : std::vector<std::pair<std::string, double>>{}) {
      const auto dot = dotted.rfind('.');
      toml::table* t = &parsed;
      if (dot != std::string::npos) {
        t = parsed.at_path(dotted.substr(0, dot)).as_table();
      }
      const std::string key = dot == std::string::npos ? dotted : dotted.substr(dot + 1);
      if (t == nullptr || !t->contains(key) || !(t->get(key)->is_number())) {
        throw ConfigError(path.string() + ": override " + dotted + ": no such numeric key");
      }
      t->insert_or_assign(key, value);
    }
    auto root = std::make_shared<const toml::table>(std::move(parsed));
    const toml::table* t = root.get();
    return TomlReader(std::move(root), t, std::move(p), "", docs);
  } catch (const toml::parse_error& e) {
    std::ostringstream s;
    s << path.string() << ":" << e.source().begin.line << ":" << e.source().begin.column
      << ": TOML syntax error: " << e.description();
    throw ConfigError(s.str());
  }
}

namespace {

void merge_over(toml::table& base, const toml::table& top) {
  for (const auto& [key, node] : top) {
    auto* below = base.get(key);
    if (below != nullptr && below->is_table() && node.is_table()) {
      merge_over(*below->as_table(), *node.as_table());
    } else {
      base.insert_or_assign(key, node);
    }
  }
}

toml::table parse_layered_one(const std::filesystem::path& path) {
  if (!std::filesystem::exists(path)) throw ConfigError(path.string() + ": no such file");
  if (!std::filesystem::is_regular_file(path)) throw ConfigError(path.string() + ": not a file (a base names a file)");
  try {
    return toml::parse_file(path.string());
  } catch (const toml::parse_error& e) {
    std::ostringstream s;
    s << path.string() << ":" << e.source().begin.line << ":" << e.source().begin.column
      << ": TOML syntax error: " << e.description();
    throw ConfigError(s.str());
  }
}

// A file's `base`: relative to the folder of the file that names it, else to the bench's config
// folder (so that `base = "scenarios/steady.toml"` serves a file kept anywhere).
std::filesystem::path base_path_of(const std::filesystem::path& file, const std::string& base) {
  const std::filesystem::path b(base);
  auto next_to = (file.parent_path() / b).lexically_normal();
  if (b.is_absolute() || std::filesystem::exists(next_to)) return next_to;
  auto in_config = (default_config_dir() / b).lexically_normal();
  if (std::filesystem::exists(in_config)) return in_config;
  throw ConfigError(file.string() + ": base = \"" + base +
                    "\": no such file, neither relative to this file's folder (" +
                    std::filesystem::absolute(next_to).lexically_normal().string() +
                    ") nor to the bench's config folder (" + in_config.string() + "; HIL_CONFIG_DIR sets it)");
}

toml::table parse_layered(const std::filesystem::path& path, int depth) {
  toml::table t = parse_layered_one(path);
  const auto* base = t.get("base");
  if (base == nullptr) return t;
  if (!base->is_string()) throw ConfigError(path.string() + ": base: expected a file name (a string)");
  if (depth >= 8) throw ConfigError(path.string() + ": base: files based on each other more than 8 deep (a cycle?)");
  const auto base_path = base_path_of(path, base->as_string()->get());
  toml::table merged = parse_layered(base_path, depth + 1);
  t.erase("base");
  merge_over(merged, t);
  return merged;
}

}  // namespace

std::filesystem::path resolve_base(const std::filesystem::path& file, const std::string& base) {
  return base_path_of(file, base);
}

std::vector<std::filesystem::path> layered_files(const std::filesystem::path& path) {
  std::vector<std::filesystem::path> out{path};
  for (int depth = 0; depth < 8; ++depth) {
    const toml::table t = parse_layered_one(out.back());
    const auto* base = t.get("base");
    if (base == nullptr || !base->is_string()) break;
    out.push_back(base_path_of(out.back(), base->as_string()->get()));
  }
  return out;
}

TomlReader TomlReader::open_layered(const std::filesystem::path& path, std::vector<ParamDoc>* docs) {
  auto root = std::make_shared<const toml::table>(parse_layered(path, 0));
  const toml::table* t = root.get();
  return TomlReader(std::move(root), t, std::make_shared<const std::filesystem::path>(path), "", docs);
}

TomlReader TomlReader::parse(std::string_view text, const std::string& name) {
  auto p = std::make_shared<const std::filesystem::path>(name);
  try {
    auto root = std::make_shared<const toml::table>(toml::parse(text, name));
    const toml::table* t = root.get();
    return TomlReader(std::move(root), t, std::move(p), "", nullptr);
  } catch (const toml::parse_error& e) {
    std::ostringstream s;
    s << name << ":" << e.source().begin.line << ":" << e.source().begin.column
      << ": TOML syntax error: " << e.description();
    throw ConfigError(s.str());
  }
}

std::string TomlReader::where(const std::string& key) const {
  return path_->string() + ": " + (prefix_.empty() ? "" : "[" + prefix_ + "] ") + key;
}

bool TomlReader::has(const std::string& key) const { return table_->contains(key); }

std::vector<std::string> TomlReader::keys() const {
  std::vector<std::pair<toml::source_position, std::string>> k;
  for (const auto& [key, node] : *table_) k.emplace_back(node.source().begin, std::string(key.str()));
  std::sort(k.begin(), k.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<std::string> out;
  out.reserve(k.size());
  for (auto& e : k) out.push_back(std::move(e.second));
  return out;
}

const void* TomlReader::node(const std::string& key) const {
  const toml::node* n = table_->get(key);
  if (n == nullptr) throw ConfigError(where(key) + ": missing key");
  return n;
}

TomlReader TomlReader::section(const std::string& name) {
  const auto* n = static_cast<const toml::node*>(node(name));
  if (!n->is_table()) throw ConfigError(where(name) + ": expected a table, got " + describe(*n));
  read_.push_back(name);
  return TomlReader(root_, n->as_table(), path_, prefix_.empty() ? name : prefix_ + "." + name, docs_);
}

double TomlReader::number(const std::string& key, const std::string& unit, double min, double max,
                          const std::string& description) {
  const auto* n = static_cast<const toml::node*>(node(key));
  read_.push_back(key);
  double v = 0.0;
  if (n->is_floating_point()) {
    v = *n->value<double>();
  } else if (n->is_integer()) {
    v = static_cast<double>(*n->value<std::int64_t>());
  } else {
    throw ConfigError(where(key) + ": expected a number in " + unit + " (" + description + "), got " + describe(*n));
  }
  if (!std::isfinite(v) || v < min || v > max) {
    throw ConfigError(where(key) + " = " + fmt_number(v) + " is out of range [" + fmt_number(min) + ", " +
                      fmt_number(max) + "] " + unit + " (" + description + ")");
  }
  if (docs_ != nullptr) {
    docs_->push_back({prefix_.empty() ? key : prefix_ + "." + key, unit, min, max, v, description});
  }
  return v;
}

std::int64_t TomlReader::integer(const std::string& key, std::int64_t min, std::int64_t max,
                                 const std::string& description) {
  const auto* n = static_cast<const toml::node*>(node(key));
  read_.push_back(key);
  if (!n->is_integer()) {
    throw ConfigError(where(key) + ": expected an integer (" + description + "), got " + describe(*n));
  }
  const auto v = *n->value<std::int64_t>();
  if (v < min || v > max) {
    throw ConfigError(where(key) + " = " + std::to_string(v) + " is out of range [" + std::to_string(min) + ", " +
                      std::to_string(max) + "] (" + description + ")");
  }
  if (docs_ != nullptr) {
    docs_->push_back({prefix_.empty() ? key : prefix_ + "." + key, "1", static_cast<double>(min),
                      static_cast<double>(max), static_cast<double>(v), description});
  }
  return v;
}

bool TomlReader::boolean(const std::string& key, const std::string& description) {
  const auto* n = static_cast<const toml::node*>(node(key));
  read_.push_back(key);
  if (!n->is_boolean()) {
    throw ConfigError(where(key) + ": expected true or false (" + description + "), got " + describe(*n));
  }
  return *n->value<bool>();
}

std::string TomlReader::any_string(const std::string& key, const std::string& description) {
  const auto* n = static_cast<const toml::node*>(node(key));
  read_.push_back(key);
  if (!n->is_string()) {
    throw ConfigError(where(key) + ": expected a string (" + description + "), got " + describe(*n));
  }
  return *n->value<std::string>();
}

std::string TomlReader::string(const std::string& key, const std::vector<std::string>& allowed,
                               const std::string& description) {
  std::string v = any_string(key, description);
  if (std::find(allowed.begin(), allowed.end(), v) == allowed.end()) {
    std::string list;
    for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
    throw ConfigError(where(key) + " = \"" + v + "\" is not one of: " + list);
  }
  return v;
}

std::vector<TomlReader> TomlReader::tables(const std::string& name) {
  std::vector<TomlReader> out;
  if (!has(name)) return out;
  const auto* n = static_cast<const toml::node*>(node(name));
  read_.push_back(name);
  const toml::array* a = n->as_array();
  if (a == nullptr) {
    throw ConfigError(where(name) + ": expected an array of tables [[" + name + "]], got " + describe(*n));
  }
  std::size_t i = 0;
  for (const toml::node& e : *a) {
    ++i;
    const std::string prefix = (prefix_.empty() ? name : prefix_ + "." + name) + "[" + std::to_string(i) + "]";
    if (!e.is_table()) throw ConfigError(path_->string() + ": " + prefix + ": expected a table, got " + describe(e));
    out.push_back(TomlReader(root_, e.as_table(), path_, prefix, docs_));
  }
  return out;
}

std::vector<std::string> TomlReader::strings(const std::string& key, const std::string& description) {
  std::vector<std::string> out;
  if (!has(key)) return out;
  const auto* n = static_cast<const toml::node*>(node(key));
  read_.push_back(key);
  const toml::array* a = n->as_array();
  if (a == nullptr) {
    throw ConfigError(where(key) + ": expected an array of strings (" + description + "), got " + describe(*n));
  }
  for (const toml::node& e : *a) {
    if (!e.is_string()) {
      throw ConfigError(where(key) + ": expected an array of strings (" + description + "), got an element " +
                        describe(e));
    }
    out.push_back(*e.value<std::string>());
  }
  return out;
}

std::vector<double> TomlReader::numbers(const std::string& key, const std::string& unit,
                                        const std::string& description) {
  const auto* n = static_cast<const toml::node*>(node(key));
  read_.push_back(key);
  const toml::array* a = n->as_array();
  if (a == nullptr || a->empty()) {
    throw ConfigError(where(key) + ": expected a non-empty array of numbers in " + unit + " (" + description +
                      "), got " + describe(*n));
  }
  std::vector<double> out;
  for (const toml::node& e : *a) {
    double v = 0.0;
    if (e.is_floating_point()) {
      v = *e.value<double>();
    } else if (e.is_integer()) {
      v = static_cast<double>(*e.value<std::int64_t>());
    } else {
      throw ConfigError(where(key) + ": expected an array of numbers in " + unit + " (" + description +
                        "), got an element " + describe(e));
    }
    if (!std::isfinite(v)) throw ConfigError(where(key) + ": " + fmt_number(v) + " is not a finite number");
    out.push_back(v);
  }
  return out;
}

void TomlReader::finish() const {
  for (const auto& [k, v] : *table_) {
    const std::string key(k.str());
    if (std::find(read_.begin(), read_.end(), key) == read_.end()) {
      throw ConfigError(where(key) + ": unknown key");
    }
  }
}

}  // namespace hil::runtime
