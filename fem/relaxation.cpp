#include "common/format.hpp"
#include "fem/relaxation.hpp"

#include <Eigen/SparseCholesky>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <optional>
#include <stdexcept>

namespace diaphragm::fem {

void RelaxationOptions::validate() const {
  auto bad = [](const char* key, const char* what) { throw std::invalid_argument(std::string(key) + ": " + what); };
  if (!(initial_damping > 0)) bad("initial_damping", "must be > 0");
  if (!(damping_decrease > 0 && damping_decrease < 1)) bad("damping_decrease", "must be in (0, 1)");
  if (!(damping_increase > 1)) bad("damping_increase", "must be > 1");
  if (!(max_damping >= initial_damping)) bad("max_damping", "must be >= initial_damping");
  if (!(switch_rtol > 0 && switch_rtol < 1)) bad("switch_rtol", "must be in (0, 1)");
  if (!(min_damping > 0 && min_damping < initial_damping)) bad("min_damping", "must be in (0, initial_damping)");
  if (max_steps < 1) bad("max_steps", "must be >= 1");
  if (pseudo_step_iterations < 1) bad("pseudo_step_iterations", "must be >= 1");
  if (simpson_segments < 2 || simpson_segments % 2) bad("simpson_segments", "must be even and >= 2");
  if (progress_every < 1) bad("progress_every", "must be >= 1");
  if (stagnation_window < 0) bad("stagnation_window", "must be >= 0 (0: no stagnation test)");
  if (!(stagnation_rtol >= 0 && stagnation_rtol < 1)) bad("stagnation_rtol", "must be in [0, 1)");
  if (method != RelaxationMethod::descent && method != RelaxationMethod::flow) bad("method", "must be descent or flow");
}

std::string RelaxationSummary::brief() const {
  char b[512];
  std::snprintf(b, sizeof b,
                "%s by %s after %d %s (%d failed), %d Newton iterations; energy released %.4g, dissipated by "
                "the damping %.4g (difference %.2g); final damping %.3g, |R| %.2e, unstable modes %d",
                converged ? "relaxed" : ("not relaxed (" + reason + ")").c_str(), method.c_str(), pseudo_steps,
                method == "descent" ? "steps" : "pseudo-steps", failed_pseudo_steps, iterations, energy_released,
                energy_dissipated, energy_error, final_damping, final_residual, unstable_modes);
  return b;
}

int unstable_modes(const NonlinearOperator& op, const LinearSolver& solver) {
  const Inertia in = solver.inertia();
  if (!in.known()) return -1;
  int n_multipliers = 0;
  if (const auto* m = op.multiplier_equations())
    for (bool b : *m) n_multipliers += b;
  return std::max(0, in.negative - n_multipliers);
}

namespace {

// R(u) + eta M (u - anchor): one backward Euler step of the damped flow as a nonlinear operator.
class DampedOperator final : public NonlinearOperator {
 public:
  DampedOperator(NonlinearOperator& op, const Vector& m) : op_(op), m_(m) {}
  void set(double eta, const Vector& anchor) {
    eta_ = eta;
    anchor_ = anchor;
  }
  Eigen::Index size() const override { return op_.size(); }
  bool residual(const Vector& x, Vector& r) const override {
    if (!op_.residual(x, r)) return false;
    r += eta_ * m_.cwiseProduct(x - anchor_);
    return true;
  }
  bool linearize(const Vector& x, Vector& r, SparseMatrix& J) const override {
    if (!op_.linearize(x, r, J)) return false;
    add(x, r, J);
    return true;
  }
  bool linearize_scaled(const Vector& x, Vector& r, SparseMatrix& J, double& scale) const override {
    if (!op_.linearize_scaled(x, r, J, scale)) return false;
    add(x, r, J);
    return true;
  }
  double residual_norm(const Vector& r) const override { return op_.residual_norm(r); }
  double increment_norm(const Vector& dx) const override { return op_.increment_norm(dx); }
  double residual_scale(const Vector& x) const override { return op_.residual_scale(x); }
  const std::vector<bool>* multiplier_equations() const override { return op_.multiplier_equations(); }

 private:
  void add(const Vector& x, Vector& r, SparseMatrix& J) const {
    r += eta_ * m_.cwiseProduct(x - anchor_);
    for (Eigen::Index k = 0; k < m_.size(); ++k)
      if (m_[k] > 0) J.coeffRef(k, k) += eta_ * m_[k];
  }
  NonlinearOperator& op_;
  const Vector& m_;
  double eta_ = 0;
  Vector anchor_;
};

// The energy descent (relaxation.hpp, RelaxationMethod::descent) from x at the operator's current load. On
// success x is the stable equilibrium reached; otherwise the summary says why (x is then unspecified).
// Phases: the multiplier block and the start; per step the shift ladder, the direction, the line search on
// the reduced energy, the progress and stagnation tests; the closing Newton solve.
class Descent {
 public:
  Descent(NonlinearOperator& op, LinearSolver& solver, Vector& x, const NewtonOptions& no, const Vector& m,
          const RelaxationOptions& o)
      : op_(op), solver_(solver), x_(x), no_(no), m_(m), o_(o) {
    sum_.method = "descent";
  }

  RelaxationSummary run() {
    e_start_ = op_.potential_energy(x_);
    if (!e_start_) return fail("the operator has no potential");
    if (!start()) return sum_;
    int step = 0;
    for (; step < o_.max_steps; ++step) {
      const double rn = op_.residual_norm(r_);
      if (rn <= no_.residual_rtol * ref_ || rn <= no_.residual_atol) break;
      if (!shift(rn)) return sum_;
      if (!solver_.solve(-r_, d_)) return fail("linear solve failed");
      // Armijo on the (reduced) energy; its slope along d is R . d (the multipliers' equations hold at x).
      const double slope = r_.dot(d_);
      if (!(slope < 0)) {  // not a descent direction (only possible with the LU's unchecked inertia)
        ++sum_.iterations;
        ++sum_.failed_pseudo_steps;
        mu_ = std::max(10 * mu_, 1e-6);
        continue;
      }
      // Near the minimum the decrease left falls to the energy's round-off, where Armijo can no longer tell
      // steps apart: Newton on the residual (below) finishes from there.
      if (-slope <= 1e-12 * (e_reduced_start_ - *e_)) break;
      if (!line_search(slope)) continue;
      if (stagnated(rn)) return sum_;
      if (!timed([&] { return op_.linearize(x_, r_, J_); })) return fail("state inadmissible");
    }
    if (step == o_.max_steps) return fail("no equilibrium within max_steps descent steps");
    return polish();
  }

 private:
  template <class F>
  bool timed(F&& evaluate) {
    const auto t0 = std::chrono::steady_clock::now();
    const bool ok = evaluate();
    sum_.assembly_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return ok;
  }
  RelaxationSummary fail(const char* why) {
    sum_.reason = why;
    return sum_;
  }
  bool failed(const char* why) {
    sum_.reason = why;
    return false;
  }

  // The multipliers of xs re-solved from their equations (K_pp dp = -r_p); false when xs is inadmissible. One
  // solve is exact where those equations are linear in p (the quadratic volumetric law, the default); for
  // another law the merit is then a close lower estimate of Pi_r (Pi is concave in p), and the closing
  // Newton solve's inertia check still guards the end state.
  bool reduce(Vector& xs, Vector& rs) {
    if (!timed([&] { return op_.residual(xs, rs); })) return false;
    if (mi_.empty()) return true;
    for (std::size_t i = 0; i < mi_.size(); ++i) rp_[i] = rs[mi_[i]];
    const Vector dp = kpp_.solve(rp_);
    for (std::size_t i = 0; i < mi_.size(); ++i) xs[mi_[i]] += dp[i];
    return true;
  }
  std::optional<double> energy(const Vector& xs) {
    std::optional<double> e;
    timed([&] { return (e = op_.potential_energy(xs)).has_value(); });
    return e;
  }
  bool stable_inertia() const {
    const Inertia in = solver_.inertia();
    return in.known() && in.negative <= static_cast<int>(mi_.size());  // as Newton's inertia correction counts it
  }

  // The multiplier block -K_pp (positive definite where the multipliers are a penalised constraint),
  // factorised once; the start state with its multipliers re-solved, and its energy.
  bool start() {
    const std::vector<bool>* multipliers = op_.multiplier_equations();
    std::vector<int> pos(static_cast<std::size_t>(op_.size()), -1);
    if (multipliers)
      for (Eigen::Index k = 0; k < op_.size(); ++k)
        if ((*multipliers)[k]) pos[k] = static_cast<int>(mi_.size()), mi_.push_back(static_cast<int>(k));
    const int n_multipliers = static_cast<int>(mi_.size());
    double scale = 0;
    if (!timed([&] { return op_.linearize_scaled(x_, r_, J_, scale); })) return failed("start state inadmissible");
    if (n_multipliers > 0) {
      std::vector<Eigen::Triplet<double>> t;
      for (int j = 0; j < J_.outerSize(); ++j)
        if (pos[j] >= 0)
          for (SparseMatrix::InnerIterator it(J_, j); it; ++it)
            if (pos[it.row()] >= 0) t.emplace_back(pos[it.row()], pos[j], -it.value());
      SparseMatrix P(n_multipliers, n_multipliers);
      P.setFromTriplets(t.begin(), t.end());
      kpp_.compute(P);
      if (kpp_.info() != Eigen::Success || !(kpp_.vectorD().minCoeff() > 0))
        return failed("the multiplier block is not negative definite (an incompressible law?)");
    }
    rp_.resize(n_multipliers);
    if (!reduce(x_, r_) || !timed([&] { return op_.linearize(x_, r_, J_); })) return failed("start state inadmissible");
    e_ = energy(x_);
    if (!e_) return failed("no potential at the start state");
    e_reduced_start_ = *e_;
    e_window_ = *e_;
    ref_ = std::max(op_.residual_norm(r_), scale);
    return true;
  }

  // The smallest stable shift of the ladder, from the last one up, factorised; false (the reason set) when
  // there is none. (A shift past the ladder's top before it starts means the steps failed at every shift,
  // not that none is stable.)
  bool shift(double rn) {
    const bool searches_exhausted = mu_ > 1e8;
    bool stable = false;
    for (double mu_t = mu_; mu_t <= 1e8 && !stable; mu_t = std::max(10 * mu_t, 1e-8)) {
      A_ = J_;
      if (mu_t > 0)
        for (Eigen::Index k = 0; k < m_.size(); ++k)
          if (m_[k] > 0) A_.coeffRef(k, k) += mu_t * m_[k];
      // A large shift of a mixed system scales the pressure pivots down until the LDL^T hands over to the LU,
      // whose inertia is unknown; its direction is used then too: the slope and the line search below check
      // that it descends, and the closing Newton solve checks the end state's inertia.
      if (solver_.factorize(A_) && (stable_inertia() || (mu_t >= 1 && !solver_.inertia().known())))
        mu_ = mu_t, stable = true;
    }
    if (stable) return true;
    if (inadmissible_searches_ > 0 && mu_ > 1e8) {
      // The shift grew past the ladder because every trial along the direction was inadmissible: the state is
      // pinned against an element about to invert or a surface about to pass through itself, which pins the
      // flow's states too.
      sum_.stagnated = true;
      char b[200];
      std::snprintf(b, sizeof b,
                    "stagnated: no admissible trial state along the descent direction at any shift (an element "
                    "about to invert or the surface about to pass through itself), |R| %.2e",
                    rn);
      sum_.reason = b;
      return false;
    }
    if (searches_exhausted)
      return failed("no step along the shifted Newton direction lowers the energy at any shift up to 1e8 |diag K| "
                    "(every line search failed Armijo's test, or the direction did not descend)");
    return failed("no shift of the tangent up to 1e8 |diag K| gives a stable inertia");
  }

  // Backtracking on the reduced energy along d; false (the shift raised) when no trial lowers it enough.
  bool line_search(double slope) {
    bool accepted = false, any_admissible = false;
    double alpha = 1;
    for (int ls = 0; ls < 6; ++ls, alpha *= 0.5) {
      x_trial_ = x_ + alpha * d_;
      if (!reduce(x_trial_, r_trial_)) continue;
      any_admissible = true;
      const std::optional<double> e_trial = energy(x_trial_);
      if (e_trial && *e_trial <= *e_ + 1e-4 * alpha * slope) {
        accepted = true;
        x_.swap(x_trial_);
        e_ = e_trial;
        break;
      }
    }
    ++sum_.iterations;
    if (!accepted) {
      ++sum_.failed_pseudo_steps;
      inadmissible_searches_ = any_admissible ? 0 : inadmissible_searches_ + 1;
      mu_ = std::max(10 * mu_, 1e-6);
      return false;
    }
    inadmissible_searches_ = 0;
    ++sum_.pseudo_steps;
    alpha_ = alpha;
    return true;
  }

  // After an accepted step: the progress line, the next shift, and whether the descent is pinned (true: the
  // summary says so).
  bool stagnated(double rn) {
    // What the descent released, from its start with the multipliers re-solved: the progress line and the
    // stagnation test read the same count (from the state as handed in, a failed attempt's iterate, the line
    // once read 2.74 where the test saw 356.3, level 4).
    const double released = e_reduced_start_ - *e_;
    if (o_.on_progress && sum_.pseudo_steps % o_.progress_every == 0) {
      char b[160];
      std::snprintf(b, sizeof b, "relaxing by descent: step %d (%d failed), |R| %.2e, %.4g released so far, shift %.2g",
                    sum_.pseudo_steps, sum_.failed_pseudo_steps, rn, released, mu_);
      o_.on_progress(b);
    }
    mu_ = alpha_ >= 1 ? (mu_ < 1e-8 ? 0.0 : 0.25 * mu_) : 2 * mu_;
    r_window_min_ = r_window_ < 0 ? rn : std::min(r_window_min_, rn);
    if (r_window_ < 0) r_window_ = rn;
    if (o_.stagnation_window > 0 && sum_.pseudo_steps % o_.stagnation_window == 0) {
      // Pinned: neither the energy nor the residual moves (a slow approach to a minimum lowers |R|).
      if (released > 0 && e_window_ - *e_ < o_.stagnation_rtol * released && r_window_min_ >= 0.5 * r_window_) {
        sum_.stagnated = true;
        char b[200];
        std::snprintf(b, sizeof b, "stagnated: %.3g released over the last %d steps, %.4g in all, |R| %.2e",
                      e_window_ - *e_, o_.stagnation_window, released, rn);
        sum_.reason = b;
        return true;
      }
      e_window_ = *e_;
      r_window_ = -1;
    }
    return false;
  }

  // Polish (the shift may not be 0 yet) and read the end state's inertia.
  RelaxationSummary polish() {
    const NewtonSummary plain = newton_solve(op_, solver_, x_, no_);
    sum_.iterations += plain.iterations;
    sum_.assembly_seconds += plain.assembly_seconds;
    if (!plain.converged) {
      sum_.reason = "the closing Newton solve did not converge (" + plain.reason + ", |r| " +
                    (plain.history.empty() ? std::string("?") : sci(plain.history.front().residual)) + " -> " +
                    (plain.history.empty() ? std::string("?") : sci(plain.history.back().residual)) + ")";
      return sum_;
    }
    sum_.unstable_modes = plain.unstable_modes;
    if (plain.unstable_modes != 0) return fail("the closing Newton solve found an unstable state");
    sum_.converged = true;
    sum_.reason = "energy descent converged";
    sum_.final_damping = 0;
    Vector rf;
    op_.residual(x_, rf);
    sum_.final_residual = op_.residual_norm(rf);
    if (const auto e_end = op_.potential_energy(x_)) sum_.energy_released = *e_start_ - *e_end;
    return sum_;
  }

  NonlinearOperator& op_;
  LinearSolver& solver_;
  Vector& x_;
  const NewtonOptions& no_;
  const Vector& m_;
  const RelaxationOptions& o_;
  RelaxationSummary sum_;
  std::optional<double> e_start_, e_;
  std::vector<int> mi_;  // the multiplier equations
  Eigen::SimplicialLDLT<SparseMatrix> kpp_;
  Vector r_, r_trial_, d_, x_trial_, rp_;
  SparseMatrix J_, A_;
  double e_reduced_start_ = 0, ref_ = 0;
  double mu_ = 1e-3, alpha_ = 1;
  int inadmissible_searches_ = 0;  // failed line searches in a row whose every trial was inadmissible
  double e_window_ = 0;            // the energy stagnation_window accepted steps ago
  double r_window_ = -1;           // |R| then (-1: not yet), and its smallest value since
  double r_window_min_ = 0;
};

// The damped flow (relaxation.hpp, RelaxationMethod::flow) from x_start: backward Euler pseudo-steps of
// M du/ds = -R(u), each a Newton solve of the damped operator, with plain Newton tried where the flow slows.
// Phases: the damping a pseudo-step needs, the pseudo-step, the energy accounts, the switch to plain Newton.
class Flow {
 public:
  Flow(NonlinearOperator& op, LinearSolver& solver, const Vector& x_start, const NewtonOptions& no, const Vector& m,
       const RelaxationOptions& o, Vector r, SparseMatrix J, double switch_force, RelaxationSummary sum)
      : op_(op), solver_(solver), x_start_(x_start), no_(no), m_(m), o_(o), damped_(op, m), r_(std::move(r)),
        J_(std::move(J)), sum_(std::move(sum)), next_switch_(switch_force), eta_(o.initial_damping) {
    e_start_ = op.potential_energy(x_start);
    damped_newton_ = no;
    damped_newton_.max_iterations = std::min(no.max_iterations, o.pseudo_step_iterations);
    if (const auto* multipliers = op.multiplier_equations())
      for (bool b : *multipliers) n_multipliers_ += b;
  }

  // x: the state reached (the relaxed equilibrium when the summary says converged).
  RelaxationSummary run(Vector& x) {
    u_prev_ = x_start_;
    for (int step = 0; step < o_.max_steps; ++step) {
      if (step > 0 && !op_.linearize(u_prev_, r_end_, J_)) {
        sum_.reason = "state inadmissible";
        break;
      }
      const double eta_step = damping_for_step();
      damped_.set(eta_step, u_prev_);
      u_ = u_prev_;
      NewtonSummary ns = newton_solve(damped_, solver_, u_, damped_newton_);
      sum_.iterations += ns.iterations;
      sum_.assembly_seconds += ns.assembly_seconds;
      if (ns.converged && ns.unstable_modes > 0) {
        ns.converged = false;
        ns.reason = "damped tangent unstable: too little damping";
      }
      if (!ns.converged) {
        ++sum_.failed_pseudo_steps;
        failed_before_ = true;
        eta_ = eta_step * o_.damping_increase;
        if (eta_ > o_.max_damping) {
          sum_.reason = "a pseudo-step failed at the largest damping (" + ns.reason + ")";
          set_exact_release(u_prev_);
          x = u_prev_;
          return sum_;
        }
        continue;
      }
      const double damping_force = take_pseudo_step(eta_step);
      bool done = false, stop = false;
      try_plain_newton(step, eta_step, damping_force, x, done, stop);
      if (done) return sum_;
      if (stop) break;
      // Less damping after an easy pseudo-step, but not right after a failure (the flow is then accelerating
      // into the unstable region, where the damping that just failed would fail again).
      eta_ = ns.iterations <= 4 && !failed_before_ ? std::max(eta_step * o_.damping_decrease, 0.5 * o_.min_damping)
                                                   : eta_step;
      failed_before_ = false;
    }
    if (sum_.reason.empty()) sum_.reason = "no equilibrium within " + std::to_string(o_.max_steps) + " pseudo-steps";
    sum_.final_damping = eta_;
    sum_.final_residual = op_.residual_norm(r_);
    sum_.distance = op_.increment_norm(u_prev_ - x_start_);
    set_exact_release(u_prev_);
    sum_.energy_error = std::abs(sum_.energy_dissipated - sum_.energy_released);
    x = u_prev_;
    return sum_;
  }

 private:
  bool damped_unstable(double e) {
    Jd_ = J_;
    for (Eigen::Index k = 0; k < m_.size(); ++k)
      if (m_[k] > 0) Jd_.coeffRef(k, k) += e * m_[k];
    if (!solver_.factorize(Jd_)) return true;
    const Inertia in = solver_.inertia();
    return in.known() && in.negative > n_multipliers_;
  }

  // Backward Euler on the flow is well posed along an unstable mode (curvature -lambda < 0 in the metric M)
  // only for eta > lambda: with less damping the step's equation has its root on the far side of the saddle
  // (u - u* = eta (u0 - u*) / (eta - lambda)), which Newton either misses or finds with an unstable damped
  // tangent. So, when the solver reports inertia, each pseudo-step's damping is raised (x3) from the
  // schedule's value until K(u_prev) + eta M is positive definite, then taken 1.5 times that (the flow then
  // leaves the saddle by a factor eta / (eta - lambda) <= 3 per step); a pseudo-step whose damped tangent is
  // unstable at its solution counts as failed.
  double damping_for_step() {
    double eta_step = eta_;
    if (damped_unstable(eta_step)) {
      do eta_step *= o_.damping_increase;
      while (eta_step <= o_.max_damping && damped_unstable(eta_step));
      eta_step *= 1.5;
    }
    return eta_step;
  }

  // An operator with a potential gives the release exactly, Pi(start) - Pi(end) (the path integral's
  // quadrature error can be large where an element is nearly crushed between two pseudo-steps' states); the
  // per-step integral is then not evaluated.
  void set_exact_release(const Vector& end) {
    if (!e_start_) return;
    if (const auto e_end = op_.potential_energy(end)) sum_.energy_released = *e_start_ - *e_end;
  }
  // -int_a^b R . du on the straight segment, composite Simpson (R at a given as r_a; R at b returned).
  double release(const Vector& a, const Vector& r_a, const Vector& b, Vector& r_b) {
    if (e_start_) {
      op_.residual(b, r_b);
      return 0.0;
    }
    const int n = o_.simpson_segments;
    const Vector d = b - a;
    double s = r_a.dot(d);
    Vector p;
    bool ok = true;
    for (int i = 1; i <= n && ok; ++i) {
      p = a + (static_cast<double>(i) / n) * d;
      Vector& rr = i == n ? r_b : r_mid_;
      ok = op_.residual(p, rr);
      if (ok) s += (i == n ? 1.0 : (i % 2 ? 4.0 : 2.0)) * rr.dot(d);
    }
    if (!ok) {  // an intermediate state inverts an element: trapezoid on the ends
      op_.residual(b, r_b);
      return -0.5 * (r_a.dot(d) + r_b.dot(d));
    }
    return -s / (3.0 * n);
  }

  // The converged pseudo-step u taken: the progress line, the energy accounts; returns the damping force.
  double take_pseudo_step(double eta_step) {
    ++sum_.pseudo_steps;
    if (o_.on_progress && sum_.pseudo_steps % o_.progress_every == 0) {
      char b[160];
      std::snprintf(b, sizeof b, "relaxing by the damped flow: pseudo-step %d (%d failed), damping %.3g",
                    sum_.pseudo_steps, sum_.failed_pseudo_steps, eta_step);
      o_.on_progress(b);
    }
    const Vector du = u_ - u_prev_;
    sum_.energy_dissipated += eta_step * du.dot(m_.cwiseProduct(du));
    sum_.energy_released += release(u_prev_, r_, u_, r_end_);
    r_.swap(r_end_);
    u_prev_ = u_;
    // The undamped residual at u is the damping force (R(u) = -eta M du to Newton's tolerance).
    return op_.residual_norm(r_);
  }

  // Drop the damping where the flow has nearly stopped (or is decelerating: a probe, with a short iteration
  // limit, at most every third pseudo-step): plain (inertia-corrected) Newton on R(u) = 0 from u. done: x is
  // its state and the summary final; stop: the flow cannot go on.
  void try_plain_newton(int step, double eta_step, double damping_force, Vector& x, bool& done, bool& stop) {
    decelerating_ = damping_force < last_force_ ? decelerating_ + 1 : 0;
    last_force_ = damping_force;
    const bool probe = decelerating_ >= 2 && step - last_probe_ >= 3;
    if (!(damping_force <= next_switch_ || eta_step <= o_.min_damping || probe)) return;
    Vector v = u_;
    NewtonOptions plain_options = no_;
    const bool full = damping_force <= next_switch_ || eta_step <= o_.min_damping;
    if (!full) plain_options.max_iterations = std::min(no_.max_iterations, o_.probe_iterations);
    last_probe_ = step;
    const NewtonSummary plain = newton_solve(op_, solver_, v, plain_options);
    sum_.iterations += plain.iterations;
    sum_.assembly_seconds += plain.assembly_seconds;
    if (plain.converged) {
      Vector r_v;
      sum_.energy_released += release(u_, r_, v, r_v);
      set_exact_release(v);
      sum_.final_damping = 0;
      sum_.final_residual = op_.residual_norm(r_v);
      sum_.unstable_modes = plain.unstable_modes;
      sum_.distance = op_.increment_norm(v - x_start_);
      sum_.energy_error = std::abs(sum_.energy_dissipated - sum_.energy_released);
      sum_.converged = sum_.unstable_modes <= 0;
      sum_.reason = sum_.converged ? "undamped Newton converged"
                                   : "undamped Newton converged to an unstable equilibrium (" +
                                         std::to_string(sum_.unstable_modes) + " negative modes)";
      x = v;
      done = true;
      return;
    }
    if (eta_step <= o_.min_damping) {
      sum_.reason = "undamped Newton failed at the smallest damping (" + plain.reason + ")";
      stop = true;
      return;
    }
    if (full) next_switch_ = 0.1 * std::min(next_switch_, damping_force);
  }

  NonlinearOperator& op_;
  LinearSolver& solver_;
  const Vector& x_start_;
  const NewtonOptions& no_;
  const Vector& m_;
  const RelaxationOptions& o_;
  DampedOperator damped_;
  NewtonOptions damped_newton_;
  Vector r_, r_mid_, r_end_, u_prev_, u_;
  SparseMatrix J_, Jd_;
  RelaxationSummary sum_;
  std::optional<double> e_start_;
  int n_multipliers_ = 0;
  double next_switch_, eta_;
  bool failed_before_ = false;
  int decelerating_ = 0, last_probe_ = -10;
  double last_force_ = INFINITY;
};

// M = |diag K| on the non-multiplier equations (floored at 1e-12 of the largest), 0 on multipliers.
Vector damping_metric(const NonlinearOperator& op, const SparseMatrix& J) {
  const std::vector<bool>* multipliers = op.multiplier_equations();
  Vector m(op.size());
  double dmax = 0;
  for (Eigen::Index k = 0; k < m.size(); ++k) dmax = std::max(dmax, std::abs(J.coeff(k, k)));
  for (Eigen::Index k = 0; k < m.size(); ++k)
    m[k] = multipliers && (*multipliers)[k] ? 0.0 : std::max(std::abs(J.coeff(k, k)), 1e-12 * dmax);
  return m;
}

}  // namespace

RelaxationSummary relax_to_equilibrium(NonlinearOperator& op, LinearSolver& solver, Vector& x,
                                       const NewtonOptions& newton, const RelaxationOptions& o) {
  o.validate();
  NewtonOptions no = newton;
  no.stabilize = true;
  no.validate();
  RelaxationSummary sum;
  const Vector x_start = x;
  Vector r;
  SparseMatrix J;
  double scale = 0;
  if (!op.linearize_scaled(x, r, J, scale)) {
    sum.reason = "start state inadmissible";
    return sum;
  }
  const double switch_force = o.switch_rtol * std::max(op.residual_norm(r), scale);
  const Vector m = damping_metric(op, J);
  if (o.method == RelaxationMethod::descent) {
    Vector xd = x_start;
    RelaxationSummary ds = Descent(op, solver, xd, no, m, o).run();
    if (ds.converged) {
      ds.distance = op.increment_norm(xd - x_start);
      x = xd;
      return ds;
    }
    // A pinned descent: the flow would be pinned there too (RelaxationOptions::stagnation_window).
    if (ds.stagnated) {
      x = xd;
      return ds;
    }
    // The flow from the start instead (r and J above are still the start's); its summary says why, and
    // counts what the descent cost.
    sum.iterations += ds.iterations;
    sum.assembly_seconds += ds.assembly_seconds;
    sum.method = "flow (the descent failed: " + ds.reason + ")";
  }
  return Flow(op, solver, x_start, no, m, o, std::move(r), std::move(J), switch_force, std::move(sum)).run(x);
}

}  // namespace diaphragm::fem
