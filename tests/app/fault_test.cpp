// Faults during a run: SIGKILL at random moments of a small characterisation (while solving, and while its
// files are being written) and a full disk. Afterwards --out is either absent or exactly one complete result
// (the previous run's or the new one's), never a mix; a later run cleans up what a killed one left beside it.
#include <gtest/gtest.h>

#include "tests/support/program.hpp"

#include <signal.h>
#include <spawn.h>
#include <sys/mount.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <fcntl.h>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace fs = std::filesystem;
using diaphragm::testing::files_under;
using diaphragm::testing::scratch_dir;
using diaphragm::testing::slurp;

namespace {

// A quick RD case with fields (many files to write) and a second that differs from it.
const std::string kCase =
    "[rd]\n[mesh]\nsize = 0.3\nmin_elements_through_thickness = 2\n"
    "[characterise.rd]\nx_min = -0.5\nx_max = 0.5\nstep = 0.25\nfit = [-0.5, 0.5]\npressures = [0.0]\n";
const char* kOther = "rd.wall_thickness=0.65";

using Snapshot = std::map<std::string, std::string>;  // relative path -> bytes

Snapshot snapshot(const fs::path& dir) {
  Snapshot s;
  if (!fs::exists(dir)) return s;
  for (const auto& f : files_under(dir)) s[f] = slurp(dir / f);
  return s;
}

pid_t spawn(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 2, "/dev/null", O_WRONLY, 0);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  return rc == 0 ? pid : -1;
}

std::vector<std::string> characterise_args(const fs::path& cfg, const fs::path& out, bool other) {
  std::vector<std::string> a{DIAPHRAGM_BINARY, "characterise", cfg.string(), "--out", out.string(), "-q"};
  if (other) a.insert(a.end(), {"--set", kOther});
  return a;
}

int run_to_end(const std::vector<std::string>& args) {
  const pid_t pid = spawn(args);
  int st = 0;
  waitpid(pid, &st, 0);
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

// Files in the staging folder of `pid` beside `out` (-1 while it does not exist).
int staged_files(const fs::path& out, pid_t pid) {
  const fs::path staging = out.parent_path() / ("." + out.filename().string() + ".staging-" + std::to_string(pid));
  std::error_code ec;
  if (!fs::exists(staging, ec)) return -1;
  int n = 0;
  for (auto it = fs::recursive_directory_iterator(staging, ec); !ec && it != fs::recursive_directory_iterator();
       it.increment(ec))
    ++n;
  return n;
}

}  // namespace

TEST(Faults, SigkillWhileSolvingOrWritingLeavesTheOldResultOrTheNewOneWhole) {
  const fs::path d = scratch_dir("kill", true);
  std::ofstream(d / "c.toml") << kCase;
  // The two complete results a killed run may leave: the previous one (A) and its own (B).
  ASSERT_EQ(run_to_end(characterise_args(d / "c.toml", d / "ref_a", false)), 0);
  ASSERT_EQ(run_to_end(characterise_args(d / "c.toml", d / "ref_b", true)), 0);
  const Snapshot A = snapshot(d / "ref_a"), B = snapshot(d / "ref_b");
  ASSERT_GE(A.size(), 10u);
  ASSERT_NE(A.at("rd_curve.csv"), B.at("rd_curve.csv"));
  const int total = static_cast<int>(B.size());

  std::mt19937 rng(20261215);  // seeded: the same moments on every run of the test
  const fs::path out = d / "out";
  int in_solve = 0, in_write = 0, committed = 0;
  for (int trial = 0; trial < 10; ++trial) {
    fs::remove_all(out);
    const bool previous = trial % 2 == 0;  // half the trials over an existing complete result
    if (previous) fs::copy(d / "ref_a", out, fs::copy_options::recursive);
    // Even trials die while solving (a random moment before any file is staged), odd ones while writing
    // (after a random number of staged files).
    const bool while_writing = trial % 4 >= 2;
    const int after_files = std::uniform_int_distribution<int>(1, total)(rng);
    const auto after_time = std::chrono::milliseconds(std::uniform_int_distribution<int>(50, 1500)(rng));
    const pid_t pid = spawn(characterise_args(d / "c.toml", out, true));
    ASSERT_GT(pid, 0);
    const auto t0 = std::chrono::steady_clock::now();
    bool killed = false;
    for (;;) {
      int st = 0;
      if (waitpid(pid, &st, WNOHANG) == pid) break;  // finished before the moment came
      const int staged = staged_files(out, pid);
      if ((while_writing && staged >= after_files) ||
          (!while_writing && std::chrono::steady_clock::now() - t0 >= after_time && staged <= 0)) {
        kill(pid, SIGKILL);
        waitpid(pid, &st, 0);
        killed = true;
        (while_writing ? in_write : in_solve)++;
        break;
      }
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
    const Snapshot now = snapshot(out);
    if (!killed || now == B) {
      ++committed;
      EXPECT_EQ(now, B) << "trial " << trial << ": a finished run leaves its whole result";
      continue;
    }
    if (previous)
      EXPECT_TRUE(now == A) << "trial " << trial << ": killed " << (while_writing ? "while writing" : "while solving")
                            << ", --out is neither the previous result nor the new one (" << now.size() << " files)";
    else
      EXPECT_FALSE(fs::exists(out)) << "trial " << trial << ": killed with no previous result, --out must not exist";
  }
  EXPECT_GE(in_solve, 2) << "the solve phase was not hit";
  EXPECT_GE(in_write, 2) << "the write phase was not hit";
  // What the killed runs left beside --out (their staging folders) goes with the next run there.
  ASSERT_EQ(run_to_end(characterise_args(d / "c.toml", out, false)), 0);
  EXPECT_EQ(snapshot(out), A);
  for (const auto& e : fs::directory_iterator(d))
    EXPECT_EQ(e.path().filename().string().rfind(".out.", 0), std::string::npos) << "left behind: " << e.path();
  std::printf("  kills while solving %d, while writing %d; finished before the kill %d\n", in_solve, in_write,
              committed);
}

TEST(Faults, AFullDiskLeavesThePreviousResultWhole) {
  // A small tmpfs: room for one result and part of a second. Needs the right to mount (root in CI); skipped
  // with a message otherwise.
  const fs::path d = scratch_dir("full", true), mnt = d / "disk";
  std::ofstream(d / "c.toml") << kCase;
  ASSERT_EQ(run_to_end(characterise_args(d / "c.toml", d / "ref_a", false)), 0);
  std::uintmax_t bytes = 0;
  for (const auto& f : files_under(d / "ref_a")) bytes += fs::file_size(d / "ref_a" / f);
  fs::create_directories(mnt);
  const std::string opts = "size=" + std::to_string(bytes + bytes / 3);
  if (::mount("tmpfs", mnt.c_str(), "tmpfs", 0, opts.c_str()) != 0)
    GTEST_SKIP() << "cannot mount a tmpfs here (" << std::strerror(errno) << "): the full-disk test needs root";
  struct Unmount {
    fs::path p;
    ~Unmount() { ::umount(p.c_str()); }
  } unmount{mnt};
  const fs::path out = mnt / "out";
  fs::copy(d / "ref_a", out, fs::copy_options::recursive);
  auto run = [&](const fs::path& o) {
    return diaphragm::testing::run_program("characterise " + (d / "c.toml").string() + " --out " + o.string() +
                                           " -q --set " + kOther);
  };
  // With no previous result: the failed run leaves nothing.
  const auto first = run(mnt / "first");
  EXPECT_EQ(first.code, 1) << first.err;
  EXPECT_FALSE(fs::exists(mnt / "first"));
  // Over a previous result: it stays whole.
  const auto r = run(out);
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find("disk full"), std::string::npos) << r.err;
  EXPECT_EQ(snapshot(out), snapshot(d / "ref_a")) << "the previous result must stay whole";
  for (const auto& e : fs::directory_iterator(mnt))
    EXPECT_EQ(e.path().filename(), "out") << "left behind: " << e.path();
}
