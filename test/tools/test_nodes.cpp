// The plant's and the ECU's CAN nodes on an in-memory bus: end-to-end checks, safe states and
// their recovery, host commands, lockstep pairing.
#include <gtest/gtest.h>

#include "hil/bridge/frame_codec.hpp"
#include "hil/bridge/in_memory_can_bus.hpp"
#include "hil/config/ecu_config.hpp"
#include "hil/ecu/node.hpp"
#include "hil/plant/node.hpp"
#include "hil/tools/closed_loop.hpp"
#include "hil/tools/plant_session.hpp"
#include "../plant/plant_fixture.hpp"

namespace hil {
namespace {

namespace db = bridge::db;
constexpr std::int64_t kMs = 1'000'000;

struct Bench {
  config::PlantConfig cfg = test::plant_config();
  config::EcuConfig ecu_cfg = config::load_ecu_config(test::config_dir() / "ecu.toml");
  tools::PlantSession session{cfg, test::scenario("paper_a_soil_pulse_30s")};
  bridge::InMemoryCanBus bus{3};
  plant::PlantNode plant{session.integrator(), bus.endpoint(0), plant::PlantNodeSettings{}, 0};
  tools::EcuControllers controllers{ecu_cfg, session.operating_state()};
  ecu::EcuNode ecu{bus.endpoint(1), controllers.raw,
                   tools::ecu_node_settings(ecu_cfg, session.operating_state(), "smc", 0.2), 0};
  bridge::CanBus& tester = bus.endpoint(2);  // a third node: sniffs and injects
  std::int64_t now() { return session.integrator().tick() * kMs; }
  // One lockstep period; `ecu_alive` false leaves the ECU silent. Returns whether it was answered.
  bool period(bool ecu_alive = true) {
    const auto echo = plant.send_sensors();
    if (ecu_alive) {
      ecu.receive(now());
      ecu.run_period(now());
    }
    const bool answered = plant.receive(now(), echo);
    for (int i = 0; i < 10; ++i) {
      plant.apply(now());
      plant.step();
    }
    drain();
    return answered;
  }
  void drain() {
    bridge::CanFrame f{};
    bridge::RxTimestamp ts{};
    while (tester.receive(f, ts) == bridge::BusStatus::kOk) {
    }
  }
};

TEST(Nodes, EcuStartsInInitAndRunsAfterARecoveryRunOfValidFrames) {
  Bench b;
  for (int k = 0; k < 9; ++k) {
    EXPECT_TRUE(b.period());
    EXPECT_EQ(b.ecu.state(), db::EcuState::kInit) << k;
  }
  b.period();
  b.period();
  EXPECT_EQ(b.ecu.state(), db::EcuState::kRun);
}

TEST(Nodes, PlantHoldsTheValveNeutralWhenCommandsStopAndRecovers) {
  Bench b;
  for (int k = 0; k < 20; ++k) b.period();
  EXPECT_FALSE(b.plant.valve_forced_neutral());
  for (int k = 0; k < 9; ++k) b.period(false);  // 90 ms of silence: still holding the last command
  EXPECT_FALSE(b.plant.valve_forced_neutral());
  for (int k = 0; k < 3; ++k) b.period(false);  // past 100 ms: de-energised
  EXPECT_TRUE(b.plant.valve_forced_neutral());
  EXPECT_EQ(b.session.integrator().valve_voltage_V(), b.session.operating_state().params.valve.neutral_V);
  for (int k = 0; k < 5; ++k) b.period();  // a run of valid commands again
  EXPECT_FALSE(b.plant.valve_forced_neutral());
}

TEST(Nodes, EcuGoesSafeOnLostSensorsAndRecoversAfterValidFrames) {
  Bench b;
  for (int k = 0; k < 20; ++k) b.period();
  ASSERT_EQ(b.ecu.state(), db::EcuState::kRun);
  // The plant goes quiet for 150 ms while the ECU keeps its 10 ms task.
  for (int k = 1; k <= 15; ++k) b.ecu.run_period(b.now() + k * 10 * kMs);
  EXPECT_EQ(b.ecu.state(), db::EcuState::kSafe);
  EXPECT_EQ(b.ecu.last_valve_V(), 2.8f);
  EXPECT_NE(b.ecu.fault_flags() & db::EcuStatus::FaultFlagsBit::kSensorTimeout, 0);
  // Frames come back (time moves on from where the ECU was).
  b.session.integrator();  // plant state unchanged meanwhile
  int periods_to_run = 0;
  for (int k = 0; k < 30 && b.ecu.state() != db::EcuState::kRun; ++k, ++periods_to_run) {
    b.plant.send_sensors();
    const std::int64_t t = b.now() + (16 + k) * 10 * kMs;
    b.ecu.receive(t);
    b.ecu.run_period(t);
  }
  EXPECT_EQ(b.ecu.state(), db::EcuState::kRun);
  EXPECT_GE(periods_to_run, 9);  // the recovery run (10 valid frames per id)
}

TEST(Nodes, CorruptedFramesAreRejectedAndCountedNotUsed) {
  Bench b;
  for (int k = 0; k < 20; ++k) b.period();
  const auto applied = b.plant.counters().commands_applied;
  // A ValveCommand with a broken CRC, full lift voltage: must not reach the valve.
  db::ValveCommand bad;
  bad.valve_voltage_V = 5.0;
  bridge::CanFrame f{};
  bridge::encode_frame(bad, 7, f);
  f.data[f.dlc - 1] ^= 0xFF;
  b.tester.send(f);
  b.plant.receive(b.now());
  EXPECT_EQ(b.plant.counters().commands_applied, applied);
  EXPECT_EQ(b.plant.counters().commands_rejected, 1u);
  EXPECT_LT(b.plant.commanded_voltage_V(), 4.0);
  // A WheelSlip frame with a replayed counter reaches the ECU: rejected.
  const auto rejected = b.ecu.counters().sensor_frames_rejected;
  b.plant.send_sensors();
  bridge::CanFrame copy{};
  bridge::RxTimestamp ts{};
  while (b.tester.receive(f, ts) == bridge::BusStatus::kOk) {
    if (f.id == db::WheelSlip::kId) copy = f;
  }
  b.tester.send(copy);  // the same frame again
  b.ecu.receive(b.now());
  EXPECT_EQ(b.ecu.counters().sensor_frames_rejected, rejected + 1);
}

TEST(Nodes, HostCommandChangesTargetAndControllerAndEnable) {
  Bench b;
  for (int k = 0; k < 20; ++k) b.period();
  db::HostCommand cmd;
  cmd.target_slip = 0.27;
  cmd.controller_select = db::ControllerId::kPid;
  cmd.enable = false;
  bridge::CanFrame f{};
  bridge::encode_frame(cmd, 0, f);
  b.tester.send(f);
  b.period();
  EXPECT_NEAR(b.ecu.target_slip(), 0.27f, 1e-6f);
  EXPECT_EQ(b.ecu.controller_id(), db::ControllerId::kPid);
  EXPECT_FALSE(b.ecu.enabled());
  EXPECT_EQ(b.ecu.last_valve_V(), 2.8f);  // disabled: neutral
}

TEST(Nodes, ParamSetIsAnsweredWithParamAck) {
  Bench b;
  db::ParamSet req;
  req.param_id = static_cast<std::uint8_t>(ecu::EcuParam::kTargetSlip);
  req.param_value = 0.95f;  // out of range
  bridge::CanFrame f{};
  bridge::encode_frame(req, 0, f);
  b.tester.send(f);
  b.ecu.receive(0);
  bridge::RxTimestamp ts{};
  db::ParamAck ack;
  bool got = false;
  while (b.tester.receive(f, ts) == bridge::BusStatus::kOk) {
    if (f.id == db::ParamAck::kId) got = bridge::decode_frame(f, ack).status == bridge::codec::DecodeStatus::kOk;
  }
  ASSERT_TRUE(got);
  EXPECT_EQ(ack.param_status, db::ParamStatus::kOutOfRange);
  EXPECT_NEAR(ack.param_value, 0.2f, 1e-6f);
}

}  // namespace
}  // namespace hil
