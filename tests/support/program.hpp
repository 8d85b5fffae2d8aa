#pragma once
// Running the diaphragm program from tests as a user would: a scratch folder per test process, the exit code
// and the output of one run, whole files as strings. DIAPHRAGM_BINARY is set by tests/CMakeLists.txt.
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace diaphragm::testing {

struct ProgramRun {
  int code;
  std::string out, err;
};

// TMP/diaphragm_tests_<pid>/<name>, created; emptied first when fresh.
inline std::filesystem::path scratch_dir(const std::string& name, bool fresh = false) {
  const auto d = std::filesystem::temp_directory_path() / ("diaphragm_tests_" + std::to_string(::getpid())) / name;
  if (fresh) std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Runs `diaphragm ARGS` with stdout and stderr captured (each run in a folder of its own), from the working
// folder `cwd` when given, behind `prefix` (e.g. "timeout 60 ").
inline ProgramRun run_program(const std::string& args, const std::filesystem::path& cwd = {},
                              const std::string& prefix = "") {
  static int runs = 0;
  const auto d = scratch_dir("run" + std::to_string(runs++), true);
  const std::string cmd = (cwd.empty() ? std::string() : "cd '" + cwd.string() + "' && ") + prefix +
                          std::string(DIAPHRAGM_BINARY) +
                          " " + args + " >" + (d / "out").string() + " 2>" + (d / "err").string();
  const int status = std::system(cmd.c_str());
  return {WEXITSTATUS(status), slurp(d / "out"), slurp(d / "err")};
}

// Every regular file under `dir`, as paths relative to it, sorted.
inline std::vector<std::string> files_under(const std::filesystem::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir))
    if (e.is_regular_file()) out.push_back(std::filesystem::relative(e.path(), dir).string());
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace diaphragm::testing
