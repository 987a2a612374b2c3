#include "hil/tools/daemon.hpp"

#include <cstdio>

#include "hil/config/toml_reader.hpp"

namespace hil::tools {

void add_daemon_options(CLI::App& app, DaemonOptions& o, const char* lockstep_help) {
  app.add_option("--can", o.can, "CAN interface")->capture_default_str();
  app.add_flag("--lockstep", o.lockstep, lockstep_help);
  app.add_option("--overrun-policy", o.overrun, "abort | log | tolerate:N")->capture_default_str();
  app.add_flag("--mlockall", o.mlock, "lock memory");
  app.add_option("--rt-priority", o.priority, "SCHED_FIFO priority (0: normal scheduler)");
  app.add_option("--cpu", o.cpu, "pin to this CPU");
  app.add_option("--summary-json", o.summary, "write counters and timing here at exit");
  app.add_option("--lcm-url", o.lcm_url, "LCM URL of the telemetry")->capture_default_str();
  app.add_flag("!--no-telemetry", o.telemetry, "do not publish LCM telemetry");
}

DaemonTelemetry::DaemonTelemetry(const DaemonOptions& o, const char* who) {
  if (!o.telemetry) return;
  try {
    sink = std::make_unique<bridge::LcmPublishSink>(o.lcm_url);
    publisher = std::make_unique<bridge::TelemetryPublisher>(*sink, 8192);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: warning: telemetry off: %s\n", who, e.what());
  }
}

void DaemonTelemetry::finish(const char* who, const std::string& url) {
  if (!publisher) return;
  publisher->stop();
  const auto c = publisher->counters();
  std::fprintf(stderr, "%s: telemetry on %s: %llu samples offered, %llu dropped by the hand-off, %llu published\n",
               who, url.c_str(), static_cast<unsigned long long>(c.offered), static_cast<unsigned long long>(c.dropped),
               static_cast<unsigned long long>(c.written));
}

int run_daemon(const char* name, const std::function<int()>& body) {
  try {
    return body();
  } catch (const config::ConfigError& e) {
    std::fprintf(stderr, "%s: configuration error: %s\n", name, e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: error: %s\n", name, e.what());
    return 1;
  }
}

}  // namespace hil::tools
