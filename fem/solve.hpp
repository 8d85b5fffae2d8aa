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
  // stable_path_stepping()) is opt-in while one snap's relaxation costs ~60 s of CPU on the example's RD.
  LoadSteppingOptions stepping;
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
