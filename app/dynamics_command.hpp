#pragma once
#include "common/config.hpp"

#include <limits>
#include <string>
#include <vector>

namespace diaphragm::app {

// Command-line values of `diaphragm dynamics`; they override the config file. NaN / empty: not given.
struct DynamicsArgs {
  std::string config;    // optional TOML file
  std::string params;    // parameter file (JSON with "dynamic_model")
  std::string out;       // output directory; empty: print the summary only
  std::string input;     // sweep | sine | step | csv
  std::string csv;       // voltage series t_s,U_V
  std::string measured;  // Bode points to overlay (frequency_hz, magnitude_db[, phase_deg])
  std::vector<double> frequencies;
  double frequency = std::numeric_limits<double>::quiet_NaN();
  double offset = std::numeric_limits<double>::quiet_NaN();
  double amplitude = std::numeric_limits<double>::quiet_NaN();
  double level = std::numeric_limits<double>::quiet_NaN();
  double step_time = std::numeric_limits<double>::quiet_NaN();
  double duration = std::numeric_limits<double>::quiet_NaN();
  double reference_frequency = std::numeric_limits<double>::quiet_NaN();
  double rtol = std::numeric_limits<double>::quiet_NaN();
  double atol = std::numeric_limits<double>::quiet_NaN();
  bool no_friction = false;
  bool quiet = false;
};

// `diaphragm dynamics`: the lumped dynamic model (calib/amplifier_model.hpp) under a sweep, a sine, a step or a
// voltage series. Returns 0 on success, 1 when a frequency does not reach periodic steady state or the
// integration fails; bad input throws ConfigError/InputError (exit 2).
int dynamics_command(const DynamicsArgs& args);

// Reads a dynamics configuration as the command does (config-keys: what its readers declare).
void read_dynamics_config(ConfigTable& root, const std::string& config_path);

}  // namespace diaphragm::app
