#include "fem/newton.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace diaphragm::fem {

void NewtonOptions::validate() const {
  auto bad = [](const char* key, const char* what) { throw std::invalid_argument(std::string(key) + ": " + what); };
  if (max_iterations < 1) bad("max_iterations", "must be >= 1");
  if (!(residual_rtol > 0 && residual_rtol < 1)) bad("residual_rtol", "must be in (0, 1)");
  if (!(residual_atol >= 0)) bad("residual_atol", "must be >= 0");
  if (!(increment_rtol > 0 && increment_rtol < 1)) bad("increment_rtol", "must be in (0, 1)");
  if (!(line_search_min_step > 0 && line_search_min_step <= 1)) bad("line_search_min_step", "must be in (0, 1]");
}

static std::string sci(double x) {
  char b[32];
  std::snprintf(b, sizeof b, "%.2e", x);
  return b;
}

std::string NewtonSummary::brief() const {
  std::string s = converged ? "converged in " + std::to_string(iterations) + " iterations"
                            : "not converged after " + std::to_string(iterations) + " iterations (" + reason + ")";
  if (!history.empty()) s += ", |r| " + sci(history.front().residual) + " -> " + sci(history.back().residual);
  return s;
}

std::string NewtonSummary::full_report() const {
  std::string s = "  iter  |residual|   |increment|  step\n";
  for (std::size_t k = 0; k < history.size(); ++k) {
    char b[96];
    std::snprintf(b, sizeof b, "  %4zu  %.3e    %.3e    %.4g\n", k, history[k].residual, history[k].increment,
                  history[k].step);
    s += b;
  }
  return s + "  " + reason + "\n";
}

NewtonSummary newton_solve(NonlinearOperator& op, LinearSolver& solver, Vector& x, const NewtonOptions& o) {
  NewtonSummary sum;
  Vector r, dx, x_trial, r_trial;
  SparseMatrix J;
  double scale = 0;
  if (!op.linearize_scaled(x, r, J, scale)) {
    sum.reason = "initial state inadmissible";
    return sum;
  }
  double rn = op.residual_norm(r);
  const double r0 = rn;
  sum.history.push_back({rn, 0.0, 0.0});
  const double ref = std::max(r0, scale);
  auto residual_ok = [&](double n) { return n <= o.residual_atol || n <= o.residual_rtol * ref; };
  if (!std::isfinite(rn)) {
    sum.reason = "residual is not finite";
    return sum;
  }
  if (rn <= o.residual_atol) {
    sum.converged = true;
    sum.reason = "initial residual below absolute tolerance";
    return sum;
  }
  for (int it = 1; it <= o.max_iterations; ++it) {
    if (!solver.factorize(J)) {
      sum.reason = "singular Jacobian";
      return sum;
    }
    if (!solver.solve(-r, dx)) {
      sum.reason = "linear solve failed";
      return sum;
    }
    // Backtracking: halve the step while the trial state is inadmissible or the residual does not decrease
    // sufficiently (Armijo on ||r||). Full steps are always tried first to keep quadratic convergence.
    double alpha = 1.0, rn_trial = 0.0;
    bool accepted = false;
    while (true) {
      x_trial = x + alpha * dx;
      const bool admissible = op.residual(x_trial, r_trial);
      rn_trial = admissible ? op.residual_norm(r_trial) : INFINITY;
      if (admissible && std::isfinite(rn_trial) &&
          (!o.line_search || rn_trial <= (1.0 - o.armijo * alpha) * rn || residual_ok(rn_trial))) {
        accepted = true;
        break;
      }
      if (!o.line_search && admissible) break;
      if (alpha * 0.5 < o.line_search_min_step) break;
      alpha *= 0.5;
    }
    if (!accepted) {
      // Take the smallest admissible step anyway if there is one: Newton may still recover, and the
      // divergence and iteration limits stop it if not.
      if (!std::isfinite(rn_trial)) {
        sum.iterations = it;
        sum.reason = "no admissible step (elements invert along the Newton direction)";
        return sum;
      }
    }
    x = x_trial;
    const double inc = op.increment_norm(alpha * dx);
    if (!op.linearize(x, r, J)) {
      sum.iterations = it;
      sum.reason = "state inadmissible";
      return sum;
    }
    rn = op.residual_norm(r);
    sum.history.push_back({rn, inc, alpha});
    sum.iterations = it;
    if (!std::isfinite(rn) || rn > o.divergence_factor * std::max(r0, 1e-300)) {
      sum.reason = "diverged";
      return sum;
    }
    const double xn = op.increment_norm(x);
    if (residual_ok(rn) && inc <= o.increment_rtol * std::max(xn, o.increment_floor)) {
      sum.converged = true;
      sum.reason = "residual and increment below tolerance";
      return sum;
    }
  }
  sum.reason = "iteration limit reached";
  return sum;
}

}  // namespace diaphragm::fem
