// The bus fault injector at frame level: each kind does to the frames of its id, inside its window
// and nowhere else, what docs/testing.md says; faults are read from [[faults]] tables as a
// scenario gives them (the same reader), and bad tables are ConfigErrors naming the key.
#include "hil/bridge/faults.hpp"

#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "hil/bridge/can_db.hpp"
#include "hil/bridge/e2e.hpp"
#include "hil/bridge/frame_codec.hpp"
#include "hil/runtime/toml_reader.hpp"

namespace hil::bridge {
namespace {

namespace db = bridge::db;
constexpr std::int64_t kMs = 1'000'000;

std::vector<FaultSpec> faults(const std::string& toml, double duration_s = 10.0) {
  const auto path =
      std::filesystem::temp_directory_path() / ("hil_faults_test_" + std::to_string(::getpid()) + ".toml");
  std::ofstream(path) << toml;
  auto root = runtime::TomlReader::open(path);
  auto out = read_faults(root, duration_s);
  std::filesystem::remove(path);
  return out;
}

struct Emitted {
  Side to;
  CanFrame frame;
  std::int64_t at_ns;
};

struct Recorder final : FaultSink {
  std::vector<Emitted> out;
  std::int64_t now = 0;
  void emit(Side to, const CanFrame& frame) noexcept override { out.push_back({to, frame, now}); }
};

// A valid SpeedSensors frame with alive counter `counter` (ground speed 3 m/s, valid bits set).
CanFrame speed_frame(std::uint8_t counter) {
  db::SpeedSensors m{};
  m.ground_speed_mps = 3.0;
  m.wheel_speed_radps = 4.0;
  m.ground_speed_valid = 1;
  m.wheel_speed_valid = 1;
  CanFrame f{};
  (void)encode_frame(m, counter, f);
  return f;
}

// Feeds one SpeedSensors frame every 10 ms for `n` periods (and a ValveCommand back, which no
// SpeedSensors fault may touch); returns what came out.
std::vector<Emitted> run(BusFaultInjector& inj, int n, std::int64_t step_ns = 10 * kMs) {
  Recorder r;
  for (int k = 0; k < n; ++k) {
    r.now = k * step_ns;
    inj.advance(r.now, r);
    inj.on_frame(Side::kToEcu, speed_frame(static_cast<std::uint8_t>(k & 0x0F)), r.now, r);
    CanFrame cmd{};
    (void)encode_frame(db::ValveCommand{}, static_cast<std::uint8_t>(k & 0x0F), cmd);
    inj.on_frame(Side::kToPlant, cmd, r.now, r);
  }
  return r.out;
}

std::vector<Emitted> of_id(const std::vector<Emitted>& all, std::uint32_t id) {
  std::vector<Emitted> out;
  for (const auto& e : all) {
    if (e.frame.id == id) out.push_back(e);
  }
  return out;
}

TEST(BusFaults, StopDropsEveryFrameOfItsIdInItsWindowOnly) {
  BusFaultInjector inj(faults(R"([[faults]]
kind = "stop"
frame = "SpeedSensors"
start_s = 0.1
duration_s = 0.2
)"),
                       1);
  const auto out = run(inj, 50);
  const auto speed = of_id(out, db::SpeedSensors::kId);
  EXPECT_EQ(speed.size(), 30u);  // 50 less the 20 of [0.1 s, 0.3 s)
  for (const auto& e : speed) EXPECT_TRUE(e.at_ns < 100 * kMs || e.at_ns >= 300 * kMs) << e.at_ns;
  EXPECT_EQ(of_id(out, db::ValveCommand::kId).size(), 50u);
  EXPECT_EQ(inj.counters().dropped, 20u);
}

TEST(BusFaults, DropBurstTakesTheFirstNFramesAndRandomDropIsSeeded) {
  BusFaultInjector burst(faults(R"([[faults]]
kind = "drop"
frame = "SpeedSensors"
start_s = 0.0
burst = 3
)"),
                         1);
  EXPECT_EQ(of_id(run(burst, 20), db::SpeedSensors::kId).size(), 17u);
  const auto spec = faults(R"([[faults]]
kind = "drop"
frame = "SpeedSensors"
start_s = 0.0
probability = 0.3
)");
  BusFaultInjector a(spec, 7), b(spec, 7), c(spec, 8);
  const auto na = of_id(run(a, 2000), db::SpeedSensors::kId).size();
  EXPECT_EQ(na, of_id(run(b, 2000), db::SpeedSensors::kId).size());  // same seed, same losses
  EXPECT_NE(na, of_id(run(c, 2000), db::SpeedSensors::kId).size());
  EXPECT_NEAR(1.0 - static_cast<double>(na) / 2000.0, 0.3, 0.04);
}

TEST(BusFaults, DelayHoldsFramesInOrderWithinTheJitter) {
  BusFaultInjector inj(faults(R"([[faults]]
kind = "delay"
frame = "SpeedSensors"
start_s = 0.0
delay_s = 0.025
jitter_s = 0.004
)"),
                       1);
  Recorder r;
  for (int k = 0; k < 100; ++k) {
    for (int sub = 0; sub < 10; ++sub) {  // 1 ms resolution, as the plant's tick
      r.now = (k * 10 + sub) * kMs;
      inj.advance(r.now, r);
      if (sub == 0) inj.on_frame(Side::kToEcu, speed_frame(static_cast<std::uint8_t>(k & 0x0F)), r.now, r);
    }
  }
  ASSERT_GE(r.out.size(), 95u);
  for (std::size_t i = 0; i < r.out.size(); ++i) {
    const std::int64_t sent = static_cast<std::int64_t>(i) * 10 * kMs;
    EXPECT_GE(r.out[i].at_ns - sent, 25 * kMs) << i;
    EXPECT_LE(r.out[i].at_ns - sent, 30 * kMs) << i;  // 25 + 4 jitter, released on the next 1 ms tick
    EXPECT_EQ(e2e::alive_counter(r.out[i].frame), i & 0x0F) << i;
  }
  EXPECT_EQ(inj.next_due_ns() < kForever, r.out.size() < 100u);
}

TEST(BusFaults, FramesHeldByADelayThatEndsGoOutBeforeNewerOnes) {
  // 30 ms late for 0.2 s, one frame every 10 ms: at the end three frames are still held. The ECU
  // once received counters 13, 0, 14, 1, 15, 2 here; on a bus one sender's frames never overtake.
  BusFaultInjector inj(faults(R"([[faults]]
kind = "delay"
frame = "SpeedSensors"
start_s = 0.1
duration_s = 0.2
delay_s = 0.03
)"),
                       1);
  const auto speed = of_id(run(inj, 50), db::SpeedSensors::kId);
  ASSERT_EQ(speed.size(), 50u);
  for (std::size_t k = 0; k < speed.size(); ++k) {
    EXPECT_EQ(e2e::alive_counter(speed[k].frame), k & 0x0F) << k;
    if (k > 0) {
      EXPECT_GE(speed[k].at_ns, speed[k - 1].at_ns) << k;
    }
  }
  // The first frame after the end waits for the last held one (sent at 0.29 s, out at 0.32 s);
  // from 0.33 s frames go straight through again.
  EXPECT_EQ(speed[30].at_ns, 320 * kMs);
  EXPECT_EQ(speed[33].at_ns, 330 * kMs);
  EXPECT_EQ(inj.next_due_ns(), kForever);
}

TEST(BusFaults, AFullDelayQueueLosesFramesCountedAndNeverReorders) {
  // 1 s late, a frame every 0.1 ms: the queue is full after 4096 frames (0.41 s), and stays full
  // until the first is due at 1 s. The frames after the fault's end (0.45 s) would have to wait
  // behind the held ones: with no room they are lost too (counted), not sent ahead of them.
  BusFaultInjector inj(faults(R"([[faults]]
kind = "delay"
frame = "SpeedSensors"
start_s = 0.0
duration_s = 0.45
delay_s = 1.0
)"),
                       1);
  Recorder r;
  constexpr int kFrames = 5000;
  for (int k = 0; k <= kFrames; ++k) {
    r.now = k * kMs / 10;
    if (k == kFrames) r.now = 3000 * kMs;  // drain
    inj.advance(r.now, r);
    if (k == kFrames) break;
    CanFrame f = speed_frame(0);
    f.data[0] = static_cast<std::uint8_t>(k & 0xFF);
    f.data[1] = static_cast<std::uint8_t>(k >> 8);
    inj.on_frame(Side::kToEcu, f, r.now, r);
  }
  ASSERT_EQ(r.out.size(), BusFaultInjector::kQueueCapacity);
  EXPECT_EQ(inj.counters().queue_full, kFrames - BusFaultInjector::kQueueCapacity);
  for (std::size_t i = 0; i < r.out.size(); ++i) {
    ASSERT_EQ(r.out[i].frame.data[0] | (r.out[i].frame.data[1] << 8), static_cast<int>(i)) << "the oldest go out";
  }
}

TEST(BusFaults, DuplicateSendsCopies) {
  BusFaultInjector inj(faults(R"([[faults]]
kind = "duplicate"
frame = "SpeedSensors"
start_s = 0.0
copies = 2
)"),
                       1);
  const auto speed = of_id(run(inj, 10), db::SpeedSensors::kId);
  ASSERT_EQ(speed.size(), 30u);
  EXPECT_EQ(speed[0].frame, speed[1].frame);
  EXPECT_EQ(speed[1].frame, speed[2].frame);
}

TEST(BusFaults, CorruptCrcBreaksOnlyTheCrc) {
  BusFaultInjector inj(faults(R"([[faults]]
kind = "corrupt_crc"
frame = "SpeedSensors"
start_s = 0.0
)"),
                       1);
  const auto speed = of_id(run(inj, 16), db::SpeedSensors::kId);
  ASSERT_EQ(speed.size(), 16u);
  for (std::size_t k = 0; k < speed.size(); ++k) {
    const CanFrame good = speed_frame(static_cast<std::uint8_t>(k));
    EXPECT_FALSE(e2e::crc_ok(speed[k].frame));
    for (int b = 0; b < 7; ++b) EXPECT_EQ(speed[k].frame.data[b], good.data[b]);
  }
}

TEST(BusFaults, FreezeAndJumpTheAliveCounterWithAValidCrc) {
  BusFaultInjector freeze(faults(R"([[faults]]
kind = "freeze_counter"
frame = "SpeedSensors"
start_s = 0.05
)"),
                          1);
  const auto frozen = of_id(run(freeze, 20), db::SpeedSensors::kId);
  for (std::size_t k = 0; k < frozen.size(); ++k) {
    EXPECT_TRUE(e2e::crc_ok(frozen[k].frame));
    EXPECT_EQ(e2e::alive_counter(frozen[k].frame), k < 5 ? k : 5u) << k;
  }
  BusFaultInjector jump(faults(R"([[faults]]
kind = "jump_counter"
frame = "SpeedSensors"
start_s = 0.0
jump = 5
)"),
                        1);
  const auto jumped = of_id(run(jump, 20), db::SpeedSensors::kId);
  for (std::size_t k = 0; k < jumped.size(); ++k) {
    EXPECT_TRUE(e2e::crc_ok(jumped[k].frame));
    EXPECT_EQ(e2e::alive_counter(jumped[k].frame), (k + 5) & 0x0F) << k;
  }
}

TEST(BusFaults, WrongDlcShortensTheFrame) {
  BusFaultInjector inj(faults(R"([[faults]]
kind = "wrong_dlc"
frame = "SpeedSensors"
start_s = 0.0
dlc = 6
)"),
                       1);
  for (const auto& e : of_id(run(inj, 5), db::SpeedSensors::kId)) {
    EXPECT_EQ(e.frame.dlc, 6);
    EXPECT_EQ(e.frame.data[6], 0);
    EXPECT_EQ(e.frame.data[7], 0);
    db::SpeedSensors m;
    EXPECT_EQ(decode_frame(e.frame, m).status, codec::DecodeStatus::kWrongLength);
  }
}

TEST(BusFaults, CycleTimeForwardsOneFramePerNewCycle) {
  BusFaultInjector inj(faults(R"([[faults]]
kind = "cycle_time"
frame = "SpeedSensors"
start_s = 0.0
cycle_s = 0.05
)"),
                       1);
  const auto speed = of_id(run(inj, 100), db::SpeedSensors::kId);
  ASSERT_EQ(speed.size(), 20u);
  for (std::size_t i = 1; i < speed.size(); ++i) EXPECT_EQ(speed[i].at_ns - speed[i - 1].at_ns, 50 * kMs);
}

TEST(BusFaults, FlipAndForceRawBitsOfASignal) {
  BusFaultInjector flip(faults(R"([[faults]]
kind = "flip_bits"
frame = "SpeedSensors"
signal = "GroundSpeed"
mask = 0x1
start_s = 0.0
)"),
                        1);
  for (const auto& e : of_id(run(flip, 5), db::SpeedSensors::kId)) {
    EXPECT_TRUE(e2e::crc_ok(e.frame));  // recompute_crc defaults to true: the sender's data is wrong
    db::SpeedSensors m;
    ASSERT_EQ(decode_frame(e.frame, m).status, codec::DecodeStatus::kOk);
    EXPECT_NEAR(m.ground_speed_mps, 3.0001, 1e-9);  // raw 30000 ^ 1
    EXPECT_NEAR(m.wheel_speed_radps, 4.0, 1e-9);
  }
  BusFaultInjector force(faults(R"([[faults]]
kind = "force_raw"
frame = "SpeedSensors"
signal = "GroundSpeed"
raw = 0
recompute_crc = false
start_s = 0.0
)"),
                         1);
  for (const auto& e : of_id(run(force, 5), db::SpeedSensors::kId)) {
    EXPECT_FALSE(e2e::crc_ok(e.frame));  // the data changed on the wire: the CRC no longer matches
    db::SpeedSensors m;
    ASSERT_EQ(decode_frame(e.frame, m).status, codec::DecodeStatus::kOk);
    EXPECT_EQ(m.ground_speed_mps, 0.0);
  }
}

TEST(BusFaults, AHighPriorityFloodBlocksLowerIdsAndALowOneDoesNot) {
  // 0x000 at 10 kHz, 8 bytes: above 100 % of 500 kbit/s; wins every arbitration.
  BusFaultInjector high(faults(R"([[faults]]
kind = "flood"
id = "0x000"
rate_Hz = 10000
start_s = 0.1
duration_s = 0.1
)"),
                        1);
  const auto out = run(high, 30, kMs * 10);
  EXPECT_EQ(of_id(out, db::SpeedSensors::kId).size(), 20u);
  EXPECT_EQ(of_id(out, db::ValveCommand::kId).size(), 20u);
  const auto flood = of_id(out, 0x000);
  EXPECT_NEAR(static_cast<double>(flood.size()), 1000.0, 10.0);  // ~10 kHz for 0.1 s, released per advance
  for (const auto& e : flood) EXPECT_EQ(e.to, Side::kBoth);
  // 0x7FF at 1 kHz: loses every arbitration, blocks nothing.
  BusFaultInjector low(faults(R"([[faults]]
kind = "flood"
id = "0x7FF"
rate_Hz = 1000
start_s = 0.0
)"),
                       1);
  const auto out_low = run(low, 30);
  EXPECT_EQ(of_id(out_low, db::SpeedSensors::kId).size(), 30u);
  EXPECT_GT(of_id(out_low, 0x7FF).size(), 250u);
}

TEST(BusFaults, TheLockstepClockIsNeverTouched) {
  BusFaultInjector inj(faults(R"([[faults]]
kind = "stop"
frame = "LockstepSync"
start_s = 0.0
[[faults]]
kind = "flood"
id = "0x000"
rate_Hz = 20000
start_s = 0.0
)"),
                       1);
  Recorder r;
  CanFrame sync{};
  (void)encode_frame(db::LockstepSync{}, 0, sync);
  inj.on_frame(Side::kToEcu, sync, 0, r);
  ASSERT_EQ(of_id(r.out, db::LockstepSync::kId).size(), 1u);
  EXPECT_EQ(r.out.back().frame, sync);
}

TEST(BusFaults, AFrameNoBusCarriesPassesThroughUnfaulted) {
  // No CanBus delivers one; if one came, it goes on for the sink's bus to refuse, not faulted
  // (nor indexed by an id outside the 11 bits).
  BusFaultInjector inj(faults(R"([[faults]]
kind = "flood"
id = "0x000"
rate_Hz = 20000
start_s = 0.0
)"),
                       1);
  Recorder r;
  CanFrame bad = speed_frame(0);
  bad.id = kMaxStandardId + 1;
  inj.on_frame(Side::kToEcu, bad, 0, r);
  ASSERT_EQ(of_id(r.out, bad.id).size(), 1u);
  EXPECT_EQ(of_id(r.out, bad.id)[0].frame, bad);
  EXPECT_EQ(inj.counters().blocked_by_flood, 0u);
}

TEST(BusFaults, BadTablesAreConfigErrorsNamingTheKey) {
  const auto error_of = [](const std::string& toml) {
    try {
      (void)faults(toml, 10.0);
    } catch (const runtime::ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  EXPECT_NE(error_of("[[faults]]\nkind = \"teleport\"\nframe = \"SpeedSensors\"\nstart_s = 0\n").find("kind"),
            std::string::npos);
  EXPECT_NE(error_of("[[faults]]\nkind = \"stop\"\nstart_s = 0\n").find("frame"), std::string::npos);
  EXPECT_NE(error_of("[[faults]]\nkind = \"stop\"\nframe = \"NoSuchFrame\"\nstart_s = 0\n").find("NoSuchFrame"),
            std::string::npos);
  EXPECT_NE(error_of("[[faults]]\nkind = \"stop\"\nframe = \"SpeedSensors\"\nstart_s = 0\ncolour = 1\n").find("colour"),
            std::string::npos);
  EXPECT_NE(error_of("[[faults]]\nkind = \"wrong_dlc\"\nframe = \"SpeedSensors\"\nstart_s = 0\ndlc = 8\n").find("dlc"),
            std::string::npos);
  EXPECT_NE(error_of("[[faults]]\nkind = \"drop\"\nframe = \"SpeedSensors\"\nstart_s = 0\nprobability = 1.5\n")
                .find("probability"),
            std::string::npos);
}

}  // namespace
}  // namespace hil::bridge
