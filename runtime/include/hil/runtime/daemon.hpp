// What plantd and ecud share: their real-time and telemetry command-line options, and the
// top-level error handling. Exit codes of both daemons:
//   0 the run ended (its duration, --max-run, or SIGINT/SIGTERM)    1 an error (message on stderr)
//   2 a configuration error (file, key and value named; or a bad command line, runtime/cli.hpp)
//   4 stopped by the overrun policy
#pragma once

#include <functional>
#include <string>

#include <CLI/CLI.hpp>

#include "hil/runtime/realtime.hpp"

namespace hil::runtime {

inline constexpr int kExitOk = 0;
inline constexpr int kExitError = 1;
inline constexpr int kExitConfigError = 2;
inline constexpr int kExitOverrunPolicy = 4;

struct DaemonOptions {
  std::string can = "vcan0";
  std::string overrun = "log";
  std::string summary;
  std::string lcm_url;  // the daemon sets the default (bridge::kDefaultLcmUrl)
  std::string record;   // the daemon's own record of the run (bridge/run_record.hpp); empty: none
  bool lockstep = false, mlock = false, telemetry = true;
  int priority = 0, cpu = -1;
  [[nodiscard]] RealtimeSetup realtime() const { return {mlock, priority, cpu}; }
};

void add_daemon_options(CLI::App& app, DaemonOptions& o, const char* lockstep_help);

// Runs `body` (the daemon's whole main: parsing and run), turning exceptions into a message on
// stderr and an exit code (ConfigError: 2, anything else: 1).
int run_daemon(const char* name, const std::function<int()>& body) noexcept;

}  // namespace hil::runtime
