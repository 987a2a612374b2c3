// `hil score`: the slip-control benchmark (docs/benchmark.md). Runs a suite's families on the seeds
// of one split for the suite's reference and the controllers given, as one batch (-j, resume,
// --slurm, run keys: tools/lib batch.hpp), and writes the scorecard: score.json (schema
// hil-score/1), score.md, score.html, compute.json. `hil score compare A.json B.json` prints the
// differences of two scorecards; `hil score manifest DIR` writes a new suite version's MANIFEST.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "hil/ecu/controller_abi.hpp"
#include "hil/runtime/json.hpp"
#include "hil/runtime/output.hpp"
#include "hil/tools/batch.hpp"
#include "hil/tools/paper_config.hpp"
#include "hil/tools/score.hpp"
#include "hil/tools/suite.hpp"

namespace hil::cli {
namespace {

namespace fs = std::filesystem;

runtime::Json read_score(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw runtime::ConfigError(path + ": no such file (hil score --out DIR writes DIR/score.json)");
  try {
    return runtime::Json::parse(in);
  } catch (const std::exception& e) {
    throw runtime::ConfigError(path + ": not JSON (" + e.what() + ")");
  }
}

}  // namespace

void add_score_command(CLI::App& app) {
  struct Options {
    std::string suite, split = "test", out = "score", ecu, rows_file;
    std::vector<std::string> controllers, labels;
    int seeds = 0;
    bool json = false;
    BatchExecOptions exec;
    std::string a, b, manifest_dir;
  };
  auto o = std::make_shared<Options>();
  o->suite = (runtime::default_config_dir() / "benchmark" / "v1").string();
  o->ecu = (runtime::default_config_dir() / "ecu.toml").string();
  auto* cmd = app.add_subcommand(
      "score", "The slip-control benchmark: a suite's families for controllers against its reference; the scorecard");
  cmd->add_option("--suite", o->suite, "the suite's folder (a released, versioned suite)")->capture_default_str();
  cmd->add_option("--split", o->split, "dev (tune on it) or test (report it)")
      ->check(CLI::IsMember({"dev", "test"}))
      ->capture_default_str();
  cmd->add_option("--controller", o->controllers, std::string("a controller to score (repeat): ") + kControllerHelp);
  cmd->add_option("--label", o->labels, "the rows' labels, one per --controller (default: the controller's name)");
  cmd->add_option("--ecu-config", o->ecu, "the --controller rows' ECU file (tuning, calibration)")
      ->capture_default_str();
  cmd->add_option("--rows", o->rows_file,
                  "more rows: the [controllers.*] tables of a paper config (config/paper.toml)");
  cmd->add_option("--seeds", o->seeds, "only the split's first N seeds (a quick look: not a reported score)")
      ->check(CLI::Range(1, 100000));
  cmd->add_option("--out", o->out, "results folder (also the batch folder: the same folder resumes)")
      ->capture_default_str();
  cmd->add_flag("--json", o->json, "print score.json instead of the table");
  add_batch_exec_options(cmd, o->exec);
  cmd->callback([o] {
    if (!o->labels.empty() && o->labels.size() != o->controllers.size()) {
      throw runtime::ConfigError("--label: " + std::to_string(o->labels.size()) + " labels for " +
                                 std::to_string(o->controllers.size()) +
                                 " --controller rows; give one per row or none");
    }
    std::vector<tools::BatchSpec::Row> rows;
    for (std::size_t i = 0; i < o->controllers.size(); ++i) {
      const auto type = ecu::ControllerType::resolve(o->controllers[i]);
      std::string label = o->labels.empty() ? type.section() : o->labels[i];
      rows.push_back({label, type.canonical_spec(), fs::absolute(o->ecu).lexically_normal()});
    }
    if (!o->rows_file.empty()) {
      for (const auto& r : tools::load_paper_config(o->rows_file).controllers) {
        rows.push_back({r.label, r.controller, r.ecu_config});
      }
    }
    const auto spec = tools::score_batch(o->suite, o->split, static_cast<std::uint64_t>(o->seeds), std::move(rows));
    throw CommandResult{execute_batch(spec, make_run_folder(o->out, "score"), o->exec, o->json)};
  });
  auto* compare = cmd->add_subcommand("compare", "The differences of two scorecards (B - A) with their intervals");
  compare->add_option("a", o->a, "score.json A")->required();
  compare->add_option("b", o->b, "score.json B")->required();
  compare->callback([o] {
    const auto a = read_score(o->a);  // A's errors first
    const auto b = read_score(o->b);
    const auto text = tools::compare_scores(a, o->a, b, o->b);
    std::printf("%s", text.c_str());
    throw CommandResult{0};
  });
  auto* manifest =
      cmd->add_subcommand("manifest", "Write a new suite version's MANIFEST (the fingerprints of its files)");
  manifest->add_option("dir", o->manifest_dir, "the new suite's folder")->required();
  manifest->callback([o] {
    const auto suite = tools::load_suite(o->manifest_dir, false);
    if (fs::exists(suite.dir / "MANIFEST")) {
      try {
        (void)tools::load_suite(o->manifest_dir, true);
        std::fprintf(stderr, "hil score manifest: %s is released and unchanged; nothing written\n", suite.dir.c_str());
        throw CommandResult{0};
      } catch (const runtime::ConfigError& e) {
        throw runtime::ConfigError(std::string(e.what()) +
                                   "\n(hil score manifest does not rewrite a released suite's MANIFEST: remove it "
                                   "first if this version was never released)");
      }
    }
    runtime::write_text_file(suite.dir / "MANIFEST", tools::suite_manifest(suite));
    std::printf("%s/MANIFEST: %zu files\n", suite.dir.c_str(), suite.files.size());
    throw CommandResult{0};
  });
}

}  // namespace hil::cli
