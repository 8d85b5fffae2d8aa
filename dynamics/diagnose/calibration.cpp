#include "dynamics/diagnose/calibration.hpp"

#include "common/ipopt_settings.hpp"

#include <IpIpoptApplication.hpp>
#include <IpTNLP.hpp>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <exception>
#include <limits>
#include <mutex>
#include <thread>

#include "common/error.hpp"
#include "common/parallel_for.hpp"
#include "dynamics/effects.hpp"

namespace diaphragm::diagnose {

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

class CalibrationNlp : public Ipopt::TNLP {
 public:
  CalibrationNlp(const FitProblem& p, std::vector<double> start, Timing* timing)
      : p_(p), start_(std::move(start)), timing_(timing) {}

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac, Ipopt::Index& nnz_h,
                    IndexStyleEnum& style) override {
    n = static_cast<Ipopt::Index>(p_.free.size());
    m = 0;
    nnz_jac = 0;
    nnz_h = n * (n + 1) / 2;
    style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Ipopt::Index n, Ipopt::Number* xl, Ipopt::Number* xu, Ipopt::Index, Ipopt::Number*,
                       Ipopt::Number*) override {
    for (Ipopt::Index i = 0; i < n; ++i) xl[i] = p_.free[i].lo, xu[i] = p_.free[i].hi;
    return true;
  }
  bool get_starting_point(Ipopt::Index n, bool, Ipopt::Number* x, bool, Ipopt::Number*, Ipopt::Number*, Ipopt::Index,
                          bool, Ipopt::Number*) override {
    for (Ipopt::Index i = 0; i < n; ++i) x[i] = start_[i];
    return true;
  }
  bool eval_f(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Number& f) override {
    if (!at(n, x, false)) return false;
    f = cache_.objective() * scale_;
    return true;
  }
  bool eval_grad_f(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Number* g) override {
    if (!at(n, x)) return false;
    const Eigen::VectorXd r =
        Eigen::Map<const Eigen::VectorXd>(cache_.r.data(), static_cast<Eigen::Index>(cache_.r.size()));
    Eigen::VectorXd grad = cache_.J.transpose() * r;
    Eigen::MatrixXd H = cache_.J.transpose() * cache_.J;
    for (Ipopt::Index i = 0; i < n; ++i) {
      const double s = p_.free[i].prior_sigma;
      if (s > 0) grad(i) += x[i] / (s * s), H(i, i) += 1 / (s * s);
      g[i] = grad(i) * scale_;
    }
    // What a Gauss-Newton step can still gain: g^T H^-1 g in chi-square units, over the variables not held
    // by a bound they are pushed against.
    std::vector<Eigen::Index> moving;
    for (Ipopt::Index i = 0; i < n; ++i) {
      const FreeParameter& f = p_.free[i];
      const double span = f.hi - f.lo, tol = 1e-4 * span;
      const bool held = (x[i] - f.lo < tol && grad(i) > 0) || (f.hi - x[i] < tol && grad(i) < 0);
      if (!held) moving.push_back(i);
    }
    if (!moving.empty()) {
      const Eigen::Index m = static_cast<Eigen::Index>(moving.size());
      Eigen::MatrixXd Hm(m, m);
      Eigen::VectorXd gm(m);
      for (Eigen::Index a = 0; a < m; ++a) {
        gm(a) = grad(moving[a]);
        for (Eigen::Index b = 0; b < m; ++b) Hm(a, b) = H(moving[a], moving[b]);
      }
      gain_ = gm.dot(Hm.ldlt().solve(gm));
    } else {
      gain_ = 0;
    }
    return true;
  }
  bool eval_g(Ipopt::Index, const Ipopt::Number*, bool, Ipopt::Index, Ipopt::Number*) override { return true; }
  bool eval_jac_g(Ipopt::Index, const Ipopt::Number*, bool, Ipopt::Index, Ipopt::Index, Ipopt::Index*, Ipopt::Index*,
                  Ipopt::Number*) override {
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
    if (!at(n, x)) return false;
    const Eigen::MatrixXd H = cache_.J.transpose() * cache_.J;  // Gauss-Newton
    Ipopt::Index k = 0;
    for (Ipopt::Index i = 0; i < n; ++i)
      for (Ipopt::Index j = 0; j <= i; ++j) {
        double h = H(i, j);
        if (i == j && p_.free[i].prior_sigma > 0) h += 1 / (p_.free[i].prior_sigma * p_.free[i].prior_sigma);
        values[k++] = obj_factor * h * scale_;
      }
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn, Ipopt::Index n, const Ipopt::Number* x, const Ipopt::Number*,
                         const Ipopt::Number*, Ipopt::Index, const Ipopt::Number*, const Ipopt::Number*, Ipopt::Number,
                         const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    best_.assign(x, x + n);
  }
  // Stop once nothing is left to gain: the objective carries the integrator's noise (~rtol), so Ipopt's
  // gradient test cannot be met at the optimum; its line search would then chase that noise. Settled when a
  // Gauss-Newton step can gain less than 0.1 in chi-square (a tenth of what one standard deviation of a
  // parameter is worth), or the chi-square changed by less than 0.1 twice in a row, or the line search had to
  // cut the step below 1e-3.
  bool intermediate_callback(Ipopt::AlgorithmMode, Ipopt::Index iter, Ipopt::Number obj, Ipopt::Number, Ipopt::Number,
                             Ipopt::Number, Ipopt::Number, Ipopt::Number, Ipopt::Number, Ipopt::Number alpha_pr,
                             Ipopt::Index, const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    iterations_ = iter;
    history_.push_back(obj);
    const std::size_t k = history_.size();
    if (iter > 0 && (alpha_pr < 1e-3 || gain_ < 0.1)) return settled_ = true, false;
    if (k >= 3 && std::abs(history_[k - 1] - history_[k - 2]) < settle_ &&
        std::abs(history_[k - 2] - history_[k - 3]) < settle_)
      return settled_ = true, false;
    return true;
  }
  bool settled() const { return settled_; }

  // The objective's factor (Ipopt sees scale * objective).
  void set_scale(double s) {
    scale_ = s;
    settle_ = 0.05 * s;  // a chi-square change of 0.1 in Ipopt's (scaled) objective
  }
  const std::vector<double>& best() const { return best_; }
  int iterations() const { return iterations_; }
  int evaluations() const { return evaluations_; }
  const Evaluation& cache() const { return cache_; }
  const std::vector<double>& cached_x() const { return x_; }
  std::string failure;

 private:
  // Evaluate at x unless it is the cached point; derivatives only when asked for (trial points of the line
  // search need the objective alone, a run without sensitivities costs ~1/(1 + parameters) of one with).
  bool at(Ipopt::Index n, const Ipopt::Number* x, bool derivatives = true) {
    const bool same = !x_.empty() && std::equal(x_.begin(), x_.end(), x);
    if (same && (!derivatives || cache_.J.size() > 0 || !cache_.ok)) return cache_.ok;
    x_.assign(x, x + n);
    ++evaluations_;
    cache_ = evaluate(p_, x_, derivatives, timing_);
    if (!cache_.ok) failure = cache_.error;
    return cache_.ok;
  }

  const FitProblem& p_;
  std::vector<double> start_;
  Timing* timing_;
  std::vector<double> x_, best_;
  Evaluation cache_;
  double scale_ = 1;
  int iterations_ = 0, evaluations_ = 0;
  std::vector<double> history_;
  double settle_ = 0;
  double gain_ = 1e300;  // chi-square a Gauss-Newton step could still gain at the last gradient
  bool settled_ = false;
};

}  // namespace

double FreeParameter::theta(double z) const {
  return map == Map::linear ? theta0 + scale * z : theta0 * std::exp(scale * z);
}

double FreeParameter::dtheta_dz(double z) const { return map == Map::linear ? scale : theta(z) * scale; }

FreeParameter FreeParameter::nominal(const std::string& name, double value, const dynamics::Uncertainty& u) {
  FreeParameter f;
  f.name = name;
  f.theta0 = value;
  f.prior_sigma = 0.5;
  if (u.kind == dynamics::Uncertainty::Kind::factor) {
    f.map = Map::log;
    f.scale = std::log(u.value);
  } else {
    f.map = Map::linear;
    f.scale = u.value * std::abs(value);
  }
  return f;
}

FreeParameter FreeParameter::search(const std::string& name, double typical, double lo, double hi, bool log,
                                    double start) {
  FreeParameter f;
  f.name = name;
  if (log) {
    f.map = Map::log;
    f.theta0 = typical;
    f.scale = std::log(10.0);
    f.lo = std::log10(lo / typical);
    f.hi = std::log10(hi / typical);
    f.start = std::log10(std::max(start, lo) / typical);
  } else {
    f.map = Map::linear;
    f.theta0 = 0;
    f.scale = typical;
    f.lo = lo / typical;
    f.hi = hi / typical;
    f.start = start / typical;
  }
  f.start = std::min(std::max(f.start, f.lo), f.hi);
  return f;
}

Timing& Timing::operator+=(const Timing& o) {
  simulation += o.simulation;
  gradients += o.gradients;
  optimisation += o.optimisation;
  runs += o.runs;
  sensitivity_runs += o.sensitivity_runs;
  return *this;
}

dynamics::ParameterSet FitProblem::parameters(const std::vector<double>& z) const {
  dynamics::ParameterSet p = base;
  for (std::size_t i = 0; i < free.size(); ++i) p.set(free[i].name, free[i].theta(z[i]));
  return p;
}

Evaluation evaluate(const FitProblem& p, const std::vector<double>& z, bool derivatives, Timing* timing) {
  const auto t0 = Clock::now();
  const dynamics::ParameterSet params = p.parameters(z);
  const auto& exps = *p.experiments;
  const std::size_t nf = p.free.size();
  Evaluation ev;
  ev.model.resize(exps.size());
  std::vector<std::vector<double>> r(exps.size());
  std::vector<Eigen::MatrixXd> J(exps.size());
  std::vector<std::string> errors(exps.size());
  parallel_for(exps.size(), p.threads, [&](std::size_t e) {
    const PreparedExperiment& x = exps[e];
    dynamics::ObservationRequest req;
    for (const auto& s : x.signals) req.channels.push_back(s.channel);
    req.times = x.model_times;
    if (derivatives)
      for (std::size_t i = 0; i < nf; ++i) {
        req.wrt.push_back(p.free[i].name);
        req.scale.push_back(p.free[i].dtheta_dz(z[i]));
      }
    dynamics::Observation o;
    try {
      o = dynamics::observe(params, {}, *x.drive, p.integrator, req);
    } catch (const std::exception& ex) {
      errors[e] = x.data->id + ": " + ex.what();
      return;
    }
    long rows = 0;
    for (const auto& s : x.signals)
      if (s.fitted) rows += static_cast<long>(s.coef.size());
    r[e].reserve(static_cast<std::size_t>(rows));
    if (derivatives) J[e].resize(rows, static_cast<Eigen::Index>(nf));
    long row = 0;
    for (std::size_t c = 0; c < x.signals.size(); ++c) {
      const MeasuredSignal& s = x.signals[c];
      std::vector<double> m = x.coefficients(o.value[c]);
      if (s.fitted) {
        std::vector<std::vector<double>> dm;
        if (derivatives)
          for (std::size_t i = 0; i < nf; ++i) dm.push_back(x.coefficients(o.d[i][c]));
        for (std::size_t q = 0; q < m.size(); ++q) {
          r[e].push_back(s.weight[q] * (s.coef[q] - m[q]));
          if (derivatives)
            for (std::size_t i = 0; i < nf; ++i) J[e](row, static_cast<Eigen::Index>(i)) = -s.weight[q] * dm[i][q];
          ++row;
        }
      }
      ev.model[e].push_back(std::move(m));
    }
  });
  for (std::size_t e = 0; e < exps.size(); ++e)
    if (!errors[e].empty()) {
      ev.ok = false;
      ev.error = errors[e];
      break;
    }
  if (ev.ok) {
    long rows = 0;
    for (const auto& v : r) rows += static_cast<long>(v.size());
    ev.r.reserve(static_cast<std::size_t>(rows));
    if (derivatives) ev.J.resize(rows, static_cast<Eigen::Index>(nf));
    long row = 0;
    for (std::size_t e = 0; e < exps.size(); ++e) {
      ev.r.insert(ev.r.end(), r[e].begin(), r[e].end());
      if (derivatives && r[e].size() > 0) ev.J.middleRows(row, J[e].rows()) = J[e];
      row += static_cast<long>(r[e].size());
    }
    for (double v : ev.r) ev.chi2 += v * v;
    for (std::size_t i = 0; i < nf; ++i)
      if (p.free[i].prior_sigma > 0) ev.prior += std::pow(z[i] / p.free[i].prior_sigma, 2);
  }
  if (timing) {
    (derivatives ? timing->gradients : timing->simulation) += seconds_since(t0);
    ++(derivatives ? timing->sensitivity_runs : timing->runs);
  }
  return ev;
}

FitResult fit(const FitProblem& p, const std::vector<std::vector<double>>& extra_starts, Timing* timing) {
  std::vector<std::vector<double>> starts;
  {
    std::vector<double> s;
    for (const auto& f : p.free) s.push_back(std::min(std::max(f.start, f.lo), f.hi));
    starts.push_back(s);
  }
  for (const auto& s : extra_starts) starts.push_back(s);
  FitResult best;
  for (const auto& start : starts) {
    const auto t0 = Clock::now();
    Timing local;
    Ipopt::SmartPtr<CalibrationNlp> nlp = new CalibrationNlp(p, start, &local);
    // Scale from the objective at the start.
    const Evaluation e0 = evaluate(p, start, false, &local);
    FitResult r;
    if (!e0.ok) {
      r.status = "the model cannot be run at the start: " + e0.error;
      if (timing) *timing += local;
      if (!best.ok && best.status.empty()) best = r;
      continue;
    }
    // Objective scaled by the number of residuals: about 1/2 at a fit to the noise, so that the stopping test
    // on its change (1e-5) means a chi-square change of ~1e-5 n, far below anything that matters (~1).
    nlp->set_scale(1 / std::max<double>(1.0, static_cast<double>(e0.r.size())));
    Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
    // The objective carries the integrator's noise (rtol): once its change is below that, further iterations
    // only chase noise. Stop on the objective's change; backtrack fast and not for long (past a few halvings
    // the trial points differ by the objective's noise).
    IpoptSettings settings;
    settings.max_iterations = p.max_iterations;
    settings.tol = 1e-7;
    settings.acceptable_tol = 1e-2;
    settings.acceptable_obj_change_tol = 1e-5;
    settings.acceptable_iter = 2;
    settings.alpha_red_factor = 0.2;
    settings.apply(*app);
    Ipopt::ApplicationReturnStatus status = app->Initialize();
    if (status == Ipopt::Solve_Succeeded) status = app->OptimizeTNLP(nlp);
    r.iterations = nlp->iterations();
    r.evaluations = nlp->evaluations();
    if (status == Ipopt::User_Requested_Stop && nlp->settled()) status = Ipopt::Solved_To_Acceptable_Level;
    switch (status) {
      case Ipopt::Solve_Succeeded:
        r.status = "optimal";
        break;
      case Ipopt::Solved_To_Acceptable_Level:
        r.status = "converged (objective settled)";
        break;
      case Ipopt::Maximum_Iterations_Exceeded:
        r.status = "iteration limit";
        break;
      case Ipopt::Search_Direction_Becomes_Too_Small:
        r.status = "step too small";
        break;
      case Ipopt::Restoration_Failed:
        r.status = "restoration failed";
        break;
      case Ipopt::Error_In_Step_Computation:
        r.status = "error in step computation";
        break;
      default:
        r.status = "Ipopt status " + std::to_string(static_cast<int>(status));
        break;
    }
    std::vector<double> z = nlp->best().empty() ? start : nlp->best();
    // The final point with derivatives (usually cached).
    r.at = (nlp->cached_x() == z && nlp->cache().ok && nlp->cache().J.size() > 0) ? nlp->cache()
                                                                                  : evaluate(p, z, true, &local);
    const double in_evaluations = local.simulation + local.gradients;
    local.optimisation += std::max(0.0, seconds_since(t0) - in_evaluations);
    if (timing) *timing += local;
    if (!r.at.ok) {
      r.status += "; the optimum cannot be run: " + r.at.error;
      if (!best.ok && best.status.empty()) best = r;
      continue;
    }
    r.ok = true;
    r.z = z;
    r.params = p.parameters(z);
    r.residuals = static_cast<long>(r.at.r.size());
    const std::size_t n = p.free.size();
    Eigen::MatrixXd F = r.at.J.transpose() * r.at.J;
    for (std::size_t i = 0; i < n; ++i)
      if (p.free[i].prior_sigma > 0) F(i, i) += 1 / (p.free[i].prior_sigma * p.free[i].prior_sigma);
    const double dof = std::max(1.0, static_cast<double>(r.residuals) - static_cast<double>(n));
    r.inflation = std::max(1.0, r.at.chi2 / dof);
    r.covariance = F.completeOrthogonalDecomposition().pseudoInverse() * r.inflation;
    for (std::size_t i = 0; i < n; ++i)
      r.sigma_theta.push_back(std::sqrt(std::max(0.0, r.covariance(i, i))) * std::abs(p.free[i].dtheta_dz(z[i])));
    if (!best.ok || r.at.objective() < best.at.objective()) best = std::move(r);
  }
  return best;
}

}  // namespace diaphragm::diagnose
