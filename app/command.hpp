#pragma once
// A subcommand of the diaphragm program: registered on the CLI11 app, run when chosen.
#include <CLI/CLI.hpp>

#include <functional>
#include <memory>

namespace diaphragm::app {

struct Command {
  CLI::App* sub = nullptr;
  std::function<int()> run;  // returns the exit code; may throw (bad input -> exit 2, see commands.cpp)
};

// Each subcommand's file defines one of these (verify_command.cpp, ...).
Command add_verify_command(CLI::App& app);
Command add_materials_command(CLI::App& app);
Command add_dynamics_command(CLI::App& app);
Command add_mesh_command(CLI::App& app);
Command add_characterise_command(CLI::App& app);
Command add_diagnose_command(CLI::App& app);

}  // namespace diaphragm::app
