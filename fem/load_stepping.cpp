#include "common/format.hpp"
#include "fem/load_stepping.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace diaphragm::fem {

namespace {
// Load parameters this close are the same t: station lists merge on it, and a step that ends this short of
// its station lands on it (k step / span and sums of steps round a hair below their value).
constexpr double kSameT = 1e-12;
}  // namespace

void LoadSteppingOptions::validate() const {
  auto bad = [](const char* key, const char* what) { throw std::invalid_argument(std::string(key) + ": " + what); };
  if (!(initial_step > 0 && initial_step <= 1)) bad("initial_step", "must be in (0, 1]");
  if (!(min_step > 0 && min_step <= initial_step)) bad("min_step", "must be in (0, initial_step]");
  if (!(max_step >= initial_step && max_step <= 1)) bad("max_step", "must be in [initial_step, 1]");
  if (!(cut_factor > 0 && cut_factor < 1)) bad("cut_factor", "must be in (0, 1)");
  if (!(grow_factor >= 1)) bad("grow_factor", "must be >= 1");
  for (double s : stations)
    if (!(s > 0 && s <= 1)) bad("stations", "every station must be in (0, 1]");
  if (!(snap_step > 0 && snap_step <= 1)) bad("snap_step", "must be in (0, 1]");
  if (!(jump_factor > 1)) bad("jump_factor", "must be > 1");
  relaxation.validate();
}

int LoadSteppingSummary::total_iterations() const {
  int n = 0;
  for (const auto& s : steps) n += s.iterations;
  return n;
}

namespace {

// The load-stepping loop's state and its phases: the next step's end, the attempt (predictor, Newton,
// multiplier updates, the checks a converged state must pass), taking a converged step, and what a failed
// one leads to (a cut, a stop, a relaxation at the end of the stable branch, or the failure).
class Stepper {
 public:
  Stepper(ParametrizedOperator& op, LinearSolver& solver, Vector& x, const NewtonOptions& newton,
          const LoadSteppingOptions& o, const StepCallback& on_step, const AttemptCallback& on_attempt)
      : op_(op), solver_(solver), x_(x), newton_(newton), o_(o), on_step_(on_step), on_attempt_(on_attempt) {
    if (o.stable_path) newton_.stabilize = true;
    stations_ = merged_stations(o.stations);
    dt_ = o.initial_step;
  }

  LoadSteppingSummary run() {
    while (t_ < 1.0) {
      if (static_cast<int>(sum_.steps.size()) >= o_.max_steps) {
        sum_.failure = "step limit (" + std::to_string(o_.max_steps) + ") reached at t = " + num(t_);
        break;
      }
      const double t_new = next_t(), h = t_new - t_;
      bool predicted = false;
      NewtonSummary ns = attempt(t_new, h, predicted);
      if (ns.converged) {
        if (!take_converged(ns, t_new, h)) return finished();
        continue;
      }
      switch (after_failure(ns, t_new, h, predicted)) {
        case Next::cut: break;
        case Next::step: continue;
        case Next::stop: return sum_;
      }
    }
    op_.set_parameter(t_);
    sum_.completed = sum_.failure.empty();
    return sum_;
  }

 private:
  enum class Next { cut, step, stop };

  // Stations closer than kSameT are one, the later: k step / span rounds to a hair below 1 (11 x 0.12 / 1.32),
  // and a station within the landing tolerance of 1 left no target beyond it once landed on (the loop read
  // past the end of the list and stepped to whatever it found).
  static std::vector<double> merged_stations(std::vector<double> stations) {
    stations.push_back(1.0);
    std::sort(stations.begin(), stations.end());
    std::vector<double> merged;
    for (double s : stations) {
      if (!merged.empty() && s - merged.back() <= kSameT)
        merged.back() = s;
      else
        merged.push_back(s);
    }
    return merged;
  }

  // The end of the next step: land on the next station exactly; avoid leaving a sliver smaller than a fifth of
  // the step, or one of rounding (ten steps of 0.1 end a hair below 1, and a step of 1e-16 would follow).
  double next_t() {
    while (next_station_ < stations_.size() && stations_[next_station_] <= t_ + 1e-14) ++next_station_;
    const double target = next_station_ < stations_.size() ? stations_[next_station_] : 1.0;
    double t_new = t_ + dt_;
    if (t_new > target || target - t_new <= kSameT || (t_new > target - 0.2 * dt_ && target - t_ <= o_.max_step))
      t_new = target;
    return t_new;
  }

  template <class F>
  bool timed(F&& evaluate) {
    const auto t0 = std::chrono::steady_clock::now();
    const bool ok = evaluate();
    sum_.assembly_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return ok;
  }

  // Euler predictor along the solution path: J x' + dR/dt = 0, with dR/dt at (x, t). After a converged step
  // the solver still holds the factorisation of the last Newton iteration's Jacobian, a state next to x: good
  // enough for a predictor, and it saves an assembly and a factorisation per step.
  bool predict(double h) {
    if (!o_.predictor || !timed([&] { return op_.parameter_derivative(x_, drdt_); })) return false;
    const bool factored =
        have_factorization_ || (timed([&] { return op_.linearize(x_, r_, J_); }) && solver_.factorize(J_));
    if (!factored || !solver_.solve(-drdt_, v_)) return false;
    x_trial_ = x_ + h * v_;
    return true;
  }

  // Contact multipliers and the like: outer iterations after a converged Newton solve.
  void augment(NewtonSummary& ns, Vector& xs) {
    for (int aug = 0; ns.converged && op_.augment(xs); ++aug) {
      if (aug >= o_.max_augmentations) {
        ns.converged = false;
        ns.reason = "multiplier (augmentation) iterations did not settle in " + std::to_string(aug);
        break;
      }
      NewtonSummary more = newton_solve(op_, solver_, xs, newton_);
      ns.iterations += more.iterations;
      ns.assembly_seconds += more.assembly_seconds;
      ns.history.insert(ns.history.end(), more.history.begin(), more.history.end());
      ns.converged = more.converged;
      ns.reason = more.reason;
      ns.unstable_modes = more.unstable_modes;
    }
  }

  // A converged state that cannot be a result (NonlinearOperator::state_defect) fails the step.
  void reject_defect(NewtonSummary& ns, const Vector& xs) {
    if (!ns.converged) return;
    const std::string why = op_.state_defect(xs);
    if (why.empty()) return;
    ns.converged = false;
    ns.reason = "converged to a state that cannot be a result: " + why;
    ++sum_.defects_rejected;
  }

  // On the stable path only stable states, reached along the path (no jump to another branch).
  void check_stable_path(NewtonSummary& ns, bool predicted, double h) {
    if (!ns.converged || !o_.stable_path) return;
    if (ns.unstable_modes > 0) {
      ns.converged = false;
      ns.reason = "converged to an unstable equilibrium (" + std::to_string(ns.unstable_modes) +
                  " negative modes of the tangent)";
      ++sum_.unstable_rejected;
    } else if (predicted) {
      const double pred = op_.increment_norm(h * v_), corr = op_.increment_norm(x_trial_ - x_ - h * v_);
      const double floor = 1e3 * newton_.increment_rtol * std::max(op_.increment_norm(x_), newton_.increment_floor);
      if (corr > o_.jump_factor * pred && corr > floor) {
        ns.converged = false;
        ns.reason = "jumped off the path (Newton correction " + num(corr) + " against a predicted increment " +
                    num(pred) + ")";
        ++sum_.jumps_rejected;
      }
    }
  }

  // One attempt from (x, t) to t_new: predictor, Newton, multiplier updates, the checks; the operator told
  // whether the step is accepted.
  NewtonSummary attempt(double t_new, double h, bool& predicted) {
    x_trial_ = x_;
    op_.set_parameter(t_);
    op_.begin_step(x_);
    predicted = predict(h);
    op_.set_parameter(t_new);
    NewtonSummary ns = newton_solve(op_, solver_, x_trial_, newton_);
    if (predicted && !ns.converged && ns.iterations == 0) {
      // The predicted state inverts elements: start from x instead.
      x_trial_ = x_;
      predicted = false;
      const double spent = ns.assembly_seconds;
      ns = newton_solve(op_, solver_, x_trial_, newton_);
      ns.assembly_seconds += spent;
    }
    have_factorization_ = have_factorization_ || ns.iterations > 0;
    augment(ns, x_trial_);
    reject_defect(ns, x_trial_);
    check_stable_path(ns, predicted, h);
    sum_.attempted_iterations += ns.iterations;
    sum_.assembly_seconds += ns.assembly_seconds;
    if (!ns.converged) ++sum_.failed_attempts;
    if (on_attempt_) on_attempt_(static_cast<int>(sum_.steps.size()) + 1, t_new, h, ns);
    if (ns.converged)
      op_.accept_step();
    else
      op_.reject_step();
    return ns;
  }

  // x_trial becomes the state; false when the caller's on_step asks to stop.
  bool accept(StepRecord rec) {
    if (!rec.relaxed) {
      path_length_ += op_.increment_norm(x_trial_ - x_);
      path_t_ += rec.dt;
      path_speed_ = path_length_ / path_t_;
    }
    x_ = x_trial_;
    t_ = rec.t;
    sum_.steps.push_back(rec);
    sum_.t_reached = t_;
    cuts_ = 0;
    return !on_step_ || on_step_(sum_.steps.back(), x_);
  }

  bool take_converged(const NewtonSummary& ns, double t_new, double h) {
    StepRecord rec;
    rec.t = t_new, rec.dt = h, rec.iterations = ns.iterations, rec.cuts = cuts_, rec.newton = ns;
    rec.unstable_modes = ns.unstable_modes;
    if (ns.iterations <= o_.easy_iterations) dt_ = std::min(o_.max_step, dt_ * o_.grow_factor);
    return accept(rec);
  }

  LoadSteppingSummary finished() {
    sum_.completed = true;
    return sum_;
  }

  // Failed: restore the last converged state and cut the step; where it cannot be cut any more, stop there if
  // asked to, before relaxing or failing.
  Next after_failure(NewtonSummary& ns, double t_new, double h, bool predicted) {
    ++cuts_;
    if (o_.stable_path) have_factorization_ = false;  // the predictor's tangent at x, not at a failed iterate
    const double cut = h * o_.cut_factor;
    const bool at_snap_step = o_.stable_path && h <= o_.snap_step * (1 + 1e-12);
    if (cuts_ >= o_.stop_after_cuts || cut < o_.min_step || at_snap_step) {
      op_.set_parameter(t_);  // x's own load (the relaxation below sets its own)
      if (o_.stop_on_failure && o_.stop_on_failure(x_)) {
        sum_.completed = sum_.stopped = true;
        sum_.stop_reason = ns.reason;
        return Next::stop;
      }
    }
    if (o_.stable_path && (at_snap_step || cut < o_.min_step)) {
      bool stop = false;
      if (relax_at_branch_end(ns, t_new, h, predicted, stop)) return stop ? Next::stop : Next::step;
    }
    if (cut < o_.min_step || at_snap_step) {
      fail(ns, t_new, h);
      return Next::stop;
    }
    dt_ = cut;
    return Next::cut;
  }

  // The stable branch ends within (t, t_new]: relax at t_new from the last stable state, or, where moving the
  // prescribed values to t_new inverts an element there (a thin wall bonded to the shaft), from the Euler
  // predictor's state. True when the relaxed state is taken (stop: and on_step asked to stop); otherwise ns's
  // reason says why not.
  bool relax_at_branch_end(NewtonSummary& ns, double t_new, double h, bool predicted, bool& stop) {
    x_trial_ = x_;
    op_.set_parameter(t_new);
    if (predicted && !op_.residual(x_trial_, r_)) x_trial_ = x_ + h * v_;
    ++sum_.relaxations;
    RelaxationOptions ro = o_.relaxation;
    if (on_attempt_ && !ro.on_progress)
      ro.on_progress = [&](const std::string& line) {
        NewtonSummary report;
        report.progress_only = true;
        report.reason = line;
        on_attempt_(static_cast<int>(sum_.steps.size()) + 1, t_new, h, report);
      };
    RelaxationSummary rs = relax_to_equilibrium(op_, solver_, x_trial_, newton_, ro);
    sum_.assembly_seconds += rs.assembly_seconds;
    NewtonSummary after;
    after.converged = rs.converged;
    after.reason = rs.converged ? "relaxed" : rs.reason;
    after.iterations = rs.iterations;
    after.unstable_modes = rs.unstable_modes;
    augment(after, x_trial_);
    reject_defect(after, x_trial_);
    if (after.converged && after.unstable_modes > 0) {
      after.converged = false;
      after.reason = "relaxation ended at an unstable equilibrium";
    }
    sum_.attempted_iterations += after.iterations;
    if (on_attempt_) on_attempt_(static_cast<int>(sum_.steps.size()) + 1, t_new, h, after);
    if (after.converged) {
      op_.accept_step();
      StepRecord rec;
      rec.t = t_new, rec.dt = h, rec.iterations = after.iterations, rec.cuts = cuts_, rec.newton = after;
      rec.unstable_modes = after.unstable_modes;
      rec.relaxed = true;
      rec.snapped = rs.distance > o_.jump_factor * path_speed_ * h;
      if (rec.snapped) {
        rec.snap = SnapRecord{t_, t_new, x_, rs};
        sum_.snaps.push_back(rec.snap);
      }
      have_factorization_ = false;
      if (!accept(rec)) {
        sum_.completed = true;
        stop = true;
      }
      return true;
    }
    ++sum_.failed_attempts;
    op_.reject_step();
    ns.reason += "; relaxation at the end of the stable branch: " + rs.brief() +
                 (rs.converged ? "; but " + after.reason : std::string());
    return false;
  }

  void fail(const NewtonSummary& ns, double t_new, double h) {
    char b[256];
    std::snprintf(b, sizeof b,
                  "load step %zu failed at t = %.6g (from t = %.6g, increment %.3g, below the minimum %.3g after "
                  "%d cuts): %s\n",
                  sum_.steps.size() + 1, t_new, t_, h, o_.stable_path ? o_.snap_step : o_.min_step, cuts_,
                  ns.reason.c_str());
    sum_.failure = std::string(b) + ns.full_report() +
                   "  try: a smaller min_step or initial_step, a finer mesh near the failure, more Newton "
                   "iterations, or a lower target load" +
                   (o_.stable_path ? std::string("; on the stable path, more relaxation pseudo-steps (relaxation.max_steps, now ") +
                                         std::to_string(o_.relaxation.max_steps) + ")"
                                   : std::string()) +
                   "; the converged steps up to t = " + num(t_) + " are kept";
    op_.set_parameter(t_);
  }

  ParametrizedOperator& op_;
  LinearSolver& solver_;
  Vector& x_;
  NewtonOptions newton_;
  const LoadSteppingOptions& o_;
  const StepCallback& on_step_;
  const AttemptCallback& on_attempt_;
  std::vector<double> stations_;
  std::size_t next_station_ = 0;
  LoadSteppingSummary sum_;
  double t_ = 0.0, dt_ = 0.0;
  int cuts_ = 0;
  Vector x_trial_, drdt_, v_, r_;
  SparseMatrix J_;
  bool have_factorization_ = false;
  // Mean distance moved per unit t along the path so far, relaxed steps left out (stable_path: the scale a
  // snap is measured against: "a step along the path" of LoadSteppingOptions::stable_path is a step of the
  // same length at this speed; the last step's speed is no measure near a fold, where dx/dt grows without
  // bound).
  double path_speed_ = 0, path_length_ = 0, path_t_ = 0;
};

}  // namespace

LoadSteppingSummary step_load(ParametrizedOperator& op, LinearSolver& solver, Vector& x, const NewtonOptions& newton,
                              const LoadSteppingOptions& o, const StepCallback& on_step,
                              const AttemptCallback& on_attempt) {
  o.validate();
  newton.validate();
  return Stepper(op, solver, x, newton, o, on_step, on_attempt).run();
}

}  // namespace diaphragm::fem
