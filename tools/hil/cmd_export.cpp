// `hil export RUN --mcap [--out FILE]`: a run folder's LCM log (records, timing, events) and CAN
// logs as one MCAP file for Foxglove or PlotJuggler (docs/telemetry.md). A command of its own, not
// a `hil report` option: report evaluates a run (metrics, CSV, plots, exit 4 on an incomplete
// log); export converts every message of it, and refuses a damaged log instead of reporting on
// the readable part.
//
// The writer is tools/export/to_mcap.py, on the build venv's Python: Foxglove's MCAP library is
// on PyPI and in no Debian package (C++ or Python), and scripts/setup.sh installs it into the
// venv as it does cantools. This command finds the run's files and checks the tools are there.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "hil/runtime/process.hpp"
#include "hil/runtime/toml_reader.hpp"

namespace hil::cli {
namespace {

namespace fs = std::filesystem;

// The candump -l logs of one folder (hil run: candump-<date>.log; hil test offline:
// candump-offline.log), in name order.
std::vector<fs::path> candump_logs(const fs::path& dir) {
  std::vector<fs::path> logs;
  if (!fs::is_directory(dir)) return logs;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (e.is_regular_file() && name.starts_with("candump-") && name.ends_with(".log")) logs.push_back(e.path());
  }
  std::sort(logs.begin(), logs.end());
  return logs;
}

}  // namespace

void add_export_command(CLI::App& app) {
  struct Options {
    std::string input, out;
    bool mcap = false;
  };
  auto o = std::make_shared<Options>();
  auto* cmd = app.add_subcommand("export", "A run folder's telemetry and CAN logs in another format (MCAP)");
  cmd->add_option("input", o->input, "run folder (hil run, or a hil test case's folder: with telemetry.lcm)")
      ->required();
  cmd->add_flag("--mcap", o->mcap, "write MCAP (JSON messages, JSON Schema): Foxglove, PlotJuggler")->required();
  cmd->add_option("--out", o->out, "the MCAP file (default: <folder>/telemetry.mcap)");
  cmd->callback([o] {
    const fs::path dir = o->input;
    const fs::path telemetry = dir / "telemetry.lcm";
    if (!fs::is_directory(dir)) throw runtime::ConfigError(o->input + ": not a run folder (no such folder)");
    if (!fs::is_regular_file(telemetry)) {
      throw runtime::ConfigError(telemetry.string() + ": no such file (not a run folder)");
    }
    const fs::path out = o->out.empty() ? dir / "telemetry.mcap" : fs::path(o->out);
    if (const fs::path parent = fs::absolute(out).parent_path(); !fs::is_directory(parent)) {
      throw runtime::ConfigError("--out " + out.string() + ": no such folder " + parent.string());
    }
    const fs::path python = HIL_VENV_PYTHON;
    if (!fs::exists(python)) {
      std::fprintf(stderr,
                   "hil export: %s: no such interpreter: the build's venv is missing; run scripts/setup.sh (or "
                   "scripts/setup.sh --venv)\n",
                   python.c_str());
      throw CommandResult{1};
    }
    std::vector<std::string> argv = {python.string(), HIL_EXPORT_SCRIPT, "--telemetry",  telemetry.string(),
                                     "--lcm-types",   HIL_LCM_TYPES_DIR, "--lcm-python", HIL_LCM_PYTHON_DIR,
                                     "--dbc",         HIL_CAN_DBC,       "--out",        out.string()};
    // One topic per bus: the run's, and on a gateway run the ECU's side of it.
    for (const auto& [topic, sub] :
         std::vector<std::pair<std::string, fs::path>>{{"CAN", dir}, {"ecu_bus/CAN", dir / "ecu_bus"}}) {
      for (const auto& log : candump_logs(sub)) {
        argv.emplace_back("--can");
        argv.push_back(topic + "=" + log.string());
      }
    }
    const int rc = runtime::ChildProcess::spawn(argv).wait();
    // 2: bad input (the writer named the file); anything else is the tool's own failure.
    if (rc != 0) throw CommandResult{rc == 2 ? 2 : 1};
    std::printf("%s\n", out.c_str());
    throw CommandResult{0};
  });
}

}  // namespace hil::cli
