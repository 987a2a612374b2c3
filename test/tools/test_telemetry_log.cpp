// Telemetry logs: the offline mode's LCM log read back gives the in-process metrics exactly; a
// truncated or corrupted log is reported as such, never a crash.
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <vector>

#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include "../plant/plant_fixture.hpp"
#include "hil/ecu/design.hpp"
#include "hil/tools/offline.hpp"
#include "hil/tools/telemetry_log.hpp"

namespace hil {
namespace {

// Per-process names: ctest runs these tests in parallel processes.
std::filesystem::path tmp(const std::string& name) {
  return std::filesystem::temp_directory_path() / (std::to_string(::getpid()) + "_" + name);
}

struct Recorded {
  tools::Metrics in_process;
  std::filesystem::path log;
};

const Recorded& recorded() {
  static const Recorded r = [] {
    Recorded x;
    x.log = tmp("hil_test_telemetry.lcm");
    const auto scenario = test::scenario("paper_b_target_pulse_30s");
    {
      bridge::LcmLogSink sink(x.log.string());
      const auto run = tools::run_offline(test::plant_config(), ecu::load_ecu_config(test::config_dir() / "ecu.toml"),
                                          scenario, "smc", test::ideal(), 1, &sink);
      x.in_process = tools::compute_metrics(run.plant.series, run.plant.soil_edges, run.plant.target_edges,
                                            tools::MetricsSettings{});
    }
    return x;
  }();
  return r;
}

TEST(TelemetryLog, OfflineLogGivesTheInProcessMetricsExactly) {
  const auto& r = recorded();
  const auto log = tools::read_telemetry_log(r.log.string());
  EXPECT_TRUE(log.complete()) << log.describe();
  EXPECT_EQ(log.scenario, "paper_b_target_pulse_30s");
  EXPECT_EQ(log.controller, "smc");
  EXPECT_EQ(log.plant.size(), 3000u);
  EXPECT_EQ(log.ecu.size(), 3000u);
  EXPECT_EQ(log.target_edges.size(), 5u);
  const auto m = tools::compute_metrics(log.plant, log.soil_edges, log.target_edges, tools::MetricsSettings{});
  EXPECT_EQ(tools::metrics_json(m, "smc", "x"), tools::metrics_json(r.in_process, "smc", "x"));
}

// A capture left running over two runs (smc, then pid): two runs, each read on its own, and
// with the metrics of that run alone; `hil report` asks which (--run).
TEST(TelemetryLog, TwoRunsInOneLogAreToldApartAndReadOneByOne) {
  const auto path = tmp("hil_test_two_runs.lcm");
  const auto scenario = test::scenario("steady");
  std::vector<tools::Metrics> alone;
  {
    bridge::LcmLogSink sink(path.string());
    for (const char* c : {"smc", "pid"}) {
      const auto run = tools::run_offline(test::plant_config(), ecu::load_ecu_config(test::config_dir() / "ecu.toml"),
                                          scenario, c, test::ideal(), 1, &sink);
      alone.push_back(tools::compute_metrics(run.plant.series, run.plant.soil_edges, run.plant.target_edges,
                                             tools::MetricsSettings{}));
    }
  }
  const auto all = tools::read_telemetry_log(path.string());
  ASSERT_EQ(all.runs.size(), 2U);
  EXPECT_EQ(all.runs[0], "steady/smc");
  EXPECT_EQ(all.runs[1], "steady/pid");
  for (std::size_t k = 0; k < 2; ++k) {
    const auto one = tools::read_telemetry_log(path.string(), k + 1);
    EXPECT_EQ(one.controller, k == 0 ? "smc" : "pid");
    EXPECT_EQ(one.plant.size(), all.plant.size() / 2);
    EXPECT_EQ(one.ecu.size(), all.ecu.size() / 2);
    const auto m = tools::compute_metrics(one.plant, one.soil_edges, one.target_edges, tools::MetricsSettings{});
    EXPECT_EQ(tools::metrics_json(m, "c", "x"), tools::metrics_json(alone[k], "c", "x"));
  }
  std::filesystem::remove(path);
}

// On one clock a run's first plant record may sort before its run-start event: one run still.
TEST(TelemetryLog, RecordsBeforeTheirRunStartEventAreThatRunsOne) {
  const auto path = tmp("hil_test_start_after_record.lcm");
  {
    lcm::LogFile f(path.string(), "w");
    std::int64_t n = 0;
    const auto write = [&](const char* channel, auto& msg) {
      std::vector<std::uint8_t> buf(static_cast<std::size_t>(msg.getEncodedSize()));
      ASSERT_EQ(msg.encode(buf.data(), 0, static_cast<int>(buf.size())), static_cast<int>(buf.size()));
      lcm::LogEvent e{};
      e.eventnum = n++;
      e.timestamp = n;
      e.channel = channel;
      e.datalen = static_cast<std::int32_t>(buf.size());
      e.data = buf.data();
      ASSERT_EQ(f.writeEvent(&e), 0);
    };
    hil_lcm::plant_state_t p{};
    write(bridge::kChannelPlant, p);  // t = 0, before the start event
    hil_lcm::run_event_t start{};
    start.kind = hil_lcm::run_event_t::RUN_START;
    start.text = "steady/smc";
    write(bridge::kChannelEvents, start);
    for (int k = 1; k < 5; ++k) {
      p.t_s = 0.01 * k;
      p.tick = std::int64_t{10} * k;
      write(bridge::kChannelPlant, p);
    }
  }
  const auto log = tools::read_telemetry_log(path.string());
  ASSERT_EQ(log.runs.size(), 1U);
  EXPECT_EQ(log.runs[0], "steady/smc");
  EXPECT_EQ(log.plant.size(), 5U);
  std::filesystem::remove(path);
}

TEST(TelemetryLog, TruncatedLogIsReportedWithWhatWasReadable) {
  const auto& r = recorded();
  std::ifstream in(r.log, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto cut = tmp("hil_test_truncated.lcm");
  std::ofstream(cut, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size() / 3 + 17));
  const auto log = tools::read_telemetry_log(cut.string());
  EXPECT_FALSE(log.complete());
  EXPECT_FALSE(log.has_run_end);
  EXPECT_LT(log.bytes_readable, log.file_size);
  EXPECT_GT(log.plant.size(), 500u);
  EXPECT_LT(log.plant.size(), 1500u);
  EXPECT_NE(log.describe().find("truncated or corrupted"), std::string::npos) << log.describe();
}

TEST(TelemetryLog, CorruptedBytesAreReportedNotFatal) {
  const auto& r = recorded();
  std::ifstream in(r.log, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (std::size_t i = bytes.size() / 2; i < bytes.size() / 2 + 300; ++i) bytes[i] = static_cast<char>(bytes[i] ^ 0x5A);
  const auto bad = tmp("hil_test_corrupted.lcm");
  std::ofstream(bad, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  const auto log = tools::read_telemetry_log(bad.string());
  EXPECT_FALSE(log.complete()) << log.describe();
  EXPECT_GT(log.plant.size(), 1000u);
}

TEST(TelemetryLog, NotALogAtAll) {
  const auto junk = tmp("hil_test_junk.lcm");
  std::ofstream(junk) << "this is not an LCM log\n";
  EXPECT_THROW((void)tools::read_telemetry_log(junk.string()), runtime::ConfigError);
  EXPECT_THROW((void)tools::read_telemetry_log("/nonexistent.lcm"), runtime::ConfigError);
}

// Found by test/fuzz/fuzz_lcm_log: a run event whose text length field is 0 made lcm-gen's decoder
// throw std::length_error out of the reader; it is an undecodable event.
TEST(TelemetryLog, AStringLengthOfZeroIsAnUndecodableEvent) {
  hil_lcm::run_event_t ev{};
  ev.kind = hil_lcm::run_event_t::RUN_START;
  ev.text = "x/smc";
  std::vector<std::uint8_t> buf(static_cast<std::size_t>(ev.getEncodedSize()));
  ASSERT_EQ(ev.encode(buf.data(), 0, static_cast<int>(buf.size())), static_cast<int>(buf.size()));
  // The text is last: its int32 length (big endian) sits before its bytes (5 + the NUL).
  const std::size_t len_at = buf.size() - 6 - 4;
  ASSERT_EQ(buf[len_at + 3], 6);
  buf[len_at + 3] = 0;
  const auto path = tmp("hil_test_zero_length.lcm");
  {
    lcm::LogFile f(path.string(), "w");
    lcm::LogEvent e{};
    e.eventnum = 0;
    e.timestamp = 0;
    e.channel = bridge::kChannelEvents;
    e.datalen = static_cast<std::int32_t>(buf.size());
    e.data = buf.data();
    ASSERT_EQ(f.writeEvent(&e), 0);
  }
  const auto log = tools::read_telemetry_log(path.string());
  EXPECT_EQ(log.events_read, 1u);
  EXPECT_EQ(log.undecodable, 1u);
  EXPECT_FALSE(log.complete());
}

// Real time: each daemon stamps its records from its own start; the recorder's receive times put
// the ECU's onto the plant's clock, each ecud instance (a restart) on its own.
TEST(TelemetryLog, EcuRecordsAreRebasedOntoThePlantClockInstanceByInstance) {
  tools::TelemetryLog log;
  constexpr std::int64_t kWallUs = 1'000'000'000;  // the recorder's clock at plant time 0
  for (std::int64_t k = 0; k < 300; ++k) {
    hil_lcm::plant_state_t p{};
    p.t_s = 0.01 * static_cast<double>(k);
    log.plant.push_back(p);
    log.plant_received_us.push_back(kWallUs + 10'000 * k + 300 + (k % 7) * 40);  // delivery 300..540 us
  }
  // First ecud started 0.25 s before the plant; killed at plant time 1.5 s; the second started at
  // plant time 2.0 s. Each publishes at plant time + 0.4 ms.
  for (std::int64_t k = 0; k < 150; ++k) {
    hil_lcm::ecu_state_t e{};
    e.utime = 250'000 + 10'000 * k;
    log.ecu.push_back(e);
    log.ecu_received_us.push_back(kWallUs + 10'000 * k + 400);
  }
  for (std::int64_t k = 0; k < 100; ++k) {
    hil_lcm::ecu_state_t e{};
    e.utime = 10'000 * k;
    log.ecu.push_back(e);
    log.ecu_received_us.push_back(kWallUs + 2'000'000 + 10'000 * k + 400);
  }
  const double shift = tools::rebase_ecu_onto_plant_time(log);
  EXPECT_NEAR(shift, -0.25, 0.5e-3);
  for (std::size_t k = 0; k < 150; ++k) {
    EXPECT_NEAR(static_cast<double>(log.ecu[k].utime), 10'000.0 * static_cast<double>(k), 500.0) << k;
  }
  for (std::size_t k = 0; k < 100; ++k) {
    EXPECT_NEAR(static_cast<double>(log.ecu[150 + k].utime), 2'000'000.0 + 10'000.0 * static_cast<double>(k), 500.0)
        << k;
  }
}

}  // namespace
}  // namespace hil
