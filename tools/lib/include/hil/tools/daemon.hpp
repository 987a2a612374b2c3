// What plantd and ecud share: their real-time and telemetry command-line options, and the
// top-level error handling (configuration error -> exit 2, other failure -> exit 1, a message).
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <string>

#include "hil/bridge/telemetry.hpp"

namespace hil::tools {

struct DaemonOptions {
  std::string can = "vcan0";
  std::string overrun = "log";
  std::string summary;
  std::string lcm_url = bridge::kDefaultLcmUrl;
  bool lockstep = false, mlock = false, telemetry = true;
  int priority = 0, cpu = -1;
};

void add_daemon_options(CLI::App& app, DaemonOptions& o, const char* lockstep_help);

// Runs `body`, turning exceptions into a message on stderr and an exit code.
int run_daemon(const char* name, const std::function<int()>& body);

}  // namespace hil::tools
