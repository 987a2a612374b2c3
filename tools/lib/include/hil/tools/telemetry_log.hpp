// Reading telemetry back from an LCM log (lcm-logger's, or the offline mode's): the run series
// for the metrics, the scenario edges from the run events, and how much of the file was readable.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "hil/bridge/telemetry.hpp"
#include "hil/tools/metrics.hpp"

namespace hil::tools {

struct TelemetryLog {
  std::vector<hil_lcm::plant_state_t> plant;  // the plant records: compute_metrics(plant, ...)
  std::vector<hil_lcm::ecu_state_t> ecu;
  std::vector<hil_lcm::run_event_t> events;
  // The recorder's receive time of each plant / ECU record (the LCM event's timestamp, us).
  std::vector<std::int64_t> plant_received_us, ecu_received_us;
  std::vector<double> soil_edges, target_edges;
  std::string scenario, controller;  // from the run-start event
  // The runs the file holds (a run-start event, or the plant's time going back, begins one), each
  // "scenario/controller" as its run-start event says ("?" without one); the records above are the
  // selected run's (all of them when none was selected).
  std::vector<std::string> runs;
  std::map<std::string, std::uint64_t> events_per_channel;
  std::uint64_t events_read = 0;
  std::uint64_t undecodable = 0;            // events whose payload did not decode as their channel's type
  std::uint64_t missing_events = 0;         // gaps in the log's event numbers (corruption skipped over)
  std::uint64_t missing_plant_samples = 0;  // gaps in the plant's sample ticks (lost in transport)
  std::uintmax_t bytes_readable = 0;
  std::uintmax_t file_size = 0;
  bool has_run_end = false;
  [[nodiscard]] bool complete() const noexcept {
    return bytes_readable == file_size && undecodable == 0 && missing_events == 0 && missing_plant_samples == 0 &&
           has_run_end;
  }
  [[nodiscard]] std::string describe() const;  // one line: what was readable
};

// Throws runtime::ConfigError if the file does not exist or is not an LCM log at all. `run`: the
// run to read (1-based; 0: every record, whatever run it belongs to).
[[nodiscard]] TelemetryLog read_telemetry_log(const std::string& path, std::size_t run = 0);

// Real time: plantd and ecud each stamp their records with their own clock (time since each one
// started), so the ECU's times are off the plant's by the gap between the starts. One recorder
// received both on one clock: the ECU's records are moved onto the plant's time by the difference
// of the median (receive time - record time) of each; an ecud that was restarted (its utime steps
// back) is moved instance by instance. Returns the first instance's shift [s] (0 when either side
// has no records).
double rebase_ecu_onto_plant_time(TelemetryLog& log);

}  // namespace hil::tools
