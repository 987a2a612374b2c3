// hil_can_busload [bitrate_bps]: prints the worst-case load of the periodic frames of
// config/can/hil.dbc (compiled in through the generated codec), by default at its Baudrate.
#include <cstdio>
#include <cstdlib>
#include <string>

#include "hil/bridge/bus_load.hpp"

int main(int argc, char** argv) {
  std::uint32_t bitrate_bps = hil::bridge::db::kBusBitrate_bps;
  if (argc > 2 || (argc == 2 && std::string(argv[1]) == "--help")) {
    std::fprintf(stderr, "usage: %s [bitrate_bps]   (default %u, the DBC's Baudrate)\n", argv[0],
                 static_cast<unsigned>(bitrate_bps));
    return argc == 2 ? 0 : 2;
  }
  if (argc == 2) {
    char* end = nullptr;
    const unsigned long value = std::strtoul(argv[1], &end, 10);
    if (end == argv[1] || *end != '\0' || value == 0 || value > 1'000'000UL) {
      std::fprintf(stderr, "%s: bitrate '%s' is not an integer in 1..1000000 bit/s\n", argv[0],
                   argv[1]);
      return 2;
    }
    bitrate_bps = static_cast<std::uint32_t>(value);
  }
  const hil::bridge::BusLoad load = hil::bridge::worst_case_bus_load(bitrate_bps);
  std::printf("Worst-case bus load of %s (%s) at %u bit/s, periodic frames only\n",
              hil::bridge::db::kDatabaseName, hil::bridge::db::kDatabaseVersion,
              static_cast<unsigned>(bitrate_bps));
  std::printf("%-6s %-14s %4s %9s %10s %10s %8s\n", "id", "frame", "dlc", "cycle_ms", "bits/frame",
              "bit/s", "load_%");
  for (std::size_t i = 0; i < load.frame_count; ++i) {
    const hil::bridge::FrameLoad& f = load.frames[i];
    std::printf("0x%03X  %-14s %4u %9u %10u %10.0f %8.3f\n", static_cast<unsigned>(f.id), f.name,
                static_cast<unsigned>(f.dlc), static_cast<unsigned>(f.cycle_time_ms),
                static_cast<unsigned>(f.frame_bits), f.bits_per_s, 100.0 * f.load);
  }
  std::printf("total %47.0f %8.3f\n", load.bits_per_s, 100.0 * load.load);
  std::printf("(%zu event-driven frames not included; bits/frame include worst-case stuffing and "
              "the 3-bit interframe space)\n",
              load.skipped_event_frames);
  return 0;
}
