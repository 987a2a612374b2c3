#include "hil/runtime/cli.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <optional>
#include <sstream>
#include <string>

#include "hil/runtime/daemon.hpp"

namespace hil::runtime {
namespace {

// A whole number that CLI11 2.1's integral_conversion (strtoll/strtoull, base 0, the whole
// string) reads as written in decimal, less what it gets wrong: an optional sign ('-' not for an
// unsigned value: strtoull wraps it), then decimal digits with no leading zero other than "0"
// itself (base 0 reads 010 as 8, 0x10 as 16, 0b10 as 2), within 64 bits (strtoull/strtoll
// saturate without a word).
bool whole_number(const std::string& v, bool is_unsigned) {
  std::size_t first = 0;
  if (!v.empty() && (v[0] == '+' || (v[0] == '-' && !is_unsigned))) first = 1;
  if (first == v.size() || v.find_first_not_of("0123456789", first) != std::string::npos) return false;
  if (v[first] == '0' && v.size() - first > 1) return false;
  errno = 0;
  if (is_unsigned) {
    (void)std::strtoull(v.c_str(), nullptr, 10);
  } else {
    (void)std::strtoll(v.c_str(), nullptr, 10);
  }
  return errno != ERANGE;
}

// What a refused whole number was not: written in decimal, when it looks like another base.
std::string not_decimal(const std::string& v) {
  const std::size_t first = !v.empty() && (v[0] == '+' || v[0] == '-') ? 1 : 0;
  return v.size() - first > 1 && v[first] == '0' ? " in decimal (no leading 0, no 0x or 0b)" : "";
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
    check = [](std::string& v) {
      return whole_number(v, true) ? std::string{} : v + " is not a whole number >= 0" + not_decimal(v);
    };
  } else if (type == "INT") {
    check = [](std::string& v) {
      return whole_number(v, false) ? std::string{} : v + " is not a whole number" + not_decimal(v);
    };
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

// A range's end as CLI::Range writes it in --help (a stream's default format: 3600, 1e+09).
std::string number_text(double x) {
  std::ostringstream out;
  out << x;
  return out.str();
}

// The program and the subcommands given on its command line: "hil batch run".
std::string command_path(const CLI::App& app, const char* program) {
  std::string path = program;
  for (const CLI::App* a = &app; !a->get_subcommands().empty();) {
    a = a->get_subcommands().front();
    path += " " + a->get_name();
  }
  return path;
}

}  // namespace

CLI::Validator float_range(double lo, double hi, bool low_open) {
  const std::string range = (low_open ? "(" : "[") + number_text(lo) + " - " + number_text(hi) + "]";
  CLI::Validator v(
      [lo, hi, low_open, range](std::string& s) {
        const double x = finite_number(s) ? std::strtod(s.c_str(), nullptr) : std::nan("");
        return (low_open ? x > lo : x >= lo) && x <= hi ? std::string{} : s + " is outside " + range;
      },
      "FLOAT in " + range);
  v.non_modifying();
  return v;
}

CLI::Validator float_range_or(double lo, double hi, double sentinel) {
  const std::string range = "[" + number_text(lo) + " - " + number_text(hi) + "]";
  const std::string what = number_text(sentinel);
  CLI::Validator v(
      [lo, hi, sentinel, range, what](std::string& s) {
        const double x = finite_number(s) ? std::strtod(s.c_str(), nullptr) : std::nan("");
        return x == sentinel || (x >= lo && x <= hi) ? std::string{} : s + " is neither " + what + " nor in " + range;
      },
      "FLOAT in " + range + " or " + what);
  v.non_modifying();
  return v;
}

std::optional<int> parse_command_line(CLI::App& app, int argc, const char* const* argv, const char* program) {
  check_numeric_options(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // CallForHelp, CallForAllHelp, CallForVersion: CLI11 prints them, exit 0.
    if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success)) return app.exit(e);
    std::fprintf(stderr, "%s: %s\nRun with --help for more information.\n", command_path(app, program).c_str(),
                 e.what());
    return kExitConfigError;
  }
  return std::nullopt;
}

}  // namespace hil::runtime
