#include "hil/bridge/controllers.hpp"

#include "hil/runtime/toml_reader.hpp"

namespace hil::bridge {

std::vector<std::string> controller_names() {
  std::vector<std::string> names;
  names.reserve(kControllerNames.size());
  for (const auto& c : kControllerNames) names.emplace_back(c.name);
  return names;
}

db::ControllerId controller_id(std::string_view name) {
  if (const auto id = find_controller(name)) return *id;
  if (name.substr(0, kPluginSpecPrefix.size()) == kPluginSpecPrefix) return db::ControllerId::kPlugin;
  std::string known;
  for (const auto& c : kControllerNames) known += std::string(known.empty() ? "" : ", ") + c.name;
  throw runtime::ConfigError("unknown controller \"" + std::string(name) + "\" (" + known + ", or plugin:PATH[#NAME])");
}

}  // namespace hil::bridge
