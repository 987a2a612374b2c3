#pragma once

#include <CLI/CLI.hpp>

namespace hil::cli {

// Thrown by a subcommand's callback to hand its exit code to main().
struct CommandResult {
  int code;
};

void add_plant_command(CLI::App& app);
void add_params_command(CLI::App& app);
void add_offline_command(CLI::App& app);
void add_paper_command(CLI::App& app);
void add_sweep_command(CLI::App& app);
void add_smc_command(CLI::App& app);
void add_run_command(CLI::App& app);
void add_can_commands(CLI::App& app);
void add_report_command(CLI::App& app);

}  // namespace hil::cli
