// Batches (tools/lib batch.hpp): the expansion and its ids, shards, the batch file round trip, the
// run keys (what makes a result stale), a run's committed result read back bit for bit, and the
// pool's isolation of a failing run. The end-to-end behaviour (-j, resume, Slurm) is in
// test_batch.py and test_slurm.py.
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "hil/runtime/toml_reader.hpp"
#include "hil/tools/batch.hpp"

namespace hil::tools {
namespace {

namespace fs = std::filesystem;
const fs::path kSrc = HIL_SOURCE_DIR;

fs::path temp_dir(const std::string& name) {
  auto d = fs::temp_directory_path() / ("hil_test_batch_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

BatchSpec small_sweep(std::uint64_t seeds = 2) {
  BatchSpec s;
  s.plant_config = kSrc / "config" / "plant.toml";
  s.seeds = seeds;
  s.duration_s = 1.0;
  s.scenarios = {{"steady", kSrc / "config" / "scenarios" / "steady.toml"},
                 {"step", kSrc / "config" / "scenarios" / "soil_step.toml"}};
  s.rows = {{"smc", "smc", kSrc / "config" / "ecu.toml"}, {"pid", "pid", kSrc / "config" / "ecu.toml"}};
  s.grid = {{"smc.boundary_layer_psi", {0.15, 0.25, 0.35}}};
  return s;
}

TEST(Batch, ExpandsToTheProductWithStableIdsInOrder) {
  const BatchContext ctx(small_sweep(2));
  // The smc.* axis is the SMC row's alone: the PID row runs once per scenario and seed.
  ASSERT_EQ(ctx.runs().size(), 2u * (3u + 1u) * 2u);
  EXPECT_EQ(ctx.points(0), 3u);
  EXPECT_EQ(ctx.points(1), 1u);
  std::set<std::string> ids;
  for (std::size_t i = 0; i < ctx.runs().size(); ++i) {
    EXPECT_EQ(ctx.runs()[i].index, i);
    ids.insert(ctx.runs()[i].id);
  }
  EXPECT_EQ(ids.size(), ctx.runs().size()) << "ids are unique";
  EXPECT_EQ(ctx.runs().front().id, "steady.smc.g000.s1");
  EXPECT_EQ(ctx.runs()[1].id, "steady.smc.g000.s2");
  EXPECT_EQ(ctx.runs()[2].id, "steady.smc.g001.s1");
  EXPECT_DOUBLE_EQ(ctx.runs()[2].overrides.at(0).second, 0.25);
  EXPECT_EQ(ctx.runs().back().id, "step.pid.s2");  // (no grid point: no axis applies to it)
  EXPECT_TRUE(ctx.runs().back().overrides.empty());
  for (std::size_t s = 0; s < 2; ++s) {
    for (std::size_t r = 0; r < 2; ++r) {
      for (std::size_t p = 0; p < ctx.points(r); ++p) {
        for (std::size_t k = 0; k < 2; ++k) {
          const auto& run = ctx.runs().at(ctx.run_index(s, r, p, k));
          EXPECT_EQ(run.scenario, s);
          EXPECT_EQ(run.row, r);
          EXPECT_EQ(run.point, p);
          EXPECT_EQ(run.seed, 1 + k);
        }
      }
    }
  }
  // More seeds: the runs that were there keep their ids and keys.
  const BatchContext more(small_sweep(3));
  for (const auto& r : ctx.runs()) {
    bool found = false;
    for (const auto& m : more.runs()) {
      if (m.id == r.id) {
        found = true;
        EXPECT_EQ(more.key(m), ctx.key(r)) << r.id;
      }
    }
    EXPECT_TRUE(found) << r.id;
  }
}

TEST(Batch, AnAxisOfTheEcusOwnSectionsAppliesToEveryRowOneNoRowHasIsAnError) {
  auto spec = small_sweep(1);
  spec.grid.push_back({"inputs.slip_filter_time_constant_s", {0.05, 0.1}});
  const BatchContext ctx(spec);
  EXPECT_EQ(ctx.points(0), 6u);  // smc: 3 x 2
  EXPECT_EQ(ctx.points(1), 2u);  // pid: the inputs axis only
  EXPECT_EQ(ctx.runs().size(), 2u * (6u + 2u));
  spec.grid.push_back({"fuzzy-pid.kp0", {16, 24}});
  spec.grid_origin = "study.toml: [grid]";
  try {
    const BatchContext bad(spec);
    FAIL() << "an axis no row's controller has";
  } catch (const hil::runtime::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("study.toml: [grid] fuzzy-pid.kp0: no row's controller"), std::string::npos)
        << e.what();
  }
}

TEST(Batch, ShardsPartitionTheRuns) {
  for (const std::size_t shards : {1u, 2u, 5u, 7u, 30u}) {
    std::vector<int> seen(24, 0);
    for (std::size_t k = 0; k < shards; ++k) {
      for (const auto i : shard_runs(24, k, shards)) ++seen.at(i);
    }
    for (const int s : seen) EXPECT_EQ(s, 1) << shards << " shards";
  }
  EXPECT_TRUE(shard_runs(24, 3, 3).empty());
}

TEST(Batch, TheBatchFileReadsBackToTheSameRunsAndKeys) {
  const auto dir = temp_dir("roundtrip");
  auto spec = small_sweep(2);
  spec.grid.push_back({"inputs.slip_filter_time_constant_s", {0.05, 0.1}});
  spec.metrics.band = 0.02;
  init_batch_folder(dir, spec);
  const BatchContext a(spec), b(load_batch_folder(dir));
  ASSERT_EQ(a.runs().size(), b.runs().size());
  for (std::size_t i = 0; i < a.runs().size(); ++i) {
    EXPECT_EQ(a.runs()[i].id, b.runs()[i].id);
    EXPECT_EQ(a.key(a.runs()[i]), b.key(b.runs()[i]));
  }
  EXPECT_THROW((void)load_batch_folder(dir / "runs"), runtime::ConfigError);
}

TEST(Batch, KeysChangeWithWhatARunDependsOn) {
  const auto dir = temp_dir("keys");
  const BatchContext base(small_sweep(1));
  auto other_profile = small_sweep(1);
  other_profile.profile = "ideal";
  auto longer = small_sweep(1);
  longer.duration_s = 2.0;
  // A tuning file with the same values but other bytes is another input.
  const auto ecu = dir / "ecu.toml";
  {
    std::ifstream in(kSrc / "config" / "ecu.toml");
    std::ofstream out(ecu);
    std::string line;
    while (std::getline(in, line)) {
      if (line.rfind("tractor = ", 0) == 0) line = "tractor = \"" + (kSrc / "config" / "plant.toml").string() + "\"";
      out << line << "\n";
    }
    out << "# edited\n";
  }
  auto edited = small_sweep(1);
  for (auto& r : edited.rows) r.ecu_config = ecu;
  for (const auto* spec : {&other_profile, &longer, &edited}) {
    const BatchContext c(*spec);
    for (std::size_t i = 0; i < c.runs().size(); ++i) EXPECT_NE(c.key(c.runs()[i]), base.key(base.runs()[i]));
  }
  const BatchContext again(small_sweep(1));
  for (std::size_t i = 0; i < again.runs().size(); ++i) EXPECT_EQ(again.key(again.runs()[i]), base.key(base.runs()[i]));
}

TEST(Batch, ACommittedResultReadsBackAndGoesStaleWithItsKey) {
  const auto dir = temp_dir("result");
  auto spec = small_sweep(1);
  spec.report = BatchReport::Paper;  // series kept
  spec.grid.clear();
  const BatchContext ctx(spec);
  const auto& run = ctx.runs().front();
  EXPECT_EQ(ctx.state(run, dir), BatchContext::State::ToDo);
  ctx.execute(run, dir);
  EXPECT_EQ(ctx.state(run, dir), BatchContext::State::Done);
  const auto r = ctx.result(run, dir, true);
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ(r->id, run.id);
  EXPECT_DOUBLE_EQ(r->simulated_s, 1.0);
  ASSERT_GT(r->series.size(), 50u);
  EXPECT_GT(r->metrics.mad, 0.0);
  EXPECT_TRUE(fs::exists(run_folder(dir, run) / "plant.csv")) << "the first seed keeps its series";
  EXPECT_TRUE(fs::exists(run_folder(dir, run) / "telemetry.lcm")) << "and its LCM log";
  // The same batch with another duration: the result is there but stale.
  auto changed = spec;
  changed.duration_s = 1.5;
  const BatchContext other(changed);
  EXPECT_EQ(other.state(other.runs().front(), dir), BatchContext::State::Stale);
  EXPECT_FALSE(other.result(other.runs().front(), dir).has_value());
}

TEST(Batch, APoolRunsEachRunInItsOwnProcessAndIsolatesAFailure) {
  const auto dir = temp_dir("pool");
  BatchSpec spec = small_sweep(2);
  spec.grid.clear();
  spec.rows.resize(1);
  // A plant kill needs separate processes: offline, that run throws (in its own process).
  spec.scenarios = {{"steady", kSrc / "config" / "scenarios" / "steady.toml"},
                    {"kill", kSrc / "test" / "hil" / "faults" / "kill_plantd.toml"}};
  const BatchContext ctx(spec);
  std::vector<std::size_t> all{0, 1, 2, 3};
  const auto rep = run_pool(ctx, dir, all, 2, ProgressStyle::None);
  EXPECT_EQ(rep.total, 4u);
  EXPECT_EQ(rep.ran, 2u);
  ASSERT_EQ(rep.failures.size(), 2u);
  EXPECT_NE(rep.failures[0].find("kill.smc.s1: "), std::string::npos) << rep.failures[0];
  EXPECT_NE(rep.failures[0].find("separate processes"), std::string::npos) << rep.failures[0];
  EXPECT_EQ(ctx.state(ctx.runs()[0], dir), BatchContext::State::Done);
  EXPECT_EQ(ctx.state(ctx.runs()[2], dir), BatchContext::State::ToDo);
  // Again: the two done are reused, the two failing fail again.
  const auto again = run_pool(ctx, dir, all, 2, ProgressStyle::None);
  EXPECT_EQ(again.reused, 2u);
  EXPECT_EQ(again.failures.size(), 2u);
}

TEST(Batch, ABadBatchFileNamesTheKey) {
  const auto dir = temp_dir("badfile");
  const auto file = dir / "b.toml";
  {
    std::ofstream out(file);
    out << "report = \"sweep\"\n[scenarios]\n\"a b\" = \"x.toml\"\n[controllers.smc]\ncontroller = \"smc\"\n";
  }
  try {
    (void)load_batch(file);
    FAIL() << "a scenario key with a blank was accepted";
  } catch (const runtime::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("part of the run ids"), std::string::npos) << e.what();
  }
  {
    std::ofstream out(file);
    out << "report = \"paper\"\npaper_config = \"" << (kSrc / "config" / "paper.toml").string()
        << "\"\n[grid]\n\"smc.boundary_layer_psi\" = [0.1]\n";
  }
  EXPECT_THROW((void)load_batch(file), runtime::ConfigError);
}

}  // namespace
}  // namespace hil::tools
