// The real-time contract over the whole control loop: the plant executive with its node, sensors,
// valve driver and integrator, the ECU task with its node, input processing and each controller
// (built in, or from a library through the controller ABI),
// the in-memory bus and the telemetry hand-off allocate nothing per period. Measured as the
// difference between a run of 11 000 periods and one of 1 000 (what a run allocates once, at its
// start, is the same for both).
#include <gtest/gtest.h>

#include "../plant/plant_fixture.hpp"
#include "hil/ecu/design.hpp"
#include "hil/runtime/alloc_counter.hpp"
#include "hil/tools/offline.hpp"

namespace hil {
namespace {

// Takes every record, keeps none.
class NullSink final : public bridge::TelemetrySink {
 public:
  void write(const bridge::TelemetryItem& /*item*/) override { ++written; }
  [[nodiscard]] std::string where() const override { return "null"; }
  std::uint64_t written = 0;
};

std::uint64_t allocations_of_a_run(const std::string& controller, double duration_s) {
  auto scenario = test::scenario("steady");
  scenario.duration_s = duration_s;
  const auto plant_cfg = test::plant_config();
  const auto ecu_cfg = ecu::load_ecu_config(test::config_dir() / "ecu.toml");
  const auto profile = test::profile("bench");
  NullSink sink;
  const auto before = runtime::allocation_count();
  const auto r = tools::run_offline(plant_cfg, ecu_cfg, scenario, controller, profile, 3, &sink);
  const auto n = runtime::allocation_count() - before;
  EXPECT_EQ(r.plant.counters.failed_ticks, 0);
  EXPECT_GT(sink.written, static_cast<std::uint64_t>(2 * duration_s / 0.01));  // plant and ECU records
  return n;
}

TEST(Allocation, NoAllocationPerControlPeriodInTheWholeLoop) {
  if (!runtime::allocation_counting_available()) GTEST_SKIP() << "no allocation counter under the sanitizers";
  (void)allocations_of_a_run("smc", 1.0);  // once-per-process initialisations (static locals)
  // The built-ins, and controllers loaded from libraries (the ABI's path through dlopen).
  const std::string builtins_plugin = std::string("plugin:") + HIL_BUILTINS_PLUGIN + "#smc";
  const std::string c_plugin = std::string("plugin:") + HIL_PLUGIN_DIR + "/faulty_none.so#well";
  for (const std::string& c :
       {std::string("smc"), std::string("fuzzy-pid"), std::string("pid"), builtins_plugin, c_plugin}) {
    const auto short_run = allocations_of_a_run(c, 10.0);
    const auto long_run = allocations_of_a_run(c, 110.0);
    EXPECT_GT(short_run, 0u);  // the counter counts (a run's set-up allocates)
    EXPECT_EQ(long_run, short_run) << c << ": " << (long_run - short_run) << " allocations in 10 000 more periods";
  }
}

}  // namespace
}  // namespace hil
