#include "common/format.hpp"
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

namespace {

// Newton's iteration in its phases: the start, the factorisation (with the inertia correction), the
// backtracking line search, and the tests an iterate passes (divergence, convergence, contraction).
class Newton {
 public:
  Newton(NonlinearOperator& op, LinearSolver& solver, Vector& x, const NewtonOptions& o)
      : op_(op), solver_(solver), x_(x), o_(o), multipliers_(op.multiplier_equations()) {
    if (multipliers_)
      for (bool m : *multipliers_) n_multipliers_ += m;
  }

  NewtonSummary run() {
    if (!start()) return sum_;
    if (rn_ <= o_.residual_atol) return converged_at("initial residual below absolute tolerance");
    for (int it = 1; it <= o_.max_iterations; ++it) {
      if (!factorize()) return sum_;
      if (!solver_.solve(-r_, dx_)) {
        sum_.reason = "linear solve failed";
        return sum_;
      }
      if (!step(it)) return sum_;
      switch (judge(it)) {
        case Verdict::go_on: break;
        case Verdict::converged: return converged_at("residual and increment below tolerance");
        case Verdict::failed: return sum_;
      }
    }
    sum_.reason = "iteration limit reached";
    return sum_;
  }

 private:
  enum class Verdict { go_on, converged, failed };

  // Every evaluation of the operator is timed (the assembly share of an iteration).
  template <class F>
  bool timed(F&& evaluate) {
    const auto t0 = std::chrono::steady_clock::now();
    const bool ok = evaluate();
    sum_.assembly_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return ok;
  }
  bool unstable(const LinearSolver& ls) const {
    const Inertia in = ls.inertia();
    return in.known() && in.negative > n_multipliers_;
  }
  bool is_multiplier(Eigen::Index k) const { return multipliers_ && (*multipliers_)[k]; }
  bool residual_ok(double n) const { return n <= o_.residual_atol || n <= o_.residual_rtol * ref_; }

  // With the inertia correction: the inertia of the tangent at the converged state (one more factorisation,
  // which the load stepper's predictor then reuses).
  NewtonSummary converged_at(const char* why) {
    sum_.converged = true;
    sum_.reason = why;
    if (o_.stabilize && solver_.factorize(J_)) {
      const Inertia in = solver_.inertia();
      if (in.known()) sum_.unstable_modes = std::max(0, in.negative - n_multipliers_);
    }
    return sum_;
  }

  bool start() {
    double scale = 0;
    if (!timed([&] { return op_.linearize_scaled(x_, r_, J_, scale); })) {
      sum_.reason = "initial state inadmissible";
      return false;
    }
    rn_ = op_.residual_norm(r_);
    r0_ = rn_;
    sum_.history.push_back({rn_, 0.0, 0.0});
    ref_ = std::max(r0_, scale);
    if (!std::isfinite(rn_)) {
      sum_.reason = "residual is not finite";
      return false;
    }
    return true;
  }

  // J factorised for the step, or, where it is unstable and the inertia correction is on, J + mu D with the
  // least mu of a ladder that makes it stable.
  bool factorize() {
    // After a corrected step the ladder starts at once, without first factorising J to read its inertia:
    // J + mu D unstable implies J unstable (a positive shift of the displacement block only removes negative
    // eigenvalues), and where J has turned stable the first shift, a decade below the last, is small.
    const bool ladder_first = o_.stabilize && corrected_ && 0.1 * mu_last_ >= 1e-6;
    if (!ladder_first && !solver_.factorize(J_)) {
      sum_.reason = "singular Jacobian";
      return false;
    }
    corrected_ = false;
    if (!(o_.stabilize && (ladder_first || unstable(solver_)))) return true;
    // Inertia correction (NewtonOptions::stabilize).
    Js_ = J_;
    double dmax = 0;
    for (Eigen::Index k = 0; k < Js_.outerSize(); ++k) dmax = std::max(dmax, std::abs(Js_.coeff(k, k)));
    bool stable = false;
    for (double mu = std::max(1e-6, 0.1 * mu_last_); mu <= 1.0 && !stable; mu *= 10) {
      Js_ = J_;
      for (Eigen::Index k = 0; k < Js_.outerSize(); ++k)
        if (!is_multiplier(k)) Js_.coeffRef(k, k) += mu * std::max(std::abs(J_.coeff(k, k)), 1e-12 * dmax);
      if (!solver_.factorize(Js_)) break;
      stable = !unstable(solver_);
      if (stable) mu_last_ = mu;
    }
    if (!stable && !solver_.factorize(J_)) {
      sum_.reason = "singular Jacobian";
      return false;
    }
    if (stable) ++sum_.stabilized_iterations, corrected_ = true;
    return true;
  }

  // Backtracking along dx: halve the step while the trial state is inadmissible or the residual does not
  // decrease sufficiently (Armijo on ||r||); full steps are always tried first to keep quadratic convergence.
  // Then x moves and r, J are those of the new x.
  bool step(int it) {
    double alpha = 1.0, rn_trial = 0.0;
    bool accepted = false, trial_linearized = false;
    while (true) {
      x_trial_ = x_ + alpha * dx_;
      // The full step is usually accepted: evaluate its tangent with its residual, so that the next
      // iteration needs no second pass over the elements. Shorter steps evaluate the residual only.
      trial_linearized = alpha == 1.0;
      const bool admissible = timed([&] {
        return trial_linearized ? op_.linearize(x_trial_, r_trial_, J_trial_) : op_.residual(x_trial_, r_trial_);
      });
      rn_trial = admissible ? op_.residual_norm(r_trial_) : INFINITY;
      if (admissible && std::isfinite(rn_trial) &&
          (!o_.line_search || rn_trial <= (1.0 - o_.armijo * alpha) * rn_ || residual_ok(rn_trial))) {
        accepted = true;
        break;
      }
      if (!o_.line_search && admissible) break;
      if (alpha * 0.5 < o_.line_search_min_step) break;
      alpha *= 0.5;
    }
    // Not accepted: take the smallest admissible step anyway if there is one: Newton may still recover, and
    // the divergence and iteration limits stop it if not.
    if (!accepted && !std::isfinite(rn_trial)) {
      sum_.iterations = it;
      sum_.reason = "no admissible step (elements invert along the Newton direction)";
      return false;
    }
    x_ = x_trial_;
    inc_ = op_.increment_norm(alpha * dx_);
    if (trial_linearized) {
      J_.swap(J_trial_);
      r_.swap(r_trial_);
    } else if (!timed([&] { return op_.linearize(x_, r_, J_); })) {
      sum_.iterations = it;
      sum_.reason = "state inadmissible";
      return false;
    }
    rn_ = op_.residual_norm(r_);
    sum_.history.push_back({rn_, inc_, alpha});
    sum_.iterations = it;
    return true;
  }

  // After iteration it: converged, failed (sum_.reason says why), or go on.
  Verdict judge(int it) {
    if (!std::isfinite(rn_) || rn_ > o_.divergence_factor * std::max(r0_, 1e-300)) {
      sum_.reason = "diverged";
      return Verdict::failed;
    }
    const double xn = op_.increment_norm(x_);
    // The increment test measures the error left in x. The step just taken, ||alpha dx||, is the error of the
    // previous iterate; near the root, error and residual are proportional (one Jacobian), so the error of x
    // is about ||alpha dx|| ||r|| / ||r_prev||. Used once the residual falls fast (10x per iteration, the
    // quadratic regime), it saves the one extra iteration that only confirmed convergence.
    const double rn_prev = sum_.history[it - 1].residual;
    const double err = rn_ <= 0.1 * rn_prev ? inc_ * (rn_ / rn_prev) : inc_;
    if (residual_ok(rn_) && err <= o_.increment_rtol * std::max(xn, o_.increment_floor)) return Verdict::converged;
    // Fail fast: Newton that has not halved the residual over a window of iterations is not in its basin of
    // quadratic convergence; a shorter load step is cheaper than running out the iteration limit.
    // While the inertia correction is on, descending to a stable state from a saddle is slow by nature: the
    // window is then twice as long. Not when x has stopped moving (increment below its tolerance): the
    // residual is then at its round-off floor, not diverging.
    const int w = sum_.stabilized_iterations == 0 ? o_.contraction_window : 2 * o_.contraction_window;
    if (w > 0 && it >= w && rn_ > o_.contraction_factor * sum_.history[it - w].residual && !residual_ok(rn_) &&
        inc_ > o_.increment_rtol * std::max(xn, o_.increment_floor)) {
      sum_.reason = "not contracting (|r| fell by less than " + sci(1 / o_.contraction_factor) + "x over " +
                    std::to_string(w) + " iterations)";
      return Verdict::failed;
    }
    return Verdict::go_on;
  }

  NonlinearOperator& op_;
  LinearSolver& solver_;
  Vector& x_;
  const NewtonOptions& o_;
  const std::vector<bool>* multipliers_;
  int n_multipliers_ = 0;
  NewtonSummary sum_;
  Vector r_, dx_, x_trial_, r_trial_;
  SparseMatrix J_, J_trial_, Js_;
  double rn_ = 0, r0_ = 0, ref_ = 0, inc_ = 0;
  bool corrected_ = false;  // the last iteration's step used the inertia correction
  // The inertia correction's last sufficient mu: the next iteration starts its search a decade below it, not
  // at 1e-6 again (each trial is a factorisation: from 1e-6 they were ~3 per iteration on the RD's fold).
  double mu_last_ = 0;
};

}  // namespace

NewtonSummary newton_solve(NonlinearOperator& op, LinearSolver& solver, Vector& x, const NewtonOptions& o) {
  return Newton(op, solver, x, o).run();
}

}  // namespace diaphragm::fem
