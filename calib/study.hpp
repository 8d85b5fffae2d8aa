#pragma once
// Design studies: a family of characterisations of one base case, each with its own named overrides (the
// dotted keys of `--set`): a bore and piston series, a wall range, tolerances by Monte Carlo. The study is a
// manifest of independent, deterministic jobs; a job's result depends only on the base file and its
// overrides, so the jobs may run at once, in any order, on one machine, a Slurm array or MPI ranks, and the
// merged tables are the same bytes.
//
//   [study]
//   base = "rd.toml"               # any characterise file, relative to the study file
//   design = "full_factorial"      # | "one_at_a_time" (each parameter over its values, the others at the
//                                  #   base's) | "latin_hypercube" | "monte_carlo"
//   samples = 200, seed = 1        # latin_hypercube, monte_carlo
//   set = ["material.kr=0.25"]     # overrides every job shares (as --set), applied before the varied ones
//   far_x1_mm = [6.0], far_x2_set_mm = [0.0]   # the coupled amplifier's FAR, F1, F2 at (x1, stop x2): each
//                                  #   job then also runs the amplifier's response sweeps (tens of seconds)
//   [[study.parameter]]
//   key = "rd.wall_thickness"      # a dotted key, as --set
//   values = [0.6, 0.7, 0.8]       # or range = [lo, hi] with count (factorial, one at a time) or alone
//                                  #   (latin hypercube: uniform over it), or distribution = "uniform" (lo, hi),
//                                  #   "normal" (mean, sd), "truncated_normal" (mean, sd, lo, hi)
//   base_value = 0.7               # one at a time: the value held while the others move (default: the
//                                  #   middle of its values)
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "calib/characterise.hpp"
#include "common/config.hpp"

namespace diaphragm::calib {

struct StudyParameter {
  std::string key;
  std::vector<double> values;                       // explicit, or from range and count
  std::optional<std::pair<double, double>> range;  // latin hypercube: uniform over it
  std::string distribution;                         // monte carlo: uniform, normal, truncated_normal
  double mean = 0, sd = 0, lo = 0, hi = 0;
  std::optional<double> base_value;
};

struct StudyPlan {
  std::string name;
  std::string study_file, base_file;  // absolute
  std::string design = "full_factorial";
  int samples = 0;
  unsigned long seed = 1;
  std::vector<Override> set;  // shared by every job, before its own
  std::vector<std::array<double, 2>> far_at;  // (x1, x2_set) mm: the amplifier's FAR collected there
  std::vector<StudyParameter> parameters;
  std::string input_hash;  // of the study file and the base file
};

// Reads the [study] table; every key checked (ConfigError naming file, line and key).
StudyPlan read_study(const std::string& path);

struct StudyJob {
  std::size_t index = 0;
  std::string id;                    // stable: a hash of the base file's bytes and the overrides
  std::vector<Override> overrides;   // the plan's shared ones, then one per parameter (shortest exact text)
  std::vector<double> values;        // the parameters' values, in plan order
  std::string varied;                // one at a time: the parameter that moves ("" for the base point)
};
// The design's jobs, deterministic for a plan (the seed fixes the samples).
std::vector<StudyJob> study_jobs(const StudyPlan& plan);

// What a job collects: for each diaphragm its coefficients, the stress check and the usable stroke; for an
// amplifier pair kp1 and kp2, and with far_at the amplifier's FAR_x1_X_set_Y, F1_..., F2_... (calib/amplifier.hpp,
// from the case's own response sweeps; empty cells where the map has no state). Columns "NAME.k_N_per_mm", ..., in a fixed order; a failed job has none.
struct StudyResult {
  bool ok = false;
  std::string failure;  // where and why (the characterisation's failure, a bad override)
  std::string case_hash;
  std::vector<std::pair<std::string, double>> values;
  double seconds = 0;
};
// Builds the job's case (base file + overrides) and characterises it; never throws for a failure of the
// case (a bad override value, a solver that fails): that is the result's failure.
StudyResult run_study_job(const StudyPlan& plan, const StudyJob& job);

}  // namespace diaphragm::calib
