#pragma once
// Progress reports on stderr ("step k: t = ..., n iterations"), silenced by --quiet.
#include "fem/newton.hpp"

#include <cstdio>
#include <string>

namespace diaphragm::app {

class Progress {
 public:
  explicit Progress(bool quiet) : quiet_(quiet) {}
  bool quiet() const { return quiet_; }
  void say(const std::string& line) const {
    if (!quiet_) std::fprintf(stderr, "%s\n", line.c_str());
  }
  // A load-step attempt: "  step 3: t = 0.45 (dt 0.15): converged in 4 iterations, |r| ..."; a sweep's own
  // note (step 0, no increment) reads "  rd sweep at t = 0.58: ...".
  void attempt(const std::string& what, int step, double t, double dt, const fem::NewtonSummary& s) const {
    if (quiet_) return;
    if (step > 0 && dt > 0)
      std::fprintf(stderr, "  %s step %d: t = %.4g (dt %.3g): %s\n", what.c_str(), step, t, dt, s.brief().c_str());
    else
      std::fprintf(stderr, "  %s at t = %.4g: %s\n", what.c_str(), t, s.brief().c_str());
  }

 private:
  bool quiet_;
};

}  // namespace diaphragm::app
