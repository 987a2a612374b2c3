// `hil fault RUN_FOLDER KEY=VALUE ...`: a live fault into a running `hil run` (and so `hil test` in
// a HIL mode): the keys of one [[faults]] table (docs/testing.md), start_s counted from now
// (default 0) on the bench's clock, sent to the run (RUN_FOLDER/fault.control), which routes it by
// its layer: a bus fault to the fault gateway (the run needs --ecu-can), an I/O fault to plantd
// (applied from its next tick), a process fault to hil run's own loop. Each is read like a
// scenario's fault and answered with the bench time it acts over. Values are TOML; a bare word is
// taken as a string (frame=SpeedSensors).
//
//   hil fault runs/steady-smc-20261215-140000 kind=stop frame=SpeedSensors duration_s=0.5
//   hil fault runs/steady-smc-20261215-140000 kind=stuck sensor=ground_speed duration_s=1
//   hil fault runs/steady-smc-20261215-140000 kind=kill process=ecud
//
// Exit codes: 0 taken ("ok: <fault> from <t> s to <t> s (bench time)"); 2 refused (the reason
// printed: a bad key or value, bus faults without a gateway, a daemon already dead, plantd's loop
// not taking it...); 3 no run for that folder (it ended, or it did not answer in time).
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "hil/console/live_fault.hpp"
#include "hil/runtime/cli.hpp"

namespace hil::cli {

void add_fault_command(CLI::App& app) {
  struct Options {
    std::string run;
    std::vector<std::string> keys;
    double timeout_s = 2.0;
  };
  auto o = std::make_shared<Options>();
  auto* cmd = app.add_subcommand("fault", "Inject a fault (bus, I/O or process) into a running hil run, now");
  cmd->add_option("run", o->run, "the run folder of a running hil run")->required();
  cmd->add_option("keys", o->keys, "the fault's keys, as in a [[faults]] table: kind=stop frame=SpeedSensors ...")
      ->required();
  cmd->add_option("--timeout", o->timeout_s, "how long to wait for the run's answer [s]")
      ->check(runtime::float_range(0.01, 60.0))
      ->capture_default_str();
  cmd->callback([o] {
    const auto a = console::send_live_fault(o->run, console::fault_table(o->keys), o->timeout_s);
    std::fprintf(a.code == 0 || a.code == 2 ? stdout : stderr, "%s%s\n",
                 a.code == 0 || a.code == 2 ? "" : "hil fault: ", a.text.c_str());
    throw CommandResult{a.code};
  });
}

}  // namespace hil::cli
