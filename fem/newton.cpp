#include "fem/newton.hpp"

#include <algorithm>
#include <chrono>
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
  if (contraction_window < 0) bad("contraction_window", "must be >= 0");
  if (!(contraction_factor > 0 && contraction_factor < 1)) bad("contraction_factor", "must be in (0, 1)");
}

static std::string sci(double x) {
  char b[32];
  std::snprintf(b, sizeof b, "%.2e", x);
  return b;
}

std::string NewtonSummary::brief() const {
  if (progress_only) return reason;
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
  // Every evaluation of the operator is timed (the assembly share of an iteration).
  auto timed = [&](auto&& evaluate) {
    const auto t0 = std::chrono::steady_clock::now();
    const bool ok = evaluate();
    sum.assembly_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return ok;
  };
  Vector r, dx, x_trial, r_trial;
  SparseMatrix J, J_trial, Js;
  const std::vector<bool>* multipliers = op.multiplier_equations();
  int n_multipliers = 0;
  if (multipliers)
    for (bool m : *multipliers) n_multipliers += m;
  auto unstable = [&](const LinearSolver& ls) {
    const Inertia in = ls.inertia();
    return in.known() && in.negative > n_multipliers;
  };
  auto is_multiplier = [&](Eigen::Index k) { return multipliers && (*multipliers)[k]; };
  // With the inertia correction: the inertia of the tangent at the converged state (one more factorisation,
  // which the load stepper's predictor then reuses).
  auto converged_at = [&](const char* why) {
    sum.converged = true;
    sum.reason = why;
    if (o.stabilize && solver.factorize(J)) {
      const Inertia in = solver.inertia();
      if (in.known()) sum.unstable_modes = std::max(0, in.negative - n_multipliers);
    }
    return sum;
  };
  double scale = 0;
  // The inertia correction's last sufficient mu: the next iteration starts its search a decade below it, not
  // at 1e-6 again (each trial is a factorisation: from 1e-6 they were ~3 per iteration on the RD's fold).
  double mu_last = 0;
  if (!timed([&] { return op.linearize_scaled(x, r, J, scale); })) {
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
  if (rn <= o.residual_atol) return converged_at("initial residual below absolute tolerance");
  bool corrected = false;  // the last iteration's step used the inertia correction
  for (int it = 1; it <= o.max_iterations; ++it) {
    // After a corrected step the ladder starts at once, without first factorising J to read its inertia:
    // J + mu D unstable implies J unstable (a positive shift of the displacement block only removes negative
    // eigenvalues), and where J has turned stable the first shift, a decade below the last, is small.
    const bool ladder_first = o.stabilize && corrected && 0.1 * mu_last >= 1e-6;
    if (!ladder_first && !solver.factorize(J)) {
      sum.reason = "singular Jacobian";
      return sum;
    }
    corrected = false;
    if (o.stabilize && (ladder_first || unstable(solver))) {
      // Inertia correction (NewtonOptions::stabilize).
      Js = J;
      double dmax = 0;
      for (Eigen::Index k = 0; k < Js.outerSize(); ++k) dmax = std::max(dmax, std::abs(Js.coeff(k, k)));
      bool stable = false;
      for (double mu = std::max(1e-6, 0.1 * mu_last); mu <= 1.0 && !stable; mu *= 10) {
        Js = J;
        for (Eigen::Index k = 0; k < Js.outerSize(); ++k)
          if (!is_multiplier(k)) Js.coeffRef(k, k) += mu * std::max(std::abs(J.coeff(k, k)), 1e-12 * dmax);
        if (!solver.factorize(Js)) break;
        stable = !unstable(solver);
        if (stable) mu_last = mu;
      }
      if (!stable && !solver.factorize(J)) {
        sum.reason = "singular Jacobian";
        return sum;
      }
      if (stable) ++sum.stabilized_iterations, corrected = true;
    }
    if (!solver.solve(-r, dx)) {
      sum.reason = "linear solve failed";
      return sum;
    }
    // Backtracking: halve the step while the trial state is inadmissible or the residual does not decrease
    // sufficiently (Armijo on ||r||). Full steps are always tried first to keep quadratic convergence.
    double alpha = 1.0, rn_trial = 0.0;
    bool accepted = false, trial_linearized = false;
    while (true) {
      x_trial = x + alpha * dx;
      // The full step is usually accepted: evaluate its tangent with its residual, so that the next
      // iteration needs no second pass over the elements. Shorter steps evaluate the residual only.
      trial_linearized = alpha == 1.0;
      const bool admissible = timed(
          [&] { return trial_linearized ? op.linearize(x_trial, r_trial, J_trial) : op.residual(x_trial, r_trial); });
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
    if (trial_linearized) {
      J.swap(J_trial);
      r.swap(r_trial);
    } else if (!timed([&] { return op.linearize(x, r, J); })) {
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
    // The increment test measures the error left in x. The step just taken, ||alpha dx||, is the error of the
    // previous iterate; near the root, error and residual are proportional (one Jacobian), so the error of x
    // is about ||alpha dx|| ||r|| / ||r_prev||. Used once the residual falls fast (10x per iteration, the
    // quadratic regime), it saves the one extra iteration that only confirmed convergence.
    const double rn_prev = sum.history[it - 1].residual;
    const double err = rn <= 0.1 * rn_prev ? inc * (rn / rn_prev) : inc;
    if (residual_ok(rn) && err <= o.increment_rtol * std::max(xn, o.increment_floor))
      return converged_at("residual and increment below tolerance");
    // Fail fast: Newton that has not halved the residual over a window of iterations is not in its basin of
    // quadratic convergence; a shorter load step is cheaper than running out the iteration limit.
    // While the inertia correction is on, descending to a stable state from a saddle is slow by nature: the
    // window is then twice as long. Not when x has stopped moving (increment below its tolerance): the
    // residual is then at its round-off floor, not diverging.
    const int w = sum.stabilized_iterations == 0 ? o.contraction_window : 2 * o.contraction_window;
    if (w > 0 && it >= w &&
        rn > o.contraction_factor * sum.history[it - w].residual && !residual_ok(rn) &&
        inc > o.increment_rtol * std::max(xn, o.increment_floor)) {
      sum.reason = "not contracting (|r| fell by less than " + sci(1 / o.contraction_factor) + "x over " +
                   std::to_string(w) + " iterations)";
      return sum;
    }
  }
  sum.reason = "iteration limit reached";
  return sum;
}

}  // namespace diaphragm::fem
