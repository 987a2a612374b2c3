// The step API (tools/stepper.hpp): driven by a built-in controller's own instance, a stepped run
// is the offline run of that controller, bit for bit (same inputs, same seed, same series);
// resets, an abandoned run, faults that skip the controller and errors.
#include <cmath>

#include <gtest/gtest.h>

#include "../plant/plant_fixture.hpp"
#include "hil/ecu/config.hpp"
#include "hil/ecu/design.hpp"
#include "hil/tools/offline.hpp"
#include "hil/tools/stepper.hpp"

namespace hil {
namespace {

ecu::EcuConfig ecu_config() { return ecu::load_ecu_config(test::config_dir() / "ecu.toml"); }

// Drives the stepper with a fresh instance of built-in `name`, reset when the ECU resets its own.
tools::OfflineRun drive(tools::ControlStepper& s, const std::string& name, std::uint64_t seed, std::int64_t* steps) {
  const auto type = ecu::ControllerType::resolve(name);
  ecu::ControllerInstance c(type, ecu::controller_parameters(s.ecu_config(), type), s.calibration());
  const hil_controller_inputs* in = s.reset(seed);
  *steps = 0;
  while (in != nullptr) {
    if (s.info().controller_reset) c.reset();
    hil_controller_outputs out{};
    EXPECT_EQ(c.step(*in, out), 0);
    in = s.step(out.valve_V);
    ++*steps;
  }
  return *s.result();
}

void expect_same_series(const std::vector<hil_lcm::plant_state_t>& a, const std::vector<hil_lcm::plant_state_t>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].slip, b[i].slip) << "period " << i;
    ASSERT_EQ(a[i].valve_command_V, b[i].valve_command_V) << "period " << i;
    ASSERT_EQ(a[i].depth_m, b[i].depth_m) << "period " << i;
  }
}

TEST(ControlStepper, DrivenByTheBuiltInPidItIsTheOfflineRunBitForBit) {
  const auto bench = test::profile("bench");
  const auto scenario = test::scenario("paper_a_soil_pulse_30s");
  const auto offline = tools::run_offline(test::plant_config(), ecu_config(), scenario, "pid", bench, 7);
  tools::ControlStepper s(test::plant_config(), ecu_config(), scenario, bench);
  std::int64_t steps = 0;
  const auto stepped = drive(s, "pid", 7, &steps);
  expect_same_series(offline.plant.series, stepped.plant.series);
  EXPECT_GT(steps, 2900);  // 3000 periods, the first ones in Init
  EXPECT_FALSE(s.pending());
  EXPECT_THROW((void)s.step(2.8), std::logic_error);
  // Again, the same seed: the same run; another seed: another one.
  const auto again = drive(s, "pid", 7, &steps);
  expect_same_series(offline.plant.series, again.plant.series);
  const auto other = drive(s, "pid", 8, &steps);
  EXPECT_NE(other.plant.series[1500].slip, offline.plant.series[1500].slip);
}

TEST(ControlStepper, TheInfoIsThePlantsRecordOfTheNewestPeriod) {
  tools::ControlStepper s(test::plant_config(), ecu_config(), test::scenario("paper_a_soil_pulse_30s"),
                          test::profile("ideal"));
  const hil_controller_inputs* in = s.reset(1);
  ASSERT_NE(in, nullptr);
  for (int k = 0; k < 200 && in != nullptr; ++k) {
    ASSERT_NE(s.info().plant, nullptr);
    // The record of the period the previous voltage acted in: one period before these inputs.
    EXPECT_NEAR(s.info().plant->t_s, in->time_s - in->period_s, 1e-6);
    const double v = k % 2 == 0 ? 3.0 : 2.5;
    in = s.step(v);
    ASSERT_NE(in, nullptr);
    EXPECT_NEAR(s.info().plant->valve_command_V, v, 0.01);  // through the DBC
  }
  EXPECT_EQ(s.info().periods, 1);
}

TEST(ControlStepper, AResetInTheMiddleEndsTheRunAndStartsAfresh) {
  tools::ControlStepper s(test::plant_config(), ecu_config(), test::scenario("paper_a_soil_pulse_30s"),
                          test::profile("bench"));
  const hil_controller_inputs* in = s.reset(3);
  ASSERT_NE(in, nullptr);
  const float first_slip = in->slip;
  for (int k = 0; k < 100; ++k) in = s.step(4.0);
  ASSERT_NE(in, nullptr);
  in = s.reset(3);
  ASSERT_NE(in, nullptr);
  EXPECT_EQ(in->slip, first_slip);
  EXPECT_TRUE(s.info().controller_reset);
  // Abandoned again by the destructor (nothing leaks: the sanitizer build runs this too).
  for (int k = 0; k < 10; ++k) in = s.step(2.8);
}

TEST(ControlStepper, WhileTheEcuIsSafeItsControllerIsNotCalled) {
  // The radar's dropout: the ECU holds the valve neutral and skips its controller.
  const auto scenario =
      plant::load_scenario(std::filesystem::path(HIL_SOURCE_DIR) / "test/hil/faults/sensor_dropout_radar.toml");
  tools::ControlStepper s(test::plant_config(), ecu_config(), scenario, test::profile("ideal"));
  const hil_controller_inputs* in = s.reset(1);
  std::int64_t skipped = 0;
  bool reset_after = false;
  while (in != nullptr) {
    if (s.info().periods > 1) {
      skipped += s.info().periods - 1;
      reset_after = reset_after || s.info().controller_reset;
    }
    in = s.step(2.8);
  }
  EXPECT_GT(skipped, 10);
  EXPECT_TRUE(reset_after);
  EXPECT_GT(s.result()->ecu_periods_in_safe, 10U);
}

TEST(ControlStepper, AVoltageOutsideTheDriveRangeIsAControllerFault) {
  tools::ControlStepper s(test::plant_config(), ecu_config(), test::scenario("paper_a_soil_pulse_30s"),
                          test::profile("ideal"));
  const hil_controller_inputs* in = s.reset(1);
  in = s.step(NAN);
  while (in != nullptr) in = s.step(2.8);
  EXPECT_GE(s.result()->ecu_controller_faults, 1U);
  EXPECT_EQ(s.result()->ecu_controller_fault_cause, ecu::ControllerFaultCause::kNonFiniteOutput);
}

TEST(ControlStepper, ARunThatCannotStartThrowsFromReset) {
  const auto scenario =
      plant::load_scenario(std::filesystem::path(HIL_SOURCE_DIR) / "test/hil/faults/kill_plantd.toml");
  tools::ControlStepper s(test::plant_config(), ecu_config(), scenario, test::profile("ideal"));
  EXPECT_THROW((void)s.reset(1), runtime::ConfigError);
  EXPECT_FALSE(s.pending());
}

}  // namespace
}  // namespace hil
