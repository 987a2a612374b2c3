// `hil report RUN_FOLDER_OR_LOG`: the metrics of a recorded run from its LCM log (lcm-logger's in
// a `hil run` folder, the offline mode's, or any capture of the HIL_* channels), with CSV for
// PlotJuggler or a spreadsheet and the plots. The same metrics and table code as the offline mode.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>

#include "commands.hpp"
#include "hil/tools/report.hpp"
#include "hil/tools/telemetry_log.hpp"

namespace hil::cli {
namespace {

void write_plant_state_csv(const std::filesystem::path& path, const tools::TelemetryLog& log) {
  std::ofstream f(path);
  f << "t_s,slip,target_slip,ground_speed_mps,theoretical_speed_mps,engine_speed_rad_s,depth_m,stroke_m,"
       "piston_velocity_mps,pressure_Pa,valve_ratio,valve_flow_m3_s,valve_V,soil_k_N_per_m2,draft_N,vertical_force_N,"
       "drive_force_N,rear_rolling_resistance_N,front_rolling_resistance_N,rear_axle_load_N,front_axle_load_N,"
       "engine_torque_Nm,tractive_efficiency,drawbar_power_W,rear_axle_drop_m,front_axle_drop_m,valve_forced_neutral,"
       "front_wheels_unloaded\n";
  f.precision(10);
  for (const auto& m : log.plant) {
    f << m.t_s << ',' << m.slip << ',' << m.target_slip << ',' << m.ground_speed_mps << ',' << m.theoretical_speed_mps
      << ',' << m.engine_speed_rad_s << ',' << m.depth_m << ',' << m.stroke_m << ',' << m.piston_velocity_mps << ','
      << m.pressure_Pa << ',' << m.valve_ratio << ',' << m.valve_flow_m3_s << ',' << m.valve_V << ','
      << m.soil_k_N_per_m2 << ',' << m.draft_N << ',' << m.vertical_force_N << ',' << m.drive_force_N << ','
      << m.rear_rolling_resistance_N << ',' << m.front_rolling_resistance_N << ',' << m.rear_axle_load_N << ','
      << m.front_axle_load_N << ',' << m.engine_torque_Nm << ',' << m.tractive_efficiency << ',' << m.drawbar_power_W
      << ',' << m.rear_axle_drop_m << ',' << m.front_axle_drop_m << ',' << int(m.valve_forced_neutral) << ','
      << int(m.front_wheels_unloaded) << '\n';
  }
}

void write_ecu_state_csv(const std::filesystem::path& path, const tools::TelemetryLog& log) {
  std::ofstream f(path);
  f << "t_s,period,target_slip,error,sliding_variable,kp,ki,kd,command,valve_V,state,controller_id,enabled,"
       "fault_flags,periods_in_safe,sensor_frames_rejected,host_commands\n";
  f.precision(10);
  for (const auto& m : log.ecu) {
    f << static_cast<double>(m.utime) / 1e6 << ',' << m.period << ',' << m.target_slip << ',' << m.error << ','
      << m.sliding_variable << ',' << m.kp << ',' << m.ki << ',' << m.kd << ',' << m.command << ',' << m.valve_V << ','
      << int(m.state) << ',' << int(m.controller_id) << ',' << int(m.enabled) << ',' << int(m.fault_flags) << ','
      << m.periods_in_safe << ',' << m.sensor_frames_rejected << ',' << m.host_commands << '\n';
  }
}

}  // namespace

void add_report_command(CLI::App& app) {
  struct Options {
    std::string input, out;
    bool json = false, plots = true;
  };
  auto o = std::make_shared<Options>();
  auto* cmd = app.add_subcommand("report", "Metrics, CSV and plots of a recorded run (run folder or LCM log)");
  cmd->add_option("input", o->input, "run folder (with telemetry.lcm) or LCM log file")->required();
  cmd->add_option("--out", o->out, "where to write the CSV and plots (default: <folder>/report or <log>.report)");
  cmd->add_flag("--json", o->json, "print the metrics as JSON");
  cmd->add_flag("!--no-plots", o->plots, "skip the PNG plots");
  cmd->callback([o] {
    std::filesystem::path in = o->input, log_path = in, out = o->out;
    if (std::filesystem::is_directory(in)) {
      log_path = in / "telemetry.lcm";
      if (out.empty()) out = in / "report";
    } else if (out.empty()) {
      out = in.string() + ".report";
    }
    const auto log = tools::read_telemetry_log(log_path.string());
    std::fprintf(stderr, "hil report: %s: %s\n", log_path.c_str(), log.describe().c_str());
    if (log.samples.empty()) {
      std::fprintf(stderr, "hil report: no plant samples (channel %s) in the log: nothing to evaluate\n",
                   bridge::kChannelPlant);
      throw CommandResult(4);
    }
    const auto m = tools::compute_metrics(log.samples, log.soil_edges, log.target_edges, tools::MetricsSettings{});
    std::filesystem::create_directories(out);
    std::string label = log.controller.empty() ? "run" : log.controller;
    for (char& c : label) c = c == '-' ? '_' : c;  // the plot script's row labels
    tools::ClosedLoopResult r;
    r.samples = log.samples;
    tools::write_run_csv((out / ("run_" + label + ".csv")).string(), r);
    write_plant_state_csv(out / "plant_state.csv", log);
    write_ecu_state_csv(out / "ecu_state.csv", log);
    const std::string json = tools::metrics_json(m, log.controller.empty() ? label : log.controller, log.scenario);
    std::ofstream(out / "metrics.json") << json << "\n";
    if (o->json) {
      std::printf("%s\n", json.c_str());
    } else {
      tools::print_metrics_table(stdout, {{label + " (" + log.scenario + ")", m}});
    }
    if (o->plots) {
      const std::string cmdline = "/usr/bin/python3 '" HIL_PLOT_SCRIPT "' '" + out.string() + "' --experiments 'run:" +
                                  log.scenario + ":plot' >&2";
      if (std::system(cmdline.c_str()) != 0) std::fprintf(stderr, "hil report: the plot script failed (CSV are written)\n");
    }
    std::fprintf(stderr, "hil report: wrote %s\n", out.c_str());
    throw CommandResult(log.complete() ? 0 : 4);
  });
}

}  // namespace hil::cli
