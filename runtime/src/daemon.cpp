#include "hil/runtime/daemon.hpp"

#include <sched.h>

#include <cstdio>

#include "hil/runtime/toml_reader.hpp"

namespace hil::runtime {

void add_daemon_options(CLI::App& app, DaemonOptions& o, const char* lockstep_help) {
  app.add_option("--can", o.can, "CAN interface")->capture_default_str();
  app.add_flag("--lockstep", o.lockstep, lockstep_help);
  app.add_option("--overrun-policy", o.overrun, "real time: abort | log | tolerate:N")->capture_default_str();
  app.add_flag("--mlockall", o.mlock, "lock memory");
  app.add_option("--rt-priority", o.priority, "SCHED_FIFO priority (0: normal scheduler)")->check(CLI::Range(0, 99));
  app.add_option("--cpu", o.cpu, "pin to this CPU (-1: not pinned)")
      ->check(CLI::Range(-1, CPU_SETSIZE - 1))
      ->capture_default_str();
  app.add_option("--summary-json", o.summary, "write counters and timing here at exit");
  app.add_option("--lcm-url", o.lcm_url, "LCM URL of the telemetry")->capture_default_str();
  app.add_flag("!--no-telemetry", o.telemetry, "do not publish LCM telemetry");
  app.add_option("--record", o.record,
                 "keep this daemon's own record of the run in this file (every item it publishes, none lost; "
                 "hil run assembles the run's telemetry.lcm from it)");
}

int run_daemon(const char* name, const std::function<int()>& body) noexcept {
  try {
    return body();
  } catch (const ConfigError& e) {
    std::fprintf(stderr, "%s: configuration error: %s\n", name, e.what());
    return kExitConfigError;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: error: %s\n", name, e.what());
    return kExitError;
  } catch (...) {
    std::fprintf(stderr, "%s: error: unknown exception\n", name);
    return kExitError;
  }
}

}  // namespace hil::runtime
