// hil-gatewayd: the fault gateway. Sits between the plant's bus and the ECU's bus (two SocketCAN
// interfaces, or two UDP groups), as Linux's `cangw` would, and forwards every frame both ways
// through the scenario's bus faults (bridge/faults.hpp): the same BusFaultInjector as the offline
// run, so a fault case reacts the same offline and in lockstep. `hil run --ecu-can` starts it.
// Thin: the forwarding loop is bridge::run_gateway, the schedule the scenario loader's.
// --control-socket PATH: live bus faults during the run (`hil fault`, routed by `hil run`): each
// datagram is the TOML of [[faults]] tables (start_s counted from now), read by the scenario's
// fault reader; the answer datagram says "ok: <fault> from <t> s to <t> s (bench time)" or
// "error: <why>".
//
// Exit codes: 0 stopped (SIGINT/SIGTERM, --max-run, --idle-stop); 1 an error; 2 a configuration error.
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <optional>
#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>

#include "hil/bridge/fault_bus.hpp"
#include "hil/bridge/open_bus.hpp"
#include "hil/plant/scenario.hpp"
#include "hil/runtime/cli.hpp"
#include "hil/runtime/control_socket.hpp"
#include "hil/runtime/daemon.hpp"
#include "hil/runtime/json.hpp"
#include "hil/runtime/output.hpp"
#include "hil/runtime/stop.hpp"
#include "hil/runtime/toml_reader.hpp"

namespace {

struct Options {
  std::string plant_can = "vcan0", ecu_can = "vcan1", scenario, summary, ready_file, control_socket;
  std::uint64_t seed = 1;
  bool lockstep = false;
  double max_run_s = 0.0, idle_stop_s = 0.0;
};

hil::runtime::Json to_json(const hil::bridge::InjectorCounters& c) {
  return hil::runtime::Json{{"frames_in", c.frames_in},
                            {"dropped", c.dropped},
                            {"delayed", c.delayed},
                            {"duplicated", c.duplicated},
                            {"modified", c.modified},
                            {"flood_frames", c.flood_frames},
                            {"blocked_by_flood", c.blocked_by_flood},
                            {"queue_full", c.queue_full}};
}

// Live bus faults on a Unix datagram socket (see the header), from `hil run`'s router.
class LiveFaults final : public hil::bridge::GatewayControl {
 public:
  LiveFaults(const std::string& path, std::uint64_t seed) : socket_(path), seed_(seed) {}
  [[nodiscard]] int fd() const noexcept override { return socket_.fd(); }
  [[nodiscard]] int added() const noexcept { return added_; }

  void on_readable(hil::bridge::BusFaultInjector& injector, std::int64_t now_ns) noexcept override {
    std::string answer;
    std::optional<hil::runtime::ControlSocket::Request> r;
    try {
      r = socket_.receive(0);
      if (!r) return;
      auto faults = hil::bridge::read_live_faults(r->text);
      for (const auto& f : faults) {
        if (f.layer() != hil::bridge::FaultLayer::kBus) {
          throw hil::runtime::ConfigError("live fault: " + f.label +
                                          ": the gateway applies bus faults only (hil run sends it I/O faults to "
                                          "plantd and applies process faults itself)");
        }
      }
      for (auto f : faults) {
        f.label = hil::bridge::live_label(f.label, "", ++added_);
        const std::int64_t length = f.end_ns == hil::bridge::kForever ? -1 : f.end_ns - f.start_ns;
        f.start_ns += now_ns;
        if (length >= 0) f.end_ns = f.start_ns + length;
        injector.add(f, seed_ * std::uint64_t{0x9E3779B97F4A7C15} +
                            static_cast<std::uint64_t>(added_) * std::uint64_t{0x2545F4914F6CDD1D});
        answer += (answer.empty() ? "" : "\n") + hil::bridge::live_answer(f.label, f.start_ns, f.end_ns);
      }
    } catch (const std::exception& e) {
      answer = std::string("error: ") + e.what();
    }
    std::fprintf(stderr, "hil-gatewayd: %s\n", answer.c_str());
    if (r) socket_.answer(*r, answer);
  }

 private:
  hil::runtime::ControlSocket socket_;
  std::uint64_t seed_;
  int added_ = 0;
};

int run(const Options& o) {
  using namespace hil;
  const auto scenario = plant::load_scenario(o.scenario);
  if (o.plant_can == o.ecu_can) {
    throw runtime::ConfigError("--plant-can and --ecu-can are both " + o.plant_can + ": the gateway joins two buses");
  }
  bridge::BusFaultInjector injector(scenario.faults, o.seed);
  const auto plant_bus = bridge::open_can_bus(o.plant_can, 4 << 20);
  const auto ecu_bus = bridge::open_can_bus(o.ecu_can, 4 << 20);
  runtime::install_stop_handlers();
  std::size_t n = 0;
  for (const auto& f : scenario.faults) n += f.layer() == bridge::FaultLayer::kBus ? 1U : 0U;
  std::fprintf(stderr, "hil-gatewayd: %s <-> %s, %zu bus faults from %s, seed %llu, %s\n",
               bridge::describe_bus(o.plant_can, *plant_bus).c_str(), bridge::describe_bus(o.ecu_can, *ecu_bus).c_str(),
               n, o.scenario.c_str(), static_cast<unsigned long long>(o.seed),
               o.lockstep ? "lockstep (time from LockstepSync)" : "real time");
  std::optional<LiveFaults> live;
  if (!o.control_socket.empty()) live.emplace(o.control_socket, o.seed);
  if (!o.ready_file.empty()) runtime::write_text_file(o.ready_file, std::to_string(getpid()) + "\n");

  runtime::MonotonicClock wall;
  bridge::GatewaySettings gs;
  gs.control = live ? &*live : nullptr;
  gs.lockstep = o.lockstep;
  gs.max_run_ns = std::llround(o.max_run_s * 1e9);
  gs.idle_stop_ns = std::llround(o.idle_stop_s * 1e9);
  const auto r = bridge::run_gateway(*plant_bus, *ecu_bus, injector, wall, gs);
  const auto& c = r.injector;
  std::fprintf(stderr,
               "hil-gatewayd: %llu frames in; to the ECU %llu, to the plant %llu, flood %llu; dropped %llu, delayed "
               "%llu, duplicated %llu, modified %llu, blocked by the flood %llu; send failures %llu\n",
               static_cast<unsigned long long>(c.frames_in), static_cast<unsigned long long>(r.to_ecu),
               static_cast<unsigned long long>(r.to_plant), static_cast<unsigned long long>(r.flood),
               static_cast<unsigned long long>(c.dropped), static_cast<unsigned long long>(c.delayed),
               static_cast<unsigned long long>(c.duplicated), static_cast<unsigned long long>(c.modified),
               static_cast<unsigned long long>(c.blocked_by_flood), static_cast<unsigned long long>(r.send_failures));
  if (!o.summary.empty()) {
    runtime::write_json_file(o.summary, runtime::Json{{"injector", to_json(c)},
                                                      {"live_faults", live ? live->added() : 0},
                                                      {"to_ecu", r.to_ecu},
                                                      {"to_plant", r.to_plant},
                                                      {"flood", r.flood},
                                                      {"send_failures", r.send_failures},
                                                      {"last_time_s", static_cast<double>(r.last_time_ns) * 1e-9},
                                                      {"plant_bus", bridge::to_json(plant_bus->counters())},
                                                      {"ecu_bus", bridge::to_json(ecu_bus->counters())}});
  }
  return runtime::kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  return hil::runtime::run_daemon("hil-gatewayd", [&] {
    Options o;
    CLI::App app{"hil-gatewayd: fault gateway between the plant's and the ECU's CAN buses"};
    app.add_option("--plant-can", o.plant_can, std::string(hil::bridge::kBusSpecHelp) + ": the plant's side")
        ->capture_default_str();
    app.add_option("--ecu-can", o.ecu_can, "the ECU's side")->capture_default_str();
    app.add_option("--scenario", o.scenario, "scenario or test case whose [[faults]] to apply")->required();
    app.add_option("--seed", o.seed, "the run's seed (random faults)")->capture_default_str();
    app.add_option("--control-socket", o.control_socket,
                   "Unix datagram socket for live faults during the run (hil fault); removed at exit");
    app.add_flag("--lockstep", o.lockstep, "bench time from the plant's LockstepSync frames (else the wall clock)");
    app.add_option("--max-run", o.max_run_s, "stop after this many seconds of wall time (0: until SIGTERM)")
        ->check(hil::runtime::float_range(0.0, hil::runtime::kMaxSeconds));
    app.add_option("--idle-stop", o.idle_stop_s, "stop after this long without a frame, once frames came (0: never)")
        ->check(hil::runtime::float_range(0.0, hil::runtime::kMaxSeconds));
    app.add_option("--summary-json", o.summary, "write the counters here at exit");
    app.add_option("--ready-file", o.ready_file, "write this file once both buses are open");
    if (const auto rc = hil::runtime::parse_command_line(app, argc, argv, "hil-gatewayd")) return *rc;
    return run(o);
  });
}
