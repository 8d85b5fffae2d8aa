#pragma once
#include "common/config.hpp"

#include <string>
#include <vector>

namespace diaphragm::app {

struct VerifyArgs {
  std::string config;  // optional TOML file; empty = defaults
  std::string out;     // output directory; empty = no files
  std::vector<std::string> set;  // --set KEY=VALUE overrides, in order
  bool quiet = false;
};

// `diaphragm verify`: runs verification cases 1-3 and prints computed vs analytic values. Returns 0 when
// every row is within its tolerance, 1 otherwise.
int verify_command(const VerifyArgs& args);

// Reads a verification file as the command does (config-keys: what its readers declare).
void read_verify_config(ConfigTable& root);

}  // namespace diaphragm::app
