// The ECU's input processing: slip from the two measured speeds through its filter, a sensor
// that reports no measurement (slip held, the filter re-seeded), depth through the nominal linkage map, the drive force
// from the engine torque, the static axle loads. Values worked by hand from the calibration below.
#include "hil/ecu/inputs.hpp"

#include <cmath>

#include <gtest/gtest.h>

namespace hil::ecu {
namespace {

InputCalibration calibration(float filter_s = 0.0f) {
  InputCalibration c;
  c.period_s = 0.01f;
  c.slip_filter_time_constant_s = filter_s;
  c.rolling_radius_m = 0.8f;
  c.depth_gain = 8.4f;
  return c;
}

RawInputs driving(float ground_mps, float wheel_rad_s) {
  RawInputs in;
  in.ground_speed_mps = ground_mps;
  in.ground_speed_valid = true;
  in.wheel_speed_rad_s = wheel_rad_s;
  in.wheel_speed_valid = true;
  in.stroke_m = 0.0883f;
  in.draft_N = 7000.0f;
  return in;
}

TEST(EcuInputs, SlipIsOneMinusGroundOverTheoreticalSpeed) {
  InputProcessing p(calibration());
  const auto& s = p.update(driving(1.6f, 2.5f), true);  // v_t = 2.0 m/s
  EXPECT_NEAR(s.theoretical_speed_mps, 2.0f, 1e-6f);
  EXPECT_NEAR(s.slip, 0.2f, 1e-6f);
  EXPECT_NEAR(p.update(driving(2.2f, 2.5f), true).slip, 0.0f, 0.0f);  // faster than the wheels: 0, not negative
}

TEST(EcuInputs, StandingOrStartingHasNoSlip) {
  InputProcessing p(calibration());
  EXPECT_EQ(p.update(driving(0.0f, 0.1f), true).slip, 0.0f);  // v_t = 0.08 m/s, below 0.1
}

// A speed that is not measured (a silent radar, a wheel sensor without pulses, invalid frames):
// the slip is unknown, it holds (no made-up full slip filtered into it), and the first valid
// measurement after it seeds the filter, so the slip is the measured one from then on.
TEST(EcuInputs, WithoutValidSpeedsTheSlipHoldsAndTheFirstValidOneReSeedsTheFilter) {
  InputProcessing p(calibration(0.05f));
  for (int k = 0; k < 100; ++k) (void)p.update(driving(1.6f, 2.5f), true);  // 0.2, settled
  auto silent = driving(0.0f, 2.5f);
  silent.ground_speed_valid = false;
  for (int k = 0; k < 50; ++k) EXPECT_NEAR(p.update(silent, false).slip, 0.2f, 1e-6f);  // 0.5 s held
  EXPECT_NEAR(p.unfiltered_slip(), 0.2f, 1e-6f);
  // Back: the first valid measurement (slip 0.3) is the slip, not 0.2 (or 0.95) filtered towards it.
  EXPECT_NEAR(p.update(driving(1.4f, 2.5f), true).slip, 0.3f, 1e-6f);
  // From then on the filter runs from there.
  EXPECT_NEAR(p.update(driving(1.6f, 2.5f), true).slip, 0.3f - 0.1f * (1.0f - std::exp(-0.2f)), 1e-5f);
}

TEST(EcuInputs, TheSlipFilterIsAFirstOrderLagWithItsTimeConstant) {
  InputProcessing p(calibration(0.05f));
  (void)p.update(driving(1.6f, 2.5f), true);  // starts at the first value: 0.2
  float slip = 0.0f;
  for (int k = 0; k < 5; ++k) slip = p.update(driving(1.4f, 2.5f), true).slip;  // 0.3 unfiltered, 50 ms
  EXPECT_NEAR(slip, 0.2f + 0.1f * (1.0f - std::exp(-1.0f)), 1e-5f);
  EXPECT_NEAR(p.unfiltered_slip(), 0.3f, 1e-6f);
}

TEST(EcuInputs, DepthComesFromTheHitchPositionThroughTheNominalMap) {
  InputProcessing p(calibration());
  auto in = driving(1.6f, 2.5f);
  in.stroke_m = 0.0883f + 0.01f;  // 1 cm of piston lifts the plough 8.4 cm
  EXPECT_NEAR(p.update(in, true).depth_m, 0.2f - 0.084f, 1e-6f);
  in.stroke_m = 0.2f;
  EXPECT_EQ(p.update(in, true).depth_m, 0.0f);  // out of the ground, not negative
}

TEST(EcuInputs, DriveForceFromEngineTorqueAndStaticAxleLoads) {
  const auto c = calibration();
  InputProcessing p(c);
  auto in = driving(1.6f, 2.5f);
  in.engine_torque_pct = 80.0f;
  const auto& s = p.update(in, true);
  const float torque = 0.8f * c.reference_torque_Nm;
  EXPECT_NEAR(s.drive_force_N, (torque - c.accessory_torque_Nm) * c.overall_ratio * c.driveline_efficiency / 0.8f,
              1.0f);
  EXPECT_NEAR(s.vertical_force_N, 0.2f * 7000.0f, 1e-3f);
  // Moments about the rear contact point; the loads add up to the weights plus R_V.
  const float front =
      (c.cg_ahead_of_rear_axle_m * c.tractor_weight_N - c.plough_cg_behind_rear_axle_m * c.plough_weight_N -
       c.draft_point_behind_rear_axle_m * 1400.0f + c.draft_depth_fraction * 0.2f * 7000.0f) /
      c.wheelbase_m;
  EXPECT_NEAR(s.front_axle_load_N, front, 0.5f);
  EXPECT_NEAR(s.rear_axle_load_N + s.front_axle_load_N, c.tractor_weight_N + c.plough_weight_N + 1400.0f, 0.5f);
  in.engine_torque_pct = 0.0f;  // motoring: no negative drive force
  EXPECT_EQ(p.update(in, true).drive_force_N, 0.0f);
}

}  // namespace
}  // namespace hil::ecu
