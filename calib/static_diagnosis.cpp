#include "calib/static_diagnosis.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>

#include "common/error.hpp"
#include "common/format.hpp"
#include "common/parallel_for.hpp"

namespace diaphragm::calib {

namespace {

using Clock = std::chrono::steady_clock;
using diagnose::FreeParameter;
constexpr double kZ95 = 1.959964;

FreeParameter search_parameter(const StaticParameter& s) {
  return FreeParameter::search(s.name, s.typical, s.lo, s.hi, s.log, s.start);
}

struct Problem {
  const StaticDataset* data;
  const DiaphragmResponse *driver, *driven;
  dynamics::ParameterSet base;
  std::vector<FreeParameter> free;
  double missing_sigmas = 10;
  int threads = 2;
  dynamics::ParameterSet parameters(const std::vector<double>& z) const {
    dynamics::ParameterSet p = base;
    for (std::size_t i = 0; i < free.size(); ++i) p.set(free[i].name, free[i].theta(z[i]));
    return p;
  }
};

struct Eval {
  std::vector<StaticPrediction> predictions;
  Eigen::VectorXd r;  // fitted observations: (measured - model) / sigma
  std::vector<char> ok;
  std::vector<long> branch;
  double chi2 = 0, prior = 0;
  int missing = 0;
  double objective() const { return chi2 + prior; }
};

Eval evaluate(const Problem& p, const std::vector<double>& z) {
  Eval e;
  const StaticModel model(*p.driver, *p.driven, p.parameters(z));
  const auto& obs = p.data->observations;
  long n = 0;
  for (const auto& o : obs) n += o.fitted ? 1 : 0;
  e.r.resize(n);
  long row = 0;
  for (const auto& o : obs) {
    e.predictions.push_back(predict(model, o));
    const StaticPrediction& q = e.predictions.back();
    if (!o.fitted) continue;
    e.ok.push_back(q.ok ? 1 : 0);
    e.branch.push_back(q.branch);
    e.r(row++) = q.ok ? (o.value - q.value) / o.sigma : p.missing_sigmas;
    if (!q.ok) ++e.missing;
  }
  e.chi2 = e.r.squaredNorm();
  for (std::size_t i = 0; i < p.free.size(); ++i)
    if (p.free[i].prior_sigma > 0) e.prior += std::pow(z[i] / p.free[i].prior_sigma, 2);
  return e;
}

// dr/dz by central differences (one-sided at a bound); a row whose state appears or vanishes across the step,
// or whose stations change branch (on or off the stop), gets 0: a jump, not a derivative.
Eigen::MatrixXd jacobian(const Problem& p, const std::vector<double>& z, const Eval& at) {
  const std::size_t k = p.free.size();
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(at.r.size(), static_cast<Eigen::Index>(k));
  constexpr double h = 1e-4;
  parallel_for(k, p.threads, [&](std::size_t i) {
    std::vector<double> up = z, dn = z;
    up[i] = std::min(z[i] + h, p.free[i].hi);
    dn[i] = std::max(z[i] - h, p.free[i].lo);
    const Eval a = evaluate(p, up), b = evaluate(p, dn);
    const double d = up[i] - dn[i];
    for (Eigen::Index row = 0; row < at.r.size(); ++row) {
      const auto q = static_cast<std::size_t>(row);
      if (a.ok[q] && b.ok[q] && at.ok[q] && a.branch[q] == at.branch[q] && b.branch[q] == at.branch[q])
        J(row, static_cast<Eigen::Index>(i)) = (a.r(row) - b.r(row)) / d;
    }
  });
  return J;
}

struct LmResult {
  std::vector<double> z;
  Eval at;
  Eigen::MatrixXd J;
  int iterations = 0, evaluations = 0;
};

LmResult levenberg_marquardt(const Problem& p, std::vector<double> z) {
  const std::size_t k = p.free.size();
  LmResult out;
  Eval e = evaluate(p, z);
  out.evaluations = 1;
  Eigen::MatrixXd J = k ? jacobian(p, z, e) : Eigen::MatrixXd();
  out.evaluations += static_cast<int>(2 * k);
  double lambda = 1e-3;
  for (int it = 0; it < 40 && k > 0; ++it) {
    out.iterations = it + 1;
    Eigen::MatrixXd A = J.transpose() * J;
    Eigen::VectorXd g = J.transpose() * e.r;
    for (std::size_t i = 0; i < k; ++i) {
      const double s = p.free[i].prior_sigma;
      if (s > 0) A(i, i) += 1 / (s * s), g(i) += z[i] / (s * s);
    }
    bool accepted = false;
    double gain = 0;
    while (lambda < 1e10) {
      Eigen::MatrixXd M = A;
      for (std::size_t i = 0; i < k; ++i) M(i, i) += lambda * std::max(A(i, i), 1e-9);
      const Eigen::VectorXd dz = M.ldlt().solve(-g);
      std::vector<double> trial = z;
      for (std::size_t i = 0; i < k; ++i) trial[i] = std::clamp(z[i] + dz(i), p.free[i].lo, p.free[i].hi);
      if (trial == z) break;
      Eval t = evaluate(p, trial);
      ++out.evaluations;
      if (t.objective() < e.objective()) {
        gain = e.objective() - t.objective();
        z = trial, e = std::move(t);
        lambda = std::max(lambda / 3, 1e-9);
        accepted = true;
        break;
      }
      lambda *= 4;
    }
    if (!accepted) break;
    J = jacobian(p, z, e);
    out.evaluations += static_cast<int>(2 * k);
    // Settled: a step gains less than 1e-3 in chi-square (a thousandth of what one standard deviation of a
    // parameter is worth) or 1e-6 of it.
    if (gain < std::max(1e-3, 1e-6 * e.objective())) break;
  }
  out.z = z;
  out.at = std::move(e);
  out.J = std::move(J);
  return out;
}

using diagnose::bic_text;
using diagnose::label_of;
using diagnose::percent_text;

class Workflow {
 public:
  Workflow(const StaticDataset& d, const DiaphragmResponse& a, const DiaphragmResponse& b,
           const StaticDiagnoseOptions& o, StaticDiagnosis& out)
      : data_(d), driver_(a), driven_(b), o_(o), out_(out) {}
  void run();

 private:
  void say(const std::string& s) const {
    if (o_.progress) o_.progress(s);
  }
  Problem problem(const dynamics::ParameterSet& base, std::vector<FreeParameter> free) const {
    return {&data_, &driver_, &driven_, base, std::move(free), o_.missing_sigmas, o_.threads};
  }
  StaticFit finish(const Problem& p, const LmResult& r, const std::string& label,
                   const std::vector<std::string>& effects) const;
  StaticFit fit(const std::vector<std::string>& effects, const StaticFit* warm) const;
  StaticCandidate judge(const std::string& id, StaticFit m, const StaticFit& ref) const;

  const StaticDataset& data_;
  const DiaphragmResponse &driver_, &driven_;
  const StaticDiagnoseOptions& o_;
  StaticDiagnosis& out_;
  std::vector<FreeParameter> nominal_;
};

StaticFit Workflow::finish(const Problem& p, const LmResult& r, const std::string& label,
                           const std::vector<std::string>& effects) const {
  StaticFit f;
  f.label = label;
  f.effects = effects;
  f.params = p.parameters(r.z);
  f.predictions = r.at.predictions;
  f.chi2 = r.at.chi2;
  f.prior = r.at.prior;
  f.missing = r.at.missing;
  f.k = static_cast<int>(p.free.size());
  f.iterations = r.iterations;
  f.evaluations = r.evaluations;
  const double n = static_cast<double>(std::max<long>(out_.fitted, 1));
  f.bic = f.chi2 + f.prior + f.k * std::log(std::max(n, 2.0));
  f.gap = std::sqrt(f.chi2 / n);
  const std::size_t k = p.free.size();
  if (k == 0) return f;
  Eigen::MatrixXd F = r.J.transpose() * r.J;
  for (std::size_t i = 0; i < k; ++i)
    if (p.free[i].prior_sigma > 0) F(i, i) += 1 / (p.free[i].prior_sigma * p.free[i].prior_sigma);
  const double dof = std::max(1.0, n - static_cast<double>(k));
  f.covariance = F.completeOrthogonalDecomposition().pseudoInverse() * std::max(1.0, f.chi2 / dof);
  for (std::size_t i = 0; i < k; ++i) {
    const FreeParameter& fp = p.free[i];
    const StaticParameter* s = find_static_parameter(fp.name);
    diagnose::Estimate e;
    e.name = fp.name;
    e.unit = s ? s->unit : "";
    e.value = fp.theta(r.z[i]);
    e.sigma = std::sqrt(std::max(0.0, f.covariance(i, i))) * std::abs(fp.dtheta_dz(r.z[i]));
    e.lo = e.value - kZ95 * e.sigma;
    e.hi = e.value + kZ95 * e.sigma;
    e.nominal = out_.given.has(fp.name) ? out_.given.get(fp.name) : 0;
    e.prior_sigma = fp.prior_sigma > 0 ? fp.prior_sigma * std::abs(fp.dtheta_dz(0)) : 0;
    const double span = fp.hi - fp.lo;
    e.at_bound = r.z[i] <= fp.lo + 1e-6 * span || r.z[i] >= fp.hi - 1e-6 * span;
    f.estimates.push_back(e);
  }
  return f;
}

StaticFit Workflow::fit(const std::vector<std::string>& effects, const StaticFit* warm) const {
  std::vector<FreeParameter> free = nominal_;
  dynamics::ParameterSet base = out_.given;
  for (const auto& id : effects)
    for (const auto& name : find_static_effect(id)->parameters) {
      base.set(name, 0);
      free.push_back(search_parameter(*find_static_parameter(name)));
    }
  if (warm)
    for (auto& f : free)
      for (const auto& e : warm->estimates)
        if (e.name == f.name) {
          const double z = f.map == FreeParameter::Map::linear ? (e.value - f.theta0) / f.scale
                                                                : std::log(std::max(e.value, 1e-300) / f.theta0) / f.scale;
          f.start = std::clamp(z, f.lo, f.hi);
        }
  const Problem p = problem(base, free);
  std::vector<double> z;
  for (const auto& f : free) z.push_back(f.start);
  return finish(p, levenberg_marquardt(p, z), label_of(effects), effects);
}

StaticCandidate Workflow::judge(const std::string& id, StaticFit m, const StaticFit& ref) const {
  StaticCandidate c;
  c.id = id;
  c.delta_bic = ref.bic - m.bic;
  const double expected = static_cast<double>(out_.fitted);
  const double excess = ref.chi2 + ref.prior - expected;
  c.explained = excess > 0 ? (ref.chi2 + ref.prior - m.chi2 - m.prior) / excess : 0;
  c.identifiable = true;
  for (const auto& name : find_static_effect(id)->parameters)
    for (std::size_t i = 0; i < m.estimates.size(); ++i) {
      const auto& e = m.estimates[i];
      if (e.name != name) continue;
      c.identifiable = c.identifiable && (e.lo > 0 || e.hi < 0);
      c.parameters += (c.parameters.empty() ? "" : ", ") + name + " = " + format("%.4g", e.value) + " [" +
                      format("%.4g", e.lo) + ", " + format("%.4g", e.hi) + "] " + e.unit;
      for (std::size_t j = 0; j < m.estimates.size(); ++j) {
        if (j == i || m.estimates[j].prior_sigma == 0 || m.covariance.rows() == 0) continue;
        const double rho = m.covariance(i, j) / std::sqrt(m.covariance(i, i) * m.covariance(j, j));
        if (std::abs(rho) > 0.95) c.mimics.push_back(m.estimates[j].name + " (correlation " + format("%.2f", rho) + ")");
        if (std::abs(rho) > 0.9)
          c.notes.push_back(name + " and " + m.estimates[j].name + " correlate (" + format("%.2f", rho) +
                            "): the data alone do not separate them; " + m.estimates[j].name + "'s uncertainty does");
      }
    }
  const bool visible = ref.gap > 1.1;
  c.wins = c.delta_bic >= o_.bic_margin && c.explained >= o_.explained_fraction && c.identifiable && visible;
  if (c.wins)
    c.reason = "named: BIC " + bic_text(c.delta_bic) + " below " + ref.label + ", explains " +
               percent_text(c.explained) + " % of its excess misfit, " + c.parameters;
  else if (c.delta_bic < o_.bic_margin)
    c.reason = "not named: BIC " +
               (c.delta_bic >= 0 ? bic_text(c.delta_bic) + " below" : bic_text(-c.delta_bic) + " above") + " " +
               ref.label + " (a clear margin is " + format("%.0f", o_.bic_margin) + "); " + c.parameters;
  else if (!visible)
    c.reason = "not named: " + ref.label + " already agrees to within the uncertainties; " + c.parameters;
  else if (!c.identifiable)
    c.reason = "not named: its parameter is not identifiable (the 95 % interval includes 0): " + c.parameters;
  else
    c.reason = "not named: explains only " + percent_text(c.explained) + " % of " + ref.label +
               "'s excess misfit (at least " + format("%.0f", 100 * o_.explained_fraction) + " % needed); " +
               c.parameters;
  c.fit = std::move(m);
  return c;
}

void Workflow::run() {
  const auto t0 = Clock::now();
  out_.dataset = data_.name;
  out_.observations = data_.observations;
  out_.given = nominal_static_parameters(data_);
  out_.notes = data_.notes;
  out_.explained_multiple = o_.explained_multiple;
  for (const auto& o : data_.observations) out_.fitted += o.fitted ? 1 : 0;
  if (out_.fitted == 0) throw InputError("experiment", "no observation is fitted");
  for (const auto& s : static_parameters()) {
    if (s.uncertainty.kind == dynamics::Uncertainty::Kind::none) continue;
    dynamics::Uncertainty u = s.uncertainty;
    for (const auto& [name, text] : data_.uncertainty)
      if (name == s.name && !diagnose::parse_uncertainty(text, u))
        throw InputError(name, "uncertainty '" + text + "' is neither \"5%\" nor \"x3\"");
    nominal_.push_back(FreeParameter::nominal(s.name, out_.given.get(s.name), u));
  }
  say("diagnose: " + std::to_string(data_.observations.size()) + " static observations (" +
      std::to_string(out_.fitted) + " fitted); the amplifier as given");
  {
    const Problem p = problem(out_.given, {});
    LmResult r;
    r.at = evaluate(p, {});
    out_.before = finish(p, r, "as given", {});
  }
  say("  gap " + format("%.2f", out_.before.gap) + " uncertainties (" + std::to_string(out_.before.missing) +
      " points without a state)");
  out_.recalibrated = fit({}, nullptr);
  say("  recalibrated: gap " + format("%.2f", out_.recalibrated.gap) + " (" +
      std::to_string(out_.recalibrated.evaluations) + " evaluations)");

  std::vector<std::string> pool = o_.candidates.empty() ? added_static_effect_ids() : o_.candidates;
  for (const auto& id : pool)
    if (!find_static_effect(id) || find_static_effect(id)->nominal)
      throw InputError("candidates", "'" + id + "' is not a static effect (" + [] {
        std::string s;
        for (const auto& e : added_static_effect_ids()) s += (s.empty() ? "" : ", ") + e;
        return s;
      }() + ")");
  StaticFit reference = out_.recalibrated;
  while (static_cast<int>(out_.effects_added.size()) < o_.max_effects) {
    StaticRound round;
    round.reference = reference.label;
    for (const auto& id : pool) {
      if (std::count(reference.effects.begin(), reference.effects.end(), id)) continue;
      // Every candidate gets the full calibration (its parameters with the nominal ones): a static fit is
      // cheap, and a screening fit of the effect alone on top of the reference misses an effect the
      // recalibration has partly absorbed (a softer rubber standing in for air) when others are present too.
      std::vector<std::string> effects = reference.effects;
      effects.push_back(id);
      StaticFit m = fit(effects, &reference);
      StaticCandidate c = judge(id, std::move(m), reference);
      say("  candidate " + id + ": gap " + format("%.2f", c.fit.gap) + ", delta BIC " + bic_text(c.delta_bic) +
          (c.wins ? ": wins" : ": no"));
      round.candidates.push_back(std::move(c));
    }
    std::stable_sort(round.candidates.begin(), round.candidates.end(),
                     [](const StaticCandidate& a, const StaticCandidate& b) { return a.fit.bic < b.fit.bic; });
    const StaticCandidate* best = nullptr;
    for (const auto& c : round.candidates)
      if (c.wins) {
        best = &c;
        break;
      }
    if (best) {
      round.winner = best->id;
      round.alternatives = best->mimics;
      for (const auto& c : round.candidates)
        if (c.wins && c.id != best->id && c.fit.bic - best->fit.bic < o_.bic_margin)
          round.indistinguishable.push_back(c.id);
    }
    out_.rounds.push_back(std::move(round));
    if (!best) break;
    const StaticRound& r = out_.rounds.back();
    const StaticCandidate& w = *std::find_if(r.candidates.begin(), r.candidates.end(),
                                             [&](const StaticCandidate& c) { return c.id == r.winner; });
    out_.effects_added.push_back(w.id);
    reference = w.fit;
    if (reference.gap <= 1.1) break;
  }
  if (!out_.effects_added.empty()) {
    out_.verdict = "named";
    out_.missing_effect = out_.effects_added.front();
  } else if (out_.recalibrated.gap <= o_.explained_multiple) {
    out_.verdict = out_.missing_effect = "none";
  } else {
    out_.verdict = out_.missing_effect = "unexplained";
  }
  out_.final_model = reference;
  out_.wall_seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  say("  verdict: " + out_.verdict + (out_.effects_added.empty() ? "" : " (" + label_of(out_.effects_added) + ")") +
      ", gap " + format("%.2f", out_.before.gap) + " -> " + format("%.2f", out_.final_model.gap) + ", " +
      format("%.1f", out_.wall_seconds) + " s");
}

}  // namespace

dynamics::ParameterSet nominal_static_parameters(const StaticDataset& data) {
  dynamics::ParameterSet p;
  p.set("modulus_scale", 1.0);
  ReplenishmentShaft shaft;
  shaft.thread_pitch_mm = data.thread_pitch_mm;
  shaft.diameter_mm = data.shaft_diameter_mm;
  p.set("V_per_deg", shaft.volume_per_degree_mm3());
  return p;
}

StaticDiagnosis diagnose_static(const StaticDataset& data, const DiaphragmResponse& driver,
                                const DiaphragmResponse& driven, const StaticDiagnoseOptions& options) {
  if (options.threads < 1) throw InputError("threads", "must be >= 1");
  if (options.max_effects < 0) throw InputError("max_effects", "must be >= 0");
  StaticDiagnosis d;
  Workflow(data, driver, driven, options, d).run();
  return d;
}

}  // namespace diaphragm::calib
