#include "fem/load_stepping.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace diaphragm::fem {

static std::string fmt_g(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

void LoadSteppingOptions::validate() const {
  auto bad = [](const char* key, const char* what) { throw std::invalid_argument(std::string(key) + ": " + what); };
  if (!(initial_step > 0 && initial_step <= 1)) bad("initial_step", "must be in (0, 1]");
  if (!(min_step > 0 && min_step <= initial_step)) bad("min_step", "must be in (0, initial_step]");
  if (!(max_step >= initial_step && max_step <= 1)) bad("max_step", "must be in [initial_step, 1]");
  if (!(cut_factor > 0 && cut_factor < 1)) bad("cut_factor", "must be in (0, 1)");
  if (!(grow_factor >= 1)) bad("grow_factor", "must be >= 1");
  for (double s : stations)
    if (!(s > 0 && s <= 1)) bad("stations", "every station must be in (0, 1]");
}

int LoadSteppingSummary::total_iterations() const {
  int n = 0;
  for (const auto& s : steps) n += s.iterations;
  return n;
}

LoadSteppingSummary step_load(ParametrizedOperator& op, LinearSolver& solver, Vector& x, const NewtonOptions& newton,
                              const LoadSteppingOptions& o, const StepCallback& on_step,
                              const AttemptCallback& on_attempt) {
  o.validate();
  newton.validate();
  std::vector<double> stations = o.stations;
  stations.push_back(1.0);
  std::sort(stations.begin(), stations.end());
  stations.erase(std::unique(stations.begin(), stations.end()), stations.end());

  LoadSteppingSummary sum;
  double t = 0.0, dt = o.initial_step;
  int cuts = 0;
  Vector x_trial, drdt, v;
  SparseMatrix J;
  Vector r;
  std::size_t next_station = 0;
  bool have_factorization = false;
  while (t < 1.0) {
    if (static_cast<int>(sum.steps.size()) >= o.max_steps) {
      sum.failure = "step limit (" + std::to_string(o.max_steps) + ") reached at t = " + fmt_g(t);
      break;
    }
    while (next_station < stations.size() && stations[next_station] <= t + 1e-14) ++next_station;
    const double target = stations[next_station];
    // Land on the next station exactly; avoid leaving a sliver smaller than a fifth of the step.
    double t_new = t + dt;
    if (t_new > target || (t_new > target - 0.2 * dt && target - t <= o.max_step)) t_new = target;
    const double h = t_new - t;

    x_trial = x;
    op.set_parameter(t);
    auto timed = [&](auto&& evaluate) {
      const auto t0 = std::chrono::steady_clock::now();
      const bool ok = evaluate();
      sum.assembly_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      return ok;
    };
    bool predicted = false;
    if (o.predictor && timed([&] { return op.parameter_derivative(x, drdt); })) {
      // Euler predictor along the solution path: J x' + dR/dt = 0, with dR/dt at (x, t). After a converged
      // step the solver still holds the factorisation of the last Newton iteration's Jacobian, a state next
      // to x: good enough for a predictor, and it saves an assembly and a factorisation per step.
      const bool factored = have_factorization || (timed([&] { return op.linearize(x, r, J); }) && solver.factorize(J));
      if (factored && solver.solve(-drdt, v)) {
        x_trial = x + h * v;
        predicted = true;
      }
    }
    op.set_parameter(t_new);
    NewtonSummary ns = newton_solve(op, solver, x_trial, newton);
    if (predicted && !ns.converged && ns.iterations == 0) {
      // The predicted state inverts elements: start from x instead.
      x_trial = x;
      const double spent = ns.assembly_seconds;
      ns = newton_solve(op, solver, x_trial, newton);
      ns.assembly_seconds += spent;
    }
    have_factorization = have_factorization || ns.iterations > 0;
    for (int aug = 0; ns.converged && op.augment(x_trial); ++aug) {
      if (aug >= o.max_augmentations) {
        ns.converged = false;
        ns.reason = "multiplier (augmentation) iterations did not settle in " + std::to_string(aug);
        break;
      }
      NewtonSummary more = newton_solve(op, solver, x_trial, newton);
      ns.iterations += more.iterations;
      ns.assembly_seconds += more.assembly_seconds;
      ns.history.insert(ns.history.end(), more.history.begin(), more.history.end());
      ns.converged = more.converged;
      ns.reason = more.reason;
    }
    sum.attempted_iterations += ns.iterations;
    sum.assembly_seconds += ns.assembly_seconds;
    if (!ns.converged) ++sum.failed_attempts;
    if (on_attempt) on_attempt(static_cast<int>(sum.steps.size()) + 1, t_new, h, ns);
    if (ns.converged)
      op.accept_step();
    else
      op.reject_step();
    if (ns.converged) {
      x = x_trial;
      t = t_new;
      StepRecord rec{t, h, ns.iterations, cuts, ns};
      sum.steps.push_back(rec);
      sum.t_reached = t;
      cuts = 0;
      if (ns.iterations <= o.easy_iterations) dt = std::min(o.max_step, dt * o.grow_factor);
      if (on_step && !on_step(rec, x)) {
        sum.completed = true;
        return sum;
      }
      continue;
    }
    // Failed: restore the last converged state and cut the step.
    ++cuts;
    const double cut = h * o.cut_factor;
    if (cut < o.min_step) {
      char b[256];
      std::snprintf(b, sizeof b,
                    "load step %zu failed at t = %.6g (from t = %.6g, increment %.3g, below the minimum %.3g after "
                    "%d cuts): %s\n",
                    sum.steps.size() + 1, t_new, t, h, o.min_step, cuts, ns.reason.c_str());
      sum.failure = std::string(b) + ns.full_report() +
                    "  try: a smaller min_step or initial_step, a finer mesh near the failure, more Newton "
                    "iterations, or a lower target load; the converged steps up to t = " +
                    fmt_g(t) + " are kept";
      op.set_parameter(t);
      return sum;
    }
    dt = cut;
  }
  op.set_parameter(t);
  sum.completed = sum.failure.empty();
  return sum;
}

}  // namespace diaphragm::fem
