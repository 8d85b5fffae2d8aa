// The calibration as an Ipopt TNLP (conventions of dynamics/diagnose/calibration.cpp): bounded least squares
// of the scaled target residuals with a Gauss-Newton Hessian, the constraints of the plan, every derivative
// by finite differences of the characterisation. See calib/calibration.hpp.
#include "calib/calibration.hpp"

#include "common/error.hpp"
#include "common/format.hpp"
#include "common/parallel_for.hpp"

#include "common/ipopt_settings.hpp"

#include <IpIpoptApplication.hpp>
#include <IpTNLP.hpp>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <exception>
#include <memory>
#include <mutex>
#include <thread>
#include <utility>

namespace diaphragm::calib {

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// One characterisation of one diaphragm at one point.
struct Job {
  std::vector<double> theta;
  std::string diaphragm;
  bool morph = true;  // from the anchor (false: the fresh mesh of this point)
};
struct Run {
  std::shared_ptr<const DiaphragmResult> result;
  std::string failure;  // the point cannot be built (geometry) or the solve failed
};

// Runs jobs on the plan's threads; counts evaluations; collects morph notes.
class Engine {
 public:
  Engine(const CalibrationPlan& plan, std::vector<std::size_t> choice) : plan_(plan), choice_(std::move(choice)) {}

  std::shared_ptr<const Case> anchor_at(const std::vector<double>& theta) const {
    return std::make_shared<const Case>(
        case_at(plan_, parameter_overrides(plan_, theta, choice_), nullptr, plan_.diaphragms));
  }

  std::vector<Run> run(const std::vector<Job>& jobs, const Case* anchor) {
    std::vector<Run> out(jobs.size());
    parallel_for(jobs.size(), plan_.jobs, [&](std::size_t i) {
      const Job& j = jobs[i];
      std::string note;
      try {
        const Case c = case_at(plan_, parameter_overrides(plan_, j.theta, choice_), j.morph ? anchor : nullptr,
                               {j.diaphragm}, &note);
        const Result r = characterise(c);
        ++evaluations_;
        if (r.diaphragms.empty()) {
          out[i].failure = j.diaphragm + ": not run";
        } else {
          out[i].result = std::make_shared<const DiaphragmResult>(r.diaphragms.front());
          if (r.diaphragms.front().failure) out[i].failure = r.diaphragms.front().failure->message, ++failed_;
        }
      } catch (const std::exception& e) {  // ConfigError / InputError: the geometry at this point is not valid
        out[i].failure = e.what();
        ++failed_;
      }
      if (!note.empty()) {
        std::lock_guard<std::mutex> lock(m_);
        notes_.push_back(note);
      }
    });
    return out;
  }

  const CalibrationPlan& plan() const { return plan_; }
  const std::vector<std::size_t>& choice() const { return choice_; }
  long evaluations() const { return evaluations_; }
  long failed() const { return failed_; }
  std::vector<std::string> take_notes() {
    std::lock_guard<std::mutex> lock(m_);
    return std::exchange(notes_, {});
  }

 private:
  const CalibrationPlan& plan_;
  std::vector<std::size_t> choice_;
  std::atomic<long> evaluations_{0}, failed_{0};
  std::mutex m_;
  std::vector<std::string> notes_;
};

// The constraints enter the least squares as one-sided penalty residuals, zero while a constraint holds and
// growing linearly with its violation (an exterior quadratic penalty in the objective, C1, with the same
// Gauss-Newton structure as the targets). As Ipopt inequality constraints they were worse: the stress maximum
// and the smallest slope are maxima and minima over stations and quadrature points, whose finite-difference
// gradients jump where the arg max moves, and Ipopt's filter then traded the targets against a slack mismatch
// of these inactive constraints. Whether each holds is checked on the answer and reported.
constexpr double kPenalty = 100;  // residual per unit violation: a 1 % stress excess weighs one tolerance

double penalty(const Constraint& c, double g) {
  return c.kind == Constraint::Kind::stress ? kPenalty * std::max(0.0, g - 1.0)  // ratio to the allowable
                                            : kPenalty * std::max(0.0, -g);      // N/mm below 0
}

std::vector<double> residuals(const CalibrationPlan& p, const Measures& m) {
  std::vector<double> r;
  for (std::size_t j = 0; j < p.targets.size(); ++j)
    r.push_back(p.targets[j].weight * (m.targets[j] - p.targets[j].value) / p.targets[j].tolerance);
  for (std::size_t k = 0; k < p.constraints.size(); ++k) r.push_back(penalty(p.constraints[k], m.constraints[k]));
  return r;
}

std::vector<const DiaphragmResult*> pointers(const std::vector<Run>& runs) {
  std::vector<const DiaphragmResult*> v;
  for (const auto& r : runs) v.push_back(r.result.get());
  return v;
}

// The finite-difference linearisation at theta on the anchor's mesh moved onto each point (fixed topology);
// without an anchor, on a fresh mesh at theta (which then becomes the anchor).
struct Linear {
  Linearisation lin;
  Measures at;
  std::shared_ptr<const Case> anchor;
  std::vector<double> theta;
};

// The linearisation in its phases: the anchor, the jobs (theta and each parameter's steps), the measures at
// theta, then per parameter its finite-difference points (the other side once where one fails) and the
// columns of J and G they give. A failure leaves why (when asked) and no linearisation.
class Lineariser {
 public:
  Lineariser(Engine& e, const std::vector<double>& theta, bool central, std::string* why)
      : e_(e), p_(e.plan()), theta_(theta), central_(central), why_(why), nd_(e.plan().diaphragms.size()) {}

  std::optional<Linear> run(std::shared_ptr<const Case> anchor) {
    L_.theta = theta_;
    const bool fresh = !anchor;
    try {
      L_.anchor = fresh ? e_.anchor_at(theta_) : std::move(anchor);
    } catch (const std::exception& ex) {
      return fail(ex.what());
    }
    plan_jobs(fresh);
    runs_ = e_.run(jobs_, L_.anchor.get());
    for (std::size_t d = 0; d < nd_; ++d)
      if (!runs_[d].failure.empty()) return fail(runs_[d].failure);
    base_.assign(runs_.begin(), runs_.begin() + static_cast<std::ptrdiff_t>(nd_));
    L_.at = measure(p_, pointers(base_));
    if (!L_.at.ok) return fail(L_.at.failure);
    const std::size_t n = theta_.size();
    const std::vector<double> r0 = residuals(p_, L_.at);
    L_.lin.residuals = r0;
    L_.lin.constraints = L_.at.constraints;
    L_.lin.J.resize(static_cast<Eigen::Index>(r0.size()), static_cast<Eigen::Index>(n));
    L_.lin.G.resize(static_cast<Eigen::Index>(L_.at.constraints.size()), static_cast<Eigen::Index>(n));
    std::size_t ci = 0;
    for (const auto& par : p_.parameters) {
      if (par.discrete()) continue;
      std::vector<std::pair<double, Measures>> points;  // (step, measures)
      if (!fd_points(par, ci, points)) return std::nullopt;
      derivatives(ci, points, r0);
      ++ci;
    }
    L_.lin.evaluations = static_cast<long>(runs_.size());
    return L_;
  }

 private:
  // No linearisation, with why (when asked).
  std::optional<Linear> fail(const std::string& why) const {
    if (why_) *why_ = why;
    return std::nullopt;
  }

  // The jobs at theta (one per diaphragm), then per parameter the steps (signed; central where both sides
  // are inside the bounds) and their jobs, the step's first index with it.
  void plan_jobs(bool fresh) {
    for (const auto& d : p_.diaphragms) jobs_.push_back({theta_, d, !fresh});
    steps_.resize(theta_.size());
    std::size_t ci = 0;
    for (const auto& par : p_.parameters) {
      if (par.discrete()) continue;
      const double h = p_.fd_step * (par.hi - par.lo);
      std::vector<double> hs;
      if (central_ && theta_[ci] - h >= par.lo && theta_[ci] + h <= par.hi)
        hs = {h, -h};
      else
        hs = {theta_[ci] + h <= par.hi ? h : -h};
      for (double s : hs) {
        steps_[ci].push_back({s, jobs_.size()});
        std::vector<double> t = theta_;
        t[ci] += s;
        for (const auto& d : par.diaphragms) jobs_.push_back({t, d, true});
      }
      ++ci;
    }
  }

  // The measures with the parameter's diaphragms from rs (from first on) and the others at theta; none when
  // one of them failed or the measures cannot be taken.
  std::optional<Measures> measures_with(const CalibParameter& par, const std::vector<Run>& rs,
                                        std::size_t first) const {
    std::vector<Run> at = base_;
    for (std::size_t k = 0; k < par.diaphragms.size(); ++k) {
      const Run& r = rs[first + k];
      if (!r.failure.empty()) return std::nullopt;
      for (std::size_t d = 0; d < nd_; ++d)
        if (p_.diaphragms[d] == par.diaphragms[k]) at[d] = r;
    }
    Measures m = measure(p_, pointers(at));
    if (!m.ok) return std::nullopt;
    return m;
  }

  // The parameter's finite-difference points (step, measures) into points; where a step's point fails, the
  // other side, once; false when both sides fail (why says it).
  bool fd_points(const CalibParameter& par, std::size_t ci, std::vector<std::pair<double, Measures>>& points) {
    for (Step s : steps_[ci]) {
      auto m = measures_with(par, runs_, s.first);
      if (!m) {
        // The other side, once (a failed solve or an invalid geometry on this one).
        const double h2 = -s.h;
        if (theta_[ci] + h2 < par.lo || theta_[ci] + h2 > par.hi) {
          fail(par.name + ": the finite-difference point fails on both sides");
          return false;
        }
        std::vector<Job> again;
        std::vector<double> t = theta_;
        t[ci] += h2;
        for (const auto& d : par.diaphragms) again.push_back({t, d, true});
        const std::vector<Run> r2 = e_.run(again, L_.anchor.get());
        m = measures_with(par, r2, 0);
        if (!m) {
          fail(par.name + ": the finite-difference points on both sides fail (" +
               (r2.empty() ? std::string() : r2.front().failure) + ")");
          return false;
        }
        s.h = h2;
      }
      points.emplace_back(s.h, *m);
    }
    return true;
  }

  // Column ci of J and G from the points: central differences where there are two opposite steps, else
  // one-sided from theta's.
  void derivatives(std::size_t ci, const std::vector<std::pair<double, Measures>>& points,
                   const std::vector<double>& r0) {
    const bool two = points.size() == 2 && points[0].first == -points[1].first;
    const std::vector<double> rps = residuals(p_, points[0].second);
    const std::vector<double> rms = two ? residuals(p_, points[1].second) : rps;
    for (std::size_t j = 0; j < r0.size(); ++j) {
      const double rp = rps[j];
      if (two) {
        const double rm = rms[j];
        L_.lin.J(static_cast<Eigen::Index>(j), static_cast<Eigen::Index>(ci)) = (rp - rm) / (2 * points[0].first);
      } else {
        L_.lin.J(static_cast<Eigen::Index>(j), static_cast<Eigen::Index>(ci)) = (rp - r0[j]) / points[0].first;
      }
    }
    for (std::size_t k = 0; k < L_.at.constraints.size(); ++k) {
      const double gp = points[0].second.constraints[k];
      L_.lin.G(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(ci)) =
          two ? (gp - points[1].second.constraints[k]) / (2 * points[0].first)
              : (gp - L_.at.constraints[k]) / points[0].first;
    }
  }

  // A finite-difference step (signed) and its jobs' first index.
  struct Step {
    double h;
    std::size_t first;
  };

  Engine& e_;
  const CalibrationPlan& p_;
  const std::vector<double>& theta_;
  const bool central_;
  std::string* why_;
  const std::size_t nd_;
  Linear L_;
  std::vector<Job> jobs_;
  std::vector<std::vector<Step>> steps_;  // per continuous parameter
  std::vector<Run> runs_, base_;          // every job's; theta's (the first nd)
};

std::optional<Linear> linearise_with(Engine& e, const std::vector<double>& theta, bool central, std::string* why,
                                     std::shared_ptr<const Case> anchor = nullptr) {
  return Lineariser(e, theta, central, why).run(std::move(anchor));
}

double objective(const std::vector<double>& r) {
  double f = 0;
  for (double v : r) f += v * v;
  return 0.5 * f;
}

// Constraint bounds: stress ratio <= 1, monotone slope >= 0.
void constraint_bounds(const Constraint& c, double& lo, double& hi) {
  const double inf = 2e19;
  if (c.kind == Constraint::Kind::stress)
    lo = -inf, hi = 1.0;
  else
    lo = 0.0, hi = inf;
}

class CalibrationNlp : public Ipopt::TNLP {
 public:
  CalibrationNlp(Engine& e, std::vector<double> start, std::shared_ptr<const Case> anchor,
                 const CalibrationObserver& obs, Clock::time_point t0, int first_iteration)
      : e_(e),
        p_(e.plan()),
        start_(std::move(start)),
        anchor_(std::move(anchor)),
        obs_(obs),
        t0_(t0),
        first_iteration_(first_iteration) {
    for (const auto& par : p_.parameters)
      if (!par.discrete()) cont_.push_back(&par);
  }

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac, Ipopt::Index& nnz_h,
                    IndexStyleEnum& style) override {
    n = static_cast<Ipopt::Index>(cont_.size());
    m = 0;  // the constraints are penalty residuals (see penalty())
    nnz_jac = 0;
    nnz_h = n * (n + 1) / 2;
    style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Ipopt::Index n, Ipopt::Number* xl, Ipopt::Number* xu, Ipopt::Index m, Ipopt::Number* gl,
                       Ipopt::Number* gu) override {
    for (Ipopt::Index i = 0; i < n; ++i) xl[i] = cont_[i]->lo / cont_[i]->scale, xu[i] = cont_[i]->hi / cont_[i]->scale;
    (void)m, (void)gl, (void)gu;
    return true;
  }
  bool get_starting_point(Ipopt::Index n, bool, Ipopt::Number* x, bool, Ipopt::Number*, Ipopt::Number*, Ipopt::Index,
                          bool, Ipopt::Number*) override {
    for (Ipopt::Index i = 0; i < n; ++i) x[i] = start_[i] / cont_[i]->scale;
    return true;
  }
  bool eval_f(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Number& f) override {
    const Measures* m = point(n, x);
    if (!m) return false;
    f = objective(residuals(p_, *m));
    return true;
  }
  bool eval_g(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Index m, Ipopt::Number* g) override {
    const Measures* me = point(n, x);
    if (!me) return false;
    for (Ipopt::Index k = 0; k < m; ++k) g[k] = me->constraints[k];
    return true;
  }
  bool eval_grad_f(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Number* grad) override {
    const Linear* L = linear(n, x);
    if (!L) return false;
    const Eigen::VectorXd r =
        Eigen::Map<const Eigen::VectorXd>(L->lin.residuals.data(), static_cast<Eigen::Index>(L->lin.residuals.size()));
    const Eigen::MatrixXd Jz = jz(*L);
    const Eigen::VectorXd g = Jz.transpose() * r;
    for (Ipopt::Index i = 0; i < n; ++i) grad[i] = g(i);
    // What a Gauss-Newton step can still gain (objective units), over the variables not held by a bound they
    // are pushed against.
    std::vector<Eigen::Index> moving;
    for (Ipopt::Index i = 0; i < n; ++i) {
      const double lo = cont_[i]->lo / cont_[i]->scale, hi = cont_[i]->hi / cont_[i]->scale, tol = 1e-4 * (hi - lo);
      const bool held = (x[i] - lo < tol && g(i) > 0) || (hi - x[i] < tol && g(i) < 0);
      if (!held) moving.push_back(i);
    }
    gain_ = 0;
    if (!moving.empty()) {
      const Eigen::Index k = static_cast<Eigen::Index>(moving.size());
      Eigen::MatrixXd H(k, k);
      Eigen::VectorXd gm(k);
      const Eigen::MatrixXd JJ = Jz.transpose() * Jz;
      for (Eigen::Index a = 0; a < k; ++a) {
        gm(a) = g(moving[a]);
        for (Eigen::Index b = 0; b < k; ++b) H(a, b) = JJ(moving[a], moving[b]);
      }
      gain_ = 0.5 * gm.dot(H.completeOrthogonalDecomposition().pseudoInverse() * gm);
    }
    return true;
  }
  bool eval_jac_g(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Index m, Ipopt::Index, Ipopt::Index* iRow,
                  Ipopt::Index* jCol, Ipopt::Number* values) override {
    if (!values) {
      Ipopt::Index k = 0;
      for (Ipopt::Index a = 0; a < m; ++a)
        for (Ipopt::Index i = 0; i < n; ++i) iRow[k] = a, jCol[k] = i, ++k;
      return true;
    }
    const Linear* L = linear(n, x);
    if (!L) return false;
    Ipopt::Index k = 0;
    for (Ipopt::Index a = 0; a < m; ++a)
      for (Ipopt::Index i = 0; i < n; ++i) values[k++] = L->lin.G(a, i) * cont_[i]->scale;
    return true;
  }
  bool eval_h(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Number obj_factor, Ipopt::Index,
              const Ipopt::Number*, bool, Ipopt::Index, Ipopt::Index* iRow, Ipopt::Index* jCol,
              Ipopt::Number* values) override {
    if (!values) {
      Ipopt::Index k = 0;
      for (Ipopt::Index i = 0; i < n; ++i)
        for (Ipopt::Index j = 0; j <= i; ++j) iRow[k] = i, jCol[k] = j, ++k;
      return true;
    }
    const Linear* L = linear(n, x);
    if (!L) return false;
    const Eigen::MatrixXd Jz = jz(*L);
    const Eigen::MatrixXd H = Jz.transpose() * Jz;  // Gauss-Newton; the constraints' curvature is left out
    Ipopt::Index k = 0;
    for (Ipopt::Index i = 0; i < n; ++i)
      for (Ipopt::Index j = 0; j <= i; ++j) values[k++] = obj_factor * H(i, j);
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn, Ipopt::Index n, const Ipopt::Number* x, const Ipopt::Number*,
                         const Ipopt::Number*, Ipopt::Index, const Ipopt::Number*, const Ipopt::Number*, Ipopt::Number,
                         const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    best_.clear();
    for (Ipopt::Index i = 0; i < n; ++i) best_.push_back(x[i] * cont_[i]->scale);
  }
  // Stop once the targets are met far inside their tolerances (every |r| < 0.01 with the constraints
  // satisfied), or nothing is left to gain: a Gauss-Newton step would lower the objective by less than 1e-4
  // (a hundredth of a tolerance, squared), or the line search had to cut the step below 1e-3 (the objective
  // carries the solver's and the mesh's noise there).
  bool intermediate_callback(Ipopt::AlgorithmMode, Ipopt::Index iter, Ipopt::Number obj, Ipopt::Number inf_pr,
                             Ipopt::Number, Ipopt::Number, Ipopt::Number, Ipopt::Number, Ipopt::Number,
                             Ipopt::Number alpha_pr, Ipopt::Index, const Ipopt::IpoptData*,
                             Ipopt::IpoptCalculatedQuantities*) override {
    // inf_pr measures g - s of Ipopt's slacks; whether the constraints hold is the measured g's business.
    bool met = !last_r_.empty() || p_.targets.empty();
    for (double r : last_r_) met = met && std::abs(r) < 0.01;
    bool feasible = true;
    for (std::size_t k = 0; k < last_g_.size(); ++k) {
      double lo, hi;
      constraint_bounds(p_.constraints[k], lo, hi);
      feasible = feasible && last_g_[k] >= lo && last_g_[k] <= hi;
    }
    // The largest violation of a constraint at the iterate (stress: ratio above 1; monotone: N/mm below 0).
    double violation = 0;
    for (std::size_t k = 0; k < last_g_.size(); ++k)
      violation = std::max(violation, penalty(p_.constraints[k], last_g_[k]) / kPenalty);
    (void)inf_pr;
    iterations_ = iter;
    IterationRecord rec;
    rec.iteration = first_iteration_ + iter;
    rec.objective = obj;
    rec.constraint_violation = violation;
    rec.evaluations = e_.evaluations();
    rec.seconds = seconds_since(t0_);
    rec.theta = x_theta_;
    history_.push_back(rec);
    if (obs_.iteration) obs_.iteration(rec);
    if (obs_.note)
      for (const auto& n : e_.take_notes()) obs_.note(n);
    if (met && feasible) return settled_ = true, false;
    if (iter > 0 && feasible && (alpha_pr < 1e-3 || gain_ < 1e-4)) return settled_ = true, false;
    // The objective settled: a relative change below 1e-2 twice in a row (each iteration is a gradient of
    // characterisations; what is left is a compromise between the targets, not a tolerance's worth).
    objectives_.push_back(obj);
    const std::size_t k = objectives_.size();
    auto small = [&](std::size_t a) {
      return std::abs(objectives_[a] - objectives_[a - 1]) <= 1e-2 * std::max(objectives_[a], 1e-12);
    };
    if (k >= 3 && small(k - 1) && small(k - 2)) return settled_ = true, false;
    return true;
  }

  bool settled() const { return settled_; }
  // Start from a linearisation already made at the start on this run's anchor.
  void prime(const Linear& L) {
    lin_theta_ = L.theta;
    last_linear = L;
  }
  int iterations() const { return iterations_; }
  const std::vector<double>& best() const { return best_; }
  const std::vector<IterationRecord>& history() const { return history_; }
  std::string failure;
  std::optional<Linear> last_linear;

 private:
  std::vector<double> theta_of(Ipopt::Index n, const Ipopt::Number* x) const {
    std::vector<double> t(static_cast<std::size_t>(n));
    for (Ipopt::Index i = 0; i < n; ++i) t[i] = x[i] * cont_[i]->scale;
    return t;
  }
  Eigen::MatrixXd jz(const Linear& L) const {
    Eigen::MatrixXd J = L.lin.J;
    for (Eigen::Index i = 0; i < J.cols(); ++i) J.col(i) *= cont_[i]->scale;
    return J;
  }
  // The measures at x: the linearisation's (fresh mesh) when x is its point, else one run per diaphragm on
  // the linearisation point's mesh moved onto x's geometry.
  const Measures* point(Ipopt::Index n, const Ipopt::Number* x) {
    const std::vector<double> t = theta_of(n, x);
    if (last_linear && t == lin_theta_) return track(t, last_linear->at);
    if (have_point_ && t == point_theta_) return point_.ok ? track(t, point_) : nullptr;
    std::vector<Job> jobs;
    for (const auto& d : p_.diaphragms) jobs.push_back({t, d, true});
    const std::vector<Run> runs = e_.run(jobs, anchor_.get());
    point_theta_ = t;
    have_point_ = true;
    point_ = Measures{};
    for (const auto& r : runs)
      if (!r.failure.empty()) {
        point_.failure = r.failure;
        failure = r.failure;
        return nullptr;
      }
    point_ = measure(p_, pointers(runs));
    if (!point_.ok) {
      failure = point_.failure;
      return nullptr;
    }
    return track(t, point_);
  }
  const Measures* track(const std::vector<double>& t, const Measures& m) {
    x_theta_ = t;
    last_r_ = residuals(p_, m);
    last_g_ = m.constraints;
    return &m;
  }
  const Linear* linear(Ipopt::Index n, const Ipopt::Number* x) {
    const std::vector<double> t = theta_of(n, x);
    if (last_linear && t == lin_theta_) return &*last_linear;
    std::string why;
    auto L = linearise_with(e_, t, p_.central, &why, anchor_);
    if (!L) {
      failure = why;
      return nullptr;
    }
    last_linear = std::move(L);
    lin_theta_ = t;
    track(t, last_linear->at);
    return &*last_linear;
  }

  Engine& e_;
  const CalibrationPlan& p_;
  std::vector<const CalibParameter*> cont_;
  std::vector<double> start_;
  std::shared_ptr<const Case> anchor_;
  const CalibrationObserver& obs_;
  Clock::time_point t0_;
  int first_iteration_ = 0;
  std::vector<double> lin_theta_, point_theta_, x_theta_, best_, last_r_, last_g_;
  bool have_point_ = false;
  Measures point_;
  double gain_ = 1e300;
  bool settled_ = false;
  int iterations_ = 0;
  std::vector<IterationRecord> history_;
  std::vector<double> objectives_;
};

std::string status_text(Ipopt::ApplicationReturnStatus s, bool settled) {
  if (s == Ipopt::User_Requested_Stop && settled) return "converged (targets met or nothing left to gain)";
  switch (s) {
    case Ipopt::Solve_Succeeded:
      return "optimal";
    case Ipopt::Solved_To_Acceptable_Level:
      return "converged to an acceptable level";
    case Ipopt::Maximum_Iterations_Exceeded:
      return "iteration limit";
    case Ipopt::Search_Direction_Becomes_Too_Small:
      return "step too small";
    case Ipopt::Restoration_Failed:
      return "restoration failed";
    case Ipopt::Infeasible_Problem_Detected:
      return "the constraints cannot be satisfied within the bounds";
    case Ipopt::Error_In_Step_Computation:
      return "error in step computation";
    case Ipopt::Invalid_Number_Detected:
      return "an evaluation failed where Ipopt could not back off";
    default:
      return "Ipopt status " + std::to_string(static_cast<int>(s));
  }
}

Identifiability identify(const CalibrationPlan& p, const Eigen::MatrixXd& J) {
  Identifiability id;
  id.jacobian = J;
  const Eigen::Index n = J.cols();
  Eigen::MatrixXd Jz = J;
  Eigen::Index ci = 0;
  for (const auto& par : p.parameters)
    if (!par.discrete()) Jz.col(ci++) *= par.scale;
  id.determined.assign(static_cast<std::size_t>(n), true);
  id.correlation = Eigen::MatrixXd::Constant(n, n, std::numeric_limits<double>::quiet_NaN());
  if (n == 0 || J.rows() == 0) return id;
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(Jz, Eigen::ComputeFullV);
  id.singular_values = svd.singularValues();
  const double smax = id.singular_values.size() ? id.singular_values(0) : 0;
  const double cut = 1e-6 * smax;
  double smin = smax;
  for (Eigen::Index k = 0; k < n; ++k) {
    const double s = k < id.singular_values.size() ? id.singular_values(k) : 0.0;
    smin = std::min(smin, s);
    if (s <= cut)
      for (Eigen::Index i = 0; i < n; ++i)
        if (std::abs(svd.matrixV()(i, k)) > 0.1) id.determined[static_cast<std::size_t>(i)] = false;
  }
  id.condition = smin > 0 ? smax / smin : std::numeric_limits<double>::infinity();
  const Eigen::MatrixXd C = (J.transpose() * J).completeOrthogonalDecomposition().pseudoInverse();
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < n; ++j)
      if (id.determined[static_cast<std::size_t>(i)] && id.determined[static_cast<std::size_t>(j)])
        id.correlation(i, j) = C(i, j) / std::sqrt(C(i, i) * C(j, j));
  return id;
}

// One Ipopt run from theta on the mesh of `fresh` (its anchor's topology throughout); its status, notes,
// iterations and history go to r; returns its best point (theta when it found none) and whether it settled.
std::vector<double> ipopt_run(Engine& e, const CalibrationPlan& plan, const std::vector<double>& theta,
                              const Linear& fresh, int run, const CalibrationObserver& obs, Clock::time_point t0,
                              CalibrationResult& r, bool& settled) {
  Ipopt::SmartPtr<CalibrationNlp> nlp = new CalibrationNlp(e, theta, fresh.anchor, obs, t0, r.iterations + (run > 0));
  nlp->prime(fresh);
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  // Backtrack fast and not for long: each trial point is a characterisation.
  IpoptSettings settings;
  settings.max_iterations = plan.max_iterations;
  settings.apply(*app);
  Ipopt::ApplicationReturnStatus status = app->Initialize();
  if (status == Ipopt::Solve_Succeeded) status = app->OptimizeTNLP(nlp);
  settled = nlp->settled() || status == Ipopt::Solve_Succeeded || status == Ipopt::Solved_To_Acceptable_Level;
  if (run == 0 || !settled) r.status = status_text(status, nlp->settled());
  if (!nlp->failure.empty() && !settled) r.notes.push_back("last failed evaluation: " + nlp->failure);
  r.iterations += nlp->iterations() + (run > 0);
  for (const auto& h : nlp->history()) r.history.push_back(h);
  return nlp->best().empty() ? theta : nlp->best();
}

// Each Ipopt run keeps its anchor's topology throughout (every point is the anchor's mesh moved onto it), so
// its objective is smooth. A run's answer then gets a fresh mesh of its own and, when that moved it, another
// run from there: the design is judged on the mesh `characterise` will make for it. The best of those
// fresh-mesh points is L (on entry the start's).
void runs_on_fresh_meshes(Engine& e, const CalibrationPlan& plan, std::vector<double>& theta, std::optional<Linear>& L,
                          const CalibrationObserver& obs, Clock::time_point t0, CalibrationResult& r) {
  std::optional<Linear> fresh = L;
  std::string why;
  for (int run = 0; run < 4; ++run) {
    bool settled = false;
    std::vector<double> next = ipopt_run(e, plan, theta, *fresh, run, obs, t0, r, settled);
    double moved = 0;
    std::size_t ci = 0;
    for (const auto& par : plan.parameters) {
      if (par.discrete()) continue;
      next[ci] = std::min(std::max(next[ci], par.lo), par.hi);  // Ipopt honours the bounds to round-off
      moved = std::max(moved, std::abs(next[ci] - theta[ci]) / (par.hi - par.lo));
      ++ci;
    }
    if (moved == 0) break;
    auto again = linearise_with(e, next, plan.central, &why);
    if (!again) {
      r.notes.push_back("the run's answer cannot be characterised on a fresh mesh (" + why +
                        "): the best point "
                        "before it is kept");
      break;
    }
    const double f_new = objective(again->lin.residuals), f_best = objective(L->lin.residuals);
    r.notes.push_back("run " + std::to_string(run + 1) + " (mesh of " + (run == 0 ? "the start" : "the previous answer") +
                      ", topology fixed): answer re-characterised on its own fresh mesh, objective " + num(f_new, 4) +
                      (f_new < f_best ? "" : ", no better than " + num(f_best, 4)));
    const bool improved = f_new < f_best;
    if (improved) L = again;
    theta = next;
    fresh = std::move(again);
    if (!settled || !improved || moved < 1e-3) break;
  }
  theta = L->theta;
}

// The targets and constraints at the answer L: achieved, residual, met.
void judge_outcomes(const CalibrationPlan& plan, const Linear& L, CalibrationResult& r) {
  r.all_met = true;
  for (std::size_t j = 0; j < plan.targets.size(); ++j) {
    TargetOutcome o;
    o.achieved = L.at.targets[j];
    o.residual = L.lin.residuals[j];
    o.extrapolated = L.at.extrapolated[j];
    o.met = std::abs(o.achieved - plan.targets[j].value) <= plan.targets[j].tolerance && !o.extrapolated;
    r.all_met = r.all_met && o.met;
    r.targets.push_back(o);
  }
  for (std::size_t k = 0; k < plan.constraints.size(); ++k) {
    ConstraintOutcome o;
    o.value = L.at.constraints[k];
    double lo, hi;
    constraint_bounds(plan.constraints[k], lo, hi);
    o.satisfied = o.value >= lo - 1e-9 && o.value <= hi + 1e-9;
    r.all_met = r.all_met && o.satisfied;
    r.constraints.push_back(o);
  }
}

// Each parameter at the answer: its value or choice, an active bound, and its standard error from
// (J^T J)^+ where the targets determine it.
void parameter_outcomes(const CalibrationPlan& plan, const std::vector<std::size_t>& choice,
                        const std::vector<double>& theta, const Linear& L, CalibrationResult& r) {
  r.identifiability = identify(plan, L.lin.J.topRows(static_cast<Eigen::Index>(plan.targets.size())));
  // (Eigen's decompositions do not take an empty matrix: no continuous parameter, nothing to invert)
  const Eigen::MatrixXd C =
      L.lin.J.cols() > 0
          ? Eigen::MatrixXd((L.lin.J.transpose() * L.lin.J).completeOrthogonalDecomposition().pseudoInverse())
          : Eigen::MatrixXd();
  const Eigen::VectorXd g =
      L.lin.J.transpose() *
      Eigen::Map<const Eigen::VectorXd>(L.lin.residuals.data(), static_cast<Eigen::Index>(L.lin.residuals.size()));
  std::size_t ci = 0, di = 0;
  for (const auto& par : plan.parameters) {
    ParameterOutcome o;
    if (par.discrete()) {
      o.choice = par.values[choice[di++]];
    } else {
      o.value = theta[ci];
      const double tol = 1e-3 * (par.hi - par.lo);
      if (theta[ci] - par.lo < tol && g(static_cast<Eigen::Index>(ci)) > 0) o.active_bound = "lower";
      if (par.hi - theta[ci] < tol && g(static_cast<Eigen::Index>(ci)) < 0) o.active_bound = "upper";
      if (r.identifiability.determined[ci] && o.active_bound.empty())
        o.sigma = std::sqrt(std::max(0.0, C(static_cast<Eigen::Index>(ci), static_cast<Eigen::Index>(ci))));
      ++ci;
    }
    r.parameters.push_back(o);
  }
}

// One continuous calibration at a discrete choice: the start characterised on a fresh mesh, the runs, the
// outcomes.
CalibrationResult calibrate_at(const CalibrationPlan& plan, const std::vector<std::size_t>& choice,
                               const CalibrationObserver& obs) {
  const auto t0 = Clock::now();
  Engine e(plan, choice);
  CalibrationResult r;
  r.choice = choice;
  std::vector<double> theta;
  for (const auto& par : plan.parameters)
    if (!par.discrete()) theta.push_back(par.start);
  std::string why;
  std::optional<Linear> L = linearise_with(e, theta, plan.central, &why);
  if (!L) {
    r.status = "the start cannot be characterised: " + why;
    r.seconds = seconds_since(t0);
    r.evaluations = e.evaluations();
    r.failed_evaluations = e.failed();
    return r;
  }
  if (!theta.empty())
    runs_on_fresh_meshes(e, plan, theta, L, obs, t0, r);
  else
    r.status = "no continuous parameter: evaluated";
  for (const auto& n : e.take_notes()) r.notes.push_back(n);
  r.ok = true;
  r.theta = theta;
  r.objective = objective(L->lin.residuals);
  judge_outcomes(plan, *L, r);
  parameter_outcomes(plan, choice, theta, *L, r);
  r.fitted = parameter_overrides(plan, theta, choice);
  r.fitted.erase(r.fitted.begin(), r.fitted.begin() + static_cast<std::ptrdiff_t>(plan.overrides.size()));
  r.evaluations = e.evaluations();
  r.failed_evaluations = e.failed();
  r.seconds = seconds_since(t0);
  return r;
}

}  // namespace

std::optional<Linearisation> linearise(const CalibrationPlan& plan, const std::vector<double>& theta,
                                       const std::vector<std::size_t>& choice, bool central, std::string* why) {
  Engine e(plan, choice);
  auto L = linearise_with(e, theta, central, why);
  if (!L) return std::nullopt;
  L->lin.evaluations = e.evaluations();
  return L->lin;
}

CalibrationResult calibrate(const CalibrationPlan& plan, const CalibrationObserver& observer) {
  // Every combination of the discrete parameters' values (the continuous problem solved for each).
  std::vector<std::size_t> sizes;
  for (const auto& par : plan.parameters)
    if (par.discrete()) sizes.push_back(par.values.size());
  std::vector<std::vector<std::size_t>> combos{{}};
  for (std::size_t s : sizes) {
    std::vector<std::vector<std::size_t>> next;
    for (const auto& c : combos)
      for (std::size_t v = 0; v < s; ++v) {
        auto d = c;
        d.push_back(v);
        next.push_back(d);
      }
    combos = next;
  }
  const auto t0 = Clock::now();
  CalibrationResult best;
  long evaluations = 0, failed = 0;
  int iterations = 0;
  std::vector<std::string> tried;
  for (const auto& combo : combos) {
    if (combos.size() > 1 && observer.note) {
      std::string what;
      std::size_t di = 0;
      for (const auto& par : plan.parameters)
        if (par.discrete()) what += (what.empty() ? "" : ", ") + par.name + " = " + par.values[combo[di++]];
      observer.note("discrete choice " + what);
    }
    CalibrationResult r = calibrate_at(plan, combo, observer);
    evaluations += r.evaluations;
    failed += r.failed_evaluations;
    iterations += r.iterations;
    if (combos.size() > 1) {
      std::string what;
      std::size_t di = 0;
      for (const auto& par : plan.parameters)
        if (par.discrete()) what += (what.empty() ? "" : ", ") + par.name + " = " + par.values[combo[di++]];
      tried.push_back(
          what + ": " +
          (r.ok ? "objective " + num(r.objective, 4) + (r.all_met ? ", all met" : "") : "failed (" + r.status + ")"));
    }
    auto feasible = [](const CalibrationResult& x) {
      for (const auto& c : x.constraints)
        if (!c.satisfied) return false;
      return true;
    };
    const bool better = r.ok && (!best.ok || (feasible(r) && !feasible(best)) ||
                                 (feasible(r) == feasible(best) && r.objective < best.objective));
    if (better || (!best.ok && best.status.empty())) best = std::move(r);
  }
  best.evaluations = evaluations;
  best.failed_evaluations = failed;
  best.iterations = iterations;
  best.seconds = seconds_since(t0);
  for (const auto& t : tried) best.notes.push_back("tried " + t);
  return best;
}

}  // namespace diaphragm::calib
