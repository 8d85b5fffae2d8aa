#include "dynamics/diagnose/diagnose.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <numbers>
#include <set>
#include <stdexcept>

#include "common/error.hpp"
#include "common/format.hpp"
#include "dynamics/diagnose/localisation.hpp"
#include "dynamics/effects.hpp"

namespace diaphragm::diagnose {

namespace {

using Clock = std::chrono::steady_clock;
constexpr double kZ95 = 1.959964;  // two-sided 95 % of the normal distribution

// Search ranges: what is physical for the rig (and what a realistic hidden effect needs room for).
//   Ke up to 3 Kf; Cf on a log scale from 2e-3 mm/N (x1 - kp1 x2 then moves by ~0.2 % of x1: below any
//   realistic noise, and the chamber mode near 200 Hz still affordable to integrate) to a very soft chamber;
//   mf up to ten times m1; Fc up to three times the drive's force; x0 +-3 mm of RD stroke; Td up to 50 ms.
//   Per channel: its own delay as Td; a gain error within +-30 %; an offset up to 3 mm, 1 A or 20 N.
const std::vector<CandidateSearch>& searches() {
  static const std::vector<CandidateSearch> s = [] {
  std::vector<CandidateSearch> s = {
      {"back_emf", "Ke", 10, 0, 75, false, {1}},                   // smooth in Ke: one start
      {"fluid_compliance", "Cf", 0.01, 2e-3, 0.5, true, {0.02}},   // one start: each run is costly
      {"fluid_inertia", "mf", 0.05, 0, 2, false, {0.005}},         // smooth: one start
      {"coulomb_friction", "Fc", 1, 0, 20, false, {0.1, 2}},       // sticking makes it non-convex: two
      {"initial_volume", "x0", 0.1, -3, 3, false, {0}},            // linear in x0: one start
      {"sensor_delay", "Td", 1e-3, 0, 0.05, false, {1e-4, 5e-3}},  // phase wraps at large delays: two
  };
  for (const dynamics::SensorChannel& c : dynamics::sensor_channels()) {
    const std::string tag = c.tag, unit = c.unit;
    const double typical = unit == "mm" ? 0.01 : unit == "A" ? 0.01 : 0.1;
    const double limit = unit == "mm" ? 3 : unit == "A" ? 1 : 20;
    if (c.displacement) s.push_back({"sensor_delay_" + tag, "Td_" + tag, 1e-3, 0, 0.05, false, {1e-4, 5e-3}});
    s.push_back({"sensor_gain_" + tag, "g_" + tag, 0.01, -0.3, 0.3, false, {0}});        // linear: one start
    s.push_back({"sensor_offset_" + tag, "o_" + tag, typical, -limit, limit, false, {0}});  // linear: one start
  }
  return s;
  }();
  return s;
}

FreeParameter search_parameter(const CandidateSearch& s, double start) {
  return FreeParameter::search(s.parameter, s.typical, s.lo, s.hi, s.log, start);
}

double z_of(const FreeParameter& f, double theta) {
  return f.map == FreeParameter::Map::linear ? (theta - f.theta0) / f.scale : std::log(theta / f.theta0) / f.scale;
}

double wrap180(double d) {
  d = std::fmod(d, 360.0);
  if (d <= -180) d += 360;
  if (d > 180) d -= 360;
  return d;
}

}  // namespace

const std::vector<CandidateSearch>& candidate_searches() { return searches(); }

std::string label_of(const std::vector<std::string>& effects) {
  if (effects.empty()) return "recalibration";
  std::string s;
  for (const auto& e : effects) s += (s.empty() ? "" : " + ") + e;
  return s;
}

std::string bic_text(double v) { return std::abs(v) >= 1e4 ? format("%.2e", v) : format("%.1f", v); }

std::string percent_text(double f) {
  const double pc = 100 * std::clamp(f, -1.0, 1.0);
  return std::abs(pc) < 0.5 ? std::string("0") : format("%.0f", pc);
}

bool parse_uncertainty(const std::string& text, dynamics::Uncertainty& u) {
  std::string t;
  for (char c : text)
    if (c != ' ') t += c;
  char* end = nullptr;
  if (!t.empty() && (t[0] == 'x' || t.rfind("factor", 0) == 0)) {
    const std::string v = t.substr(t[0] == 'x' ? 1 : 6);
    const double f = std::strtod(v.c_str(), &end);
    if (v.empty() || end != v.c_str() + v.size() || !(f > 1) || !std::isfinite(f)) return false;
    u = {dynamics::Uncertainty::Kind::factor, f, "given"};
    return true;
  }
  const bool percent = !t.empty() && t.back() == '%';
  const std::string v = percent ? t.substr(0, t.size() - 1) : t;
  double r = std::strtod(v.c_str(), &end);
  if (v.empty() || end != v.c_str() + v.size() || !std::isfinite(r)) return false;
  if (percent) r /= 100;
  if (!(r > 0 && r < 1)) return false;
  u = {dynamics::Uncertainty::Kind::relative, r, "given"};
  return true;
}

const CandidateSearch* find_search(const std::string& parameter) {
  for (const auto& s : searches())
    if (s.parameter == parameter) return &s;
  return nullptr;
}

DiagnoseOptions::DiagnoseOptions() {
  // Tolerances of the calibration's runs: the objective's noise (~rtol relative) is then far below the
  // measurement's (noise floors of 0.1 % and more), and a run costs a few milliseconds.
  integrator.rtol = 1e-6;
  integrator.atol = 1e-8;
}

const SignalGap* ExperimentGap::signal(const std::string& name) const {
  for (const auto& s : signals)
    if (s.name == name) return &s;
  return nullptr;
}

GapReport gap_report(const std::vector<PreparedExperiment>& ex,
                     const std::vector<std::vector<std::vector<double>>>& model) {
  GapReport g;
  int n = 0;
  for (std::size_t e = 0; e < ex.size(); ++e) {
    const PreparedExperiment& x = ex[e];
    ExperimentGap eg;
    eg.id = x.data->id;
    eg.frequency_hz = x.periodic ? x.f : std::numeric_limits<double>::quiet_NaN();
    for (std::size_t c = 0; c < x.signals.size(); ++c) {
      const MeasuredSignal& s = x.signals[c];
      // Periodic: mean (x - s)^2 = mean (x - m)^2 + mean (m - s)^2 over whole periods (m, s orthogonal
      // series; exact for uniform sampling), the second from the coefficients. Transients: sample by sample.
      double ss = 0;
      if (x.periodic) {
        double d = std::pow(s.coef[0] - model[e][c][0], 2);
        for (std::size_t q = 1; q < s.coef.size(); ++q) d += 0.5 * std::pow(s.coef[q] - model[e][c][q], 2);
        ss = (s.residual_ms + d) * static_cast<double>(x.last - x.first);
      } else {
        const std::vector<double>& y = x.data->signals.at(s.name);
        for (std::size_t i = x.first; i < x.last; ++i) {
          const double r = y[i] - x.value(model[e][c], x.data->t[i]);
          ss += r * r;
        }
      }
      SignalGap sg;
      sg.name = s.name;
      sg.fitted = s.fitted;
      sg.gap = 100 * std::sqrt(ss / static_cast<double>(x.last - x.first)) / std::max(s.rms, 1e-300);
      sg.noise_floor = 100 * s.noise_floor();
      if (x.periodic) {
        const double Am = s.coef[1], Bm = s.coef[2], As = model[e][c][1], Bs = model[e][c][2];
        const double mm = std::hypot(Am, Bm), ms = std::hypot(As, Bs);
        sg.magnitude_error_db = mm > 0 && ms > 0 ? 20 * std::log10(ms / mm) : 0;
        // y = A cos + B sin = R sin(w t + phi), phi = atan2(A, B); error: model minus measurement.
        sg.phase_error_deg = wrap180((std::atan2(As, Bs) - std::atan2(Am, Bm)) * 180 / std::numbers::pi);
      }
      eg.signals.push_back(sg);
    }
    if (const SignalGap* s = eg.signal("x2_mm")) g.x2 += s->gap, g.noise_floor += s->noise_floor, ++n;
    g.experiments.push_back(std::move(eg));
  }
  if (n > 0) g.x2 /= n, g.noise_floor /= n;
  return g;
}

namespace {

// The workflow's state: the data, the given parameters, the options, and how each model is fitted.
class Workflow {
 public:
  Workflow(const Dataset& d, const dynamics::ParameterSet& given, const DiagnoseOptions& o, Diagnosis& out)
      : data_(d), given_(dynamics::canonical(given)), o_(o), out_(out) {}

  void run();

 private:
  void say(const std::string& s) const {
    if (o_.progress) o_.progress(s);
  }
  FitProblem problem(const std::vector<std::string>& effects, const std::vector<FreeParameter>& free) const;
  std::vector<FreeParameter> nominal_parameters() const;  // every nominal parameter a prior can move
  void identify(const std::vector<FreeParameter>& all);
  // Fits the given model plus `effects`; nominal parameters recal_, effect parameters searched; warm start.
  ModelFit fit_model(const std::vector<std::string>& effects, const ModelFit* warm);
  // The new effect's parameters alone, everything else held at the reference's values.
  ModelFit screen(const std::string& id, const ModelFit& ref);
  void finish(ModelFit& m, const FitProblem& p) const;
  Candidate judge(const std::string& id, ModelFit m, const ModelFit& ref) const;
  // The phases of run(), in order.
  void prepare_experiments();
  void find_given_effects();
  void simulate_as_given();
  void recalibrate();
  std::vector<std::string> candidate_pool() const;
  ModelFit add_effects(const std::vector<std::string>& pool);
  void find_worst_signal();
  void decide_verdict();
  // The parts of add_effects().
  Candidate try_candidate(const std::string& id, const std::vector<std::string>& model_effects,
                          const ModelFit& reference);
  Round try_round(const std::vector<std::string>& pool, const std::vector<std::string>& model_effects,
                  const ModelFit& reference);
  const Candidate* pick_winner(Round& round) const;
  bool within_noise(const ModelFit& m) const;

  const Dataset& data_;
  dynamics::ParameterSet given_;
  const DiagnoseOptions& o_;
  Diagnosis& out_;
  std::vector<FreeParameter> recal_;        // the nominal parameters recalibrated
  std::vector<std::string> given_effects_;  // added effects the given file already holds
  long residuals_ = 0;
};

FitProblem Workflow::problem(const std::vector<std::string>& effects, const std::vector<FreeParameter>& free) const {
  FitProblem p;
  p.experiments = &out_.experiments;
  p.base = given_;
  for (const auto& e : effects) p.base = dynamics::with_effect(p.base, e);
  p.free = free;
  p.integrator = o_.integrator;
  p.threads = o_.threads;
  return p;
}

std::vector<FreeParameter> Workflow::nominal_parameters() const {
  std::vector<FreeParameter> v;
  for (const auto& s : dynamics::parameter_catalogue()) {
    if (!dynamics::find_effect(s.effect)->paper || !given_.has(s.name)) continue;
    dynamics::Uncertainty u = s.uncertainty;
    if (auto it = o_.uncertainty.find(s.name); it != o_.uncertainty.end()) u = it->second;
    const double value = given_.get(s.name);
    if (u.kind == dynamics::Uncertainty::Kind::none || !(u.value > 0) || value == 0) continue;
    if (u.kind == dynamics::Uncertainty::Kind::factor && !(u.value > 1)) continue;
    if (u.kind == dynamics::Uncertainty::Kind::relative && !(u.value < 1)) continue;
    v.push_back(FreeParameter::nominal(s.name, value, u));
  }
  return v;
}

void Workflow::identify(const std::vector<FreeParameter>& all) {
  const FitProblem p = problem(given_effects_, all);
  const Evaluation e = evaluate(p, std::vector<double>(all.size(), 0.0), true, &out_.timing);
  if (!e.ok) throw std::runtime_error("the model as given cannot be simulated: " + e.error);
  const Eigen::Index n = static_cast<Eigen::Index>(all.size());
  Eigen::MatrixXd F = e.J.transpose() * e.J;
  Eigen::MatrixXd P = F;
  for (Eigen::Index i = 0; i < n; ++i) P(i, i) += 1 / (all[i].prior_sigma * all[i].prior_sigma);
  const Eigen::MatrixXd S = P.completeOrthogonalDecomposition().pseudoInverse();
  for (Eigen::Index i = 0; i < n; ++i) {
    Identifiability id;
    id.name = all[i].name;
    id.information = F(i, i);
    id.posterior_ratio = std::sqrt(std::max(0.0, S(i, i))) / all[i].prior_sigma;
    // Recalibrated: the full uncertainty range (z = +-1) moves the chi-square by more than 1, or named.
    id.recalibrated = o_.recalibrate.empty()
                          ? F(i, i) >= 1
                          : std::find(o_.recalibrate.begin(), o_.recalibrate.end(), id.name) != o_.recalibrate.end();
    if (id.recalibrated) recal_.push_back(all[i]);
    out_.identifiability.push_back(id);
  }
  for (const auto& name : o_.recalibrate)
    if (std::none_of(all.begin(), all.end(), [&](const FreeParameter& f) { return f.name == name; }))
      throw InputError("recalibrate", "'" + name + "' is not a nominal parameter with an uncertainty");
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < i; ++j) {
      const double rho = S(i, j) / std::sqrt(S(i, i) * S(j, j));
      if (std::abs(rho) > 0.9 && out_.identifiability[i].recalibrated && out_.identifiability[j].recalibrated)
        out_.correlations.push_back(all[j].name + " and " + all[i].name +
                                    " are not separated by the data (posterior "
                                    "correlation " +
                                    format("%.2f", rho) + "): their uncertainties decide the split");
    }
}

void Workflow::finish(ModelFit& m, const FitProblem& p) const {
  const FitResult& r = m.fit;
  m.chi2 = r.at.chi2;
  m.prior = r.at.prior;
  m.k = static_cast<int>(p.free.size());
  m.bic = m.chi2 + m.prior + m.k * std::log(static_cast<double>(std::max<long>(out_.samples, 2)));
  m.gap = gap_report(out_.experiments, r.at.model);
  for (std::size_t i = 0; i < p.free.size(); ++i) {
    const FreeParameter& f = p.free[i];
    const dynamics::ParameterSpec* s = dynamics::find_parameter(f.name);
    Estimate e;
    e.name = f.name;
    e.unit = s ? s->unit : "";
    e.value = f.theta(r.z[i]);
    e.sigma = r.sigma_theta[i];
    e.lo = e.value - kZ95 * e.sigma;
    e.hi = e.value + kZ95 * e.sigma;
    e.nominal = given_.has(f.name) ? given_.get(f.name) : 0;
    e.prior_sigma = f.prior_sigma > 0 ? f.prior_sigma * std::abs(f.dtheta_dz(0)) : 0;
    const double span = f.hi - f.lo;
    e.at_bound = r.z[i] <= f.lo + 1e-6 * span || r.z[i] >= f.hi - 1e-6 * span;
    m.estimates.push_back(e);
  }
}

ModelFit Workflow::fit_model(const std::vector<std::string>& effects, const ModelFit* warm) {
  std::vector<FreeParameter> free = recal_;
  // Start the nominal ones where the warm model ended.
  auto warm_value = [&](const std::string& name, double& theta) {
    if (!warm) return false;
    for (const auto& e : warm->estimates)
      if (e.name == name) return theta = e.value, true;
    return false;
  };
  for (auto& f : free) {
    double th;
    if (warm_value(f.name, th)) f.start = std::min(std::max(z_of(f, th), f.lo), f.hi);
  }
  // Effect parameters: from the warm model or the given file, else each of the search's starts.
  std::vector<std::vector<double>> alternatives;  // per new parameter, its other starts (z)
  std::vector<std::size_t> new_index;
  for (const auto& id : effects)
    for (const auto& name : dynamics::find_effect(id)->parameters) {
      const CandidateSearch* s = find_search(name);
      if (!s) throw std::logic_error("no search range for " + name);
      double th;
      if (warm_value(name, th) || (std::count(given_effects_.begin(), given_effects_.end(), id) && given_.has(name) &&
                                   (th = given_.get(name), true))) {
        free.push_back(search_parameter(*s, th));
      } else {
        free.push_back(search_parameter(*s, s->starts.front()));
        std::vector<double> others;
        for (std::size_t k = 1; k < s->starts.size(); ++k) others.push_back(search_parameter(*s, s->starts[k]).start);
        alternatives.push_back(others);
        new_index.push_back(free.size() - 1);
      }
    }
  FitProblem p = problem(effects, free);
  std::vector<std::vector<double>> extra;
  for (std::size_t a = 0; a < alternatives.size(); ++a)
    for (double z : alternatives[a]) {
      std::vector<double> s;
      for (const auto& f : free) s.push_back(f.start);
      s[new_index[a]] = z;
      extra.push_back(s);
    }
  ModelFit m;
  m.label = label_of(effects);
  m.effects = effects;
  m.fit = fit(p, extra, &out_.timing);
  if (!m.fit.ok) throw std::runtime_error(m.label + ": calibration failed: " + m.fit.status);
  finish(m, p);
  return m;
}

ModelFit Workflow::screen(const std::string& id, const ModelFit& ref) {
  std::vector<FreeParameter> free;
  std::vector<std::vector<double>> extra;
  for (const auto& name : dynamics::find_effect(id)->parameters) {
    const CandidateSearch* s = find_search(name);
    free.push_back(search_parameter(*s, s->starts.front()));
    for (std::size_t k = 1; k < s->starts.size(); ++k) {
      std::vector<double> z;
      for (const auto& f : free) z.push_back(f.start);
      z.back() = search_parameter(*s, s->starts[k]).start;
      extra.push_back(z);
    }
  }
  FitProblem p;
  p.experiments = &out_.experiments;
  p.base = dynamics::with_effect(ref.fit.params, id);
  p.free = free;
  p.integrator = o_.integrator;
  p.threads = o_.threads;
  ModelFit m;
  m.label = id + " (screening)";
  m.effects = ref.effects;
  m.effects.push_back(id);
  m.fit = fit(p, extra, &out_.timing);
  if (!m.fit.ok) throw std::runtime_error(m.label + ": calibration failed: " + m.fit.status);
  finish(m, p);
  // As a model it holds the reference's free parameters too: its prior and its parameter count.
  m.prior = ref.prior;
  m.k = ref.k + static_cast<int>(free.size());
  m.bic = m.chi2 + m.prior + m.k * std::log(static_cast<double>(std::max<long>(out_.samples, 2)));
  return m;
}

// Per fitted signal: its gap over its noise floor, both averaged over the experiments.
std::vector<std::pair<std::string, double>> gap_ratios(const GapReport& g) {
  std::vector<std::pair<std::string, double>> out;
  for (const std::string& name : signal_names()) {
    double gap = 0, floor = 0;
    int n = 0;
    for (const auto& e : g.experiments)
      if (const SignalGap* s = e.signal(name); s && s->fitted) gap += s->gap, floor += s->noise_floor, ++n;
    if (n > 0 && floor > 0) out.emplace_back(name, gap / floor);
  }
  return out;
}

Candidate Workflow::judge(const std::string& id, ModelFit m, const ModelFit& ref) const {
  Candidate c;
  c.id = id;
  c.delta_bic = ref.bic - m.bic;
  const double expected = static_cast<double>(residuals_);  // chi-square of a model that fits to the noise
  const double excess = ref.chi2 + ref.prior - expected;
  c.explained = excess > 0 ? (ref.chi2 + ref.prior - m.chi2 - m.prior) / excess : 0;
  c.identifiable = true;
  std::string params;
  for (const auto& name : dynamics::find_effect(id)->parameters)
    for (const auto& e : m.estimates)
      if (e.name == name) {
        c.identifiable = c.identifiable && (e.lo > 0 || e.hi < 0);
        params += (params.empty() ? "" : ", ") + name + " = " + format("%.4g", e.value) + " [" + format("%.4g", e.lo) +
                  ", " + format("%.4g", e.hi) + "] " + e.unit;
      }
  // Strong correlations of the effect's parameter with nominal ones: the priors decide between them.
  const auto& cov = m.fit.covariance;
  const std::size_t n = m.estimates.size();
  for (const auto& name : dynamics::find_effect(id)->parameters)
    for (std::size_t i = 0; i < n; ++i)
      if (m.estimates[i].name == name)
        for (std::size_t j = 0; j < n; ++j) {
          if (j == i || m.estimates[j].prior_sigma == 0) continue;
          const double rho = cov(i, j) / std::sqrt(cov(i, i) * cov(j, j));
          if (std::abs(rho) > 0.95) c.mimics.push_back(m.estimates[j].name + " (correlation " + format("%.2f", rho) + ")");
          if (std::abs(rho) > 0.9)
            c.notes.push_back(name + " and " + m.estimates[j].name + " correlate (" + format("%.2f", rho) +
                              "): the data alone do not separate them; " + m.estimates[j].name + "'s uncertainty does");
        }
  // A misfit worth explaining shows in the gaps: some fitted signal more than 10 % above its noise floor.
  bool visible = false;
  for (const auto& [name, ratio] : gap_ratios(ref.gap)) visible = visible || ratio > 1.1;
  c.parameters = params;
  c.wins = c.delta_bic >= o_.bic_margin && c.explained >= o_.explained_fraction && c.identifiable && visible;
  if (c.wins)
    c.reason = "named: BIC " + bic_text(c.delta_bic) + " below " + ref.label + ", explains " +
               percent_text(c.explained) + " % of its excess misfit, " + params;
  else if (c.delta_bic < o_.bic_margin)
    c.reason = "not named: BIC " +
               (c.delta_bic >= 0 ? bic_text(c.delta_bic) + " below" : bic_text(-c.delta_bic) + " above") +
               " " + ref.label + " (a clear margin is " + format("%.0f", o_.bic_margin) + "); " + params;
  else if (!visible)
    c.reason = "not named: " + ref.label + " already fits every signal to within 10 % of its noise floor; " + params;
  else if (!c.identifiable)
    c.reason = "not named: its parameter is not identifiable (the 95 % interval includes 0): " + params;
  else
    c.reason = "not named: explains only " + percent_text(c.explained) + " % of " + ref.label +
               "'s excess misfit (at least " + format("%.0f", 100 * o_.explained_fraction) + " % needed); " + params;
  c.model = std::move(m);
  return c;
}

// The experiments prepared for comparison, with their notes; the fitted signals' samples and residuals counted.
void Workflow::prepare_experiments() {
  out_.dataset = data_.name;
  out_.given = given_;
  out_.notes = data_.notes;
  for (const auto& e : data_.experiments) {
    out_.experiments.push_back(prepare(e, o_.prepare));
    for (const auto& n : e.notes) out_.notes.push_back(e.id + ": " + n);
    out_.notes.push_back(e.id + ": " + out_.experiments.back().drive_note);
  }
  for (const auto& x : out_.experiments)
    for (const auto& s : x.signals)
      if (s.fitted) {
        out_.samples += s.samples;
        residuals_ += static_cast<long>(s.coef.size());
        if (s.sigma_used > s.sigma)
          out_.notes.push_back(x.data->id + ": " + s.name + " is nearly noise-free (" +
                               format("%.2g", 100 * s.noise_floor()) + " %); weighted as if its noise were " +
                               format("%.2g", 100 * s.sigma_used / s.rms) +
                               " % of its RMS (the model's numerical accuracy)");
      }
}

// The added effects the given file already holds (some of their parameters are in it).
void Workflow::find_given_effects() {
  for (const std::string& id : dynamics::added_effect_ids()) {
    const dynamics::Effect* e = dynamics::find_effect(id);
    if (std::any_of(e->parameters.begin(), e->parameters.end(), [&](const std::string& n) { return given_.has(n); }))
      given_effects_.push_back(id);
  }
}

// 1. The model as given: its gaps and where it disagrees.
void Workflow::simulate_as_given() {
  say("diagnose: " + std::to_string(out_.experiments.size()) + " experiments, " + std::to_string(out_.samples) +
      " samples; simulating the model as given");
  {
    const std::vector<FreeParameter> none;
    const Evaluation e = evaluate(problem(given_effects_, none), {}, false, &out_.timing);
    if (!e.ok) throw std::runtime_error("the model as given cannot be simulated: " + e.error);
    out_.model_before = e.model;
    out_.before = gap_report(out_.experiments, e.model);
  }
  out_.findings_before = localise(out_.experiments, out_.before, out_.model_before);
  say("  gap " + format("%.2f", out_.before.x2) + " % (noise floor " + format("%.2f", out_.before.noise_floor) + " %)");
}

// 4. Recalibration of what the data identify: the parameters chosen, fitted, the remaining gaps localised.
void Workflow::recalibrate() {
  identify(nominal_parameters());
  std::string names;
  for (const auto& f : recal_) names += (names.empty() ? "" : " ") + f.name;
  say("  recalibrating " + names);
  const auto tr = Clock::now();
  out_.recalibrated = fit_model(given_effects_, nullptr);
  say("  (" + format("%.1f", std::chrono::duration<double>(Clock::now() - tr).count()) + " s, " +
      std::to_string(out_.recalibrated.fit.evaluations) + " evaluations)");
  out_.model_recalibrated = out_.recalibrated.fit.at.model;
  out_.findings_recalibrated = localise(out_.experiments, out_.recalibrated.gap, out_.model_recalibrated);
  say("  recalibrated: gap " + format("%.2f", out_.recalibrated.gap.x2) + " %, " + out_.recalibrated.fit.status + ", " +
      std::to_string(out_.recalibrated.fit.iterations) + " iterations");
}

// The effects to try: those asked for, else every added one the fitted signals can show.
std::vector<std::string> Workflow::candidate_pool() const {
  // A channel's own sensor effects only for the channels fitted (the common delay: when a displacement is).
  std::set<std::string> fitted;
  for (const auto& x : out_.experiments)
    for (const auto& s : x.signals)
      if (s.fitted) fitted.insert(s.name);
  auto measured = [&](const dynamics::Effect& e) {
    if (!e.measurement) return true;
    if (!e.channel.empty()) return fitted.count(e.channel) > 0;
    return fitted.count("x1_mm") + fitted.count("x2_mm") > 0;
  };
  std::vector<std::string> pool;
  for (const auto& id : o_.candidates.empty() ? dynamics::added_effect_ids() : o_.candidates) {
    const dynamics::Effect* e = dynamics::find_effect(id);
    if (!e || e->paper) throw InputError("candidates", "'" + id + "' is not an added effect");
    if (measured(*e)) pool.push_back(id);
    else if (!o_.candidates.empty())
      throw InputError("candidates", "'" + id + "' belongs to " + (e->channel.empty() ? "the displacements" : e->channel) +
                                         ", which no experiment fits");
  }
  return pool;
}

// One candidate added to the model: screened alone, calibrated in full when that promises enough, judged.
Candidate Workflow::try_candidate(const std::string& id, const std::vector<std::string>& model_effects,
                                  const ModelFit& reference) {
  std::vector<std::string> effects = model_effects;
  effects.push_back(id);
  say("  candidate " + label_of(effects) + " ...");
  const auto tc = Clock::now();
  ModelFit m = screen(id, reference);
  // The effect switched off is the reference itself: a fit that ends above it gained nothing.
  const double improvement = std::max(0.0, reference.chi2 - m.chi2);
  const double excess = reference.chi2 + reference.prior - static_cast<double>(residuals_);
  const bool promising = improvement >= std::max(2.0, o_.screen_fraction * excess);
  if (promising) m = fit_model(effects, &reference);
  const double seconds = std::chrono::duration<double>(Clock::now() - tc).count();
  Candidate c = judge(id, std::move(m), reference);
  c.screen_improvement = improvement;
  if (!promising) {
    c.screened_out = true;
    c.wins = false;
    c.reason = "not named: alone it lowers the chi-square by only " + format("%.3g", improvement) +
               " (a full calibration needs at least " + format("%.3g", std::max(2.0, o_.screen_fraction * excess)) +
               "); " + c.parameters;
  }
  say("    gap " + format("%.2f", c.model.gap.x2) + " %, delta BIC " + bic_text(c.delta_bic) + ": " +
      (c.wins ? "wins" : "no") + " (" + format("%.1f", seconds) + " s, " + std::to_string(c.model.fit.iterations) +
      " iterations, " + std::to_string(c.model.fit.evaluations) + " evaluations)");
  return c;
}

// A round: each effect of the pool the model does not hold yet, tried against the reference; ranked by BIC.
Round Workflow::try_round(const std::vector<std::string>& pool, const std::vector<std::string>& model_effects,
                          const ModelFit& reference) {
  Round round;
  round.reference = reference.label;
  for (const auto& id : pool) {
    if (std::count(model_effects.begin(), model_effects.end(), id)) continue;
    round.candidates.push_back(try_candidate(id, model_effects, reference));
  }
  std::sort(round.candidates.begin(), round.candidates.end(),
            [](const Candidate& a, const Candidate& b) { return a.model.bic < b.model.bic; });
  return round;
}

// The round's best winner (nullptr when none wins), with the other winners it cannot be told from and its
// look-alikes among the nominal parameters written into the round.
const Candidate* Workflow::pick_winner(Round& round) const {
  const Candidate* best = nullptr;
  for (const auto& c : round.candidates)
    if (c.wins) {
      best = &c;
      break;
    }
  if (best) {
    round.winner = best->id;
    for (const auto& c : round.candidates)
      if (c.wins && c.id != best->id && c.model.bic - best->model.bic < o_.bic_margin)
        round.indistinguishable.push_back(c.id);
    round.alternatives = best->mimics;
  }
  return best;
}

// True when what the model leaves is within the noise: no gap 10 % above its floor, or an excess below
// 3 sqrt(2 n).
bool Workflow::within_noise(const ModelFit& m) const {
  const double excess = m.chi2 + m.prior - static_cast<double>(residuals_);
  bool visible = false;
  for (const auto& [name, ratio] : gap_ratios(m.gap)) visible = visible || ratio > 1.1;
  return !visible || excess < 3 * std::sqrt(2.0 * static_cast<double>(residuals_));
}

// 3, 5. Candidates, rounds while one wins and misfit is left; returns the last accepted model.
ModelFit Workflow::add_effects(const std::vector<std::string>& pool) {
  std::vector<std::string> model_effects = given_effects_;
  ModelFit reference = out_.recalibrated;
  while (static_cast<int>(out_.effects_added.size()) < o_.max_effects) {
    Round round = try_round(pool, model_effects, reference);
    const Candidate* best = pick_winner(round);
    out_.rounds.push_back(round);
    if (!best) break;
    const Candidate& w = out_.rounds.back().candidates[static_cast<std::size_t>(best - round.candidates.data())];
    out_.effects_added.push_back(w.id);
    model_effects.push_back(w.id);
    reference = w.model;
    if (within_noise(reference)) break;
  }
  return reference;
}

// The recalibrated model's worst fitted signal: its gap over its noise floor, averaged over the experiments.
void Workflow::find_worst_signal() {
  // Against the noise floor, but never one below 0.1 % of the signal: two simulators of one model (another
  // integrator, its tolerances, the sampling) differ by about that, so a smaller gap is no evidence (data
  // without noise have a floor near 0).
  constexpr double kNumericalFloor = 0.1;  // percent
  for (const std::string& name : signal_names()) {
    double gap = 0, floor = 0;
    int n = 0;
    for (const auto& e : out_.recalibrated.gap.experiments)
      if (const SignalGap* sg = e.signal(name); sg && sg->fitted) gap += sg->gap, floor += sg->noise_floor, ++n;
    if (n == 0) continue;
    const double ratio = gap / std::max(floor, n * kNumericalFloor);
    if (ratio > out_.worst_ratio) out_.worst_ratio = ratio, out_.worst_signal = name;
  }
}

// The verdict: "named" (effects added), "none" (the recalibrated model within the noise) or "unexplained".
void Workflow::decide_verdict() {
  if (!out_.effects_added.empty()) {
    out_.verdict = "named";
    out_.missing_effect = out_.effects_added.front();
  } else if (out_.worst_ratio <= o_.explained_multiple) {
    out_.verdict = out_.missing_effect = "none";
  } else {
    // No candidate is named, and the recalibrated model is not within the noise: never "explained".
    out_.verdict = out_.missing_effect = "unexplained";
  }
}

void Workflow::run() {
  const auto t0 = Clock::now();
  prepare_experiments();
  find_given_effects();
  simulate_as_given();
  recalibrate();
  const ModelFit reference = add_effects(candidate_pool());
  out_.explained_multiple = o_.explained_multiple;
  find_worst_signal();
  decide_verdict();
  out_.final_model = reference;
  out_.model_after = reference.fit.at.model;
  out_.updated = dynamics::canonical(reference.fit.params);
  out_.wall_seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  say("  verdict: " + out_.missing_effect + ", gap " + format("%.2f", out_.before.x2) + " % -> " +
      format("%.2f", out_.final_model.gap.x2) + " % (noise floor " + format("%.2f", out_.before.noise_floor) + " %), " +
      format("%.1f", out_.wall_seconds) + " s");
}

}  // namespace

bool Estimate::determined() const {
  if (at_bound || !(sigma > 0) || !std::isfinite(sigma)) return false;
  if (prior_sigma > 0) return sigma < prior_sigma;
  return 2 * 1.959964 * sigma < std::abs(value);
}

Diagnosis diagnose(const Dataset& data, const dynamics::ParameterSet& given, const DiagnoseOptions& options) {
  dynamics::validate(given);
  if (options.threads < 1) throw InputError("threads", "must be >= 1");
  Diagnosis d;
  Workflow(data, given, options, d).run();
  return d;
}

}  // namespace diaphragm::diagnose
