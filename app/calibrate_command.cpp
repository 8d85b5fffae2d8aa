// `diaphragm calibrate CONFIG.toml --out DIR [--jobs N] [--set KEY=VALUE ...] [--quiet]`: the dimensions (or any
// numeric configuration values) that give target coefficients (calib/calibration.hpp). Writes the calibrated
// configuration, the calibration's figures, a report with the iteration history, and the characterisation of
// the calibrated design, all or nothing.
#include "app/characterisation_files.hpp"
#include "app/characterisation_pictures.hpp"
#include "app/command.hpp"
#include "app/progress.hpp"
#include "calib/calibration.hpp"
#include "calib/case_config.hpp"
#include "common/atomic_file.hpp"
#include "common/error.hpp"
#include "common/format.hpp"
#include "common/output_folder.hpp"
#include "common/plot.hpp"
#include "common/provenance.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <memory>
#include <sstream>

namespace diaphragm::app {

namespace {

struct Args {
  std::string config, out;
  std::vector<std::string> set;
  int jobs = 0;
  bool quiet = false;
};


nlohmann::ordered_json nan_or(double v) {
  return std::isfinite(v) ? nlohmann::ordered_json(v) : nlohmann::ordered_json();
}

// r: the outcomes as the calibrated design's own characterisation gives them (whole stroke, every pressure);
// search: as the search saw them (its last fresh-mesh evaluation, evaluate_with applied). (long: one JSON
// document written field after field in the order docs/commands/calibrate.md documents.)
nlohmann::ordered_json calibration_json(const calib::CalibrationPlan& plan, const calib::CalibrationResult& r,
                                        const calib::CalibrationResult& search, const Provenance& prov) {
  nlohmann::ordered_json j;
  j["case_hash"] = prov.case_hash;
  j["status"] = r.status;
  j["all_met"] = r.all_met;
  j["objective"] = r.objective;
  nlohmann::ordered_json ps = nlohmann::ordered_json::array();
  std::size_t ci = 0;
  for (std::size_t i = 0; i < plan.parameters.size(); ++i) {
    const auto& par = plan.parameters[i];
    const auto& o = r.parameters.at(i);
    nlohmann::ordered_json p;
    p["name"] = par.name;
    p["keys"] = par.keys;
    if (par.discrete()) {
      p["choice"] = o.choice;
      p["values"] = par.values;
    } else {
      p["value"] = o.value;
      p["start"] = par.start;
      p["lo"] = par.lo;
      p["hi"] = par.hi;
      p["active_bound"] = o.active_bound.empty() ? nlohmann::ordered_json() : nlohmann::ordered_json(o.active_bound);
      p["sigma"] = nan_or(o.sigma);
      p["determined"] = r.identifiability.determined.empty() ? true : bool(r.identifiability.determined[ci]);
      ++ci;
    }
    p["diaphragms"] = par.diaphragms;
    ps.push_back(p);
  }
  j["parameters"] = ps;
  nlohmann::ordered_json ts = nlohmann::ordered_json::array();
  for (std::size_t k = 0; k < plan.targets.size(); ++k) {
    const auto& g = plan.targets[k];
    const auto& o = r.targets.at(k);
    nlohmann::ordered_json t;
    t["label"] = g.label;
    for (const auto& q : calib::quantity_names())
      if (q.q == g.quantity) t["quantity"] = q.name;
    if (!g.diaphragm.empty()) t["diaphragm"] = g.diaphragm;
    if (g.quantity == calib::Quantity::displacement || g.quantity == calib::Quantity::force ||
        g.quantity == calib::Quantity::stress)
      t["at"] = g.at;
    t["unit"] = g.unit();
    t["target"] = g.value;
    t["tolerance"] = g.tolerance;
    t["weight"] = g.weight;
    t["achieved"] = o.achieved;
    t["achieved_search"] = search.targets.at(k).achieved;
    t["relative_deviation"] =
        g.value != 0 ? nlohmann::ordered_json((o.achieved - g.value) / g.value) : nlohmann::ordered_json();
    t["residual"] = o.residual;
    t["met"] = o.met;
    t["extrapolated_beyond_sweep"] = o.extrapolated;
    ts.push_back(t);
  }
  j["targets"] = ts;
  nlohmann::ordered_json cs = nlohmann::ordered_json::array();
  for (std::size_t k = 0; k < plan.constraints.size(); ++k) {
    nlohmann::ordered_json c;
    c["constraint"] = plan.constraints[k].label();
    c["diaphragm"] = plan.constraints[k].diaphragm;
    c["kind"] = plan.constraints[k].kind == calib::Constraint::Kind::stress ? "stress" : "monotone";
    c["value"] = r.constraints.at(k).value;
    c["bound"] = plan.constraints[k].kind == calib::Constraint::Kind::stress
                     ? "<= 1 (max von Mises outside the "
                       "exclusion radius / allowable)"
                     : ">= 0 N/mm (smallest dF/dx in the fit window)";
    c["satisfied"] = r.constraints.at(k).satisfied;
    c["value_search"] = search.constraints.at(k).value;
    cs.push_back(c);
  }
  j["constraints"] = cs;
  const auto& id = r.identifiability;
  nlohmann::ordered_json idj;
  idj["singular_values_scaled"] =
      std::vector<double>(id.singular_values.data(), id.singular_values.data() + id.singular_values.size());
  idj["condition_number"] = nan_or(id.condition);
  nlohmann::ordered_json corr = nlohmann::ordered_json::array();
  for (Eigen::Index a = 0; a < id.correlation.rows(); ++a) {
    nlohmann::ordered_json row = nlohmann::ordered_json::array();
    for (Eigen::Index b = 0; b < id.correlation.cols(); ++b) row.push_back(nan_or(id.correlation(a, b)));
    corr.push_back(row);
  }
  idj["correlation"] = corr;
  nlohmann::ordered_json jac = nlohmann::ordered_json::array();
  for (Eigen::Index a = 0; a < id.jacobian.rows(); ++a) {
    nlohmann::ordered_json row = nlohmann::ordered_json::array();
    for (Eigen::Index b = 0; b < id.jacobian.cols(); ++b) row.push_back(id.jacobian(a, b));
    jac.push_back(row);
  }
  idj["jacobian_residual_per_unit"] = jac;
  idj["note"] =
      "residual = weight (achieved - target) / tolerance; sigma = sqrt(diag((J^T J)^+)) in the parameter's "
      "unit: the change that moves the targets by one tolerance (a one-standard-deviation interval when the "
      "tolerances are the targets' standard deviations); parameters at an active bound have none";
  j["identifiability"] = idj;
  nlohmann::ordered_json h = nlohmann::ordered_json::array();
  for (const auto& it : r.history) {
    nlohmann::ordered_json e;
    e["iteration"] = it.iteration;
    e["objective"] = it.objective;
    e["constraint_violation"] = it.constraint_violation;
    e["evaluations"] = it.evaluations;
    e["parameters"] = it.theta;
    h.push_back(e);
  }
  j["history"] = h;
  j["iterations"] = r.iterations;
  j["evaluations"] = r.evaluations;
  j["failed_evaluations"] = r.failed_evaluations;
  j["notes"] = r.notes;
  j["gradients"] = std::string(plan.central ? "central" : "forward") + " differences, step " + num(plan.fd_step) +
                   " of each bound range; mesh " +
                   (plan.morph ? "of each run's start moved onto every point (fixed topology), "
                                 "answers re-characterised on fresh meshes"
                               : "fresh at every evaluation");
  return j;
}

void plot_history(const OutputFolder& out, const calib::CalibrationPlan& plan, const calib::CalibrationResult& r) {
  plot::Figure fig;
  fig.title = "calibration: objective and parameters per Ipopt iteration";
  plot::Panel a;
  a.x.label = "Ipopt iteration";
  a.y.label = "objective 1/2 sum r^2 (r = residual / tolerance)";
  a.y.log = true;
  plot::Series s{"objective", {}, {}, plot::Style::line_markers, 0};
  for (const auto& h : r.history)
    if (h.objective > 0) s.x.push_back(h.iteration), s.y.push_back(h.objective);
  a.series.push_back(s);
  fig.panels.push_back(a);
  std::size_t ci = 0;
  for (const auto& par : plan.parameters) {
    if (par.discrete()) continue;
    plot::Panel p;
    p.x.label = "Ipopt iteration";
    p.y.label = par.name;
    plot::Series ps{par.name, {}, {}, plot::Style::line_markers, 1};
    for (const auto& h : r.history)
      if (ci < h.theta.size()) ps.x.push_back(h.iteration), ps.y.push_back(h.theta[ci]);
    p.series.push_back(ps);
    fig.panels.push_back(p);
    if (++ci >= 4) break;  // a readable picture: the first four parameters
  }
  fig.columns = fig.panels.size() > 2 ? 2 : 1;
  if (r.history.empty()) return;
  plot::write_png(fig, out.path("calibration_history.png"));
  plot::write_svg(fig, out.path("calibration_history.svg"));
}

// final_failure: why the calibrated design's own characterisation failed (empty: it ran, and r holds its
// outcomes); then r repeats the search's. (long: one document written top to bottom, in its sections' order.)
std::string report(const calib::CalibrationPlan& plan, const calib::CalibrationResult& r, const Provenance& prov,
                   const calib::CalibrationResult& search, const std::string& final_failure) {
  std::ostringstream o;
  o << "# Calibration\n\n"
    << prov.tool << ", case " << prov.case_hash << " (provenance.json). Status: " << r.status << ". "
    << (r.all_met ? "Every target is met and every constraint satisfied." : "**Not every target is met.**")
    << "\n\n## Parameters\n\n| parameter | start | bounds | calibrated | sigma (one tolerance) | active bound |\n"
    << "|---|---|---|---|---|---|\n";
  for (std::size_t i = 0; i < plan.parameters.size(); ++i) {
    const auto& p = plan.parameters[i];
    const auto& q = r.parameters[i];
    if (p.discrete()) {
      std::string vals;
      for (const auto& v : p.values) vals += (vals.empty() ? "" : ", ") + v;
      o << "| " << p.name << " | | {" << vals << "} | " << q.choice << " | | |\n";
    } else {
      o << "| " << p.name << " | " << num(p.start) << " | [" << num(p.lo) << ", " << num(p.hi)
        << "] | " << num(q.value) << " | " << (std::isfinite(q.sigma) ? num(q.sigma) : "-") << " | "
        << (q.active_bound.empty() ? "-" : q.active_bound) << " |\n";
    }
  }
  if (final_failure.empty())
    o << "\n## Targets\n\nAchieved: by the calibrated design's characterisation (`characterisation/`: the whole "
         "stroke, every pressure); search: by the search's last evaluation there.\n\n";
  else
    o << "\n## Targets\n\n**The calibrated design's own characterisation (the whole stroke, every pressure) "
         "failed**: "
      << final_failure
      << "\n\nSo nothing below is confirmed by it: achieved repeats the search's last evaluation (under its "
         "overrides), and every target counts as not met.\n\n";
  o << "| target | value | tolerance | achieved | deviation | met | search |\n|---|---|---|---|---|---|---|\n";
  for (std::size_t k = 0; k < plan.targets.size(); ++k) {
    const auto& g = plan.targets[k];
    const auto& t = r.targets[k];
    const double a = t.achieved;
    o << "| " << g.label << " (" << g.unit() << ") | " << num(g.value) << " | " << num(g.tolerance) << " | "
      << num(a) << (t.extrapolated ? " (beyond the sweep: extrapolated with the fitted k)" : "") << " | "
      << (g.value != 0 ? format("%+.2f%%", 100 * (a - g.value) / g.value) : "-") << " | " << (t.met ? "yes" : "**no**")
      << " | " << num(search.targets[k].achieved) << " |\n";
  }
  if (!plan.constraints.empty()) {
    o << "\n## Constraints\n\n| constraint | calibrated design | satisfied | search |\n|---|---|---|---|\n";
    for (std::size_t k = 0; k < plan.constraints.size(); ++k)
      o << "| " << plan.constraints[k].label() << " | "
        << (plan.constraints[k].kind == calib::Constraint::Kind::stress
                ? format("%.3f of the allowable", r.constraints[k].value)
                : format("smallest dF/dx %.4g N/mm", r.constraints[k].value))
        << " | " << (r.constraints[k].satisfied ? "yes" : "**no**") << " | "
        << format("%.4g", search.constraints[k].value) << " |\n";
  }
  if (!r.all_met) {
    o << "\n## What is not met, and why\n\n";
    std::string active;
    for (std::size_t i = 0; i < plan.parameters.size(); ++i)
      if (!r.parameters[i].active_bound.empty())
        active += (active.empty() ? "" : ", ") + plan.parameters[i].name + " at its " + r.parameters[i].active_bound +
                  " bound";
    for (std::size_t k = 0; k < plan.targets.size(); ++k)
      if (!r.targets[k].met)
        o << "- " << plan.targets[k].label << ": " << num(r.targets[k].achieved) << " against "
          << num(plan.targets[k].value) << " +- " << num(plan.targets[k].tolerance)
          << (r.targets[k].extrapolated ? " (the force is never reached within the sweep)" : "") << ".\n";
    for (std::size_t k = 0; k < plan.constraints.size(); ++k)
      if (!r.constraints[k].satisfied) o << "- constraint " << plan.constraints[k].label() << " violated.\n";
    o << "- Active bounds: " << (active.empty() ? "none (a compromise between targets, or a local minimum)" : active)
      << ".\n";
    if (!plan.evaluation_overrides.empty()) {
      std::string ev;
      for (const auto& e : plan.evaluation_overrides) ev += (ev.empty() ? "" : ", ") + e.text();
      o << "- The search ran with evaluate_with = " << ev << ": what it met but the calibrated design's whole "
        << "characterisation does not lies in what those overrides left out.\n";
    }
  }
  const auto& id = r.identifiability;
  o << "\n## Identifiability\n\nSingular values of the target Jacobian (scaled parameters): ";
  for (Eigen::Index k = 0; k < id.singular_values.size(); ++k)
    o << (k ? ", " : "") << format("%.4g", id.singular_values(k));
  o << "; condition " << format("%.3g", id.condition) << ". ";
  std::size_t ci = 0;
  std::string undetermined;
  for (const auto& p : plan.parameters)
    if (!p.discrete()) {
      if (!id.determined.empty() && !id.determined[ci]) undetermined += (undetermined.empty() ? "" : ", ") + p.name;
      ++ci;
    }
  o << (undetermined.empty() ? "The targets determine every parameter."
                             : "The targets do not determine: " + undetermined + ".")
    << " sigma is the parameter change that moves the targets by one tolerance (sqrt(diag((J^T J)^+))).\n";
  if (id.correlation.rows() > 1) {
    o << "\nCorrelations:\n\n|";
    for (const auto& p : plan.parameters)
      if (!p.discrete()) o << " | " << p.name;
    o << " |\n|---";
    for (Eigen::Index b = 0; b < id.correlation.cols(); ++b) o << "|---";
    o << "|\n";
    ci = 0;
    for (const auto& p : plan.parameters) {
      if (p.discrete()) continue;
      o << "| " << p.name;
      for (Eigen::Index b = 0; b < id.correlation.cols(); ++b)
        o << " | " << (std::isfinite(id.correlation(ci, b)) ? format("%.3f", id.correlation(ci, b)) : "-");
      o << " |\n";
      ++ci;
    }
  }
  o << "\n## Cost\n\n"
    << r.iterations << " Ipopt iterations, " << r.evaluations << " characterisations of one diaphragm ("
    << r.failed_evaluations << " failed: Ipopt backed off), " << format("%.1f", r.seconds) << " s wall, " << plan.jobs
    << " at once. Gradients: " << (plan.central ? "central" : "forward")
    << " differences of the characterisation, step " << num(plan.fd_step) << " of each bound range; "
    << (plan.morph ? "each Ipopt run moves one mesh (of its starting point) onto every "
                     "point it evaluates (fixed topology: a smooth objective), its answer "
                     "is re-characterised on a fresh mesh, and another run starts there "
                     "when that moved it"
                   : "a fresh mesh at every evaluation")
    << ".\n";
  if (!r.notes.empty()) {
    o << "\nNotes:\n\n";
    for (const auto& n : r.notes) o << "- " << n << "\n";
  }
  o << "\n![history](calibration_history.png)\n\nThe calibrated configuration is `calibrated.toml`; "
    << (final_failure.empty() ? "its characterisation (curves, shapes, parameter file) is in `characterisation/`.\n"
                              : "its characterisation failed (above), so there is no `characterisation/`.\n");
  return o.str();
}

// The run's first line on stderr: what is calibrated against how many targets.
void say_plan(const calib::CalibrationPlan& plan, const Progress& progress) {
  std::string names;
  for (const auto& p : plan.parameters) names += (names.empty() ? "" : ", ") + p.name;
  progress.say("calibrating " + names + " against " + std::to_string(plan.targets.size()) + " targets (" +
               std::to_string(plan.jobs) + " evaluations at once)");
}

// The search's progress on stderr: each Ipopt iteration (with the continuous parameters' values), each note.
calib::CalibrationObserver progress_observer(const calib::CalibrationPlan& plan, const Progress& progress) {
  calib::CalibrationObserver obs;
  obs.iteration = [&plan, &progress](const calib::IterationRecord& it) {
    std::string line = "iteration " + std::to_string(it.iteration) + ": objective " + format("%.4g", it.objective) +
                       ", constraint violation " + format("%.3g", it.constraint_violation) + ", " +
                       std::to_string(it.evaluations) + " evaluations, " + format("%.1f s", it.seconds);
    std::size_t ci = 0;
    for (const auto& p : plan.parameters)
      if (!p.discrete() && ci < it.theta.size()) line += ", " + p.name + " = " + format("%.6g", it.theta[ci++]);
    progress.say(line);
  };
  obs.note = [&progress](const std::string& n) { progress.say("  " + n); };
  return obs;
}

// calibrated.toml: the configuration with the --set values and the fitted ones written in; returns its text.
std::string write_calibrated_config(const OutputFolder& out, const Args& a, const calib::CalibrationPlan& plan,
                                    const std::vector<Override>& overrides, const calib::CalibrationResult& r) {
  std::vector<Override> all = overrides;
  all.insert(all.end(), r.fitted.begin(), r.fitted.end());
  const std::string text = calib::text_with_values(plan.config_text, a.config, all);
  write_text_atomically(out.path("calibrated.toml"), text);
  return text;
}

// The calibrated design characterised as the user will characterise it, its shapes captured for the plots.
calib::Result characterise_calibrated(const calib::Case& c, StateCapture& capture) {
  calib::Observer cobs;
  cobs.on_state = [&](const calib::DiaphragmCase& d, const fem::AxisymmetricSolid& solid, const fem::Vector& x,
                      const calib::SweepRow* row) { capture(d, solid, x, row); };
  cobs.on_restart = [&](const calib::DiaphragmCase& d) { capture.forget(d.name()); };
  return calib::characterise(c, cobs);
}

// characterisation/: the calibrated design's curves, shapes and files.
void write_characterisation(const OutputFolder& out, const calib::Case& c, const calib::Result& cr,
                            const StateCapture& capture) {
  OutputFolder sub(out.dir() / "characterisation");
  for (const auto& d : cr.diaphragms) {
    write_curve_plots(sub, d);
    (void)write_shape_plots(sub, d.name, capture.shapes(d.name), d.coefficients.load_case, &d.coefficients);
  }
  write_characterisation_files(sub, c, cr);
  sub.commit();
}

// The targets and constraints of `rf` (the search's result) as the calibrated design's characterisation `cr`
// gives them.
void measure_calibrated(const calib::CalibrationPlan& plan, const calib::Result& cr, calib::CalibrationResult& rf) {
  std::vector<const calib::DiaphragmResult*> runs;
  for (const auto& d : cr.diaphragms) runs.push_back(&d);
  const calib::Measures m = calib::measure(plan, runs);
  if (m.ok) {
    rf.all_met = true;
    for (std::size_t k = 0; k < plan.targets.size(); ++k) {
      const auto& g = plan.targets[k];
      auto& t = rf.targets[k];
      t.achieved = m.targets[k];
      t.extrapolated = m.extrapolated[k];
      t.residual = g.weight * (t.achieved - g.value) / g.tolerance;
      t.met = std::abs(t.achieved - g.value) <= g.tolerance && !t.extrapolated;
      rf.all_met = rf.all_met && t.met;
    }
    for (std::size_t k = 0; k < plan.constraints.size(); ++k) {
      auto& c = rf.constraints[k];
      c.value = m.constraints[k];
      c.satisfied = plan.constraints[k].kind == calib::Constraint::Kind::stress ? c.value <= 1.0 : c.value >= 0.0;
      rf.all_met = rf.all_met && c.satisfied;
    }
  } else {
    rf.all_met = false;
    rf.notes.push_back("the calibrated design's characterisation cannot be measured: " + m.failure);
  }
}

// Nothing the search found is confirmed when the calibrated design's characterisation failed: no target of `rf`
// met, no constraint satisfied; returns the failures in one line.
std::string confirm_nothing(const calib::Result& cr, calib::CalibrationResult& rf) {
  std::string final_failure;
  rf.all_met = false;
  for (auto& t : rf.targets) t.met = false;
  for (auto& k : rf.constraints) k.satisfied = false;
  for (const calib::Failure* f : cr.failures()) {
    final_failure += (final_failure.empty() ? "" : "; ") + f->message;
    rf.notes.push_back("the calibrated design's characterisation failed: " + f->message);
  }
  return final_failure;
}

// calibration.json, the history plot, report.md and provenance.json, then the folder committed; returns the
// report. rf: the outcomes as the calibrated design's characterisation gives them; r: as the search saw them.
std::string write_calibration_files(OutputFolder& out, const Args& a, const std::vector<Override>& overrides,
                                    const calib::CalibrationPlan& plan, const calib::CalibrationResult& rf,
                                    const calib::CalibrationResult& r, const std::string& final_failure) {
  ConfigTable root = ConfigTable::parse_file(a.config, overrides);
  (void)calib::read_calibration(root, a.config, plan.config_text, overrides);
  (void)calib::read_case(root);
  Provenance prov = make_provenance(root);
  prov.note("calibration", r.status + "; " + std::to_string(r.evaluations) + " evaluations");
  write_text_atomically(out.path("calibration.json"), calibration_json(plan, rf, r, prov).dump(2) + "\n");
  plot_history(out, plan, r);
  const std::string rep = report(plan, rf, prov, r, final_failure);
  write_text_atomically(out.path("report.md"), rep);
  write_text_atomically(out.path("provenance.json"), prov.to_json().dump(2) + "\n");
  out.commit();
  return rep;
}

int calibrate(const Args& a) {
  const std::vector<Override> overrides = overrides_of(a.set);
  calib::CalibrationPlan plan = calib::load_calibration(a.config, overrides);
  if (a.jobs > 0) plan.jobs = a.jobs;
  OutputFolder out(a.out);
  Progress progress(a.quiet);
  say_plan(plan, progress);
  const calib::CalibrationResult r = calib::calibrate(plan, progress_observer(plan, progress));
  if (!r.ok) {
    std::fprintf(stderr, "diaphragm: calibration failed: %s\n", r.status.c_str());
    for (const auto& n : r.notes) std::fprintf(stderr, "diaphragm: %s\n", n.c_str());
    return 1;
  }
  // The calibrated configuration (the --set values and the fitted ones written in), characterised as the user
  // will characterise it.
  const std::string text = write_calibrated_config(out, a, plan, overrides, r);
  progress.say("characterising the calibrated design");
  calib::Case c = calib::build_case_from_text(text, "calibrated.toml");
  calib::mesh_case(c);
  StateCapture capture(false);
  const calib::Result cr = characterise_calibrated(c, capture);
  std::string final_failure;
  // The outcomes as the calibrated design's own characterisation gives them: what the user gets.
  calib::CalibrationResult rf = r;
  if (cr.ok()) {
    write_characterisation(out, c, cr, capture);
    measure_calibrated(plan, cr, rf);
  } else {
    final_failure = confirm_nothing(cr, rf);
  }
  const std::string rep = write_calibration_files(out, a, overrides, plan, rf, r, final_failure);
  std::fputs(rep.c_str(), stdout);
  if (!cr.ok()) {
    for (const calib::Failure* f : cr.failures())
      std::fprintf(stderr, "diaphragm: the calibrated design's characterisation failed: %s\n", f->message.c_str());
    return 1;
  }
  return rf.all_met ? 0 : 1;
}

}  // namespace

Command add_calibrate_command(CLI::App& app) {
  auto a = std::make_shared<Args>();
  Command c;
  c.sub = app.add_subcommand("calibrate",
                             "Geometry calibration and inverse design: the dimensions that give target "
                             "coefficients (Ipopt over the characterisation)");
  c.sub->add_option("config", a->config, "TOML file with the diaphragms and a [calibrate] table")
      ->required()
      ->check(CLI::ExistingFile);
  c.sub->add_option("--out", a->out, "output directory")->required();
  c.sub->add_option("--jobs", a->jobs, "evaluations of one gradient at once (default: [calibrate] jobs)")
      ->check(CLI::Range(1, 64));
  add_set_option(c.sub, a->set);
  add_quiet_flag(c.sub, a->quiet);
  c.run = [a] { return calibrate(*a); };
  return c;
}

}  // namespace diaphragm::app
