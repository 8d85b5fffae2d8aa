#pragma once
// Adaptive load stepping for R(x; t) = 0, t from 0 to 1: Newton at each step, a tangent (Euler) predictor,
// step cutting on failure (divergence, iteration limit, inverted elements) and growth after easy steps;
// optionally on the stable path only, with the snaps at its folds (LoadSteppingOptions::stable_path).
// Knows nothing of finite elements.
#include "fem/newton.hpp"
#include "fem/relaxation.hpp"

#include <functional>

namespace diaphragm::fem {

class ParametrizedOperator : public NonlinearOperator {
 public:
  // Set the load parameter t (prescribed values and loads scale with it).
  virtual void set_parameter(double t) = 0;
  // dR/dt at fixed x, for the tangent predictor x' = -J^-1 dR/dt. Return false if unavailable.
  virtual bool parameter_derivative(const Vector& x, Vector& drdt) const {
    (void)x;
    (void)drdt;
    return false;
  }
  // Augmented-Lagrangian style outer iterations (contact multipliers): called after Newton converged at a
  // step. Update the internal multipliers from x and return true if the step must be solved again.
  virtual bool augment(const Vector& x) {
    (void)x;
    return false;
  }
  // A load step (each attempt at it) starts from the converged state x: internal state that the step holds
  // fixed is taken from it here (the self-contact's integration pieces).
  virtual void begin_step(const Vector& x) { (void)x; }
  // The step converged (commit internal state such as multipliers) / failed (restore the last commit).
  virtual void accept_step() {}
  virtual void reject_step() {}
};

struct LoadSteppingOptions {
  double initial_step = 0.1;
  double min_step = 1e-5;
  double max_step = 0.25;
  double cut_factor = 0.5;
  double grow_factor = 1.5;
  int easy_iterations = 4;  // grow after a step converging in at most this many iterations
  int max_steps = 10000;
  bool predictor = true;
  int max_augmentations = 30;  // outer (multiplier) iterations per step before the step counts as failed
  // Parameter values the stepper must land on exactly (output stations), in (0, 1]; 1 is always one.
  std::vector<double> stations;
  // Stable-path following (snap-through). Newton runs with the inertia correction (NewtonOptions::stabilize),
  // and a step counts as failed when it converges to an unstable equilibrium (negative eigenvalues of the
  // tangent beyond the multiplier block's) or lands far off the path (its Newton correction more than
  // jump_factor times the tangent predictor's increment: Newton has jumped to another branch within the
  // step). When a step no longer than snap_step still fails from a stable state, the stable branch ends
  // there (a fold, or a bifurcation whose stable branches leave it): the state is relaxed at the step's end
  // load to the next stable equilibrium (fem/relaxation.hpp), the stepping continues from there, and the
  // jump is recorded as a snap when the state moved more than jump_factor times a step along the path.
  // Without inertia from the linear solver (an LU) only the jump test and the relaxation at a stall apply.
  bool stable_path = false;
  double snap_step = 2e-3;
  double jump_factor = 20;
  RelaxationOptions relaxation;
  // Asked when a step has failed stop_after_cuts times in a row or cannot be cut further (before the stable
  // path relaxes), with the last converged state: true ends the stepping there as completed
  // (LoadSteppingSummary::stopped), e.g. beyond a physical limit where the states no longer mean anything (a
  // diaphragm past the onset of a crease, where cutting down to min_step costs seconds and buys nothing to
  // design to). Empty: never.
  std::function<bool(const Vector& x)> stop_on_failure;
  int stop_after_cuts = 3;
  void validate() const;  // throws std::invalid_argument naming the field
};

// A snap: the stable branch ended between t_before and t (the fold lies in between) and relaxation at t
// found the next stable state.
struct SnapRecord {
  double t_before = 0, t = 0;
  Vector x_before;  // the last state on the ended branch (at t_before)
  RelaxationSummary relaxation;
};

struct StepRecord {
  double t = 0, dt = 0;
  int iterations = 0;
  int cuts = 0;  // failed attempts before this step converged
  NewtonSummary newton;
  int unstable_modes = -1;  // stable_path: of the converged state's tangent (0 stable; -1 unknown)
  bool relaxed = false;     // reached by relaxation (stable_path), not by Newton from the predictor
  bool snapped = false;     // ... and far from the last state: a snap, `snap` describes it
  SnapRecord snap;
};

struct LoadSteppingSummary {
  bool completed = false;
  double t_reached = 0;
  std::vector<StepRecord> steps;
  // On failure: where (step, t), the last attempt's residual history and advice.
  std::string failure;
  int total_iterations() const;  // of the converged steps
  // Every attempt's Newton iterations (failed ones too) and the wall time spent evaluating the operator
  // (Newton's and the predictor's), for the cost split of a solve.
  int attempted_iterations = 0, failed_attempts = 0;
  double assembly_seconds = 0;
  // stable_path: the snaps passed, and the attempts rejected because they converged to an unstable state or
  // jumped off the path.
  std::vector<SnapRecord> snaps;
  int unstable_rejected = 0, jumps_rejected = 0, relaxations = 0;
  int defects_rejected = 0;  // converged attempts rejected by NonlinearOperator::state_defect
  // Ended at a failed step because LoadSteppingOptions::stop_on_failure said so (completed is then true and
  // t_reached the last converged load); stop_reason is the failed attempt's reason.
  bool stopped = false;
  std::string stop_reason;
};

// Called after every converged step with the step record and the converged x. Returning false stops the
// stepping (e.g. a user-defined end condition); stopping this way still counts as completed.
using StepCallback = std::function<bool(const StepRecord&, const Vector&)>;
// Called at every attempt (converged or not) for progress reports.
using AttemptCallback = std::function<void(int step, double t, double dt, const NewtonSummary&)>;

// x enters as the converged state at t = 0 (R(x; 0) = 0) and leaves as the last converged state.
LoadSteppingSummary step_load(ParametrizedOperator& op, LinearSolver& solver, Vector& x, const NewtonOptions& newton,
                              const LoadSteppingOptions& options, const StepCallback& on_step = {},
                              const AttemptCallback& on_attempt = {});

}  // namespace diaphragm::fem
