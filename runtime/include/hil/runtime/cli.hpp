// The command line of every program (hil and the daemons), parsed one way: a bad value is refused
// like a bad config value, with exit 2 and a message naming the option, the value and what it
// accepts, before any work starts.
#pragma once

#include <optional>

#include <CLI/CLI.hpp>

namespace hil::runtime {

// Parses argv into `app` (all its options and subcommands defined by now). First every numeric
// option of `app` and of its subcommands is given the check of its type, ahead of its own checks
// (ranges): INT a whole number, UINT a whole number without a sign (CLI11 itself reads -3 as
// 2^64 - 3), FLOAT a finite number. --help and --help-all print and give 0; any other CLI11 parse
// error prints "<program>: <CLI11's message>" on stderr and gives kExitConfigError (2). Returns the
// exit code to end with, or std::nullopt when the command line is good (subcommand callbacks have
// run; what they throw passes through).
[[nodiscard]] std::optional<int> parse_command_line(CLI::App& app, int argc, const char* const* argv,
                                                    const char* program);

}  // namespace hil::runtime
