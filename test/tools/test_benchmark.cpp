// The benchmark's pieces (docs/benchmark.md): KPIs on series whose answers are known, the suite's
// freeze (a changed file is refused), its expansion into runs, a profile based on another, the
// mismatch at a fixed corner, and the cone index's physics (a wet patch raises the slip).
// hil score end to end (-j, Slurm, a plugin): test_score.py, test_slurm.py, test_sdk.py.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "hil/plant/assembly.hpp"
#include "hil/plant/config.hpp"
#include "hil/plant/profile.hpp"
#include "hil/plant/scenario.hpp"
#include "hil/runtime/toml_reader.hpp"
#include "hil/tools/batch.hpp"
#include "hil/tools/kpis.hpp"
#include "hil/tools/offline.hpp"
#include "hil/tools/suite.hpp"

namespace hil::tools {
namespace {

namespace fs = std::filesystem;
const fs::path kSrc = HIL_SOURCE_DIR;
const fs::path kSuite = kSrc / "config" / "benchmark" / "v1";

double kpi(const KpiValues& v, Kpi k) { return v[static_cast<std::size_t>(k)]; }

std::vector<hil_lcm::plant_state_t> series(std::size_t n, double period) {
  std::vector<hil_lcm::plant_state_t> s(n);
  for (std::size_t i = 0; i < n; ++i) {
    s[i].t_s = static_cast<double>(i) * period;
    s[i].target_slip = 0.2;
    s[i].slip = 0.2;
    s[i].valve_command_V = 2.8;
    s[i].theoretical_speed_mps = 2.0;
    s[i].distance_m = 1.6 * s[i].t_s;  // travel reduction 0.2
    s[i].drawbar_power_W = 50e3;
    s[i].tractive_efficiency = 0.7;
  }
  return s;
}

TEST(Kpis, ValveWearCountsItsTravelReversalsAndRails) {
  // 10 s at 10 ms: the command is a triangle between 2 V and 3 V with a period of 2 s (a reversal
  // at every peak and trough), then 1 s at the 5 V rail.
  auto s = series(1101, 0.01);
  for (std::size_t i = 0; i < 1000; ++i) {
    const double ph = std::fmod(s[i].t_s, 2.0);
    s[i].valve_command_V = ph < 1.0 ? 2.0 + ph : 4.0 - ph;
  }
  for (std::size_t i = 1000; i < s.size(); ++i) s[i].valve_command_V = 5.0;
  Metrics m{};
  KpiSettings ks;
  const auto v = compute_kpis(s, m, 0, ks);
  // Travel: 1 V up and 1 V down per 2 s for 10 s (10 V), then the jump from 2 V to 5 V (3 V).
  EXPECT_NEAR(kpi(v, Kpi::kValveTotalVariation), (10.0 + 3.0) / 11.0, 0.01);
  // Reversals at the peaks and troughs 1, 2, ..., 9 s and at 10 s (down, then up to the rail).
  EXPECT_NEAR(kpi(v, Kpi::kValveReversals), 10.0 / 11.0, 1e-9);
  EXPECT_NEAR(kpi(v, Kpi::kValveAtRails), 101.0 / 1101.0, 1e-9);
  EXPECT_NEAR(kpi(v, Kpi::kTravelReduction), 0.2, 1e-9);
  EXPECT_NEAR(kpi(v, Kpi::kDrawbarPower), 50.0, 1e-9);
  EXPECT_NEAR(kpi(v, Kpi::kTractiveEfficiency), 0.7, 1e-12);
  EXPECT_EQ(kpi(v, Kpi::kNeutralPeriods), 0.0);
}

TEST(Kpis, ItaeWeighsTheErrorByTheTimeSinceTheLastEdge) {
  auto s = series(1001, 0.01);      // 10 s
  for (auto& r : s) r.slip = 0.25;  // |e| = 0.05 throughout
  Metrics m{};
  m.mad = 0.05;
  const auto none = compute_kpis(s, m, 3, KpiSettings{});
  // No edge: from the start, 0.05 * 10^2 / 2.
  EXPECT_NEAR(kpi(none, Kpi::kItae), 0.05 * 50.0, 0.05 * 0.2);
  EXPECT_NEAR(kpi(none, Kpi::kRms), 0.05, 1e-12);
  EXPECT_NEAR(kpi(none, Kpi::kSafeTime), 0.03, 1e-12);
  m.edges.push_back(EdgeResult{5.0, false, 0, true, 0, true, 0});
  const auto edge = compute_kpis(s, m, 0, KpiSettings{});
  // An edge at 5 s restarts the clock: two halves of 5 s, 0.05 * 2 * 25 / 2.
  EXPECT_NEAR(kpi(edge, Kpi::kItae), 0.05 * 25.0, 0.05 * 0.2);
}

TEST(Suite, V1LoadsWithItsFamiliesSplitsAndReference) {
  const Suite s = load_suite(kSuite);
  EXPECT_EQ(s.version, 1);
  EXPECT_EQ(s.families.size(), 7u);
  EXPECT_EQ(s.reference.label, "reference_smc");
  EXPECT_GT(s.test.first, s.dev.first + s.dev.count - 1) << "held-out seeds";
  std::size_t runs = 0;
  for (const auto& f : s.families) {
    EXPECT_FALSE(f.reason.empty()) << f.key;
    runs += f.runs.size();
  }
  EXPECT_EQ(runs, 30u);
  const auto spec = score_batch(kSuite, "test", 2, {{"pid", "pid", kSrc / "config" / "ecu.toml"}});
  const BatchContext ctx(spec);
  EXPECT_EQ(ctx.runs().size(), 30u * 2u * 2u);
  EXPECT_EQ(ctx.runs().front().seed, s.test.first);
  // A family of several profiles runs each scenario on each: the roughness classes differ.
  std::size_t road_a = 0, road_e = 0;
  for (std::size_t i = 0; i < spec.scenarios.size(); ++i) {
    if (spec.scenarios[i].key == "roughness-steady-20s-road-a") road_a = i;
    if (spec.scenarios[i].key == "roughness-steady-20s-road-e") road_e = i;
  }
  ASSERT_NE(road_a, road_e);
  EXPECT_DOUBLE_EQ(ctx.profile(road_a).field.road.gd_n0_m3, 16e-6);
  EXPECT_DOUBLE_EQ(ctx.profile(road_e).field.road.gd_n0_m3, 4096e-6);
  EXPECT_EQ(ctx.profile(road_e).radar.noise_sd, plant::load_profile(kSuite / "profiles" / "bench.toml").radar.noise_sd)
      << "the rest from its base";
}

TEST(Suite, AChangedFileOfAReleasedSuiteIsRefused) {
  const auto dir = fs::temp_directory_path() / "hil_test_suite_changed";
  fs::remove_all(dir);
  fs::copy(kSuite, dir, fs::copy_options::recursive);
  EXPECT_NO_THROW((void)load_suite(dir));
  {
    std::ofstream f(dir / "scenarios" / "wet_patch.toml", std::ios::app);
    f << "# an innocent comment\n";
  }
  try {
    (void)load_suite(dir);
    FAIL() << "a changed scenario was accepted";
  } catch (const runtime::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("wet_patch.toml: changed since suite v1 was released"), std::string::npos)
        << e.what();
  }
  fs::remove(dir / "MANIFEST");
  EXPECT_THROW((void)load_suite(dir), runtime::ConfigError) << "no MANIFEST: not a released suite";
  fs::remove_all(dir);
}

TEST(Profile, AFixedMismatchGivesEverySeedTheSamePlant) {
  const auto cfg = plant::load_plant_config(kSrc / "config" / "plant.toml");
  const auto scenario = plant::load_scenario(kSuite / "scenarios" / "steady_20s.toml");
  const auto hard = plant::load_profile(kSuite / "profiles" / "mismatch_hard.toml");
  ASSERT_TRUE(hard.mismatch.fixed);
  const plant::PlantAssembly a(cfg, scenario, hard, 1), b(cfg, scenario, hard, 2);
  EXPECT_DOUBLE_EQ(a.perturbation().valve_lag_factor, 1.4);
  EXPECT_DOUBLE_EQ(b.perturbation().valve_lag_factor, 1.4);
  EXPECT_DOUBLE_EQ(a.perturbation().cone_index_factor, 0.905);
  EXPECT_DOUBLE_EQ(a.perturbation().vertical_ratio, 0.25);
  const auto bench = plant::load_profile(kSuite / "profiles" / "bench.toml");
  const plant::PlantAssembly c(cfg, scenario, bench, 1), d(cfg, scenario, bench, 2);
  EXPECT_NE(c.perturbation().valve_lag_factor, d.perturbation().valve_lag_factor) << "the bench draws per seed";
}

TEST(ConeIndex, AWetPatchRaisesTheSlipUntilTheHitchAnswers) {
  // Ideal profile, the hitch held by the ECU's SMC: the wet patch (cone index x 0.75 from 5 to
  // 11 s) takes traction away; the slip rises above the target at its start and the controller
  // lifts the plough (a shallower depth) until it is back.
  const auto cfg = plant::load_plant_config(kSrc / "config" / "plant.toml");
  const auto ecu = ecu::load_ecu_config(kSrc / "config" / "ecu.toml");
  const auto ideal = plant::load_profile(plant::profile_path("ideal"));
  const auto wet = plant::load_scenario(kSuite / "scenarios" / "wet_patch.toml");
  auto dry = wet;
  dry.cone_index = plant::SignalSpec{};
  dry.cone_index.value = 1.0;
  const auto w = run_offline(cfg, ecu, wet, "smc", ideal, 1);
  const auto d = run_offline(cfg, ecu, dry, "smc", ideal, 1);
  double max_slip_w = 0, max_slip_d = 0, depth_w = 0, depth_d = 0;
  for (const auto& r : w.plant.series) {
    if (r.t_s > 5.0 && r.t_s < 7.0) max_slip_w = std::max(max_slip_w, r.slip);
    if (std::abs(r.t_s - 10.0) < 1e-6) depth_w = r.depth_m;
  }
  for (const auto& r : d.plant.series) {
    if (r.t_s > 5.0 && r.t_s < 7.0) max_slip_d = std::max(max_slip_d, r.slip);
    if (std::abs(r.t_s - 10.0) < 1e-6) depth_d = r.depth_m;
  }
  EXPECT_GT(max_slip_w, max_slip_d + 0.01) << "the patch takes traction away";
  EXPECT_LT(depth_w, depth_d - 0.005) << "the controller lifts the plough on the wet patch";
  EXPECT_EQ(w.plant.counters.failed_ticks, 0);
  ASSERT_FALSE(w.plant.soil_edges.empty()) << "the patch's edges are disturbance edges";
  EXPECT_NEAR(w.plant.soil_edges.front(), 5.0, 1e-9);
}

TEST(Profile, ABaseThatIsMissingOrNotAFileIsAnErrorNamingIt) {
  const auto dir = fs::temp_directory_path() / "hil_test_profile_base";
  fs::create_directories(dir);
  for (const std::string base : {"missing.toml", "/dev/zero"}) {
    const auto p = dir / "derived.toml";
    std::ofstream(p) << "base = \"" << base << "\"\n";
    try {
      (void)plant::load_profile(p);
      FAIL() << base;
    } catch (const runtime::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(fs::path(base).filename().string()), std::string::npos) << e.what();
    }
  }
}

TEST(Scenario, AConeIndexOtherThanOneAtTheStartIsAnError) {
  const auto dir = fs::temp_directory_path() / "hil_test_cone";
  fs::create_directories(dir);
  const auto p = dir / "bad.toml";
  std::ofstream(p) << "description = \"x\"\nduration_s = 5.0\n[soil_specific_resistance]\nunit = \"N/m^2\"\n"
                      "kind = \"constant\"\nvalue = 30000.0\n[target_slip]\nunit = \"1\"\nkind = \"constant\"\n"
                      "value = 0.2\n[cone_index]\nunit = \"1\"\nkind = \"constant\"\nvalue = 0.7\n";
  try {
    (void)plant::load_scenario(p);
    FAIL();
  } catch (const runtime::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("cone_index: the factor must be 1 at t = 0"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace hil::tools
