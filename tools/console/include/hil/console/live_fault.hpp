// A live fault into a running `hil run`: the keys of one [[faults]] table (docs/testing.md), start_s
// counted from now, sent to the run's socket (its fault.control names it), where hil run routes
// it by its layer (bus: the fault gateway, --ecu-can; io: plantd; process: hil run itself); each
// reads it as a scenario's fault and answers. Used by `hil fault` and by `hil console`.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace hil::console {

// KEY=VALUE arguments -> the text of one [[faults]] table (start_s = 0 unless given). Values are
// TOML; a bare word is taken as a string (frame=SpeedSensors). ConfigError for a bad argument or
// a TOML syntax error.
[[nodiscard]] std::string fault_table(const std::vector<std::string>& key_values);

// The first [[faults]] table of a scenario or test case file (the fault catalogue's cases,
// test/hil/faults/), as fault_table gives it, start_s 0 (now) and its description. ConfigError
// if the file has none.
struct CatalogueFault {
  std::string name;  // the file's stem
  std::string description;
  std::string table;
};
[[nodiscard]] CatalogueFault catalogue_fault(const std::filesystem::path& file);
// Every *.toml of `dir` with a [[faults]] table, by name (files without one are left out).
[[nodiscard]] std::vector<CatalogueFault> fault_catalogue(const std::filesystem::path& dir);

struct FaultAnswer {
  int code = 0;      // 0 taken, 2 refused, 3 no run to take it (or no answer), 1 local error
  std::string text;  // the answer ("ok: <fault> from <t> s to <t> s (bench time)" or the reason), or what went wrong
};
// Sends `table` to the run in `run_folder` (its fault.control names the socket) and waits for the
// answer.
[[nodiscard]] FaultAnswer send_live_fault(const std::filesystem::path& run_folder, const std::string& table,
                                          double timeout_s);

}  // namespace hil::console
