// `hil console`: the operator console (docs/console.md). Serves a page on this machine that shows a
// running bench live through its LCM telemetry (or replays a recorded run), and, with --write,
// changes its ECU parameters over ParamSet, starts and stops runs and injects live faults:
//
//   hil console --write --can udp --ecu-can udp://239.74.163.3:43113     (then open the URL it prints)
//   hil console --replay runs/steady-smc-20261215-140000 --speed 4
//
// Exit codes: 0 stopped with Ctrl-C / SIGTERM; 1 it cannot serve (port taken, LCM not starting, the
// page missing, no such replay); a bad option value: CLI11's usage code, as every command.
#include <cstdio>
#include <memory>

#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "hil/bridge/open_bus.hpp"
#include "hil/bridge/telemetry.hpp"
#include "hil/console/console.hpp"
#include "hil/runtime/cli.hpp"
#include "hil/runtime/process.hpp"
#include "hil/runtime/stop.hpp"
#include "hil/runtime/toml_reader.hpp"

namespace hil::cli {

void add_console_command(CLI::App& app) {
  auto o = std::make_shared<console::ConsoleOptions>();
  o->lcm_url = bridge::kDefaultLcmUrl;
  o->scenarios = runtime::default_config_dir() / "scenarios";
  o->faults = runtime::default_config_dir().parent_path() / "test" / "hil" / "faults";
  o->out = "runs";
  auto* cmd = app.add_subcommand("console", "Operator console: live traces, instruments, parameters, runs, faults");
  cmd->add_option("--bind", o->bind,
                  "one IPv4 or IPv6 address to serve on (127.0.0.1: this machine only; 0.0.0.0 or ::: every network, "
                  "with a warning)")
      ->capture_default_str();
  cmd->add_option("--port", o->port, "TCP port (0: any free one)")->check(CLI::Range(0, 65535))->capture_default_str();
  cmd->add_flag("--write", o->write,
                "allow changes (parameters, runs, faults): the printed URL carries the session's token");
  cmd->add_option("--can", o->can, std::string(bridge::kBusSpecHelp) + " (the bench's, for runs it starts)")
      ->capture_default_str();
  cmd->add_option("--ecu-can", o->ecu_can,
                  "the ECU's own bus behind the fault gateway (ParamSet goes there; live faults need it)");
  cmd->add_option("--lcm-url", o->lcm_url, "the bench's telemetry")->capture_default_str();
  cmd->add_option("--replay", o->replay, "replay a run folder or LCM log instead of attaching to a bench");
  cmd->add_option("--speed", o->speed, "replay speed (simulated seconds per second)")
      ->check(runtime::float_range(0.0, 1000.0, true))
      ->capture_default_str();
  cmd->add_option("--run", o->run, "the folder of a hil run --ecu-can already going on (for live faults)");
  cmd->add_option("--scenarios", o->scenarios, "the scenarios offered to start a run")->capture_default_str();
  cmd->add_option("--faults", o->faults, "the fault catalogue offered")->capture_default_str();
  cmd->add_option("--out", o->out, "where runs started from the console go")->capture_default_str();
  cmd->add_option("--controller", o->controller,
                  "a controller library the bench runs or may run (plugin:PATH[#NAME]): offered for runs, its "
                  "parameters in the table");
  cmd->add_option("--param-timeout", o->param_timeout_s, "seconds to wait for the ECU's ParamAck")
      ->check(runtime::float_range(0.01, 60.0))
      ->capture_default_str();
  cmd->callback([o] {
    o->hil = runtime::self_executable();
    o->assets = bench_part(HIL_CONSOLE_ASSETS_REL, "web");
    if (!o->out.is_absolute()) o->out = std::filesystem::absolute(o->out);
    runtime::install_stop_handlers();
    std::unique_ptr<console::Console> c;
    try {
      c = std::make_unique<console::Console>(*o);
    } catch (const runtime::ConfigError&) {
      throw;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "hil console: error: %s\n", e.what());
      throw CommandResult{1};
    }
    std::printf("console: %s\n", c->url().c_str());
    std::fflush(stdout);
    if (c->network_reachable()) {
      std::fprintf(stderr,
                   "hil console: warning: --bind %s serves the console to the network, in plain HTTP: its data%s "
                   "cross the network unencrypted and anyone who can reach the port sees the bench. For a browser "
                   "on another machine prefer an SSH tunnel to 127.0.0.1 (docs/console.md, \"From another "
                   "machine\"). Addresses:\n",
                   o->bind.c_str(), o->write && o->replay.empty() ? " and the session token" : "");
      for (const auto& u : c->urls()) std::fprintf(stderr, "  %s\n", u.c_str());
    }
    std::fprintf(
        stderr, "hil console: %s%s; Ctrl-C stops it\n",
        o->replay.empty() ? ("attached to " + o->lcm_url).c_str() : ("replaying " + o->replay.string()).c_str(),
        o->write && o->replay.empty() ? ", write access (keep the URL to yourself)" : ", read-only");
    try {
      c->run();
    } catch (const std::exception& e) {
      std::fprintf(stderr, "hil console: error: %s\n", e.what());
      throw CommandResult{1};
    }
    throw CommandResult{0};
  });
}

}  // namespace hil::cli
