// `hil report RUN_FOLDER_OR_LOG`: the metrics of a recorded run from its LCM log (a `hil run`
// folder's telemetry.lcm, assembled from the daemons' own records; the offline mode's; or any
// capture of the HIL_* channels, lcm-logger's included), with CSV for
// PlotJuggler or a spreadsheet and the plots. The same metrics and table code as the offline mode.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <vector>

#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "hil/bridge/records.hpp"
#include "hil/console/operator_log.hpp"
#include "hil/runtime/json.hpp"
#include "hil/runtime/output.hpp"
#include "hil/runtime/process.hpp"
#include "hil/runtime/toml_reader.hpp"
#include "hil/tools/metrics.hpp"
#include "hil/tools/report.hpp"
#include "hil/tools/run_recording.hpp"
#include "hil/tools/telemetry_log.hpp"

namespace hil::cli {

void add_report_command(CLI::App& app) {
  struct Options {
    std::string input, out;
    std::size_t run = 0;
    bool json = false, plots = true;
  };
  auto o = std::make_shared<Options>();
  auto* cmd = app.add_subcommand("report", "Metrics, CSV and plots of a recorded run (run folder or LCM log)");
  cmd->add_option("input", o->input, "run folder (with telemetry.lcm) or LCM log file")->required();
  cmd->add_option("--out", o->out, "where to write the CSV and plots (default: <folder>/report or <log>.report)");
  cmd->add_flag("--json", o->json, "print the metrics as JSON");
  cmd->add_option("--run", o->run, "the run to evaluate, 1, 2, ..., when the log holds more than one")
      ->check(CLI::Range(std::size_t{1}, std::size_t{1000000}));
  cmd->add_flag("!--no-plots", o->plots, "skip the PNG plots");
  cmd->callback([o] {
    std::filesystem::path in = o->input, log_path = in, out = o->out;
    if (std::filesystem::is_directory(in)) {
      log_path = in / "telemetry.lcm";
      if (out.empty()) out = in / "report";
    } else if (out.empty()) {
      out = in.string() + ".report";
    }
    const auto log = tools::read_telemetry_log(log_path.string(), o->run);
    // Two runs in one log (a capture left running): one is evaluated, the user says which.
    if (log.runs.size() > 1 && o->run == 0) {
      std::string list;
      for (std::size_t i = 0; i < log.runs.size(); ++i) {
        list += "\n  --run " + std::to_string(i + 1) + ": " + log.runs[i];
      }
      throw runtime::ConfigError(log_path.string() + ": holds " + std::to_string(log.runs.size()) +
                                 " runs; hil report evaluates one: choose it with --run" + list);
    }
    if (o->run > log.runs.size()) {
      throw runtime::ConfigError(log_path.string() + ": --run " + std::to_string(o->run) + ": the log holds " +
                                 std::to_string(log.runs.size()) + " run(s)");
    }
    std::fprintf(stderr, "hil report: %s: %s\n", log_path.c_str(), log.describe().c_str());
    // A `hil run` folder: telemetry.lcm is assembled from the daemons' own records; the live
    // capture beside it is judged against it.
    if (const auto live = in / "telemetry-live.lcm";
        std::filesystem::is_directory(in) && std::filesystem::exists(live)) {
      try {
        const std::string lost = tools::live_capture_losses(log_path, live);
        std::fprintf(stderr, "hil report: the live capture (%s) %s\n", live.c_str(),
                     lost.empty() ? "lost nothing" : ("lost messages: " + lost).c_str());
      } catch (const std::exception& e) {
        std::fprintf(stderr, "hil report: the live capture: %s\n", e.what());
      }
    }
    if (log.plant.empty()) {
      std::fprintf(stderr, "hil report: no plant samples (channel %s) in the log: nothing to evaluate\n",
                   bridge::kChannelPlant);
      throw CommandResult{4};
    }
    const auto m = tools::compute_metrics(log.plant, log.soil_edges, log.target_edges, tools::MetricsSettings{});
    std::filesystem::create_directories(out);
    std::string label = log.controller.empty() ? "run" : log.controller;
    for (char& c : label) c = c == '-' ? '_' : c;  // the plot script's row labels
    bridge::write_plant_records(out / ("run_" + label + ".csv"), log.plant);
    bridge::write_ecu_records(out / "ecu_state.csv", log.ecu);
    const auto json = tools::metrics_json(m, log.controller.empty() ? label : log.controller, log.scenario);
    runtime::write_json_file(out / "metrics.json", json);
    // What operators did during the run (hil console, hil set), in order: also operator_actions.csv.
    const auto actions = console::operator_actions(log.events);
    {
      std::string csv = "t_s,value,action\n";
      for (const auto& a : actions) {
        std::string text = a.text;
        for (char& ch : text) ch = ch == '"' ? '\'' : ch;
        char num[64];
        std::snprintf(num, sizeof num, "%.17g,%.17g,", a.t_s, a.value);
        csv += num + ("\"" + text + "\"\n");
      }
      runtime::write_text_file(out / "operator_actions.csv", csv);
    }
    // The live faults that took effect (hil fault, the console): start on the bench's clock,
    // duration (NaN, in JSON null: to the end).
    std::vector<hil_lcm::run_event_t> live_faults;
    for (const auto& e : log.events) {
      if (e.kind == hil_lcm::run_event_t::FAULT) live_faults.push_back(e);
    }
    if (o->json) {
      auto j = json;
      j["operator_actions"] = runtime::Json::array();
      for (const auto& a : actions) {
        j["operator_actions"].push_back(runtime::Json{{"t_s", a.t_s}, {"value", a.value}, {"text", a.text}});
      }
      j["live_faults"] = runtime::Json::array();
      for (const auto& f : live_faults) {
        j["live_faults"].push_back(
            runtime::Json{{"t_s", f.t_s},
                          {"duration_s", std::isfinite(f.value) ? runtime::Json(f.value) : runtime::Json(nullptr)},
                          {"text", f.text}});
      }
      std::printf("%s\n", j.dump().c_str());
    } else {
      tools::print_metrics_table(stdout, {{label + " (" + log.scenario + ")", m}});
      std::printf("\nOperator actions: %s\n", actions.empty() ? "none" : std::to_string(actions.size()).c_str());
      for (const auto& a : actions) {
        if (std::isfinite(a.t_s)) {
          std::printf("  t = %8.3f s  %s\n", a.t_s, a.text.c_str());
        } else {
          std::printf("  t =        ? s  %s\n", a.text.c_str());
        }
      }
      std::printf("Live faults: %s\n", live_faults.empty() ? "none" : std::to_string(live_faults.size()).c_str());
      for (const auto& f : live_faults) {
        if (std::isfinite(f.value)) {
          std::printf("  t = %8.3f s  %s for %.3f s\n", f.t_s, f.text.c_str(), f.value);
        } else {
          std::printf("  t = %8.3f s  %s to the end\n", f.t_s, f.text.c_str());
        }
      }
    }
    bool plots_ok = true;
    if (o->plots) {
      // Its output goes to our stderr: stdout may be the JSON.
      try {
        auto plot = runtime::ChildProcess::spawn(
            {"/usr/bin/python3", HIL_PLOT_SCRIPT, out.string(), "--experiments", "run:" + log.scenario + ":plot"},
            {{}, {}, {}, true});
        plots_ok = plot.wait() == 0;
      } catch (const std::exception& e) {
        std::fprintf(stderr, "hil report: %s\n", e.what());
        plots_ok = false;
      }
      if (!plots_ok) std::fprintf(stderr, "hil report: error: the plot script failed (the CSV files are written)\n");
    }
    std::fprintf(stderr, "hil report: wrote %s\n", out.c_str());
    if (!log.complete()) throw CommandResult{4};
    throw CommandResult{plots_ok ? 0 : 1};
  });
}

}  // namespace hil::cli
