#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include <CLI/CLI.hpp>

#include "hil/plant/profile.hpp"

namespace hil::cli {

// Thrown by a subcommand's callback to hand its exit code to main().
struct CommandResult {
  int code;
};

// --profile and --seed, the same on every command that runs the plant.
struct BenchOptions {
  std::string profile = "bench";
  std::uint64_t seed = 1;
};
void add_bench_options(CLI::App* cmd, BenchOptions& o, const char* default_profile = "bench");
[[nodiscard]] plant::Profile load_bench_profile(const BenchOptions& o);

// A run's folder, created, as an absolute path: `given`, or runs/<stem>-<YYYYmmdd-HHMMSS>.
[[nodiscard]] std::filesystem::path make_run_folder(const std::string& given, const std::string& stem);

void add_plant_command(CLI::App& app);
void add_params_command(CLI::App& app);
void add_offline_command(CLI::App& app);
void add_paper_command(CLI::App& app);
void add_sweep_command(CLI::App& app);
void add_smc_command(CLI::App& app);
void add_run_command(CLI::App& app);
void add_can_commands(CLI::App& app);
void add_report_command(CLI::App& app);
void add_bench_command(CLI::App& app);
void add_test_command(CLI::App& app);
void add_soak_command(CLI::App& app);
void add_fault_command(CLI::App& app);

}  // namespace hil::cli
