// libFuzzer target: the LCM log reader of `hil report` and `hil test` (read_telemetry_log) on any
// bytes: a log cut short, corrupted, or not a log at all. Outcome: what was readable, with the
// loss counted (TelemetryLog::describe), or ConfigError for a file that holds no event.
// Seed corpus: test/fuzz/corpus/lcm_log (short logs written by the offline mode).
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "fuzz_support.hpp"
#include "hil/runtime/toml_reader.hpp"
#include "hil/tools/telemetry_log.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto& dir = hil::fuzz::work_dir("lcm_log");
  const auto path = hil::fuzz::write_input(dir, "telemetry.lcm", data, size);
  try {
    const hil::tools::TelemetryLog log = hil::tools::read_telemetry_log(path.string());
    if (log.bytes_readable > log.file_size) std::abort();
    (void)log.describe();
    (void)log.complete();
  } catch (const hil::runtime::ConfigError&) {
  }
  return 0;
}
