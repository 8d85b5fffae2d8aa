#pragma once
// Adaptive load stepping for R(x; t) = 0, t from 0 to 1: Newton at each step, a tangent (Euler) predictor,
// step cutting on failure (divergence, iteration limit, inverted elements) and growth after easy steps.
// Knows nothing of finite elements.
#include "fem/newton.hpp"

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
  void validate() const;  // throws std::invalid_argument naming the field
};

struct StepRecord {
  double t = 0, dt = 0;
  int iterations = 0;
  int cuts = 0;  // failed attempts before this step converged
  NewtonSummary newton;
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
