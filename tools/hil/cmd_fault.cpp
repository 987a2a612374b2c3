// `hil fault RUN_FOLDER KEY=VALUE ...`: a live bus fault into a running `hil run --ecu-can` (and so
// `hil test` in a HIL mode): the keys of one [[faults]] table (docs/testing.md), start_s counted from
// now (default 0), sent to the run's fault gateway, which validates it like a scenario's fault and
// answers. Values are TOML; a bare word is taken as a string (frame=SpeedSensors).
//
//   hil fault runs/steady-smc-20261215-140000 kind=stop frame=SpeedSensors duration_s=0.5
//
// Exit codes: 0 the gateway took the fault; 2 it refused it (the reason printed); 3 no gateway
// running for that folder (no --ecu-can, the run ended, or it did not answer within 2 s).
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
  auto* cmd = app.add_subcommand("fault", "Inject a bus fault into a running hil run (its fault gateway), now");
  cmd->add_option("run", o->run, "the run folder of a running hil run --ecu-can")->required();
  cmd->add_option("keys", o->keys, "the fault's keys, as in a [[faults]] table: kind=stop frame=SpeedSensors ...")
      ->required();
  cmd->add_option("--timeout", o->timeout_s, "how long to wait for the gateway's answer [s]")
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
