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
  if (!(snap_step > 0 && snap_step <= 1)) bad("snap_step", "must be in (0, 1]");
  if (!(jump_factor > 1)) bad("jump_factor", "must be > 1");
  relaxation.validate();
}

int LoadSteppingSummary::total_iterations() const {
  int n = 0;
  for (const auto& s : steps) n += s.iterations;
  return n;
}

LoadSteppingSummary step_load(ParametrizedOperator& op, LinearSolver& solver, Vector& x, const NewtonOptions& newton_in,
                              const LoadSteppingOptions& o, const StepCallback& on_step,
                              const AttemptCallback& on_attempt) {
  o.validate();
  newton_in.validate();
  NewtonOptions newton = newton_in;
  if (o.stable_path) newton.stabilize = true;
  std::vector<double> stations = o.stations;
  stations.push_back(1.0);
  std::sort(stations.begin(), stations.end());
  // Stations closer than kSameT are one, the later: k step / span rounds to a hair below 1 (11 x 0.12 / 1.32),
  // and a station within the landing tolerance of 1 left no target beyond it once landed on (the loop read
  // past the end of the list and stepped to whatever it found).
  std::vector<double> merged;
  for (double s : stations) {
    if (!merged.empty() && s - merged.back() <= kSameT)
      merged.back() = s;
    else
      merged.push_back(s);
  }
  stations = std::move(merged);

  LoadSteppingSummary sum;
  double t = 0.0, dt = o.initial_step;
  int cuts = 0;
  Vector x_trial, drdt, v;
  SparseMatrix J;
  Vector r;
  std::size_t next_station = 0;
  bool have_factorization = false;
  // Mean distance moved per unit t along the path so far, relaxed steps left out (stable_path: the scale a
  // snap is measured against: "a step along the path" of LoadSteppingOptions::stable_path is a step of the
  // same length at this speed; the last step's speed is no measure near a fold, where dx/dt grows without
  // bound).
  double path_speed = 0, path_length = 0, path_t = 0;
  auto timed = [&](auto&& evaluate) {
    const auto t0 = std::chrono::steady_clock::now();
    const bool ok = evaluate();
    sum.assembly_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return ok;
  };
  // Contact multipliers and the like: outer iterations after a converged Newton solve.
  auto augment = [&](NewtonSummary& ns, Vector& xs) {
    for (int aug = 0; ns.converged && op.augment(xs); ++aug) {
      if (aug >= o.max_augmentations) {
        ns.converged = false;
        ns.reason = "multiplier (augmentation) iterations did not settle in " + std::to_string(aug);
        break;
      }
      NewtonSummary more = newton_solve(op, solver, xs, newton);
      ns.iterations += more.iterations;
      ns.assembly_seconds += more.assembly_seconds;
      ns.history.insert(ns.history.end(), more.history.begin(), more.history.end());
      ns.converged = more.converged;
      ns.reason = more.reason;
      ns.unstable_modes = more.unstable_modes;
    }
  };
  // A converged state that cannot be a result (NonlinearOperator::state_defect) fails the step.
  auto reject_defect = [&](NewtonSummary& ns, const Vector& xs) {
    if (!ns.converged) return;
    const std::string why = op.state_defect(xs);
    if (why.empty()) return;
    ns.converged = false;
    ns.reason = "converged to a state that cannot be a result: " + why;
    ++sum.defects_rejected;
  };
  while (t < 1.0) {
    if (static_cast<int>(sum.steps.size()) >= o.max_steps) {
      sum.failure = "step limit (" + std::to_string(o.max_steps) + ") reached at t = " + fmt_g(t);
      break;
    }
    while (next_station < stations.size() && stations[next_station] <= t + 1e-14) ++next_station;
    const double target = next_station < stations.size() ? stations[next_station] : 1.0;
    // Land on the next station exactly; avoid leaving a sliver smaller than a fifth of the step, or one of
    // rounding (ten steps of 0.1 end a hair below 1, and a step of 1e-16 would follow).
    double t_new = t + dt;
    if (t_new > target || target - t_new <= kSameT || (t_new > target - 0.2 * dt && target - t <= o.max_step))
      t_new = target;
    const double h = t_new - t;

    x_trial = x;
    op.set_parameter(t);
    op.begin_step(x);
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
      predicted = false;
      const double spent = ns.assembly_seconds;
      ns = newton_solve(op, solver, x_trial, newton);
      ns.assembly_seconds += spent;
    }
    have_factorization = have_factorization || ns.iterations > 0;
    augment(ns, x_trial);
    reject_defect(ns, x_trial);
    if (ns.converged && o.stable_path) {
      // Only stable states on the path.
      if (ns.unstable_modes > 0) {
        ns.converged = false;
        ns.reason = "converged to an unstable equilibrium (" + std::to_string(ns.unstable_modes) +
                    " negative modes of the tangent)";
        ++sum.unstable_rejected;
      } else if (predicted) {
        const double pred = op.increment_norm(h * v), corr = op.increment_norm(x_trial - x - h * v);
        const double floor = 1e3 * newton.increment_rtol * std::max(op.increment_norm(x), newton.increment_floor);
        if (corr > o.jump_factor * pred && corr > floor) {
          ns.converged = false;
          ns.reason = "jumped off the path (Newton correction " + fmt_g(corr) + " against a predicted increment " +
                      fmt_g(pred) + ")";
          ++sum.jumps_rejected;
        }
      }
    }
    sum.attempted_iterations += ns.iterations;
    sum.assembly_seconds += ns.assembly_seconds;
    if (!ns.converged) ++sum.failed_attempts;
    if (on_attempt) on_attempt(static_cast<int>(sum.steps.size()) + 1, t_new, h, ns);
    if (ns.converged)
      op.accept_step();
    else
      op.reject_step();
    auto accept = [&](StepRecord rec) {
      if (!rec.relaxed) {
        path_length += op.increment_norm(x_trial - x);
        path_t += rec.dt;
        path_speed = path_length / path_t;
      }
      x = x_trial;
      t = rec.t;
      sum.steps.push_back(rec);
      sum.t_reached = t;
      cuts = 0;
      return !on_step || on_step(sum.steps.back(), x);
    };
    if (ns.converged) {
      StepRecord rec;
      rec.t = t_new, rec.dt = h, rec.iterations = ns.iterations, rec.cuts = cuts, rec.newton = ns;
      rec.unstable_modes = ns.unstable_modes;
      if (ns.iterations <= o.easy_iterations) dt = std::min(o.max_step, dt * o.grow_factor);
      if (!accept(rec)) {
        sum.completed = true;
        return sum;
      }
      continue;
    }
    // Failed: restore the last converged state and cut the step; where it cannot be cut any more, stop there
    // if asked to, before relaxing or failing.
    ++cuts;
    if (o.stable_path) have_factorization = false;  // the predictor's tangent at x, not at a failed iterate
    const double cut = h * o.cut_factor;
    if (cuts >= o.stop_after_cuts || cut < o.min_step || (o.stable_path && h <= o.snap_step * (1 + 1e-12))) {
      op.set_parameter(t);  // x's own load (the relaxation below sets its own)
      if (o.stop_on_failure && o.stop_on_failure(x)) {
        sum.completed = sum.stopped = true;
        sum.stop_reason = ns.reason;
        return sum;
      }
    }
    if (o.stable_path && (h <= o.snap_step * (1 + 1e-12) || cut < o.min_step)) {
      // The stable branch ends within (t, t_new]: relax at t_new from the last stable state, or, where moving
      // the prescribed values to t_new inverts an element there (a thin wall bonded to the shaft), from the
      // Euler predictor's state.
      x_trial = x;
      op.set_parameter(t_new);
      if (predicted && !op.residual(x_trial, r)) x_trial = x + h * v;
      ++sum.relaxations;
      RelaxationOptions ro = o.relaxation;
      if (on_attempt && !ro.on_progress)
        ro.on_progress = [&](const std::string& line) {
          NewtonSummary report;
          report.progress_only = true;
          report.reason = line;
          on_attempt(static_cast<int>(sum.steps.size()) + 1, t_new, h, report);
        };
      RelaxationSummary rs = relax_to_equilibrium(op, solver, x_trial, newton, ro);
      sum.assembly_seconds += rs.assembly_seconds;
      NewtonSummary after;
      after.converged = rs.converged;
      after.reason = rs.converged ? "relaxed" : rs.reason;
      after.iterations = rs.iterations;
      after.unstable_modes = rs.unstable_modes;
      augment(after, x_trial);
      reject_defect(after, x_trial);
      if (after.converged && after.unstable_modes > 0) {
        after.converged = false;
        after.reason = "relaxation ended at an unstable equilibrium";
      }
      sum.attempted_iterations += after.iterations;
      if (on_attempt) on_attempt(static_cast<int>(sum.steps.size()) + 1, t_new, h, after);
      if (after.converged) {
        op.accept_step();
        StepRecord rec;
        rec.t = t_new, rec.dt = h, rec.iterations = after.iterations, rec.cuts = cuts, rec.newton = after;
        rec.unstable_modes = after.unstable_modes;
        rec.relaxed = true;
        rec.snapped = rs.distance > o.jump_factor * path_speed * h;
        if (rec.snapped) {
          rec.snap = SnapRecord{t, t_new, x, rs};
          sum.snaps.push_back(rec.snap);
        }
        have_factorization = false;
        if (!accept(rec)) {
          sum.completed = true;
          return sum;
        }
        continue;
      }
      ++sum.failed_attempts;
      op.reject_step();
      ns.reason += "; relaxation at the end of the stable branch: " + rs.brief() +
                   (rs.converged ? "; but " + after.reason : std::string());
    }
    if (cut < o.min_step || (o.stable_path && h <= o.snap_step * (1 + 1e-12))) {
      char b[256];
      std::snprintf(b, sizeof b,
                    "load step %zu failed at t = %.6g (from t = %.6g, increment %.3g, below the minimum %.3g after "
                    "%d cuts): %s\n",
                    sum.steps.size() + 1, t_new, t, h, o.stable_path ? o.snap_step : o.min_step, cuts,
                    ns.reason.c_str());
      sum.failure = std::string(b) + ns.full_report() +
                    "  try: a smaller min_step or initial_step, a finer mesh near the failure, more Newton "
                    "iterations, or a lower target load" +
                    (o.stable_path ? std::string("; on the stable path, more relaxation pseudo-steps (relaxation.max_steps, now ") +
                                         std::to_string(o.relaxation.max_steps) + ")"
                                   : std::string()) +
                    "; the converged steps up to t = " +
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
