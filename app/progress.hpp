#pragma once
// Progress reports on stderr, in three modes:
//   quiet    nothing (--quiet);
//   normal   a line per station a sweep reaches ("rd stroke + station 5 of 12: x = 2.5 mm, F = 5.97 N, 42 %,
//            about 2 s left") and the notes a command says; on a terminal the station lines of the running
//            sweeps are one status line rewritten in place;
//   verbose  every load-step attempt as well ("rd stroke + step 3: t = 0.45 (dt 0.15): converged in 4
//            iterations, |r| ..."), as plain lines (--verbose).
// No library: a status line on a terminal is a carriage return and an erase-line escape, which every
// terminal emulator understands; the rest is plain lines. Thread-safe (sweeps report from their threads).
#include "fem/newton.hpp"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <map>
#include <mutex>
#include <string>

namespace diaphragm::app {

class Progress {
 public:
  explicit Progress(bool quiet, bool verbose = false)
      : quiet_(quiet), verbose_(verbose), terminal_(!verbose && ::isatty(2) == 1) {}
  ~Progress() { end_status(); }
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  bool quiet() const { return quiet_; }
  void say(const std::string& line) const {
    if (quiet_) return;
    std::lock_guard<std::mutex> lock(m_);
    end_status_locked();
    std::fprintf(stderr, "%s\n", line.c_str());
  }
  // A load-step attempt, or (what ending in " station") a station reached; a sweep's own note (step 0, no
  // increment) reads "  rd sweep at t = 0.58: ...".
  void attempt(const std::string& what, int step, double t, double dt, const fem::NewtonSummary& s) const {
    if (quiet_) return;
    const bool station = what.size() > 8 && what.compare(what.size() - 8, 8, " station") == 0;
    std::lock_guard<std::mutex> lock(m_);
    if (station) {
      const std::string branch = what.substr(0, what.size() - 8);
      const auto now = std::chrono::steady_clock::now();
      auto [it, fresh] = started_.try_emplace(branch, now);
      (void)fresh;
      const double elapsed = std::chrono::duration<double>(now - it->second).count();
      std::string line = "  " + branch + " " + s.brief();
      char b[96];
      std::snprintf(b, sizeof b, ", %.0f %%", 100 * t);
      line += b;
      if (t > 0.05 && t < 1 && elapsed * (1 - t) / t >= 1) {
        std::snprintf(b, sizeof b, ", about %.0f s left", elapsed * (1 - t) / t);
        line += b;
      }
      if (verbose_) return;  // the attempts say it all
      if (terminal_) {
        std::fprintf(stderr, "\r\033[K%s", line.c_str());
        std::fflush(stderr);
        status_ = true;
      } else {
        std::fprintf(stderr, "%s\n", line.c_str());
      }
      return;
    }
    const bool note = !(step > 0 && dt > 0);
    if (!verbose_ && !note) return;
    end_status_locked();
    if (!note)
      std::fprintf(stderr, "  %s step %d: t = %.4g (dt %.3g): %s\n", what.c_str(), step, t, dt, s.brief().c_str());
    else
      std::fprintf(stderr, "  %s at t = %.4g: %s\n", what.c_str(), t, s.brief().c_str());
  }

 private:
  void end_status() const {
    std::lock_guard<std::mutex> lock(m_);
    end_status_locked();
  }
  void end_status_locked() const {
    if (status_) std::fputc('\n', stderr);
    status_ = false;
  }
  bool quiet_, verbose_, terminal_;
  mutable std::mutex m_;
  mutable bool status_ = false;
  mutable std::map<std::string, std::chrono::steady_clock::time_point> started_;
};

}  // namespace diaphragm::app
