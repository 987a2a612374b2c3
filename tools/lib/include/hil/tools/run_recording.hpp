// A HIL run's recording, assembled from the daemons' own records (bridge/run_record.hpp) rather
// than taken from a multicast receiver: `telemetry.lcm` in the LCM log format (lcm-logplayer,
// `hil report`, the console's replay read it) holds every record, timing sample and run event the
// daemons produced, on one clock, with the operators' actions from the live stream in their
// places; and what the live stream (lcm-logger's `telemetry-live.lcm`) lost is stated, not hidden.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "hil/bridge/run_record.hpp"
#include "hil_lcm/run_event_t.hpp"

namespace hil::tools {

// One daemon instance's record, and whether the run meant it to end by SIGKILL (a process fault).
struct RecordSource {
  std::filesystem::path file;
  bool killed_by_scenario = false;
};

struct RecordingSummary {
  struct Source {
    std::string file, who, describe;
    std::uint64_t plant = 0, ecu = 0, rt = 0, events = 0;
    bool closed = false, killed_by_scenario = false;
    std::uint64_t overflowed = 0;
  };
  std::vector<Source> sources;
  // Per channel: messages in the assembled log, and in the live capture (absent: no capture).
  std::map<std::string, std::uint64_t> recorded, live;
  bool have_live = false;
  std::uint64_t operator_actions = 0;  // taken from the live capture
  // Why the run's own recording is incomplete (empty: complete).
  std::vector<std::string> problems;
  [[nodiscard]] bool complete() const noexcept { return problems.empty(); }
  // What the live capture lost, channel by channel ("" when it lost nothing or there was none).
  [[nodiscard]] std::string live_losses() const;
};

// Writes `out` (an LCM log) from `sources` (the plant's first; a missing file is a problem, not an
// exception), `events` (the run's own, from the tool that ran it: `hil run`'s live process faults,
// t_s and utime on the bench's clock) and the operator actions of `live` (lcm-logger's capture;
// may not exist). Both kinds of event are put on the plant's clock. Lockstep:
// every daemon's records are on bench time, put on the plant's clock origin; real time: each on
// its own origin (the records' utime counts from it), so the LCM timestamps of all are on one
// wall clock. Throws runtime::ConfigError if `out` cannot be written or a record is of another
// build.
RecordingSummary assemble_run_recording(const std::vector<RecordSource>& sources,
                                        const std::vector<hil_lcm::run_event_t>& events,
                                        const std::filesystem::path& live, bool lockstep,
                                        const std::filesystem::path& out);

// What a live capture lost against an assembled log: per channel counts, as `hil report` states
// them ("" when nothing). Reads both logs.
[[nodiscard]] std::string live_capture_losses(const std::filesystem::path& assembled,
                                              const std::filesystem::path& live);

}  // namespace hil::tools
