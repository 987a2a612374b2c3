// hil-gatewayd: the fault gateway. Sits between the plant's bus and the ECU's bus (two SocketCAN
// interfaces, or two UDP groups), as Linux's `cangw` would, and forwards every frame both ways
// through the scenario's bus faults (bridge/faults.hpp): the same BusFaultInjector as the offline
// run, so a fault case reacts the same offline and in lockstep. `hil run --ecu-can` starts it.
// Thin: the forwarding loop is bridge::run_gateway, the schedule the scenario loader's.
// --control-socket PATH: live faults during the run (`hil fault`): each datagram is the TOML of
// [[faults]] tables (start_s counted from now), read by the scenario's fault reader; the answer
// datagram says "ok: <fault> from <t> s" or "error: <why>".
//
// Exit codes: 0 stopped (SIGINT/SIGTERM, --max-run, --idle-stop); 1 an error; 2 a configuration error.
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <optional>
#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>
#include <sys/socket.h>
#include <sys/un.h>

#include "hil/bridge/fault_bus.hpp"
#include "hil/bridge/open_bus.hpp"
#include "hil/plant/scenario.hpp"
#include "hil/runtime/cli.hpp"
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

// Live faults on a Unix datagram socket (see the header).
class LiveFaults final : public hil::bridge::GatewayControl {
 public:
  LiveFaults(const std::string& path, std::uint64_t seed) : path_(path), seed_(seed) {
    sockaddr_un a{};
    if (path.size() >= sizeof a.sun_path) {
      throw hil::runtime::ConfigError("--control-socket " + path + ": longer than a socket path may be");
    }
    fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    if (fd_ < 0) throw std::runtime_error(std::string("control socket: ") + std::strerror(errno));
    a.sun_family = AF_UNIX;
    std::memcpy(a.sun_path, path.c_str(), path.size() + 1);
    ::unlink(path.c_str());
    if (::bind(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) {
      const int e = errno;
      ::close(fd_);
      throw std::runtime_error("control socket " + path + ": " + std::strerror(e));
    }
  }
  ~LiveFaults() override {
    ::close(fd_);
    ::unlink(path_.c_str());
  }
  LiveFaults(const LiveFaults&) = delete;
  LiveFaults& operator=(const LiveFaults&) = delete;
  [[nodiscard]] int fd() const noexcept override { return fd_; }
  [[nodiscard]] int added() const noexcept { return added_; }

  void on_readable(hil::bridge::BusFaultInjector& injector, std::int64_t now_ns) noexcept override {
    std::array<char, 8192> buf{};
    sockaddr_un from{};
    socklen_t from_len = sizeof from;
    const ssize_t n =
        ::recvfrom(fd_, buf.data(), buf.size() - 1, MSG_DONTWAIT, reinterpret_cast<sockaddr*>(&from), &from_len);
    if (n <= 0) return;
    std::string answer;
    try {
      auto root =
          hil::runtime::TomlReader::parse(std::string_view(buf.data(), static_cast<std::size_t>(n)), "live fault");
      auto faults = hil::bridge::read_faults(root, 1e9);
      root.finish();
      if (faults.empty()) throw hil::runtime::ConfigError("live fault: no [[faults]] table");
      for (const auto& f : faults) {
        if (f.layer() != hil::bridge::FaultLayer::kBus) {
          throw hil::runtime::ConfigError("live fault: " + f.label +
                                          ": the gateway applies bus faults only (I/O and process faults come from "
                                          "the scenario's [[faults]])");
        }
      }
      for (auto f : faults) {
        // "1: stop SpeedSensors" (its table number) -> "live 3: stop SpeedSensors" (the run's count).
        const auto colon = f.label.find(": ");
        f.label = "live " + std::to_string(++added_) + ": " +
                  (colon == std::string::npos ? f.label : f.label.substr(colon + 2));
        const std::int64_t length = f.end_ns == hil::bridge::kForever ? -1 : f.end_ns - f.start_ns;
        f.start_ns += now_ns;
        if (length >= 0) f.end_ns = f.start_ns + length;
        injector.add(f, seed_ * std::uint64_t{0x9E3779B97F4A7C15} +
                            static_cast<std::uint64_t>(added_) * std::uint64_t{0x2545F4914F6CDD1D});
        char line[256];
        if (length >= 0) {
          std::snprintf(line, sizeof line, "ok: %s from %.3f s to %.3f s (bench time)", f.label.c_str(),
                        static_cast<double>(f.start_ns) * 1e-9, static_cast<double>(f.end_ns) * 1e-9);
        } else {
          std::snprintf(line, sizeof line, "ok: %s from %.3f s to the end (bench time)", f.label.c_str(),
                        static_cast<double>(f.start_ns) * 1e-9);
        }
        answer += (answer.empty() ? "" : "\n") + std::string(line);
      }
    } catch (const std::exception& e) {
      answer = std::string("error: ") + e.what();
    }
    std::fprintf(stderr, "hil-gatewayd: %s\n", answer.c_str());
    if (from_len > sizeof(sa_family_t)) {
      (void)::sendto(fd_, answer.data(), answer.size(), MSG_DONTWAIT, reinterpret_cast<const sockaddr*>(&from),
                     from_len);
    }
  }

 private:
  std::string path_;
  std::uint64_t seed_;
  int fd_ = -1;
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
