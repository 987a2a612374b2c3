// `hil`: the product's one command line. Each subcommand lives in its own cmd_*.cpp.
#include <cstdio>
#include <ctime>
#include <exception>

#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "hil/runtime/cli.hpp"
#include "hil/runtime/process.hpp"
#include "hil/runtime/toml_reader.hpp"

// Exit codes: 0 ok; 1 an error (the message names the file or the cause); 2 a configuration
// error (file, key and value named); 3 no CAN interface (hil run) or an integrator failure; 4 an
// incomplete log (hil report); 5 a recorder failed (hil run); 130 interrupted. A bad command line
// (a value of the wrong type or out of its range, an unknown or missing option) is a
// configuration error too: 2, option and value named (runtime/cli.hpp).
namespace hil::cli {

void add_bench_options(CLI::App* cmd, BenchOptions& o, const char* default_profile) {
  o.profile = default_profile;
  cmd->add_option("--profile", o.profile,
                  "bench profile: bench (sensors, valve driver, latency, rough field, varying soil, plant-ECU "
                  "mismatch) | ideal | a profile file")
      ->capture_default_str();
  cmd->add_option("--seed", o.seed, "the run's seed (sensor noise, field, plant perturbation); same seed, same run")
      ->capture_default_str();
}

plant::Profile load_bench_profile(const BenchOptions& o) { return plant::load_profile(plant::profile_path(o.profile)); }

std::filesystem::path bench_part(const char* build_relative, const char* name) {
  const auto here = runtime::self_executable().parent_path();
  auto in_build = (here / build_relative).lexically_normal();
  if (std::filesystem::exists(in_build)) return in_build;
  if (auto beside = here / name; std::filesystem::exists(beside)) return beside;
  return in_build;
}

std::filesystem::path make_run_folder(const std::string& given, const std::string& stem) {
  std::filesystem::path dir = given;
  if (dir.empty()) {
    char stamp[32];
    const std::time_t now = std::time(nullptr);
    std::strftime(stamp, sizeof stamp, "%Y%m%d-%H%M%S", std::localtime(&now));
    dir = std::filesystem::path("runs") / (stem + "-" + stamp);
  }
  std::filesystem::create_directories(dir);
  return std::filesystem::absolute(dir);
}

}  // namespace hil::cli

int main(int argc, char** argv) {
  try {
    CLI::App app{"hil: tractor drive-wheel slip control bench (plant, ECU, CAN, telemetry)"};
    app.require_subcommand(1);
    hil::cli::add_plant_command(app);
    hil::cli::add_params_command(app);
    hil::cli::add_offline_command(app);
    hil::cli::add_paper_command(app);
    hil::cli::add_sweep_command(app);
    hil::cli::add_smc_command(app);
    hil::cli::add_run_command(app);
    hil::cli::add_can_commands(app);
    hil::cli::add_report_command(app);
    hil::cli::add_export_command(app);
    hil::cli::add_bench_command(app);
    hil::cli::add_test_command(app);
    hil::cli::add_soak_command(app);
    hil::cli::add_fault_command(app);
    hil::cli::add_batch_commands(app);
    hil::cli::add_merge_command(app);
    hil::cli::add_score_command(app);
    hil::cli::add_set_get_commands(app);
    hil::cli::add_console_command(app);
    if (const auto rc = hil::runtime::parse_command_line(app, argc, argv, "hil")) return *rc;
  } catch (const hil::cli::CommandResult& r) {
    return r.code;
  } catch (const hil::runtime::ConfigError& e) {
    std::fprintf(stderr, "hil: configuration error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hil: error: %s\n", e.what());
    return 1;
  } catch (...) {
    std::fprintf(stderr, "hil: error: unknown exception\n");
    return 1;
  }
  return 0;
}
