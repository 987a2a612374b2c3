// A daemon's own record of its run: every item appended comes back in order and decoded; a full
// record counts what it could not keep and says so; a writer killed by SIGKILL leaves what it had;
// a stalled live stream loses nothing of the record; a file that is not a record is refused.
#include "hil/bridge/run_record.hpp"

#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include <gtest/gtest.h>
#include <sys/wait.h>

#include "hil/runtime/alloc_counter.hpp"
#include "hil/runtime/toml_reader.hpp"

namespace hil::bridge {
namespace {

namespace fs = std::filesystem;

fs::path tmp(const std::string& name) {
  return fs::temp_directory_path() / ("hil_run_record_" + std::to_string(::getpid()) + "_" + name);
}

hil_lcm::plant_state_t plant(std::int64_t k) {
  hil_lcm::plant_state_t p{};
  p.tick = k * 10;
  p.utime = k * std::int64_t{10'000};
  p.t_s = static_cast<double>(k) * 0.01;
  p.slip = 0.2 + 1e-3 * static_cast<double>(k);
  return p;
}

TEST(RunRecord, EveryItemComesBackInOrder) {
  const auto path = tmp("order.rec");
  {
    RunRecorder r(path.string(), 1000 * record_bytes_per_period(), "plantd");
    ASSERT_TRUE(r.append(run_start_event("soil", "smc")));
    for (int k = 0; k < 1000; ++k) {
      ASSERT_TRUE(r.append(plant(k)));
      hil_lcm::rt_stats_t st{};
      st.utime = k * std::int64_t{10'000};
      st.ticks = k;
      ASSERT_TRUE(r.append(st));
    }
    ASSERT_TRUE(r.append(EventSample::make(10.0, hil_lcm::run_event_t::RUN_END, 0.0, "")));
    EXPECT_EQ(r.entries(), 2002U);
    r.close();
  }
  const auto f = read_run_record(path.string());
  EXPECT_TRUE(f.complete());
  EXPECT_EQ(f.who, "plantd");
  ASSERT_EQ(f.entries.size(), 2002U);
  const auto& start = std::get<hil_lcm::run_event_t>(f.entries.front());
  EXPECT_EQ(start.kind, std::int8_t{hil_lcm::run_event_t::RUN_START});
  EXPECT_EQ(start.text, "soil/smc");
  for (int k = 0; k < 1000; ++k) {
    const auto& p = std::get<hil_lcm::plant_state_t>(f.entries[1 + 2 * static_cast<std::size_t>(k)]);
    EXPECT_EQ(p.tick, k * 10);
    EXPECT_EQ(p.slip, plant(k).slip);  // bit for bit
    EXPECT_EQ(std::get<hil_lcm::rt_stats_t>(f.entries[2 + 2 * static_cast<std::size_t>(k)]).ticks, k);
  }
  EXPECT_EQ(std::get<hil_lcm::run_event_t>(f.entries.back()).kind, std::int8_t{hil_lcm::run_event_t::RUN_END});
  fs::remove(path);
}

TEST(RunRecord, EventEncodingIsLcmsOwn) {
  // The record encodes a run event from its fixed-size sample without building the message: the
  // same bytes as lcm-gen's encoder, for an empty, a short and a truncated text.
  for (const std::string& text : {std::string(), std::string("kp"), std::string(80, 'x')}) {
    const auto path = tmp("event.rec");
    const auto e = EventSample::make(1.25, hil_lcm::run_event_t::PARAMETER_CHANGE, 0.5, text.c_str());
    {
      RunRecorder r(path.string(), 4096, "ecud");
      ASSERT_TRUE(r.append(e));
    }
    const auto f = read_run_record(path.string());
    ASSERT_EQ(f.entries.size(), 1U);
    const auto& m = std::get<hil_lcm::run_event_t>(f.entries[0]);
    EXPECT_EQ(m.utime, e.utime);
    EXPECT_EQ(m.t_s, 1.25);
    EXPECT_EQ(m.value, 0.5);
    EXPECT_EQ(m.text, text.substr(0, 47));
    fs::remove(path);
  }
}

TEST(RunRecord, AFullRecordCountsWhatItLostAndSaysSo) {
  const auto path = tmp("full.rec");
  {
    RunRecorder r(path.string(), 10 * record_entry_bytes(plant(0)), "plantd");
    int kept = 0;
    for (int k = 0; k < 25; ++k) kept += r.append(plant(k)) ? 1 : 0;
    EXPECT_EQ(kept, 10);
    EXPECT_EQ(r.overflowed(), 15U);
  }
  const auto f = read_run_record(path.string());
  EXPECT_EQ(f.entries.size(), 10U);
  EXPECT_EQ(f.overflowed, 15U);
  EXPECT_FALSE(f.complete());
  EXPECT_NE(f.describe().find("INCOMPLETE"), std::string::npos) << f.describe();
  fs::remove(path);
}

TEST(RunRecord, AWriterKilledBySigkillLeavesWhatItHad) {
  const auto path = tmp("killed.rec");
  const auto ready = tmp("killed.ready");
  fs::remove(ready);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    RunRecorder r(path.string(), 100000 * record_bytes_per_period(), "ecud");
    for (int k = 0; k < 777; ++k) (void)r.append(plant(k));
    std::ofstream(ready) << "1";
    for (;;) ::pause();  // killed here, never closed
  }
  while (!fs::exists(ready)) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  ::kill(child, SIGKILL);
  int status = 0;
  ::waitpid(child, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status));
  const auto f = read_run_record(path.string());
  EXPECT_FALSE(f.closed);
  EXPECT_EQ(f.entries.size(), 777U);
  EXPECT_NE(f.describe().find("not closed"), std::string::npos);
  EXPECT_EQ(std::get<hil_lcm::plant_state_t>(f.entries.back()).tick, 7760);
  fs::remove(path);
  fs::remove(ready);
}

TEST(RunRecord, AppendDoesNotAllocate) {
  if (!runtime::allocation_counting_available()) GTEST_SKIP() << "no allocation counting under the sanitizers";
  const auto path = tmp("alloc.rec");
  RunRecorder r(path.string(), 200 * record_bytes_per_period(), "plantd");
  const auto e = EventSample::make(0.5, hil_lcm::run_event_t::SOIL_EDGE, 60000.0, "a text longer than fifteen");
  const auto before = runtime::allocation_count();
  for (int k = 0; k < 100; ++k) {
    (void)r.append(plant(k));
    (void)r.append(e);
  }
  EXPECT_EQ(runtime::allocation_count(), before);
  r.close();
  fs::remove(path);
}

TEST(RunRecord, AStalledLiveStreamLosesNothingOfTheRecord) {
  // The live hand-off drops when its ring is full; the record beside it keeps everything.
  class SlowSink final : public TelemetrySink {
   public:
    void write(const TelemetryItem& /*item*/) override { std::this_thread::sleep_for(std::chrono::milliseconds(2)); }
    [[nodiscard]] std::string where() const override { return "slow"; }
  } sink;
  const auto path = tmp("stalled.rec");
  {
    RunRecorder record(path.string(), 5000 * record_bytes_per_period(), "plantd");
    TelemetryPublisher pub(sink, 16);
    pub.record_to(&record);
    for (int k = 0; k < 5000; ++k) (void)pub.offer(plant(k));
    pub.stop();
    EXPECT_GT(pub.counters().dropped, 0U);
  }
  EXPECT_EQ(read_run_record(path.string()).entries.size(), 5000U);
  fs::remove(path);
}

TEST(RunRecord, NotARecordIsRefusedNamingTheFile) {
  const auto path = tmp("not.rec");
  std::ofstream(path) << std::string(5000, 'z');
  try {
    (void)read_run_record(path.string());
    FAIL() << "no error";
  } catch (const runtime::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos);
  }
  fs::remove(path);
  EXPECT_THROW((void)read_run_record(path.string()), runtime::ConfigError);  // gone
  EXPECT_THROW(RunRecorder("/nonexistent-dir/x.rec", 4096, "plantd"), std::runtime_error);
}

}  // namespace
}  // namespace hil::bridge
