#pragma once
// Newton-Raphson for R(x) = 0 with a backtracking line search. Knows nothing of finite elements: it sees an
// operator (residual, Jacobian, admissibility, norms) and a linear solver handed to it.
#include "fem/linear_solver.hpp"

#include <optional>
#include <string>
#include <vector>

namespace diaphragm::fem {

class NonlinearOperator {
 public:
  virtual ~NonlinearOperator() = default;
  virtual Eigen::Index size() const = 0;
  // Residual at x. Returns false when x is inadmissible (e.g. an element inside out); r is then unspecified.
  // Evaluations are const: they may run concurrently on different states.
  virtual bool residual(const Vector& x, Vector& r) const = 0;
  // Residual and Jacobian dR/dx at x. J's sparsity pattern may change between calls (contact pairs that
  // come and go); linear solvers redo their symbolic analysis only when it does.
  virtual bool linearize(const Vector& x, Vector& r, SparseMatrix& J) const = 0;
  // Norms for the convergence test. Operators whose unknowns carry different units (forces and volumes)
  // scale the blocks here; the defaults are Euclidean.
  virtual double residual_norm(const Vector& r) const { return r.norm(); }
  virtual double increment_norm(const Vector& dx) const { return dx.norm(); }
  // A typical size of the residual's terms at x (e.g. of the internal forces), against which the relative
  // residual tolerance is measured when the first residual of a solve is small. 0 if unknown.
  virtual double residual_scale(const Vector& x) const {
    (void)x;
    return 0.0;
  }
  // Saddle-point operators (Lagrange multipliers such as a mixed pressure): the equations of the multiplier
  // field, whose block of a stable tangent is negative definite; null when there are none. Newton uses it to
  // read the inertia of the tangent (NewtonOptions::stabilize).
  virtual const std::vector<bool>* multiplier_equations() const { return nullptr; }
  // The potential whose gradient is the residual, when the operator has one (conservative loads): exact energy
  // differences for a relaxation's release. Nothing by default.
  virtual std::optional<double> potential_energy(const Vector& x) const {
    (void)x;
    return std::nullopt;
  }
  // Why an equilibrium at x cannot be taken as a result, though R(x) = 0 (a state no body can be in, such as
  // a surface passing through itself); empty when it can. Load stepping rejects such a step and cuts back.
  virtual std::string state_defect(const Vector& x) const {
    (void)x;
    return {};
  }
  // linearize() and residual_scale() in one evaluation (operators that get the scale from their assembly
  // override it to save a second pass).
  virtual bool linearize_scaled(const Vector& x, Vector& r, SparseMatrix& J, double& scale) const {
    if (!linearize(x, r, J)) return false;
    scale = residual_scale(x);
    return true;
  }
};

struct NewtonOptions {
  int max_iterations = 30;
  double residual_rtol = 1e-8;   // ||r|| <= rtol * max(||r_0||, residual_scale)
  double residual_atol = 1e-11;  // or ||r|| <= atol (absolute floor, operator's units)
  double increment_rtol = 1e-8;  // error of x <= rtol * max(||x||, increment_floor); the error is ||dx||, or
                                 // ||dx|| ||r|| / ||r_prev|| once ||r|| falls 10x per iteration
  double increment_floor = 1.0;  // in the increment norm's units (mm for displacement problems)
  bool line_search = true;
  double line_search_min_step = 1.0 / 64.0;
  double armijo = 1e-4;            // sufficient decrease of ||r||
  double divergence_factor = 1e8;  // ||r|| > factor * ||r_0||: diverged
  // Not contracting: ||r|| > factor * ||r|| of `window` iterations before stops the solve (0: never); twice
  // the window once the inertia correction has acted (leaving a saddle is slow by nature).
  int contraction_window = 6;
  double contraction_factor = 0.5;
  // Inertia correction: when the solver reports the tangent's inertia and it has negative eigenvalues beyond
  // the multiplier block's (an unstable equilibrium is near: past a bifurcation or limit point of the path),
  // the step is taken with J + mu D instead (D: |diagonal| of the non-multiplier equations, mu raised x10
  // from 1e-6 until the inertia is that of a stable state). The step then descends towards a stable
  // equilibrium instead of the saddle; the equations themselves are unchanged, so a converged state is an
  // exact equilibrium (the correction adds no energy to it). With it on, a converged solve also factorises
  // the tangent at the converged state and reports its inertia (NewtonSummary::unstable_modes). Load
  // stepping turns it on for LoadSteppingOptions::stable_path; at a fold, where the stable branch ends, the
  // descent cannot find the far branch within a step, and the stepper relaxes there instead
  // (fem/relaxation.hpp).
  bool stabilize = false;
  // Throws std::invalid_argument naming the offending field.
  void validate() const;
};

struct NewtonIteration {
  double residual = 0;   // ||r|| after the iteration (iteration 0: the initial residual)
  double increment = 0;  // ||alpha dx||
  double step = 1;       // line-search step alpha
};

struct NewtonSummary {
  bool converged = false;
  std::string reason;  // why it stopped, one line
  bool progress_only = false;  // not a solve's end but a progress report of a long one (reason: the line)
  int iterations = 0;
  int stabilized_iterations = 0;  // iterations whose step used the inertia correction
  // With stabilize, on convergence: negative eigenvalues of the tangent at the converged state beyond the
  // multiplier block's (0: a stable equilibrium); -1 when unknown (the solver gives no inertia, an LU).
  int unstable_modes = -1;
  std::vector<NewtonIteration> history;
  double assembly_seconds = 0;      // wall time in the operator's residual and Jacobian evaluations
  std::string brief() const;        // "converged in 4 iterations, |r| 3.1e-02 -> 2.2e-12"
  std::string full_report() const;  // one line per iteration
};

// Solve R(x) = 0 starting from x (updated in place; on failure x holds the last iterate).
NewtonSummary newton_solve(NonlinearOperator& op, LinearSolver& solver, Vector& x, const NewtonOptions& options);

}  // namespace diaphragm::fem
