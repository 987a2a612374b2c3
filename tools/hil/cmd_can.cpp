// CAN tools on the DBC: `hil busload` (worst-case bus load of the periodic frames),
// `hil can-encode` (a frame with alive counter and CRC, in cansend's format) and `hil can-log`
// (candump -l for any bus, the UDP one included: what `hil run` records a UDP bus with).
#include <time.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <tuple>

#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "hil/bridge/bus_load.hpp"
#include "hil/bridge/candump.hpp"
#include "hil/bridge/frame_codec.hpp"
#include "hil/bridge/open_bus.hpp"
#include "hil/runtime/cli.hpp"
#include "hil/runtime/output.hpp"
#include "hil/runtime/stop.hpp"
#include "hil/runtime/toml_reader.hpp"

namespace hil::cli {
namespace {

// Encodes message `name` with NAME=VALUE assignments (DBC signal name or struct field).
template <class Msg>
bool encode_named(const std::string& name, const std::vector<std::string>& sets, unsigned counter,
                  bridge::CanFrame& frame) {
  if (name != Msg::kName) return false;
  Msg m{};
  const auto& signals = Msg::kInfo.signals;
  for (const auto& s : sets) {
    const auto eq = s.find('=');
    if (eq == std::string::npos) throw runtime::ConfigError("\"" + s + "\": expected SIGNAL=VALUE");
    const std::string key = s.substr(0, eq);
    std::size_t i = 0;
    while (i < signals.size() && key != signals[i].name && key != signals[i].field) ++i;
    if (i == signals.size()) {
      std::string names;
      for (const auto& sig : signals) {
        if (!names.empty()) names += ", ";
        names += sig.name;
      }
      throw runtime::ConfigError(std::string(Msg::kName) + " has no signal \"" + key + "\" (" + names + ")");
    }
    double v = 0.0;
    try {
      v = std::stod(s.substr(eq + 1));
    } catch (const std::exception&) {
      throw runtime::ConfigError("\"" + s + "\": the value is not a number");
    }
    if (v < signals[i].minimum || v > signals[i].maximum) {
      throw runtime::ConfigError(std::string(signals[i].name) + " = " + s.substr(eq + 1) + " is outside [" +
                                 std::to_string(signals[i].minimum) + ", " + std::to_string(signals[i].maximum) + "]");
    }
    bridge::db::set_signal_value(m, i, v);
  }
  bridge::encode_frame(m, static_cast<std::uint8_t>(counter & 0xFU), frame);
  return true;
}

}  // namespace

void add_can_commands(CLI::App& app) {
  auto bitrate = std::make_shared<std::uint32_t>(bridge::db::kBusBitrate_bps);
  auto* bl = app.add_subcommand("busload", "Worst-case bus load of the DBC's periodic frames");
  bl->add_option("--bitrate", *bitrate, "bit/s (default: the DBC's Baudrate)")->check(CLI::Range(1u, 1000000u));
  bl->callback([bitrate] {
    const auto load = bridge::worst_case_bus_load(*bitrate);
    std::printf(
        "Worst-case bus load of %s at %u bit/s (periodic frames; worst-case bit stuffing and the 3-bit "
        "interframe space included)\n",
        bridge::db::kDatabaseName, static_cast<unsigned>(*bitrate));
    std::printf("%-6s %-14s %4s %9s %10s %10s %8s\n", "id", "frame", "dlc", "cycle_ms", "bits/frame", "bit/s",
                "load_%");
    for (std::size_t i = 0; i < load.frame_count; ++i) {
      const auto& f = load.frames[i];
      std::printf("0x%03X  %-14s %4u %9u %10u %10.0f %8.3f\n", static_cast<unsigned>(f.id), f.name,
                  static_cast<unsigned>(f.dlc), static_cast<unsigned>(f.cycle_time_ms),
                  static_cast<unsigned>(f.frame_bits), f.bits_per_s, 100.0 * f.load);
    }
    std::printf("total %47.0f %8.3f\n(%zu event-driven frames not included)\n", load.bits_per_s, 100.0 * load.load,
                load.skipped_event_frames);
    throw CommandResult{0};
  });

  struct EncodeOptions {
    std::string message;
    std::vector<std::string> sets;
    unsigned counter = 0;
  };
  auto e = std::make_shared<EncodeOptions>();
  auto* enc = app.add_subcommand("can-encode", "Encode a DBC frame with alive counter and CRC, as ID#DATA for cansend");
  enc->add_option("message", e->message, "message name, e.g. HostCommand")->required();
  enc->add_option("signals", e->sets, "SIGNAL=VALUE ... (DBC name or field name, physical units)");
  enc->add_option("--counter", e->counter, "alive counter 0..15")->check(CLI::Range(0u, 15u));
  enc->callback([e] {
    bridge::CanFrame f{};
    const bool found = std::apply(
        [&](auto... msgs) { return (encode_named<decltype(msgs)>(e->message, e->sets, e->counter, f) || ...); },
        bridge::db::AllMessages{});
    if (!found) throw runtime::ConfigError("no message \"" + e->message + "\" in the DBC");
    std::printf("%s\n", bridge::frame_text(f).c_str());
    throw CommandResult{0};
  });

  struct LogOptions {
    std::string can, dir = ".", name;
    double duration_s = 0.0;
    int rcvbuf = 4 << 20;
  };
  auto l = std::make_shared<LogOptions>();
  auto* log = app.add_subcommand(
      "can-log", "Record a bus in candump -l's format (candump-DATE_TIME.log) until SIGINT/SIGTERM; any bus, UDP too");
  log->add_option("--can", l->can, bridge::kBusSpecHelp)->required();
  log->add_option("--dir", l->dir, "folder of the log (made if missing)")->capture_default_str();
  log->add_option("--name", l->name, "interface name written on each line (default: the bus's name)");
  log->add_option("--duration", l->duration_s, "stop after this many seconds (0: at SIGINT/SIGTERM)")
      ->check(runtime::float_range(0.0, runtime::kMaxSeconds));
  log->add_option("--rcvbuf", l->rcvbuf, "socket receive buffer [bytes] (as candump -r; capped by net.core.rmem_max)")
      ->check(CLI::Range(0, 1 << 30))
      ->capture_default_str();
  log->callback([l] {
    auto bus = bridge::open_can_bus(l->can, l->rcvbuf);
    const std::string iface = l->name.empty() ? (bridge::is_udp_bus_spec(l->can) ? "udp" : l->can) : l->name;
    char stamp[64];
    const std::time_t now = std::time(nullptr);
    std::strftime(stamp, sizeof stamp, "candump-%Y-%m-%d_%H%M%S.log", std::localtime(&now));
    const auto path = std::filesystem::path(l->dir) / stamp;
    std::error_code mk;
    std::filesystem::create_directories(l->dir, mk);  // as hil run, sweep and paper make theirs
    if (mk) throw runtime::OutputError("hil can-log: cannot make the folder " + l->dir + ": " + mk.message());
    std::FILE* f = std::fopen(path.c_str(), "w");
    if (f == nullptr) {
      throw runtime::OutputError("hil can-log: cannot write " + path.string() + ": " + std::strerror(errno));
    }
    runtime::install_stop_handlers();
    std::fprintf(stderr, "hil can-log: %s -> %s\n", bridge::describe_bus(l->can, *bus).c_str(), path.c_str());
    const auto t_end = std::chrono::steady_clock::now() + std::chrono::duration<double>(l->duration_s);
    std::uint64_t frames = 0;
    bool write_failed = false;
    auto last_flush = std::chrono::steady_clock::now();
    while (!runtime::stop_requested() && (l->duration_s <= 0 || std::chrono::steady_clock::now() < t_end)) {
      if (!bus->wait(std::chrono::milliseconds(100))) continue;
      bridge::CanFrame fr{};
      bridge::RxTimestamp ts{};
      while (bus->receive(fr, ts) == bridge::BusStatus::kOk) {
        std::int64_t ns = ts.ns;
        if (ns == 0) {
          timespec t{};
          ::clock_gettime(CLOCK_REALTIME, &t);
          ns = static_cast<std::int64_t>(t.tv_sec) * 1'000'000'000 + t.tv_nsec;
        }
        if (std::fputs(bridge::candump_log_line(ns, iface, fr).c_str(), f) < 0) write_failed = true;
        ++frames;
      }
      if (std::chrono::steady_clock::now() - last_flush > std::chrono::seconds(1)) {
        write_failed = write_failed || std::fflush(f) != 0;
        last_flush = std::chrono::steady_clock::now();
      }
      if (write_failed) break;
    }
    write_failed = std::fclose(f) != 0 || write_failed;
    const auto c = bus->counters();
    std::fprintf(stderr,
                 "hil can-log: %llu frames; ignored %llu, malformed %llu, error frames %llu, overflow drops %llu\n",
                 static_cast<unsigned long long>(frames), static_cast<unsigned long long>(c.rx_ignored),
                 static_cast<unsigned long long>(c.rx_malformed), static_cast<unsigned long long>(c.rx_error_frames),
                 static_cast<unsigned long long>(c.rx_overflow_drops));
    if (write_failed) {
      std::fprintf(stderr, "hil can-log: error: writing %s failed\n", path.c_str());
      throw CommandResult{1};
    }
    throw CommandResult{0};
  });
}

}  // namespace hil::cli
