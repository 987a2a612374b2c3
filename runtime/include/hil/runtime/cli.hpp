// The command line of every program (hil and the daemons), parsed one way: a bad value is refused
// like a bad config value, with exit 2 and a message naming the option, the value and what it
// accepts, before any work starts.
#pragma once

#include <optional>

#include <CLI/CLI.hpp>

namespace hil::runtime {

// Parses argv into `app` (all its options and subcommands defined by now). First every numeric
// option of `app` and of its subcommands is given the check of its type, ahead of its own checks
// (ranges): INT a whole number in decimal, UINT the same without a sign (CLI11 itself reads -3 as
// 2^64 - 3, and 010 as 8 and 0x10 as 16: a leading zero, other than 0 itself, and a 0x/0b prefix
// are refused), FLOAT a finite number. --help and --help-all print and give 0; any other CLI11
// parse error prints "<program> <subcommand path>: <CLI11's message>" on stderr (e.g. "hil
// offline: --seed: -3 is not a whole number >= 0") and gives kExitConfigError (2). Returns the
// exit code to end with, or std::nullopt when the command line is good (subcommand callbacks have
// run; what they throw passes through).
[[nodiscard]] std::optional<int> parse_command_line(CLI::App& app, int argc, const char* const* argv,
                                                    const char* program);

// The longest wall or bench time an option in seconds may give: 1e9 s (31 years) in nanoseconds
// still fits an int64_t.
inline constexpr double kMaxSeconds = 1e9;

// The range of a FLOAT option, as a check: lo <= x <= hi, or lo < x <= hi with `low_open`. --help
// shows it as CLI::Range does, "FLOAT in [lo - hi]" ("FLOAT in (lo - hi]" with low_open); a value
// outside is refused as "<value> is outside [lo - hi]" (the option's name ahead of it).
[[nodiscard]] CLI::Validator float_range(double lo, double hi, bool low_open = false);

// The same with one value outside [lo, hi] that has a meaning of its own (0: the scenario's; -1:
// never): "FLOAT in [lo - hi] or sentinel"; the option's help text says what the sentinel means.
[[nodiscard]] CLI::Validator float_range_or(double lo, double hi, double sentinel);

}  // namespace hil::runtime
