#include "hil/runtime/cli.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <optional>
#include <string>

#include "hil/runtime/daemon.hpp"

namespace hil::runtime {
namespace {

// What CLI11 2.1's integral_conversion reads (strtoll/strtoull, base 0, the whole string), less
// what it gets wrong: a leading '-' of an unsigned value (strtoull wraps it) and a value beyond
// 64 bits (strtoull/strtoll saturate without a word).
bool whole_number(const std::string& v, bool is_unsigned) {
  if (v.empty()) return false;
  if (is_unsigned) {
    const auto first = v.find_first_not_of(" \t\n\v\f\r");
    if (first != std::string::npos && v[first] == '-') return false;
  }
  char* end = nullptr;
  errno = 0;
  if (is_unsigned) {
    (void)std::strtoull(v.c_str(), &end, 0);
  } else {
    (void)std::strtoll(v.c_str(), &end, 0);
  }
  return errno != ERANGE && end == v.c_str() + v.size();
}

bool finite_number(const std::string& v) {
  if (v.empty()) return false;
  char* end = nullptr;
  const double x = std::strtod(v.c_str(), &end);
  return end == v.c_str() + v.size() && std::isfinite(x);
}

// The check of an option's type, or none (a text).
std::optional<CLI::Validator> type_check(const std::string& type) {
  std::function<std::string(std::string&)> check;
  if (type == "UINT") {
    check = [](std::string& v) { return whole_number(v, true) ? std::string{} : v + " is not a whole number >= 0"; };
  } else if (type == "INT") {
    check = [](std::string& v) { return whole_number(v, false) ? std::string{} : v + " is not a whole number"; };
  } else if (type == "FLOAT") {
    check = [](std::string& v) { return finite_number(v) ? std::string{} : v + " is not a finite number"; };
  } else {
    return std::nullopt;
  }
  // No description: the option's --help stays as its own checks describe it.
  CLI::Validator v(std::move(check), std::string{});
  v.non_modifying();
  return v;
}

void check_numeric_options(CLI::App& app) {
  for (CLI::Option* opt : app.get_options()) {
    if (opt->get_type_size_max() == 0) continue;  // a flag
    // get_type_name() is the type, then ":" and each check's description.
    const std::string full = opt->get_type_name();
    // transform() puts the check ahead of the option's own, so "1.5" is refused as not a whole
    // number rather than as out of a range.
    if (auto check = type_check(full.substr(0, full.find(':')))) opt->transform(std::move(*check));
  }
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) check_numeric_options(*sub);
}

}  // namespace

std::optional<int> parse_command_line(CLI::App& app, int argc, const char* const* argv, const char* program) {
  check_numeric_options(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // CallForHelp, CallForAllHelp, CallForVersion: CLI11 prints them, exit 0.
    if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success)) return app.exit(e);
    std::fprintf(stderr, "%s: %s\nRun with --help for more information.\n", program, e.what());
    return kExitConfigError;
  }
  return std::nullopt;
}

}  // namespace hil::runtime
