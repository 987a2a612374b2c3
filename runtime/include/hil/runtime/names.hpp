// Names a user types for things of the bench (controllers, row labels): `-` and `_` are the same
// letter in them, so `fuzzy_pid` (how tables, run ids and batch labels print it) and `fuzzy-pid`
// (the controller's own name) name one controller everywhere.
#pragma once

#include <string_view>

namespace hil::runtime {

[[nodiscard]] constexpr bool same_name(std::string_view given, std::string_view name) noexcept {
  if (given.size() != name.size()) return false;
  for (std::size_t i = 0; i < given.size(); ++i) {
    const char a = given[i] == '_' ? '-' : given[i];
    const char b = name[i] == '_' ? '-' : name[i];
    if (a != b) return false;
  }
  return true;
}

}  // namespace hil::runtime
