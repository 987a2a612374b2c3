// Closed-loop test cases (`hil test`): a case is a scenario file (its signals, or `base = ...`, and
// its [[faults]]) with a [test] table (controller, profile, seed, modes) and [[expect]] tables:
// assertions over time windows on the recorded telemetry (the plant's and the ECU's records, the
// same in every mode: read back from the run's LCM log). Each assertion reports what it measured
// beside its bound. docs/testing.md teaches the format.
//
//   check = "reaches"  the condition first holds within `within_s` after the window's start
//   check = "holds"    the condition holds at every sample of the window
//   check = "never"    the condition holds at no sample of the window
//   check = "max" | "min" | "mean" | "max_abs" | "mean_abs"   a statistic of `signal` (minus
//                      `minus`, if given) over the window, `below` and/or `above` a bound
//   check = "longest"  the longest stretch of consecutive samples of the window in which the
//                      condition holds lasts less than `below_s` (e.g. the valve command saturated)
//   check = "finite"   no NaN or infinity in any recorded number
//   check = "complete" the log is complete (no gap, a run end) and holds every control period
//
// Conditions: `signal` with one of equals / not_equals / above / below (numbers; `equals` also
// takes the names of ecu.state: Init, Run, Safe, and of ecu.controller_id). Signals: plant.<column>
// and ecu.<column> (the CSV column names, docs/telemetry.md), ecu.fault_flags.<Bit> (the DBC's bit
// names). Windows: `from` and `until` are "start", "end", "fault_start", "fault_end" (of the fault
// numbered `fault`, 1-based; default 1), "recovery" (the first ECU period in Run at or after that
// fault's end), plus `after_s` / `until_after_s` offsets.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "hil/plant/scenario.hpp"
#include "hil/tools/telemetry_log.hpp"

namespace hil::tools {

enum class TestMode : std::uint8_t { kOffline, kLockstep, kRealtime };
[[nodiscard]] const char* to_string(TestMode m) noexcept;
[[nodiscard]] std::string modes_text(const std::vector<TestMode>& modes);  // "offline, lockstep"

struct Expectation {
  enum class Check : std::uint8_t {
    kReaches,
    kHolds,
    kNever,
    kMax,
    kMin,
    kMean,
    kMaxAbs,
    kMeanAbs,
    kFinite,
    kComplete,
    kLongest
  };
  enum class Ref : std::uint8_t { kStart, kEnd, kFaultStart, kFaultEnd, kRecovery };
  enum class Op : std::uint8_t { kNone, kEquals, kNotEquals, kAbove, kBelow };
  std::string name;
  Check check = Check::kHolds;
  std::string signal, minus;
  Op op = Op::kNone;
  double value = 0.0;                  // of the condition
  std::string value_text;              // as written (for reports)
  std::optional<double> below, above;  // statistics
  double within_s = 0.0;               // reaches
  double below_s = 0.0;                // longest
  Ref from = Ref::kStart, until = Ref::kEnd;
  int fault = 1;
  double after_s = 0.0, until_after_s = 0.0;
};

struct TestCase {
  std::filesystem::path path;
  std::string name;  // file stem
  plant::Scenario scenario;
  std::string controller = "smc";
  std::string profile = "bench";
  std::uint64_t seed = 1;
  std::vector<TestMode> modes{TestMode::kOffline};
  double lockstep_timeout_s = 0.25;
  std::vector<Expectation> expectations;
};

// Throws runtime::ConfigError naming the file, the table and the key.
[[nodiscard]] TestCase load_test_case(const std::filesystem::path& path);

struct AssertionResult {
  std::string name;
  bool passed = false;
  std::string measured;  // e.g. "60 ms", "0.0123", "Safe at 2.070 s"
  std::string bound;     // e.g. "<= 120 ms"
  std::string detail;    // for a failure: where it failed
};

struct CaseRecording {
  TelemetryLog log;
  double duration_s = 0.0;
  double period_s = 0.01;
};

[[nodiscard]] std::vector<AssertionResult> evaluate(const TestCase& c, const CaseRecording& rec);

// One case in one mode, for the JUnit report and the table.
struct CaseResult {
  std::string case_name, mode;
  std::filesystem::path folder;
  std::vector<AssertionResult> assertions;
  std::string error;  // the run itself failed (then no assertions)
  double seconds = 0.0;
  [[nodiscard]] bool passed() const noexcept;
};

// JUnit XML (the schema GitLab, GitHub and Jenkins read): one testsuite per case and mode, one
// testcase per assertion, a <failure> naming the assertion, its bound and the measured value.
[[nodiscard]] std::string junit_xml(const std::vector<CaseResult>& results);

}  // namespace hil::tools
