// `hil console`: the bench's operator console (docs/console.md), a page served on this machine
// (Boost.Beast: HTTP and a WebSocket) that attaches to a running bench through its LCM telemetry, or
// replays a recorded run at a chosen speed: live traces, instruments, every ECU parameter through
// ParamSet, start and stop of a run from a scenario, live faults from the catalogue. Every operator
// action goes into the bench's telemetry (OperatorLog). Read-only unless started with write
// access; write requests carry the session's token, and a WebSocket from another origin is refused.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace hil::console {

struct ConsoleOptions {
  std::string bind = "127.0.0.1";  // one IPv4 or IPv6 address
  int port = 8765;                 // 0: any free port
  bool write = false;
  std::string can = "vcan0";        // where ParamSet goes (the ECU's bus: --ecu-can of the run if it has one)
  std::string run_can;              // the plant's bus for a run the console starts (default: can)
  std::string ecu_can;              // the ECU's own bus for a run the console starts (live faults need it)
  std::string lcm_url;              // the bench's telemetry
  std::filesystem::path replay;     // a run folder (its telemetry.lcm) or an LCM log: replay, no bench
  double speed = 1.0;               // replay: simulated seconds per wall second
  std::filesystem::path run;        // an already running `hil run`'s folder (live faults)
  std::filesystem::path scenarios;  // offered to start a run
  std::filesystem::path faults;     // the fault catalogue
  std::filesystem::path out;        // where started runs go
  std::filesystem::path hil;        // this hil binary (starts `hil run`)
  std::filesystem::path assets;     // index.html, console.js, console.css, dygraph.js, dygraph.css
  double param_timeout_s = 1.0;
  std::string controller;  // a plugin (plugin:PATH[#NAME]): offered for runs, its parameters in the table
};

class Console {
 public:
  // Checks the options and starts serving (std::runtime_error naming the cause if it cannot: the
  // port taken, the replay file missing, LCM not starting...).
  explicit Console(ConsoleOptions options);
  ~Console();
  Console(const Console&) = delete;
  Console& operator=(const Console&) = delete;

  // The page's address (with ?token=... when the console has write access): for a wildcard bind,
  // one per address of this machine, the network's first.
  [[nodiscard]] std::vector<std::string> urls() const;
  [[nodiscard]] std::string url() const;  // urls().front()
  // Whether it is served on more than the loopback interface.
  [[nodiscard]] bool network_reachable() const;
  // Serves until runtime::stop_requested() (SIGINT / SIGTERM); stops a run it started.
  void run();

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace hil::console
