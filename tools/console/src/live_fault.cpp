#include "hil/console/live_fault.hpp"

#include <algorithm>
#include <cctype>
#include <fstream>
#include <sstream>

#include <toml++/toml.h>

#include "hil/runtime/control_socket.hpp"
#include "hil/runtime/toml_reader.hpp"

namespace hil::console {
namespace {

namespace fs = std::filesystem;

// KEY=VALUE -> a TOML line; a value that is not a TOML number, boolean, string or array is quoted.
std::string toml_line(const std::string& arg) {
  const auto eq = arg.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw runtime::ConfigError("\"" + arg + "\" is not KEY=VALUE (e.g. kind=stop)");
  }
  const std::string key = arg.substr(0, eq), value = arg.substr(eq + 1);
  for (const char c : key) {
    if (std::isalnum(static_cast<unsigned char>(c)) == 0 && c != '_') {
      throw runtime::ConfigError("\"" + key + "\" is not a key");
    }
  }
  // (0x... is an id, which the fault tables take as a string.)
  const bool hex = value.rfind("0x", 0) == 0 || value.rfind("0X", 0) == 0;
  const bool literal =
      !hex && (value == "true" || value == "false" || (!value.empty() && (value[0] == '"' || value[0] == '[')) ||
               (!value.empty() && (std::isdigit(static_cast<unsigned char>(value[0])) != 0 || value[0] == '-' ||
                                   value[0] == '+' || value[0] == '.')));
  if (literal) return key + " = " + value + "\n";
  std::string quoted = "\"";
  for (const char c : value) {
    if (c == '"' || c == '\\') quoted += '\\';
    quoted += c;
  }
  return key + " = " + quoted + "\"\n";
}

}  // namespace

std::string fault_table(const std::vector<std::string>& key_values) {
  std::string toml = "[[faults]]\n";
  bool has_start = false;
  for (const auto& k : key_values) {
    toml += toml_line(k);
    has_start = has_start || k.rfind("start_s=", 0) == 0;
  }
  if (!has_start) toml += "start_s = 0.0\n";
  (void)runtime::TomlReader::parse(toml, "live fault");  // a syntax error here, not in the gateway
  return toml;
}

CatalogueFault catalogue_fault(const fs::path& file) {
  toml::table root;
  try {
    root = toml::parse_file(file.string());
  } catch (const toml::parse_error& e) {
    throw runtime::ConfigError(file.string() + ": " + std::string(e.description()));
  }
  const auto* faults = root["faults"].as_array();
  if (faults == nullptr || faults->empty() || !faults->front().is_table()) {
    throw runtime::ConfigError(file.string() + ": no [[faults]] table");
  }
  toml::table t = *faults->front().as_table();
  t.insert_or_assign("start_s", 0.0);  // now
  std::ostringstream s;
  s << "[[faults]]\n" << t << "\n";
  CatalogueFault c;
  c.name = file.stem().string();
  c.description = root["description"].value_or(std::string{});
  c.table = s.str();
  return c;
}

std::vector<CatalogueFault> fault_catalogue(const fs::path& dir) {
  std::vector<CatalogueFault> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (e.path().extension() != ".toml") continue;
    try {
      out.push_back(catalogue_fault(e.path()));
    } catch (const runtime::ConfigError&) {
      // a case without a live-injectable fault table: not part of the catalogue
    }
  }
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.name < b.name; });
  return out;
}

FaultAnswer send_live_fault(const fs::path& run_folder, const std::string& table, double timeout_s) {
  const fs::path control = run_folder / "fault.control";
  std::ifstream in(control);
  std::string socket_path;
  if (!in || !std::getline(in, socket_path) || socket_path.empty()) {
    return {3, "no live faults for " + run_folder.string() + " (" + control.string() +
                   " missing): is a `hil run` running there?"};
  }
  const auto a = runtime::control_request(socket_path, table, timeout_s, "hil run");
  return {a.code, a.text};
}

}  // namespace hil::console
