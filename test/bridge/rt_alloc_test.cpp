// The real-time path of the CAN layer does not allocate: encode/decode of every message, E2E
// protect/check/supervise, in-memory bus send/receive, the bus fault injector (every bus kind,
// frames held behind a delay that ends), over many simulated 10 ms periods.
// Allocations counted by the shared counter (hil_alloc_counter) over a test window.
#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <new>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

#include "hil/bridge/bus_load.hpp"
#include "hil/bridge/can_db.hpp"
#include "hil/bridge/e2e.hpp"
#include "hil/bridge/faults.hpp"
#include "hil/bridge/frame_codec.hpp"
#include "hil/bridge/in_memory_can_bus.hpp"
#include "hil/runtime/alloc_counter.hpp"

namespace {

using namespace hil::bridge;

constexpr std::int64_t kPeriod_ns = 10'000'000;
constexpr int kPeriods = 5000;

struct AllocationWindow {
  std::uint64_t start = hil::runtime::allocation_count();
  std::uint64_t count() const { return hil::runtime::allocation_count() - start; }
};

template <class Msg>
void send_one(CanBus& bus, e2e::AliveCounter& counter, std::uint64_t& saturations, const Msg& m = Msg{}) {
  CanFrame f;
  saturations += static_cast<std::uint64_t>(encode_frame(m, counter.next(), f).saturated_count());
  (void)bus.send(f);
}

TEST(RealTimePath, NoAllocationOverManyControlPeriods) {
  if (!hil::runtime::allocation_counting_available()) GTEST_SKIP() << "no allocation counter under the sanitizers";
  // Set-up (may allocate).
  InMemoryCanBus bus(2, 64);
  CanBus& plant = bus.endpoint(0);
  CanBus& ecu = bus.endpoint(1);
  const std::array<e2e::RxConfig, 4> rx{
      e2e::rx_config_for<db::SpeedSensors>(10 * kPeriod_ns), e2e::rx_config_for<db::HitchSensors>(10 * kPeriod_ns),
      e2e::rx_config_for<db::EngineStatus>(10 * kPeriod_ns), e2e::rx_config_for<db::PlantStatus>(10 * kPeriod_ns)};
  e2e::E2eChecker checker(rx, 0);
  e2e::AliveCounter c_slip, c_hitch, c_forces, c_axles, c_valve;
  std::uint64_t saturations = 0;
  std::uint64_t ok_frames = 0;
  std::uint64_t decode_flags = 0;

  std::uint64_t allocations = 0;
  {
    const AllocationWindow window;
    for (int period = 0; period < kPeriods; ++period) {
      const std::int64_t now = (period + 1) * kPeriod_ns;
      bus.set_time_ns(now);
      send_one<db::SpeedSensors>(plant, c_slip, saturations);
      send_one<db::HitchSensors>(plant, c_hitch, saturations);
      send_one<db::EngineStatus>(plant, c_forces, saturations,
                                 db::EngineStatus{.engine_speed_rpm = 2272.0, .actual_torque_pct = 40.0});
      send_one<db::PlantStatus>(plant, c_axles, saturations);

      CanFrame f;
      RxTimestamp ts;
      while (ecu.receive(f, ts) == BusStatus::kOk) {
        if (checker.check(f, ts.ns) != e2e::RxStatus::kOk) continue;
        ++ok_frames;
        switch (f.id) {
          case db::SpeedSensors::kId: {
            db::SpeedSensors m;
            decode_flags += decode_frame(f, m).out_of_range_signals;
            break;
          }
          case db::HitchSensors::kId: {
            db::HitchSensors m;
            decode_flags += decode_frame(f, m).out_of_range_signals;
            break;
          }
          default:
            break;
        }
      }
      checker.supervise(now);
      db::ValveCommand cmd;
      cmd.ecu_state = checker.all_valid() ? db::EcuState::kRun : db::EcuState::kInit;
      send_one(ecu, c_valve, saturations, cmd);
      while (plant.receive(f, ts) == BusStatus::kOk) {
        db::ValveCommand back;
        decode_flags += decode_frame(f, back).out_of_range_signals;
      }
      const BusLoad load = worst_case_bus_load();
      if (load.frame_count == 0) ++saturations;
    }
    allocations = window.count();
  }
  EXPECT_EQ(allocations, 0U);
  EXPECT_EQ(ok_frames, 4U * kPeriods);
  EXPECT_EQ(saturations, 0U);
  EXPECT_EQ(decode_flags, 0U);
  EXPECT_TRUE(checker.all_valid());
}

TEST(RealTimePath, TheCounterSeesAnAllocation) {
  if (!hil::runtime::allocation_counting_available()) GTEST_SKIP() << "no allocation counter under the sanitizers";
  // Guards the guard: the counting allocator is really in use.
  std::uint64_t n = 0;
  {
    const AllocationWindow window;
    auto* volatile p = new int(3);  // volatile: not elided
    delete p;
    n = window.count();
  }
  EXPECT_EQ(n, 1U);
}

TEST(RealTimePath, TheFaultInjectorDoesNotAllocate) {
  if (!hil::runtime::allocation_counting_available()) GTEST_SKIP() << "no allocation counter under the sanitizers";
  // Set-up (may allocate): delays that start and end (frames held behind them), with jitter and
  // copies, and a fault of every other bus kind on the same ids.
  std::vector<FaultSpec> faults;
  const auto fault = [&](FaultKind kind, std::uint32_t id, std::int64_t start_ns, std::int64_t end_ns) -> FaultSpec& {
    FaultSpec f;
    f.kind = kind;
    f.frame_id = id;
    f.start_ns = start_ns;
    f.end_ns = end_ns;
    return faults.emplace_back(f);
  };
  for (std::int64_t k = 0; k < 40; ++k) {
    const std::int64_t t = k * 1'000'000'000;
    FaultSpec& d = fault(FaultKind::kDelay, db::SpeedSensors::kId, t, t + 300'000'000);
    d.delay_ns = 35'000'000;
    d.jitter_ns = 15'000'000;
    fault(FaultKind::kDuplicate, db::SpeedSensors::kId, t + 200'000'000, t + 400'000'000).copies = 2;
    fault(FaultKind::kDelay, db::ValveCommand::kId, t + 500'000'000, t + 700'000'000).delay_ns = 30'000'000;
  }
  fault(FaultKind::kFreezeCounter, db::HitchSensors::kId, 0, kForever);
  fault(FaultKind::kDrop, db::ValveCommand::kId, 0, kForever).probability = 0.1;
  fault(FaultKind::kCycleTime, db::HitchSensors::kId, 0, kForever).cycle_ns = 20'000'000;
  FaultSpec& flood = fault(FaultKind::kFlood, 0x7FF, 0, kForever);
  flood.rate_Hz = 500.0;
  flood.dlc = 8;
  BusFaultInjector injector(faults, 1);
  struct CountingSink final : FaultSink {
    std::uint64_t frames = 0;
    void emit(Side, const CanFrame&) noexcept override { ++frames; }
  } sink;
  std::uint64_t allocations = 0;
  {
    AllocationWindow window;
    for (std::int64_t k = 0; k < kPeriods; ++k) {
      const std::int64_t now = k * kPeriod_ns;
      for (const std::uint32_t id : {db::SpeedSensors::kId, db::HitchSensors::kId}) {
        CanFrame f{};
        f.id = id;
        f.dlc = 8;
        (void)e2e::protect(f, static_cast<std::uint8_t>(k & 0x0F));
        injector.advance(now, sink);
        injector.on_frame(Side::kToEcu, f, now, sink);
      }
      CanFrame cmd{};
      cmd.id = db::ValveCommand::kId;
      cmd.dlc = 5;
      injector.advance(now + kPeriod_ns / 2, sink);
      injector.on_frame(Side::kToPlant, cmd, now + kPeriod_ns / 2, sink);
    }
    allocations = window.count();
  }
  EXPECT_EQ(allocations, 0U);
  EXPECT_GT(injector.counters().delayed, 1000U);
  EXPECT_GT(sink.frames, static_cast<std::uint64_t>(kPeriods) * 2);
}

}  // namespace
