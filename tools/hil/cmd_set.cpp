// `hil set NAME=VALUE ...` and `hil get NAME ...`: the ECU's parameters over the bus while the
// bench runs, as an operator's tool would change them (ParamSet / ParamAck, docs/can-protocol.md;
// the table of names, units and ranges is ecu/params.hpp). The ECU checks each value against its
// range, applies it between two periods and answers with the value in effect:
//
//   hil set --can udp smc.boundary_layer_psi=0.3 pid.kp=20     hil get --can vcan0 --all
//
// Exit codes: 0 every request accepted; 2 a name this ECU does not have, a bad value or a refusal
// (its reason printed); 3 no ParamAck within the timeout (no ECU on that bus?); 1 the bus cannot be
// opened (what to do is printed).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "hil/bridge/open_bus.hpp"
#include "hil/bridge/telemetry.hpp"
#include "hil/console/operator_log.hpp"
#include "hil/console/param_client.hpp"
#include "hil/ecu/params.hpp"
#include "hil/runtime/cli.hpp"
#include "hil/runtime/toml_reader.hpp"

namespace hil::cli {
namespace {

namespace db = bridge::db;
using console::param_named;
using console::param_value;
using console::ParamClient;

ParamClient open_client(const std::string& can, double timeout_s) {
  try {
    return ParamClient(can, timeout_s);
  } catch (const console::BusUnavailable& e) {
    std::fprintf(stderr, "hil: error: %s", e.what());
    throw CommandResult{1};
  }
}

void print_value(const ecu::ParamInfo& p, float v, const char* note) {
  std::printf("%s = %.7g %s%s\n", p.name.c_str(), static_cast<double>(v), p.unit.c_str(), note);
}

struct ParamOptions {
  std::string can = "vcan0";
  std::string lcm_url = bridge::kDefaultLcmUrl;
  double timeout_s = 1.0;
  std::vector<std::string> args;
  bool all = false;
  std::string controller;  // the ECU's plugin, for its parameter table (names, units, ranges)
  // The ECU's parameter table as this tool knows it: the built-ins', and the plugin's if named.
  [[nodiscard]] ecu::ParamTable table() const {
    if (controller.empty()) return ecu::ParamTable::builtin();
    const auto type = ecu::ControllerType::resolve(controller);
    return ecu::ParamTable::for_controller(type.is_plugin() ? &type : nullptr);
  }
};

void add_bus_options(CLI::App* cmd, ParamOptions& o) {
  cmd->add_option("--can", o.can, bridge::kBusSpecHelp)->capture_default_str();
  cmd->add_option("--controller", o.controller,
                  "the plugin the ECU runs (plugin:PATH[#NAME]): its parameters' names, units and ranges");
  cmd->add_option("--timeout", o.timeout_s, "seconds to wait for the ECU's answer")
      ->check(runtime::float_range(0.01, 60.0))
      ->capture_default_str();
}

}  // namespace

void add_set_get_commands(CLI::App& app) {
  {
    auto o = std::make_shared<ParamOptions>();
    auto* cmd = app.add_subcommand("set", "Write ECU parameters over the bus (ParamSet): NAME=VALUE ...");
    add_bus_options(cmd, *o);
    cmd->add_option("--lcm-url", o->lcm_url, "where each change is logged (the bench's telemetry; none: nowhere)")
        ->capture_default_str();
    cmd->add_option("assignments", o->args, "NAME=VALUE (names: hil get --all)")->required();
    cmd->callback([o] {
      std::vector<std::pair<const ecu::ParamInfo*, float>> todo;  // every argument checked before one is sent
      const auto table = o->table();
      for (const auto& a : o->args) {
        const auto eq = a.find('=');
        if (eq == std::string::npos || eq == 0) throw runtime::ConfigError("\"" + a + "\": expected NAME=VALUE");
        const auto& p = param_named(table, a.substr(0, eq));
        todo.emplace_back(&p, param_value(p, a.substr(eq + 1)));
      }
      auto client = open_client(o->can, o->timeout_s);
      // Each change into the bench's telemetry (its run's log lists it: hil report), if LCM runs here.
      std::unique_ptr<console::OperatorLog> log;
      if (o->lcm_url != "none") {
        try {
          log = std::make_unique<console::OperatorLog>(o->lcm_url);
        } catch (const std::exception& e) {
          std::fprintf(stderr, "hil set: warning: %s: the changes are not logged in the telemetry\n", e.what());
        }
      }
      const auto note = [&](const std::string& text, double value) {
        if (log && !log->record(NAN, console::kHilSetActionPrefix + text, value)) {
          std::fprintf(stderr, "hil set: warning: the change could not be logged on %s\n", o->lcm_url.c_str());
        }
      };
      int rc = 0;
      for (const auto& [p, v] : todo) {
        const auto ack = client.request(*p, true, v);
        if (!ack) {
          std::fprintf(stderr, "hil set: no answer to %s from an ECU on %s within %.2f s (is ecud running there?)\n",
                       p->name.c_str(), o->can.c_str(), o->timeout_s);
          throw CommandResult{3};
        }
        char what[128];
        std::snprintf(what, sizeof what, "set %s=%.7g: ", p->name.c_str(), static_cast<double>(v));
        if (ack->param_status == db::ParamStatus::kAccepted) {
          print_value(*p, ack->param_value, " (accepted)");
          char val[64];
          std::snprintf(val, sizeof val, "accepted (%.7g %s)", static_cast<double>(ack->param_value), p->unit.c_str());
          note(std::string(what) + val, ack->param_value);
        } else {
          const auto why = console::refusal_text(*p, *ack);
          std::fprintf(stderr, "hil set: %s = %g refused: %s\n", p->name.c_str(), static_cast<double>(v), why.c_str());
          note(std::string(what) + "refused: " + why, ack->param_value);
          rc = 2;
        }
      }
      throw CommandResult{rc};
    });
  }
  {
    auto o = std::make_shared<ParamOptions>();
    auto* cmd = app.add_subcommand("get", "Read ECU parameters over the bus (ParamSet read): NAME ... | --all");
    add_bus_options(cmd, *o);
    cmd->add_option("names", o->args, "parameter names");
    cmd->add_flag("--all", o->all, "every parameter, with its unit and range");
    cmd->callback([o] {
      std::vector<const ecu::ParamInfo*> todo;
      const auto table = o->table();
      if (o->all) {
        for (const auto& p : table.all()) todo.push_back(&p);
      }
      for (const auto& n : o->args) todo.push_back(&param_named(table, n));
      if (todo.empty()) throw runtime::ConfigError("hil get: name a parameter, or --all");
      auto client = open_client(o->can, o->timeout_s);
      int rc = 0;
      for (const auto* p : todo) {
        const auto ack = client.request(*p, false, 0.0f);
        if (!ack) {
          std::fprintf(stderr, "hil get: no answer to %s from an ECU on %s within %.2f s (is ecud running there?)\n",
                       p->name.c_str(), o->can.c_str(), o->timeout_s);
          throw CommandResult{3};
        }
        if (ack->param_status != db::ParamStatus::kAccepted) {
          std::fprintf(stderr, "hil get: %s: %s\n", p->name.c_str(), console::status_reason(ack->param_status));
          rc = 2;
          continue;
        }
        char range[96];
        std::snprintf(range, sizeof range, "   [%g, %g] %s", p->min, p->max, p->description.c_str());
        print_value(*p, ack->param_value, o->all ? range : "");
      }
      throw CommandResult{rc};
    });
  }
}

}  // namespace hil::cli
