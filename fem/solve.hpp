#pragma once
// Solving a model: settings of the nonlinear and linear solvers and a one-call driver (mesh + material +
// loads -> load-stepped equilibrium path). Knows no diaphragm.
#include "fem/axisymmetric_solid.hpp"

#include <memory>
#include <string>

namespace diaphragm::fem {

// Load stepping on the stable path with snap-through (LoadSteppingOptions::stable_path).
inline LoadSteppingOptions stable_path_stepping() {
  LoadSteppingOptions o;
  o.stable_path = true;
  return o;
}

struct SolverSettings {
  ElementType element = ElementType::TaylorHoodP2P1;
  // "auto": CHOLMOD when the tangent is symmetric positive definite in the small-strain limit (displacement
  // elements, no follower loads); LDL^T with its LU fallback (linear_solver.hpp) for the mixed element's
  // symmetric indefinite system (a liquid's pressure is p dV on a closed volume: conservative, symmetric);
  // UMFPACK where follower pressure on an open surface makes the load stiffness unsymmetric. Or "umfpack",
  // "cholmod", "ldlt" to force one.
  std::string linear_solver = "auto";
  // Threads for assembly; 0 = one per core. Results do not depend on it (axisymmetric_solid.hpp).
  int threads = 0;
  NewtonOptions newton;
  // Plain load stepping by default; stable-path following with snap-through ([solver.stepping] stable_path,
  // stable_path_stepping()) costs about 3x as much on the example's RD, so it is used from the start only
  // when asked for, and otherwise for a run that plain stepping could not finish (below).
  LoadSteppingOptions stepping;
  // [solver.stepping] on_stall = "stable_path": a diaphragm sweep whose plain stepping stalls (a step that
  // fails at the minimum increment: at a fold, a crease, the unstable branch's end) is run again from the
  // mounted state on the stable path, and says so (calib::SweepResult::stepping). "stop": the stall ends it.
  // Used by the sweeps (calib/diaphragm_sweep.hpp), not by step_load.
  bool stable_path_on_stall = true;
  AttemptCallback progress;  // optional: called at every load-step attempt (progress reports)
};

// A solved problem, for tests that need more than the summary (convergence histories, fields).
struct SolvedProblem {
  std::unique_ptr<AxisymmetricSolid> solid;
  Vector x;
  LoadSteppingSummary summary;
};
SolvedProblem solve(Model model, const SolverSettings& s);
// The linear solver "auto" resolves to for a model.
std::string auto_linear_solver(const Model& model);

}  // namespace diaphragm::fem
