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
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "hil/bridge/controllers.hpp"
#include "hil/bridge/frame_codec.hpp"
#include "hil/bridge/open_bus.hpp"
#include "hil/ecu/params.hpp"
#include "hil/runtime/clock.hpp"
#include "hil/runtime/toml_reader.hpp"

namespace hil::cli {
namespace {

namespace db = bridge::db;

const ecu::ParamInfo& param_named(const std::string& name) {
  if (const auto* p = ecu::find_param(name)) return *p;
  std::string known;
  for (const auto& p : ecu::ecu_params()) known += std::string(known.empty() ? "" : ", ") + p.name;
  throw runtime::ConfigError("\"" + name + "\" is no ECU parameter; the parameters: " + known);
}

// A value for `p`: a number, or for the controller its name (smc, fuzzy-pid, pid).
float param_value(const ecu::ParamInfo& p, const std::string& text) {
  if (p.id == ecu::ParamId::kControllerSelect) {
    const auto& names = bridge::controller_names();
    for (std::size_t i = 0; i < names.size(); ++i) {
      if (text == names[i]) return static_cast<float>(i);
    }
  }
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end == nullptr || *end != '\0') {
    throw runtime::ConfigError(std::string(p.name) + "=" + text + ": \"" + text + "\" is not a number");
  }
  return static_cast<float>(v);
}

const char* status_reason(db::ParamStatus s) {
  switch (s) {
    case db::ParamStatus::kAccepted:
      return "accepted";
    case db::ParamStatus::kUnknownId:
      return "this ECU has no such parameter (its controller is not built in)";
    case db::ParamStatus::kOutOfRange:
      return "out of range";
    case db::ParamStatus::kReadOnly:
      return "read-only";
    case db::ParamStatus::kBusy:
      return "busy";
  }
  return "unknown status";
}

class ParamClient {
 public:
  ParamClient(const std::string& spec, double timeout_s) : timeout_s_(timeout_s) {
    std::string reason;
    if (!bridge::can_bus_available(spec, &reason)) {
      std::fprintf(stderr, "hil: error: %s\n%s", reason.c_str(), bridge::bus_setup_hint(spec).c_str());
      throw CommandResult{1};
    }
    bus_ = bridge::open_can_bus(spec);
    // Another hil set may have just used a counter: start somewhere else (a repeated counter is
    // dropped by the ECU's end-to-end check, and the retry below takes the next one).
    counter_ = static_cast<std::uint8_t>(runtime::monotonic_ns() / 1000 % 16);
  }

  // One request; nullopt if no ParamAck of that id came (three tries of a third of the timeout).
  std::optional<db::ParamAck> request(const ecu::ParamInfo& p, bool write, float value) {
    for (int attempt = 0; attempt < 3; ++attempt) {
      db::ParamSet req;
      req.param_id = static_cast<std::uint8_t>(p.id);
      req.param_value = value;
      req.param_operation = write ? db::ParamOperation::kWrite : db::ParamOperation::kRead;
      bridge::CanFrame f{};
      (void)bridge::encode_frame(req, counter_, f);
      counter_ = static_cast<std::uint8_t>((counter_ + 1) & 0x0F);
      if (bus_->send(f) != bridge::BusStatus::kOk) continue;
      const auto until = runtime::monotonic_ns() + static_cast<std::int64_t>(timeout_s_ / 3 * 1e9);
      while (runtime::monotonic_ns() < until) {
        (void)bus_->wait(std::chrono::nanoseconds(until - runtime::monotonic_ns()));
        bridge::RxTimestamp ts{};
        while (bus_->receive(f, ts) == bridge::BusStatus::kOk) {
          db::ParamAck ack;
          if (f.id == db::ParamAck::kId && bridge::decode_frame(f, ack).status == bridge::codec::DecodeStatus::kOk &&
              ack.param_id == req.param_id) {
            return ack;
          }
        }
      }
    }
    return std::nullopt;
  }

 private:
  std::unique_ptr<bridge::CanBus> bus_;
  double timeout_s_;
  std::uint8_t counter_ = 0;
};

void print_value(const ecu::ParamInfo& p, float v, const char* note) {
  std::printf("%s = %.7g %s%s\n", p.name, static_cast<double>(v), p.unit, note);
}

struct ParamOptions {
  std::string can = "vcan0";
  double timeout_s = 1.0;
  std::vector<std::string> args;
  bool all = false;
};

void add_bus_options(CLI::App* cmd, ParamOptions& o) {
  cmd->add_option("--can", o.can, bridge::kBusSpecHelp)->capture_default_str();
  cmd->add_option("--timeout", o.timeout_s, "seconds to wait for the ECU's answer")
      ->check(CLI::Range(0.01, 60.0))
      ->capture_default_str();
}

}  // namespace

void add_set_get_commands(CLI::App& app) {
  {
    auto o = std::make_shared<ParamOptions>();
    auto* cmd = app.add_subcommand("set", "Write ECU parameters over the bus (ParamSet): NAME=VALUE ...");
    add_bus_options(cmd, *o);
    cmd->add_option("assignments", o->args, "NAME=VALUE (names: hil get --all)")->required();
    cmd->callback([o] {
      std::vector<std::pair<const ecu::ParamInfo*, float>> todo;  // every argument checked before one is sent
      for (const auto& a : o->args) {
        const auto eq = a.find('=');
        if (eq == std::string::npos || eq == 0) throw runtime::ConfigError("\"" + a + "\": expected NAME=VALUE");
        const auto& p = param_named(a.substr(0, eq));
        todo.emplace_back(&p, param_value(p, a.substr(eq + 1)));
      }
      ParamClient client(o->can, o->timeout_s);
      int rc = 0;
      for (const auto& [p, v] : todo) {
        const auto ack = client.request(*p, true, v);
        if (!ack) {
          std::fprintf(stderr, "hil set: no answer to %s from an ECU on %s within %.2f s (is ecud running there?)\n",
                       p->name, o->can.c_str(), o->timeout_s);
          throw CommandResult{3};
        }
        if (ack->param_status == db::ParamStatus::kAccepted) {
          print_value(*p, ack->param_value, " (accepted)");
        } else {
          std::fprintf(stderr, "hil set: %s = %g refused: %s", p->name, static_cast<double>(v),
                       status_reason(ack->param_status));
          if (ack->param_status == db::ParamStatus::kOutOfRange) {
            std::fprintf(stderr, " [%g, %g] %s (%s)", p->min, p->max, p->unit, p->description);
          }
          std::fprintf(stderr, "; in effect: %.7g %s\n", static_cast<double>(ack->param_value), p->unit);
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
      if (o->all) {
        for (const auto& p : ecu::ecu_params()) todo.push_back(&p);
      }
      for (const auto& n : o->args) todo.push_back(&param_named(n));
      if (todo.empty()) throw runtime::ConfigError("hil get: name a parameter, or --all");
      ParamClient client(o->can, o->timeout_s);
      int rc = 0;
      for (const auto* p : todo) {
        const auto ack = client.request(*p, false, 0.0f);
        if (!ack) {
          std::fprintf(stderr, "hil get: no answer to %s from an ECU on %s within %.2f s (is ecud running there?)\n",
                       p->name, o->can.c_str(), o->timeout_s);
          throw CommandResult{3};
        }
        if (ack->param_status != db::ParamStatus::kAccepted) {
          std::fprintf(stderr, "hil get: %s: %s\n", p->name, status_reason(ack->param_status));
          rc = 2;
          continue;
        }
        char range[96];
        std::snprintf(range, sizeof range, "   [%g, %g] %s", p->min, p->max, p->description);
        print_value(*p, ack->param_value, o->all ? range : "");
      }
      throw CommandResult{rc};
    });
  }
}

}  // namespace hil::cli
