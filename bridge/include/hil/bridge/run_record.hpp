// A daemon's own record of its run: every telemetry item it produces (its records, timing
// samples and run events), kept in a file it maps into memory, so that the run's recording does
// not depend on a multicast receiver keeping up (lcm-logger loses messages at lockstep speed).
//
//   configure time : the file is created at its full size (blocks reserved: no SIGBUS on a full
//                    disk later), mapped shared and every page written once;
//   each period    : append() LCM-encodes the item into the next free bytes and then publishes
//                    the new length (release order): no allocation, no system call, no lock;
//   the end        : close() marks the record complete and cuts the file to its length.
// A process killed by SIGKILL (a scenario's process fault) or one that crashes leaves what it had:
// the pages are the kernel's page cache, the length in the header counts only whole entries. The
// reader tells a closed record from one whose writer never closed it. The writer's clock origin
// (its time 0 on CLOCK_MONOTONIC and CLOCK_REALTIME) is in the header: `hil run` puts the records of
// daemons started at different times onto one clock with it (docs/telemetry.md, "The run's own
// records").
//
// File layout (little-endian host order; read by the same build's tools, which check the layout
// fingerprint): a 4096-byte header, then entries of [u32 bytes][u8 type][3 zero][payload padded to 8].
// Payload: the LCM encoding of plant_state_t / ecu_state_t / rt_stats_t / run_event_t.
#pragma once

#include <cstdint>
#include <string>
#include <variant>
#include <vector>

#include "hil/bridge/telemetry.hpp"

namespace hil::bridge {

// Bytes an item takes in a record (its entry header included). Constant per type except events
// (their text).
[[nodiscard]] std::size_t record_entry_bytes(const TelemetryItem& item) noexcept;
// A generous size for one control period of a daemon's record: its record, a timing sample and a
// few events.
[[nodiscard]] std::size_t record_bytes_per_period() noexcept;

struct RunRecordHeader;  // the file's first 4096 bytes (run_record.cpp)

class RunRecorder {
 public:
  // Creates (truncates) `path` with room for `capacity_bytes` of entries. `who` names the writer
  // (plantd, ecud). Throws std::runtime_error naming the file if it cannot be created, sized or
  // mapped.
  RunRecorder(const std::string& path, std::size_t capacity_bytes, const std::string& who);
  ~RunRecorder();  // close(), errors reported on stderr
  RunRecorder(const RunRecorder&) = delete;
  RunRecorder& operator=(const RunRecorder&) = delete;

  // The writer's time 0 (its records' utime counts from it) on CLOCK_MONOTONIC [ns]; the matching
  // CLOCK_REALTIME is taken at the call. Call before the first period.
  void set_origin(std::int64_t monotonic_ns) noexcept;
  // Real-time safe. False (and counted) when the record is full: the record is then incomplete,
  // which the reader reports.
  bool append(const TelemetryItem& item) noexcept;
  // Marks the record complete, unmaps it and cuts the file to its length. Idempotent. Throws
  // std::runtime_error if the file cannot be finished.
  void close();

  [[nodiscard]] std::uint64_t entries() const noexcept;
  [[nodiscard]] std::uint64_t overflowed() const noexcept;
  [[nodiscard]] const std::string& path() const noexcept { return path_; }

 private:
  std::string path_;
  int fd_ = -1;
  void* map_ = nullptr;
  std::size_t map_bytes_ = 0;
  RunRecordHeader* header_ = nullptr;
  unsigned char* data_ = nullptr;
  std::size_t capacity_ = 0;
};

// One entry of a record, decoded.
using RecordEntry =
    std::variant<hil_lcm::plant_state_t, hil_lcm::ecu_state_t, hil_lcm::rt_stats_t, hil_lcm::run_event_t>;

// What a record file holds.
struct RunRecordFile {
  std::string path, who;
  bool closed = false;           // its writer closed it (else: killed, crashed, or still running)
  std::uint64_t overflowed = 0;  // items the writer could not keep (the record was full)
  std::uint64_t capacity_bytes = 0, used_bytes = 0;
  std::int64_t origin_monotonic_ns = 0, origin_realtime_us = 0;
  std::vector<RecordEntry> entries;  // in the order the writer appended them
  [[nodiscard]] bool complete() const noexcept { return closed && overflowed == 0; }
  // One line: who, how many items of each kind, complete or why not.
  [[nodiscard]] std::string describe() const;
};

// Throws runtime::ConfigError naming the file if it is not a record of this build's layout or is
// damaged (an entry that does not decode).
[[nodiscard]] RunRecordFile read_run_record(const std::string& path);

}  // namespace hil::bridge
