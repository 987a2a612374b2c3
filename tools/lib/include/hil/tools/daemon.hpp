// What plantd and ecud share: their real-time and telemetry command-line options, and the
// top-level error handling (configuration error -> exit 2, other failure -> exit 1, a message).
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <memory>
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

// A daemon's telemetry: LCM publisher thread on the configured URL, or nothing (with a warning)
// where LCM cannot start; the run goes on either way.
struct DaemonTelemetry {
  std::unique_ptr<bridge::LcmPublishSink> sink;
  std::unique_ptr<bridge::TelemetryPublisher> publisher;
  DaemonTelemetry(const DaemonOptions& o, const char* who);
  // Stops the publisher thread and prints what was offered, dropped and published.
  void finish(const char* who, const std::string& url);
};

// Runs `body`, turning exceptions into a message on stderr and an exit code.
int run_daemon(const char* name, const std::function<int()>& body);

}  // namespace hil::tools
