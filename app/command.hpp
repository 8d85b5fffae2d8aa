#pragma once
// A subcommand of the diaphragm program: registered on the CLI11 app, run when chosen.
#include "common/config.hpp"

#include <CLI/CLI.hpp>

#include <cmath>
#include <functional>
#include <string>
#include <memory>
#include <vector>

namespace diaphragm::app {

// The exit-code contract (README "Exit codes"): every command returns one of these.
inline constexpr int kExitCompleted = 0;    // completed; failed design checks are reported, not fatal
inline constexpr int kExitNoResult = 1;     // a result could not be computed (a solver failure)
inline constexpr int kExitBadInput = 2;     // bad input: one line naming the file, key and problem
inline constexpr int kExitDesignCheck = 3;  // --strict: completed, but a design check failed

struct Command {
  CLI::App* sub = nullptr;
  std::function<int()> run;  // returns the exit code; may throw (bad input -> exit 2, see commands.cpp)
};

// A numeric option's check: a finite number (NaN and infinity are never meant on a command line).
inline CLI::Validator finite_number() {
  return CLI::Validator(
      [](std::string& s) -> std::string {
        std::size_t used = 0;
        double v = 0;
        try {
          v = std::stod(s, &used);
        } catch (const std::exception&) {
          return "'" + s + "' is not a number";
        }
        if (used != s.size()) return "'" + s + "' is not a number";
        if (!std::isfinite(v)) return "must be a finite number, got " + s;
        return {};
      },
      "NUMBER");
}

// The options the commands share, worded and parsed the same everywhere.
// --set KEY=VALUE, repeatable: a configuration value overridden (common/config.hpp, Override).
inline CLI::Option* add_set_option(CLI::App* sub, std::vector<std::string>& set) {
  return sub
      ->add_option("--set", set,
                   "override a configuration value, KEY=VALUE with a dotted key (rd.wall_thickness=0.7, "
                   "cd.mesh.size=0.2, material.C10=0.8); repeatable, checked like the file")
      ->take_all()
      ->allow_extra_args(false);
}
// The --set arguments as overrides (a malformed one: ConfigError naming it).
inline std::vector<Override> overrides_of(const std::vector<std::string>& set) {
  std::vector<Override> out;
  for (const auto& s : set) out.push_back(parse_override(s));
  return out;
}
inline CLI::Option* add_quiet_flag(CLI::App* sub, bool& quiet) {
  return sub->add_flag("--quiet,-q", quiet, "no progress on stderr");
}

// Each subcommand's file defines one of these (verify_command.cpp, ...).
Command add_verify_command(CLI::App& app);
Command add_materials_command(CLI::App& app);
Command add_dynamics_command(CLI::App& app);
Command add_mesh_command(CLI::App& app);
Command add_characterise_command(CLI::App& app);
Command add_diagnose_command(CLI::App& app);
Command add_grid_study_command(CLI::App& app);
Command add_calibrate_command(CLI::App& app);
Command add_amplifier_command(CLI::App& app);
Command add_study_command(CLI::App& app);
Command add_export_inp_command(CLI::App& app);
Command add_config_keys_command(CLI::App& app);

}  // namespace diaphragm::app
