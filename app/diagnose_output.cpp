// Files of `diaphragm diagnose` (diagnose_output.hpp).
#include "app/diagnose_output.hpp"
#include "app/valid_stroke.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>
#include <tuple>

#include "common/atomic_file.hpp"
#include "common/format.hpp"
#include "common/plot.hpp"
#include "dynamics/effects.hpp"
#include "dynamics/parameter_file.hpp"

namespace diaphragm::app {

namespace {

using diagnose::bic_text;
// The fraction of the misfit a candidate explains: 0..100 %, never "-0 %".
std::string explained_text(double f) { return diagnose::percent_text(f) + " %"; }
// A 95 % interval a reader can use: in the unit and as a percentage of the value, or why there is none.
std::string interval_text(const diagnose::Estimate& e) {
  if (e.at_bound) return "not determined (at its bound)";
  if (!e.determined()) return "not determined by the data";
  const double half = 0.5 * (e.hi - e.lo);
  std::string t = "+-" + format("%.2g", half);
  if (e.value != 0) t += " (" + format("%.2g", 100 * half / std::abs(e.value)) + " %)";
  return t;
}


namespace fs = std::filesystem;
using diagnose::Diagnosis;
using diagnose::PreparedExperiment;
using Coefs = std::vector<std::vector<std::vector<double>>>;

constexpr double kPi = std::numbers::pi;

std::string pct(double x) { return format("%.2f", x) + " %"; }


nlohmann::ordered_json estimate_json(const diagnose::Estimate& e) {
  nlohmann::ordered_json j;
  j["name"] = e.name;
  j["unit"] = e.unit;
  j["value"] = round_to(e.value, 8);
  j["sigma"] = round_to(e.sigma, 4);
  j["ci95"] = {round_to(e.lo, 6), round_to(e.hi, 6)};
  j["at_bound"] = e.at_bound;
  j["determined"] = e.determined();
  if (e.prior_sigma > 0) {
    j["given"] = e.nominal;
    j["prior_sigma"] = round_to(e.prior_sigma, 4);
  }
  return j;
}

nlohmann::ordered_json gap_json(const diagnose::GapReport& g) {
  nlohmann::ordered_json a = nlohmann::ordered_json::array();
  for (const auto& e : g.experiments) {
    nlohmann::ordered_json x;
    x["id"] = e.id;
    if (e.frequency_hz == e.frequency_hz) x["frequency_hz"] = e.frequency_hz;
    nlohmann::ordered_json s = nlohmann::ordered_json::object();
    for (const auto& sg : e.signals) {
      nlohmann::ordered_json v;
      v["gap_pct"] = round_to(sg.gap, 5);
      v["noise_floor_pct"] = round_to(sg.noise_floor, 5);
      if (e.frequency_hz == e.frequency_hz) {
        v["magnitude_error_db"] = round_to(sg.magnitude_error_db, 5);
        v["phase_error_deg"] = round_to(sg.phase_error_deg, 5);
      }
      v["fitted"] = sg.fitted;
      s[sg.name] = v;
    }
    x["signals"] = s;
    a.push_back(x);
  }
  return a;
}

nlohmann::ordered_json candidate_json(const diagnose::Candidate& c, int round) {
  nlohmann::ordered_json j;
  j["id"] = c.id;
  j["round"] = round;
  nlohmann::ordered_json ps = nlohmann::ordered_json::array();
  for (const auto& name : dynamics::find_effect(c.id)->parameters)
    for (const auto& e : c.model.estimates)
      if (e.name == name) ps.push_back(estimate_json(e));
  j["parameters"] = ps;
  j["gap"] = round_to(c.model.gap.x2, 5);
  j["bic"] = round_to(c.model.bic, 8);
  j["delta_bic"] = round_to(c.delta_bic, 6);
  j["explained"] = round_to(c.explained, 4);
  j["identifiable"] = c.identifiable;
  j["screened_out"] = c.screened_out;
  j["named"] = c.wins;
  j["verdict"] = c.reason;
  if (!c.notes.empty()) j["notes"] = c.notes;
  j["calibration"] = c.model.fit.status + ", " + std::to_string(c.model.fit.iterations) + " iterations";
  return j;
}

// Measured and model fundamentals of a signal against the drive's: gain (unit/V) and phase (deg).
struct Fundamental {
  double gain = 0, phase = 0;
};
Fundamental fundamental(const PreparedExperiment& e, const std::vector<double>& coef) {
  const std::vector<double> u = diagnose::fourier_fit(e.data->t, e.data->U, e.f, 1, e.first, e.last);
  const double U = std::hypot(u[1], u[2]), X = std::hypot(coef[1], coef[2]);
  double ph = (std::atan2(coef[1], coef[2]) - std::atan2(u[1], u[2])) * 180 / kPi;
  while (ph > 30) ph -= 360;  // displacement lags the drive: keep it on (-330, 30]
  while (ph <= -330) ph += 360;
  return {U > 0 ? X / U : 0, ph};
}

std::vector<std::size_t> periodic_order(const Diagnosis& d) {
  std::vector<std::size_t> order;
  for (std::size_t i = 0; i < d.experiments.size(); ++i)
    if (d.experiments[i].periodic) order.push_back(i);
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return d.experiments[a].f < d.experiments[b].f; });
  return order;
}

int signal_index(const PreparedExperiment& e, const std::string& name) {
  for (std::size_t c = 0; c < e.signals.size(); ++c)
    if (e.signals[c].name == name) return static_cast<int>(c);
  return -1;
}

// Bode panels (gain, phase) of one signal: measured and the three models.
std::vector<plot::Panel> bode_panels(const Diagnosis& d, const std::string& signal, const std::string& what,
                                     const std::string& unit) {
  plot::Panel g, p;
  g.title = what + ": fundamental against the drive";
  g.x = {"frequency (Hz)", true, {}};
  g.y = {"gain (" + unit + "/V)", false, {}};
  p.x = g.x;
  p.y = {"phase (deg)", false, {}};
  g.legend = p.legend = plot::LegendPosition::bottom_left;
  const std::vector<std::size_t> order = periodic_order(d);
  struct Line {
    const char* label;
    const Coefs* coefs;
    plot::Dash dash;
    int color;
  };
  const Line lines[] = {{"model as given", &d.model_before, plot::Dash::dotted, 1},
                        {"recalibrated", &d.model_recalibrated, plot::Dash::dashed, 2},
                        {"with the effect(s) added", &d.model_after, plot::Dash::solid, 3}};
  plot::Series mg, mp;
  mg.label = mp.label = "measured";
  mg.style = mp.style = plot::Style::markers;
  mg.color = mp.color = 0;
  mg.marker_size = mp.marker_size = 1.4;
  for (std::size_t i : order) {
    const int c = signal_index(d.experiments[i], signal);
    if (c < 0) continue;
    const Fundamental f = fundamental(d.experiments[i], d.experiments[i].signals[c].coef);
    mg.x.push_back(d.experiments[i].f), mg.y.push_back(f.gain);
    mp.x.push_back(d.experiments[i].f), mp.y.push_back(f.phase);
  }
  if (mg.x.empty()) return {};
  for (const Line& l : lines) {
    if (l.coefs == &d.model_after && d.effects_added.empty()) continue;
    plot::Series sg, sp;
    sg.label = sp.label = l.label;
    sg.style = sp.style = plot::Style::line_markers;
    sg.dash = sp.dash = l.dash;
    sg.color = sp.color = l.color;
    sg.marker = sp.marker = plot::Marker::cross;
    for (std::size_t i : order) {
      const int c = signal_index(d.experiments[i], signal);
      if (c < 0) continue;
      const Fundamental f = fundamental(d.experiments[i], (*l.coefs)[i][static_cast<std::size_t>(c)]);
      sg.x.push_back(d.experiments[i].f), sg.y.push_back(f.gain);
      sp.x.push_back(d.experiments[i].f), sp.y.push_back(f.phase);
    }
    g.series.push_back(sg);
    p.series.push_back(sp);
  }
  g.series.insert(g.series.begin(), mg);
  p.series.insert(p.series.begin(), mp);
  p.legend = plot::LegendPosition::none;
  return {g, p};
}

plot::Panel gap_panel(const Diagnosis& d) {
  plot::Panel p;
  p.title = "gap of x2 per experiment";
  const bool periodic = !periodic_order(d).empty();
  p.x = {periodic ? "frequency (Hz)" : "experiment", periodic, {}};
  p.y = {"RMS residual / RMS signal (%)", true, {}};
  p.legend = plot::LegendPosition::top_left;
  struct Line {
    const char* label;
    const diagnose::GapReport* g;
    int color;
    plot::Dash dash;
  };
  const Line lines[] = {{"model as given", &d.before, 1, plot::Dash::dotted},
                        {"recalibrated", &d.recalibrated.gap, 2, plot::Dash::dashed},
                        {"with the effect(s) added", &d.final_model.gap, 3, plot::Dash::solid}};
  std::vector<std::size_t> order = periodic_order(d);
  if (!periodic)
    for (std::size_t i = 0; i < d.experiments.size(); ++i) order.push_back(i);
  auto x_of = [&](std::size_t i, std::size_t k) { return periodic ? d.experiments[i].f : static_cast<double>(k + 1); };
  for (const Line& l : lines) {
    if (l.g == &d.final_model.gap && d.effects_added.empty()) continue;
    plot::Series s;
    s.label = l.label;
    s.style = plot::Style::line_markers;
    s.color = l.color;
    s.dash = l.dash;
    for (std::size_t k = 0; k < order.size(); ++k)
      if (const auto* sg = l.g->experiments[order[k]].signal("x2_mm"))
        s.x.push_back(x_of(order[k], k)), s.y.push_back(sg->gap);
    p.series.push_back(s);
  }
  plot::Series floor;
  floor.label = "noise floor (the data's own)";
  floor.style = plot::Style::line;
  floor.color = 7;
  floor.dash = plot::Dash::dashed;
  for (std::size_t k = 0; k < order.size(); ++k)
    if (const auto* sg = d.before.experiments[order[k]].signal("x2_mm"))
      floor.x.push_back(x_of(order[k], k)), floor.y.push_back(sg->noise_floor);
  p.series.push_back(floor);
  // Headroom above the data (log axis) so that the legend at the top left hides none of it.
  double lo = HUGE_VAL, hi = 0;
  for (const auto& s : p.series)
    for (double y : s.y)
      if (y > 0) lo = std::min(lo, y), hi = std::max(hi, y);
  if (hi > 0) p.y.range = std::pair{lo / 1.5, hi * std::pow(hi / lo, 0.8) * 1.5};
  return p;
}

// One period (or the record) of one experiment: the measured samples and the models, and the residuals.
plot::Figure traces_figure(const Diagnosis& d, std::size_t i) {
  const PreparedExperiment& e = d.experiments[i];
  plot::Figure f;
  f.title = e.data->id + (e.periodic ? ": one period (" + num(e.periods) + " analysed, folded)" : ": the record");
  f.columns = 2;
  for (const std::string name : {"x2_mm", "I_A", "x1_mm"}) {
    const int c = signal_index(e, name);
    if (c < 0) continue;
    const auto& y = e.data->signals.at(name);
    const double t0 = e.window_start;
    auto phase = [&](double t) { return e.periodic ? std::fmod(t - t0, e.T) : t; };
    // Measured samples, at most ~600 shown.
    const std::size_t n = e.last - e.first, stride = std::max<std::size_t>(1, n / 600);
    plot::Series meas, rb, ra;
    meas.label = "measured";
    meas.style = rb.style = ra.style = plot::Style::markers;
    meas.color = 0;
    meas.marker_size = rb.marker_size = ra.marker_size = 0.5;
    rb.label = "as given";
    rb.color = 1;
    ra.label = d.effects_added.empty() ? "recalibrated" : "with the effect(s)";
    ra.color = 3;
    const auto& after = d.effects_added.empty() ? d.model_recalibrated : d.model_after;
    for (std::size_t k = e.first; k < e.last; k += stride) {
      const double t = e.data->t[k];
      meas.x.push_back(phase(t)), meas.y.push_back(y[k]);
      rb.x.push_back(phase(t)), rb.y.push_back(y[k] - e.value(d.model_before[i][static_cast<std::size_t>(c)], t));
      ra.x.push_back(phase(t)), ra.y.push_back(y[k] - e.value(after[i][static_cast<std::size_t>(c)], t));
    }
    plot::Series mb, ma;
    mb.label = "model as given";
    mb.color = 1;
    mb.dash = plot::Dash::dotted;
    ma.label = ra.label;
    ma.color = 3;
    const double span = e.periodic ? e.T : e.window_end - e.window_start;
    for (int k = 0; k <= 240; ++k) {
      const double t = t0 + span * k / 240;
      mb.x.push_back(e.periodic ? span * k / 240 : t),
          mb.y.push_back(e.value(d.model_before[i][static_cast<std::size_t>(c)], t));
      ma.x.push_back(e.periodic ? span * k / 240 : t),
          ma.y.push_back(e.value(after[i][static_cast<std::size_t>(c)], t));
    }
    const std::string unit = name.substr(name.find('_') + 1), q = name.substr(0, name.find('_'));
    plot::Panel p, r;
    p.x = r.x = {e.periodic ? "time in the period (s)" : "time (s)", false, {}};
    p.y = {q + " (" + unit + ")", false, {}};
    // Short enough for the panel's height (a long rotated label runs into the figure's title); the panel's
    // title says what the residual is.
    r.y = {q + " residual (" + unit + ")", false, {}};
    r.title = "measured - model";
    p.series = {meas, mb, ma};
    r.series = {rb, ra};
    p.legend = plot::LegendPosition::top_right;
    r.legend = plot::LegendPosition::top_right;
    f.panels.push_back(p);
    f.panels.push_back(r);
  }
  return f;
}

// The candidates of each round by rank: their gap of x2 (one marker each, named in the legend) against the
// reference's and the noise floor.
plot::Figure ranking_figure(const Diagnosis& d) {
  plot::Figure f;
  f.title = "candidate ranking (by BIC)";
  const plot::Marker markers[] = {plot::Marker::circle,  plot::Marker::square, plot::Marker::triangle,
                                  plot::Marker::diamond, plot::Marker::cross,  plot::Marker::plus};
  for (std::size_t k = 0; k < d.rounds.size(); ++k) {
    const auto& round = d.rounds[k];
    plot::Panel p;
    p.title =
        (d.rounds.size() > 1 ? "round " + std::to_string(k + 1) + ": " : std::string()) + "against " + round.reference;
    // Room on the right for the legend.
    p.x = {"rank", false, std::make_pair(0.5, static_cast<double>(round.candidates.size()) + 4.5)};
    // A log axis only where the gaps span more than a decade: within one, its ticks carry no labels to read.
    double lo = d.before.noise_floor, hi = d.before.noise_floor;
    for (const auto& c : round.candidates) lo = std::min(lo, c.model.gap.x2), hi = std::max(hi, c.model.gap.x2);
    lo = std::min(lo, d.recalibrated.gap.x2), hi = std::max(hi, d.recalibrated.gap.x2);
    p.y = {"gap of x2 (%)", lo > 0 && hi > 10 * lo, {}};
    p.legend = plot::LegendPosition::top_right;
    for (std::size_t i = 0; i < round.candidates.size(); ++i) {
      const auto& c = round.candidates[i];
      plot::Series s;
      s.label = c.id + (c.wins ? (c.id == round.winner ? " (named)" : " (wins too)") : "");
      s.style = plot::Style::markers;
      s.marker = markers[i % 6];
      s.marker_size = 1.6;
      s.x = {static_cast<double>(i + 1)};
      s.y = {c.model.gap.x2};
      p.series.push_back(s);
    }
    const diagnose::GapReport* ref = &d.recalibrated.gap;
    if (k > 0)
      for (const auto& c : d.rounds[k - 1].candidates)
        if (c.id == d.rounds[k - 1].winner) ref = &c.model.gap;
    for (const auto& [label, value, dash] : std::vector<std::tuple<std::string, double, plot::Dash>>{
             {round.reference, ref->x2, plot::Dash::dashed},
             {"noise floor", d.before.noise_floor, plot::Dash::dotted}}) {
      plot::Series h;
      h.label = label;
      h.color = 7;
      h.dash = dash;
      h.x = {0.5, static_cast<double>(round.candidates.size()) + 0.5};  // clear of the legend on the right
      h.y = {value, value};
      p.series.push_back(h);
    }
    f.panels.push_back(p);
  }
  return f;
}

void write_figure(const plot::Figure& f, const OutputFolder& out, const std::string& stem) {
  plot::write_png(f, out.path(stem + ".png"));
  plot::write_svg(f, out.path(stem + ".svg"));
}

std::string effect_params_text(const diagnose::Candidate& c) {
  std::string s;
  for (const auto& name : dynamics::find_effect(c.id)->parameters)
    for (const auto& e : c.model.estimates)
      if (e.name == name)
        s += (s.empty() ? "" : "; ") + name + " = " + format("%.4g", e.value) + " " + e.unit + " [" +
             format("%.4g", e.lo) + ", " + format("%.4g", e.hi) + "]";
  return s;
}

// The measured strokes against what the parameter file's coefficients are valid for, one line each.
std::vector<std::string> measured_stroke_warnings(const Diagnosis& d, const std::string& params_path) {
  std::vector<std::string> out;
  const auto valid = valid_strokes(params_path);
  if (valid.empty()) return out;
  for (const auto& e : d.experiments)
    for (const char* shaft : {"x1", "x2"}) {
      const auto it = e.data->signals.find(std::string(shaft) + "_mm");
      if (it == e.data->signals.end() || it->second.empty()) continue;
      const auto [lo, hi] = std::minmax_element(it->second.begin(), it->second.end());
      for (auto& w : stroke_warnings(valid, shaft, *lo, *hi, "experiment " + e.data->id + " (measured)"))
        out.push_back(std::move(w));
    }
  return out;
}

// report.md of the discrepancy workflow (long: one document written top to bottom, in its sections' order).
std::string report(const Diagnosis& d, const std::string& params_path, const Provenance& prov,
                   const std::vector<std::string>& traces) {
  std::ostringstream r;
  r << "# Diagnosis of " << d.dataset << "\n\n";
  r << prov.tool << ", parameter file `" << params_path << "`, " << d.experiments.size() << " experiments ("
    << "inputs, hashes and options in `provenance.json`).\n\n";
  for (const auto& w : measured_stroke_warnings(d, params_path)) r << "**Warning**: " << w << ".\n\n";
  r << "**Verdict: " << (d.effects_added.empty() ? d.verdict : "");
  for (std::size_t k = 0; k < d.effects_added.size(); ++k) r << (k ? " + " : "") << "`" << d.effects_added[k] << "`";
  r << "**. ";
  if (d.verdict == "none")
    r << "Recalibrating the nominal parameters within their uncertainties explains the data (every fitted "
         "signal within " << num(d.explained_multiple) << " times its noise floor); no candidate effect is needed.\n\n";
  else if (d.verdict == "unexplained") {
    r << "No candidate explains what recalibration leaves: the recalibrated gap of " << d.worst_signal << " is "
      << format("%.1f", d.worst_ratio) << " times its noise floor (x2: " << pct(d.recalibrated.gap.x2) << " against "
      << pct(d.before.noise_floor) << ").";
    const diagnose::Candidate* best = nullptr;
    if (!d.rounds.empty())
      for (const auto& c : d.rounds.front().candidates)
        if (!best || c.model.gap.x2 < best->model.gap.x2) best = &c;
    if (best)
      r << " The best candidate, `" << best->id << "`, brings x2 to " << pct(best->model.gap.x2) << " (" << best->reason
        << ").";
    r << " Where the disagreement lies points to the kind of effect missing:";
    for (const auto& f : d.findings_recalibrated) r << " " << f;
    r << "\n\n";
  } else
    r << "The model as given misses " << (d.effects_added.size() > 1 ? "these effects" : "this effect")
      << "; with it added and the model recalibrated the gap closes to the noise.\n\n";
  r << "![overview](overview.png)\n\n";
  r << "| model | gap of x2 (mean over the experiments) |\n|---|---|\n";
  r << "| as given | " << pct(d.before.x2) << " |\n| recalibrated | " << pct(d.recalibrated.gap.x2) << " |\n";
  if (!d.effects_added.empty())
    r << "| " << d.final_model.label << ", recalibrated | " << pct(d.final_model.gap.x2) << " |\n";
  r << "| noise floor (the data's own) | " << pct(d.before.noise_floor) << " |\n\n";
  r << "The gap is the RMS of measured minus model over the periodic steady state, relative to the signal's RMS "
       "about its mean; the noise floor is the same measure of a smooth periodic fit to the data alone, what a "
       "perfect model scores.\n\n";

  r << "## Where the model as given disagrees\n\n";
  for (const auto& s : d.findings_before) r << "- " << s << "\n";
  r << "\nAfter recalibration:\n\n";
  for (const auto& s : d.findings_recalibrated) r << "- " << s << "\n";

  r << "\n![Bode](bode.png)\n\n";

  r << "## Recalibration\n\n";
  r << "Each nominal parameter carries an uncertainty (its Ipopt bounds; a Gaussian prior with half of it as "
       "standard deviation). Recalibrated are those whose full uncertainty range moves the chi-square by more than "
       "1 (the data's Fisher information on the scaled parameter >= 1), unless named with `--recalibrate`.\n\n";
  r << "| parameter | given | recalibrated | 95 % interval | unit | information | posterior / prior sigma |\n"
       "|---|---|---|---|---|---|---|\n";
  for (const auto& id : d.identifiability) {
    const diagnose::Estimate* e = nullptr;
    for (const auto& x : d.recalibrated.estimates)
      if (x.name == id.name) e = &x;
    const dynamics::ParameterSpec* s = dynamics::find_parameter(id.name);
    r << "| " << id.name << " | " << format("%.5g", d.given.get(id.name)) << " | "
      << (e ? format("%.5g", e->value) + (e->at_bound ? " (at its bound)" : "") : std::string("held")) << " | "
      << (e ? interval_text(*e) : std::string()) << " | " << s->unit << " | " << format("%.3g", id.information) << " | " << format("%.2f", id.posterior_ratio)
      << " |\n";
  }
  if (d.recalibrated.fit.inflation > 1.5)
    r << "\nThe intervals are the recalibrated model's, widened by its reduced chi-square (" +
             format("%.3g", d.recalibrated.fit.inflation) +
             "): a model that misses an effect cannot pin its parameters; the final model's are in `diagnosis.json`.\n";
  r << "\n";
  {
    std::vector<std::string> bound;
    for (const auto& e : d.recalibrated.estimates)
      if (e.at_bound) bound.push_back(e.name);
    if (!bound.empty())
      r << "**At a bound:** " << join(bound) << (bound.size() > 1 ? " end" : " ends")
        << " on the edge of " << (bound.size() > 1 ? "their" : "its")
        << " uncertainty: the data pull further than the prior allows, so the value is the bound's and its interval "
           "says nothing; the verdict then rests on an effect's being needed even with "
        << (bound.size() > 1 ? "these" : "this") << " at the edge (widen the uncertainty with `--uncertainty` "
           "if the nominal value may be that far off).\n\n";
  }
  for (const auto& c : d.correlations) r << "- " << c << ".\n";
  r << "\nThe calibrations are maximum a posteriori fits with Ipopt: the residuals of every experiment's Fourier "
       "coefficients weighted by their noise, the priors, Gauss-Newton Hessian from CVODES forward sensitivities.\n";

  for (std::size_t k = 0; k < d.rounds.size(); ++k) {
    const auto& round = d.rounds[k];
    r << "\n## Candidate effects" << (d.rounds.size() > 1 ? ", round " + std::to_string(k + 1) : "") << " (against "
      << round.reference << ")\n\n";
    r << "| rank | effect | parameter [95 % interval] | gap of x2 | delta BIC | explains | verdict |\n"
         "|---|---|---|---|---|---|---|\n";
    for (std::size_t i = 0; i < round.candidates.size(); ++i) {
      const auto& c = round.candidates[i];
      r << "| " << i + 1 << " | `" << c.id << "` | " << effect_params_text(c) << " | " << pct(c.model.gap.x2) << " | "
        << bic_text(c.delta_bic) << " | " << explained_text(c.explained) << " | "
        << (c.wins ? (c.id == round.winner ? "**named**" : "wins too") : "no") << " |\n";
    }
    if (k == 0) r << "\n![ranking](ranking.png)\n";
    r << "\nA candidate is named when it lowers the BIC (chi-square + prior + k ln n) by at least 10 against the "
         "reference, explains at least a third of the misfit the reference leaves above the noise, and its "
         "parameter's 95 % interval (Fisher information, inflated by the reduced chi-square when above 1) "
         "excludes 0.\n\n";
    if (!round.indistinguishable.empty()) {
      r << "**Indistinguishable:** ";
      for (const auto& id : round.indistinguishable) r << "`" << id << "` ";
      r << "explain the data about as well as `" << round.winner
        << "` (BIC within 10); the data cannot tell them "
           "apart, `"
        << round.winner << "` is chosen by the smaller BIC.\n\n";
    }
    if (!round.alternatives.empty()) {
      r << "**Alternatives the data cannot rule out:** `" << round.winner << "`'s parameter moves in step with ";
      for (std::size_t a = 0; a < round.alternatives.size(); ++a)
        r << (a ? ", " : "") << round.alternatives[a];
      r << ": the same data follow from " << (round.alternatives.size() > 1 ? "those" : "that")
        << " nominal parameter moved beyond its uncertainty. Only that uncertainty decides; an independent "
           "measurement of it (or a check of the sensor) settles which.\n\n";
    }
    for (const auto& c : round.candidates) {
      const dynamics::Effect* e = dynamics::find_effect(c.id);
      r << "- **`" << c.id << "`** (" << e->title << "). " << e->explanation << " *" << c.reason << ".*";
      for (const auto& n : c.notes) r << " " << n << ".";
      r << "\n";
    }
  }

  r << "\n## The model after\n\n";
  r << "`params_updated.json` holds it (" << d.final_model.label
    << "): readable by `diaphragm dynamics` and by "
       "`diaphragm diagnose`.\n\n| parameter | given | now | unit |\n|---|---|---|---|\n";
  for (const auto& [name, value] : d.updated.entries()) {
    const dynamics::ParameterSpec* s = dynamics::find_parameter(name);
    r << "| " << name << " | " << (d.given.has(name) ? format("%.6g", d.given.get(name)) : std::string("(added)"))
      << " | " << format("%.6g", value) << " | " << s->unit << " |\n";
  }

  r << "\n## Experiments\n\n| experiment | signal | noise floor | gap as given | recalibrated | after | magnitude "
       "error as given (dB) | phase error as given (deg) |\n|---|---|---|---|---|---|---|---|\n";
  for (std::size_t i = 0; i < d.experiments.size(); ++i)
    for (const auto& s : d.before.experiments[i].signals) {
      const auto* rc = d.recalibrated.gap.experiments[i].signal(s.name);
      const auto* af = d.final_model.gap.experiments[i].signal(s.name);
      r << "| " << d.experiments[i].data->id << " | " << s.name << (s.fitted ? "" : " (not fitted)") << " | "
        << pct(s.noise_floor) << " | " << pct(s.gap) << " | " << pct(rc->gap) << " | " << pct(af->gap) << " | "
        << (d.experiments[i].periodic ? format("%.3f", s.magnitude_error_db) : "") << " | "
        << (d.experiments[i].periodic ? format("%.2f", s.phase_error_deg) : "") << " |\n";
    }
  r << "\n";
  for (const auto& t : traces) r << "![" << t << "](" << t << ".png)\n\n";
  if (!d.notes.empty()) {
    r << "## Notes\n\n";
    for (const auto& n : d.notes) r << "- " << n << "\n";
  }
  return r.str();
}

std::string csv_text(const Diagnosis& d) {
  std::string s =
      "experiment,frequency_hz,signal,fitted,noise_floor_pct,gap_before_pct,gap_recalibrated_pct,gap_after_pct,"
      "magnitude_error_before_db,phase_error_before_deg,magnitude_error_after_db,phase_error_after_deg\n";
  for (std::size_t i = 0; i < d.experiments.size(); ++i)
    for (const auto& b : d.before.experiments[i].signals) {
      const auto* rc = d.recalibrated.gap.experiments[i].signal(b.name);
      const auto* af = d.final_model.gap.experiments[i].signal(b.name);
      const bool per = d.experiments[i].periodic;
      s += d.experiments[i].data->id + "," + (per ? num(d.experiments[i].f, 9) : std::string("")) + "," + b.name + "," +
           (b.fitted ? "1" : "0") + "," + format("%.5f,%.5f,%.5f,%.5f", b.noise_floor, b.gap, rc->gap, af->gap) + "," +
           (per ? format("%.5f,%.4f,%.5f,%.4f", b.magnitude_error_db, b.phase_error_deg, af->magnitude_error_db,
                         af->phase_error_deg)
                : std::string(",,,")) +
           "\n";
    }
  return s;
}

}  // namespace

std::vector<std::string> stroke_warnings_of(const Diagnosis& d, const std::string& params_path) {
  return measured_stroke_warnings(d, params_path);
}

std::string summary_text(const Diagnosis& d) {
  std::string s = "diagnose " + d.dataset + ": " + std::to_string(d.experiments.size()) + " experiments\n";
  s += "  missing effect: " + d.missing_effect;
  if (d.verdict == "unexplained")
    s += " (recalibrated, " + d.worst_signal + " stays " + format("%.1f", d.worst_ratio) + " times its noise floor)";
  if (d.effects_added.size() > 1) {
    s += " (added:";
    for (const auto& e : d.effects_added) s += " " + e;
    s += ")";
  }
  s += "\n  gap of x2: as given " + pct(d.before.x2) + ", recalibrated " + pct(d.recalibrated.gap.x2) + ", after " +
       pct(d.final_model.gap.x2) + "; noise floor " + pct(d.before.noise_floor) + "\n";
  for (const auto& round : d.rounds)
    for (const auto& c : round.candidates)
      s += "  " + c.id + ": gap " + pct(c.model.gap.x2) + ", delta BIC " + bic_text(c.delta_bic) + ": " +
           c.reason + "\n";
  return s;
}

void write_diagnosis_files(const OutputFolder& out, const Diagnosis& d, const std::string& params_path,
                           const Provenance& prov) {
  // diagnosis.json
  nlohmann::ordered_json j;
  j["dataset"] = d.dataset;
  j["missing_effect"] = d.missing_effect;
  j["verdict"] = d.verdict;
  j["recalibrated_worst_gap_over_noise"] = d.worst_ratio;
  j["effects_added"] = d.effects_added;
  j["gap_before"] = round_to(d.before.x2, 5);
  j["gap_recalibrated"] = round_to(d.recalibrated.gap.x2, 5);
  j["gap_after"] = round_to(d.final_model.gap.x2, 5);
  j["noise_floor"] = round_to(d.before.noise_floor, 5);
  j["stroke_warnings"] = measured_stroke_warnings(d, params_path);
  j["gap_unit"] = "percent: RMS(measured - model) / RMS(measured about its mean) of x2, mean over the experiments";
  nlohmann::ordered_json cands = nlohmann::ordered_json::array();
  for (std::size_t k = 0; k < d.rounds.size(); ++k)
    for (const auto& c : d.rounds[k].candidates) cands.push_back(candidate_json(c, static_cast<int>(k + 1)));
  j["candidates"] = cands;
  nlohmann::ordered_json rounds = nlohmann::ordered_json::array();
  for (const auto& r : d.rounds)
    rounds.push_back({{"reference", r.reference},
                      {"winner", r.winner.empty() ? "none" : r.winner},
                      {"indistinguishable", r.indistinguishable},
                      {"alternatives", r.alternatives}});
  j["rounds"] = rounds;
  j["findings"] = {{"as_given", d.findings_before}, {"recalibrated", d.findings_recalibrated}};
  nlohmann::ordered_json rec = nlohmann::ordered_json::array();
  for (const auto& e : d.recalibrated.estimates) rec.push_back(estimate_json(e));
  j["recalibrated"] = {
      {"parameters", rec}, {"bic", round_to(d.recalibrated.bic, 8)}, {"calibration", d.recalibrated.fit.status}};
  nlohmann::ordered_json fin = nlohmann::ordered_json::array();
  for (const auto& e : d.final_model.estimates) fin.push_back(estimate_json(e));
  j["final"] = {{"model", d.final_model.label}, {"parameters", fin}, {"bic", round_to(d.final_model.bic, 8)}};
  nlohmann::ordered_json ids = nlohmann::ordered_json::array();
  for (const auto& i : d.identifiability)
    ids.push_back({{"name", i.name},
                   {"information", round_to(i.information, 4)},
                   {"posterior_over_prior_sigma", round_to(i.posterior_ratio, 3)},
                   {"recalibrated", i.recalibrated}});
  j["identifiability"] = ids;
  j["correlations"] = d.correlations;
  j["experiments"] = {{"before", gap_json(d.before)},
                      {"recalibrated", gap_json(d.recalibrated.gap)},
                      {"after", gap_json(d.final_model.gap)}};
  j["samples"] = d.samples;
  j["notes"] = d.notes;
  j["provenance"] = {{"tool", prov.tool}, {"case_hash", prov.case_hash}, {"details", "provenance.json"}};
  write_text_atomically(out.path("diagnosis.json"), j.dump(2) + "\n");

  // params_updated.json: the given file with the model replaced.
  nlohmann::ordered_json pj;
  {
    std::ifstream in(params_path, std::ios::binary);
    pj = nlohmann::ordered_json::parse(in);
  }
  pj["dynamic_model"] = dynamics::to_json(d.updated)["dynamic_model"];
  pj["diagnosis"] = {{"tool", prov.tool},
                     {"dataset", d.dataset},
                     {"effects_added", d.effects_added},
                     {"gap_before", round_to(d.before.x2, 5)},
                     {"gap_after", round_to(d.final_model.gap.x2, 5)},
                     {"case_hash", prov.case_hash}};
  write_text_atomically(out.path("params_updated.json"), pj.dump(2) + "\n");

  write_text_atomically(out.path("gaps.csv"), csv_text(d));

  // Pictures.
  plot::Figure overview;
  overview.title = d.dataset + ": verdict " + d.missing_effect;
  overview.columns = 1;
  overview.panels.push_back(gap_panel(d));
  for (auto& p : bode_panels(d, "x2_mm", "x2", "mm")) overview.panels.push_back(p);
  overview.height_px = 300 * static_cast<int>(overview.panels.size());
  write_figure(overview, out, "overview");
  plot::Figure bode;
  bode.title = "measured against the model (fundamentals)";
  bode.columns = 2;
  for (const auto& [name, what, unit] : std::vector<std::tuple<std::string, std::string, std::string>>{
           {"x2_mm", "x2", "mm"}, {"I_A", "I", "A"}, {"x1_mm", "x1", "mm"}})
    for (auto& p : bode_panels(d, name, what, unit)) bode.panels.push_back(p);
  if (!bode.panels.empty()) write_figure(bode, out, "bode");
  if (!d.rounds.empty()) write_figure(ranking_figure(d), out, "ranking");
  std::vector<std::string> traces;
  for (std::size_t i = 0; i < d.experiments.size(); ++i) {
    std::string stem = "traces_" + d.experiments[i].data->id;
    for (char& c : stem)
      if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_' && c != '-' && c != '.') c = '_';
    write_figure(traces_figure(d, i), out, stem);
    traces.push_back(stem);
  }
  write_text_atomically(out.path("report.md"), report(d, params_path, prov, traces));
}

}  // namespace diaphragm::app
