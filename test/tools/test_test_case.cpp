// `hil test`'s assertion language on records made by hand: check = "longest" (the longest stretch
// a condition holds in one go) measures what it says, passes and fails at its bound, and a case
// that lacks its keys is refused at load time.
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "hil/runtime/toml_reader.hpp"
#include "hil/tools/test_case.hpp"

namespace hil {
namespace {

// Per-process names: ctest runs these tests in parallel processes.
std::filesystem::path write_case(const std::string& name, const std::string& expect) {
  auto p = std::filesystem::temp_directory_path() / (std::to_string(::getpid()) + "_" + name + ".toml");
  std::ofstream(p) << "base = \"" << HIL_SOURCE_DIR << "/config/scenarios/steady.toml\"\n"
                   << "duration_s = 2.0\n[test]\nseed = 1\n"
                   << "[[faults]]\nkind = \"dropout\"\nsensor = \"ground_speed\"\nstart_s = 0.5\nduration_s = 0.5\n"
                   << "[[expect]]\n"
                   << expect;
  return p;
}

// ECU records every 10 ms for 2 s: valve_V 5 V in [0.20, 0.40) (20 periods, before the fault),
// [1.10, 1.23) (13 periods) and from 1.95 s to the end (5 periods), 2.8 V otherwise.
tools::CaseRecording recording() {
  tools::CaseRecording rec;
  rec.duration_s = 2.0;
  for (int k = 0; k < 200; ++k) {
    hil_lcm::ecu_state_t e{};
    e.utime = static_cast<std::int64_t>(k) * 10'000;
    const bool sat = (k >= 20 && k < 40) || (k >= 110 && k < 123) || k >= 195;
    e.valve_V = sat ? 5.0F : 2.8F;
    e.state = 1;
    rec.log.ecu.push_back(e);
  }
  return rec;
}

tools::AssertionResult run(const std::string& name, const std::string& expect) {
  const auto c = tools::load_test_case(write_case(name, expect));
  const auto r = tools::evaluate(c, recording());
  EXPECT_EQ(r.size(), 1u);
  return r.at(0);
}

const char* kAfterFault =
    "name = \"x\"\ncheck = \"longest\"\nsignal = \"ecu.valve_V\"\nabove = 4.999\nfrom = \"fault_end\"\n"
    "until = \"fault_end\"\nuntil_after_s = 0.5\n";

TEST(TestCaseLongest, MeasuresTheLongestStretchInTheWindow) {
  // [1.0, 1.5] s: only the 13-period stretch; the 20-period one before the fault is outside.
  const auto a = run("longest_pass", std::string(kAfterFault) + "below_s = 0.14\n");
  EXPECT_TRUE(a.passed) << a.measured << " | " << a.bound;
  EXPECT_EQ(a.measured, "0.130 s (13 samples from 1.100 s)");
}

TEST(TestCaseLongest, FailsAtItsBound) {
  const auto a = run("longest_fail", std::string(kAfterFault) + "below_s = 0.13\n");
  EXPECT_FALSE(a.passed) << a.measured << " | " << a.bound;
  const auto whole = run("longest_whole",
                         "name = \"x\"\ncheck = \"longest\"\nsignal = \"ecu.valve_V\"\n"
                         "above = 4.999\nbelow_s = 0.2\n");
  EXPECT_FALSE(whole.passed);
  EXPECT_EQ(whole.measured, "0.200 s (20 samples from 0.200 s)");
}

TEST(TestCaseLongest, AStretchAtTheEndOfTheSeriesGetsItsLastSpacing) {
  const auto a = run("longest_end",
                     "name = \"x\"\ncheck = \"longest\"\nsignal = \"ecu.valve_V\"\nabove = 4.999\n"
                     "from = \"fault_end\"\nafter_s = 0.5\nbelow_s = 1.0\n");
  EXPECT_TRUE(a.passed);
  EXPECT_EQ(a.measured, "0.050 s (5 samples from 1.950 s)");
}

TEST(TestCaseLongest, NeverHoldingIsZeroAndPasses) {
  const auto a = run("longest_never",
                     "name = \"x\"\ncheck = \"longest\"\nsignal = \"ecu.valve_V\"\nbelow = 0.001\n"
                     "below_s = 0.01\n");
  EXPECT_TRUE(a.passed);
  EXPECT_EQ(a.measured, "never");
}

TEST(TestCaseLongest, NeedsItsConditionAndBelowS) {
  EXPECT_THROW((void)tools::load_test_case(write_case("longest_no_bound",
                                                      "name = \"x\"\ncheck = \"longest\"\nsignal = \"ecu.valve_V\"\n"
                                                      "above = 4.999\n")),
               runtime::ConfigError);
  EXPECT_THROW((void)tools::load_test_case(write_case("longest_no_condition",
                                                      "name = \"x\"\ncheck = \"longest\"\nsignal = \"ecu.valve_V\"\n"
                                                      "below_s = 0.1\n")),
               runtime::ConfigError);
}

}  // namespace
}  // namespace hil
