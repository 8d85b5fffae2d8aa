#include "app/diagnose_static_output.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <sstream>
#include <tuple>

#include "common/atomic_file.hpp"
#include "common/format.hpp"
#include "common/plot.hpp"

namespace diaphragm::app {

namespace {


std::string csv_cell(const std::string& s) {
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string prediction_text(const calib::StaticPrediction& p) { return p.ok ? num(p.value, 6) : std::string(""); }

// "2.5 [2.1, 2.9] N (+-16 %)" or "at its bound", "not determined".
std::string estimate_text(const diagnose::Estimate& e) {
  std::string s = num(e.value, 4) + " " + e.unit;
  if (e.at_bound) return s + " (at the bound of its range: not an estimate)";
  if (!e.determined()) return s + " (not determined by the data)";
  const double pc = e.value != 0 ? 100 * 1.959964 * e.sigma / std::abs(e.value) : 0;
  return s + ", 95 % interval [" + num(e.lo, 4) + ", " + num(e.hi, 4) + "] (+-" + format("%.0f", pc) + " %)";
}

nlohmann::ordered_json estimates_json(const calib::StaticFit& f) {
  nlohmann::ordered_json a = nlohmann::ordered_json::array();
  for (const auto& e : f.estimates)
    a.push_back({{"name", e.name},
                 {"unit", e.unit},
                 {"value", round_to(e.value, 8)},
                 {"sigma", round_to(e.sigma, 6)},
                 {"lo95", round_to(e.lo, 8)},
                 {"hi95", round_to(e.hi, 8)},
                 {"nominal", round_to(e.nominal, 8)},
                 {"at_bound", e.at_bound},
                 {"determined", e.determined()}});
  return a;
}

std::string observations_csv(const calib::StaticDiagnosis& d) {
  std::ostringstream o;
  o << "id,quantity,of,unit,measured,sigma,model_before,model_recalibrated,model_after,residual_after_sigmas,fitted,"
       "why_not_fitted,source\n";
  for (std::size_t i = 0; i < d.observations.size(); ++i) {
    const auto& ob = d.observations[i];
    const auto& a = d.final_model.predictions[i];
    o << csv_cell(ob.id) << "," << ob.quantity << "," << ob.of << "," << csv_cell(ob.unit()) << ","
      << num(ob.value, 8) << "," << num(ob.sigma, 6) << "," << prediction_text(d.before.predictions[i]) << ","
      << prediction_text(d.recalibrated.predictions[i]) << "," << prediction_text(a) << ","
      << (a.ok ? format("%.3f", (ob.value - a.value) / ob.sigma) : std::string("")) << "," << (ob.fitted ? 1 : 0)
      << "," << csv_cell(ob.why_not_fitted) << "," << csv_cell(ob.source) << "\n";
  }
  return o.str();
}

void residual_figure(const OutputFolder& out, const calib::StaticDiagnosis& d) {
  plot::Figure f;
  f.title = "Static observations: (measured - model) / uncertainty";
  plot::Panel p;
  p.x.label = "observation (order of dataset.toml)";
  p.y.label = "residual (uncertainties)";
  const std::tuple<const calib::StaticFit*, const char*, plot::Marker, double> models[] = {
      {&d.before, "as given", plot::Marker::square, 1.4},
      {&d.recalibrated, "recalibrated", plot::Marker::diamond, 1.0},
      {&d.final_model, "after", plot::Marker::circle, 1.0}};
  plot::Series none;
  none.label = "no model state (as given)";
  none.style = plot::Style::markers;
  none.marker = plot::Marker::cross;
  double lim = 3;
  for (const auto& [m, label, marker, size] : models) {
    plot::Series s;
    s.label = label;
    s.style = plot::Style::markers;
    s.marker = marker;
    s.marker_size = size;
    for (std::size_t i = 0; i < d.observations.size(); ++i) {
      const auto& ob = d.observations[i];
      if (!ob.fitted) continue;
      const auto& q = m->predictions[i];
      if (!q.ok) {
        if (m == &d.before) none.x.push_back(static_cast<double>(i + 1));
        continue;
      }
      const double r = (ob.value - q.value) / ob.sigma;
      s.x.push_back(static_cast<double>(i + 1));
      s.y.push_back(r);
      lim = std::max(lim, std::abs(r));
    }
    p.series.push_back(std::move(s));
  }
  none.y.assign(none.x.size(), 0.0);
  if (!none.x.empty()) p.series.push_back(std::move(none));
  for (double y : {-1.0, 1.0}) {
    plot::Series band;
    band.x = {0.0, static_cast<double>(d.observations.size() + 1)};
    band.y = {y, y};
    band.dash = plot::Dash::dashed;
    band.color = 7;
    p.series.push_back(band);
  }
  f.panels.push_back(std::move(p));
  plot::write_png(f, out.path("static_gaps.png"));
  plot::write_svg(f, out.path("static_gaps.svg"));
}

std::string report(const calib::StaticDiagnosis& d, const calib::StaticDataset& data, const Provenance& prov) {
  std::ostringstream r;
  r << "# Static discrepancy diagnosis: " << d.dataset << "\n\n" << prov.text_header() << "\n";
  r << "The model: the coupled amplifier from the diaphragms' response data (`"
    << std::filesystem::path(data.driver_response).filename().string() << "`, `"
    << std::filesystem::path(data.driven_response).filename().string()
    << "`), frictionless, no air, an incompressible liquid; no FE run here. " << d.observations.size()
    << " observations, " << d.fitted << " fitted (each residual over its stated uncertainty; the gap is their RMS, "
    << "1 = within the uncertainties; a point without a model state counts as 10).\n\n";
  r << "## Verdict: " << d.verdict << "\n\n";
  if (d.verdict == "named") {
    r << "Added, in order: ";
    for (std::size_t i = 0; i < d.effects_added.size(); ++i)
      r << (i ? ", " : "") << "`" << d.effects_added[i] << "` (" << calib::find_static_effect(d.effects_added[i])->title
        << ")";
    r << ". ";
  } else if (d.verdict == "unexplained") {
    r << "No candidate pays for itself, yet the recalibrated model stays " << format("%.2f", d.recalibrated.gap)
      << " uncertainties off (more than " << format("%.0f", d.explained_multiple) << "). ";
  } else {
    r << "Recalibrating the nominal parameters within their uncertainties explains the data. ";
  }
  r << "Gap: " << format("%.2f", d.before.gap) << " as given (" << d.before.missing << " points without a state), "
    << format("%.2f", d.recalibrated.gap) << " recalibrated, " << format("%.2f", d.final_model.gap) << " after.\n\n";
  r << "![residuals](static_gaps.png)\n\n## The model after\n\n";
  for (const auto& e : d.final_model.estimates) r << "- `" << e.name << "` = " << estimate_text(e) << "\n";
  for (std::size_t k = 0; k < d.rounds.size(); ++k) {
    const auto& round = d.rounds[k];
    r << "\n## Candidates, round " << k + 1 << " (against " << round.reference << ")\n\n";
    r << "| rank | effect | gap | delta BIC | verdict |\n|---|---|---|---|---|\n";
    for (std::size_t i = 0; i < round.candidates.size(); ++i) {
      const auto& c = round.candidates[i];
      r << "| " << i + 1 << " | `" << c.id << "` | " << format("%.2f", c.fit.gap) << " | "
        << diagnose::bic_text(c.delta_bic) << " | "
        << (c.id == round.winner ? "**named**" : c.wins ? "wins too" : "no") << " |\n";
    }
    if (!round.indistinguishable.empty()) {
      r << "\n**Indistinguishable:** ";
      for (const auto& id : round.indistinguishable) r << "`" << id << "` ";
      r << "explain the data about as well as `" << round.winner << "` (BIC within 10).\n";
    }
    if (!round.alternatives.empty()) {
      r << "\n**Alternatives the data cannot rule out:** `" << round.winner << "`'s parameter moves in step with ";
      for (std::size_t a = 0; a < round.alternatives.size(); ++a) r << (a ? ", " : "") << round.alternatives[a];
      r << ".\n";
    }
    r << "\n";
    for (const auto& c : round.candidates) {
      const auto* e = calib::find_static_effect(c.id);
      r << "- **`" << c.id << "`** (" << e->title << "). " << e->explanation << " *" << c.reason << ".*";
      for (const auto& n : c.notes) r << " " << n << ".";
      r << "\n";
    }
  }
  r << "\n## Observations\n\n| id | measured | as given | after | residual after |\n|---|---|---|---|---|\n";
  for (std::size_t i = 0; i < d.observations.size(); ++i) {
    const auto& ob = d.observations[i];
    const auto& b = d.before.predictions[i];
    const auto& a = d.final_model.predictions[i];
    r << "| " << ob.id << (ob.fitted ? "" : " (not fitted)") << " | " << num(ob.value, 4) << " +- " << num(ob.sigma, 3)
      << " " << ob.unit() << " | " << (b.ok ? num(b.value, 4) : "no state") << " | "
      << (a.ok ? num(a.value, 4) : "no state") << " | "
      << (a.ok ? format("%.2f", (ob.value - a.value) / ob.sigma) : std::string("")) << " |\n";
  }
  r << "\nSources:\n\n";
  for (const auto& ob : d.observations)
    if (!ob.source.empty() && ob.id.find('[') == std::string::npos) r << "- " << ob.id << ": " << ob.source << "\n";
  bool any = false;
  for (const auto& ob : d.observations)
    if (!ob.fitted) {
      if (!any) r << "\nNot fitted:\n\n";
      any = true;
      r << "- " << ob.id << ": " << ob.why_not_fitted << "\n";
    }
  for (std::size_t i = 0; i < d.observations.size(); ++i)
    if (!d.before.predictions[i].ok) {
      r << "\nAs given, " << d.observations[i].id << " has no state: " << d.before.predictions[i].why << "\n";
      break;
    }
  return r.str();
}

}  // namespace

std::string static_summary_text(const calib::StaticDiagnosis& d) {
  std::ostringstream o;
  o << "static diagnosis of " << d.dataset << ": " << d.observations.size() << " observations (" << d.fitted
    << " fitted)\n";
  o << "  verdict: " << d.verdict << "\n";
  o << "  missing effect: " << d.missing_effect << "\n";
  for (const auto& id : d.effects_added) {
    o << "  added " << id << ":";
    for (const auto& name : calib::find_static_effect(id)->parameters)
      for (const auto& e : d.final_model.estimates)
        if (e.name == name) o << " " << name << " = " << estimate_text(e);
    o << "\n";
  }
  o << "  gap (RMS residual over the uncertainties): " << format("%.2f", d.before.gap) << " as given, "
    << format("%.2f", d.recalibrated.gap) << " recalibrated, " << format("%.2f", d.final_model.gap) << " after\n";
  return o.str();
}

void write_static_diagnosis_files(const OutputFolder& out, const calib::StaticDiagnosis& d,
                                  const calib::StaticDataset& data, const Provenance& prov) {
  nlohmann::ordered_json j;
  j["kind"] = "static";
  j["dataset"] = d.dataset;
  j["verdict"] = d.verdict;
  j["missing_effect"] = d.missing_effect;
  j["effects_added"] = d.effects_added;
  j["gap_before"] = round_to(d.before.gap, 5);
  j["gap_recalibrated"] = round_to(d.recalibrated.gap, 5);
  j["gap_after"] = round_to(d.final_model.gap, 5);
  j["gap_unit"] = "RMS of (measured - model) / uncertainty over the fitted observations; 1 = within the uncertainties";
  j["points_without_state_before"] = d.before.missing;
  j["observations"] = d.observations.size();
  j["fitted"] = d.fitted;
  j["estimates"] = estimates_json(d.final_model);
  j["recalibrated_estimates"] = estimates_json(d.recalibrated);
  nlohmann::ordered_json rounds = nlohmann::ordered_json::array();
  for (const auto& r : d.rounds) {
    nlohmann::ordered_json cs = nlohmann::ordered_json::array();
    for (const auto& c : r.candidates)
      cs.push_back({{"id", c.id},
                    {"gap", round_to(c.fit.gap, 5)},
                    {"delta_bic", round_to(c.delta_bic, 6)},
                    {"explained", round_to(c.explained, 4)},
                    {"wins", c.wins},
                    {"reason", c.reason},
                    {"estimates", estimates_json(c.fit)}});
    rounds.push_back({{"reference", r.reference},
                      {"winner", r.winner.empty() ? "none" : r.winner},
                      {"indistinguishable", r.indistinguishable},
                      {"alternatives", r.alternatives},
                      {"candidates", cs}});
  }
  j["rounds"] = rounds;
  write_text_atomically(out.path("diagnosis.json"), j.dump(2) + "\n");
  nlohmann::ordered_json params;
  for (const auto& [name, v] : d.final_model.params.entries()) params[name] = round_to(v, 10);
  write_text_atomically(out.path("static_params.json"), nlohmann::ordered_json{{"static_model", params}}.dump(2) + "\n");
  write_text_atomically(out.path("observations.csv"), observations_csv(d));
  residual_figure(out, d);
  write_text_atomically(out.path("report.md"), report(d, data, prov));
}

}  // namespace diaphragm::app
