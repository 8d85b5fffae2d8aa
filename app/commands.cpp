#include "app/commands.hpp"

#include "app/command.hpp"
#include "common/error.hpp"
#include "materials/library.hpp"
#include "version.hpp"

#include <CLI/CLI.hpp>

#include <cstdio>
#include <iostream>

namespace diaphragm::app {

namespace {

// Exit codes: 0 success, 1 a result failed (solver did not converge, a check failed), 2 bad input.
int guarded(const std::function<int()>& body) {
  try {
    return body();
  } catch (const ConfigError& e) {
    std::fprintf(stderr, "diaphragm: error: %s\n", e.what());
    return 2;
  } catch (const InputError& e) {
    std::fprintf(stderr, "diaphragm: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "diaphragm: error: %s\n", e.what());
    return 1;
  }
}

}  // namespace

Command add_materials_command(CLI::App& app) {
  Command c;
  c.sub = app.add_subcommand("materials", "List the built-in material library (TOML)");
  c.run = [] {
    std::fputs(materials::builtin_library_toml().c_str(), stdout);
    return 0;
  };
  return c;
}

int run(int argc, char** argv) {
  CLI::App app{"diaphragm " + std::string(kVersion) +
               ": finite-element characterisation of the rubber diaphragms of hydraulic amplifiers"};
  app.set_version_flag("--version", std::string("diaphragm ") + kVersion);
  app.require_subcommand(1);

  // One line per subcommand.
  std::vector<Command> commands{
      add_verify_command(app),
      add_materials_command(app),
      add_dynamics_command(app),
      add_mesh_command(app),
      add_characterise_command(app),
      add_diagnose_command(app),
      add_grid_study_command(app),
      add_calibrate_command(app),
      add_amplifier_command(app),
      add_study_command(app),
      add_export_inp_command(app),
      add_config_keys_command(app),
  };

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);
    // Bad arguments are one line, like every other bad input (--help lists the options).
    std::fprintf(stderr, "diaphragm: error: command line: %s (see --help)\n", e.what());
    return 2;
  }
  for (const auto& c : commands)
    if (*c.sub) return guarded(c.run);
  return 2;
}

}  // namespace diaphragm::app
