#include "app/amplifier_files.hpp"

#include "common/atomic_file.hpp"
#include "common/error.hpp"
#include "common/format.hpp"
#include "common/plot.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

namespace diaphragm::app {

namespace {

using calib::ReferenceValues;
using json = nlohmann::ordered_json;

// %.9g, and an empty field for a value not known (a CSV reader takes it as missing).
std::string cell(double v) { return std::isfinite(v) ? format("%.9g", v) : std::string(); }
std::string cell4(double v) { return std::isfinite(v) ? num(v, 4) : std::string("-"); }
json jnum(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

const calib::MapPoint* at(const std::vector<calib::MapPoint>& map, double x1, double x2, double angle) {
  return calib::find_point(map, x1, x2, angle);
}

std::string far_map_csv(const std::vector<calib::MapPoint>& map) {
  std::ostringstream o;
  o << "x1_mm,x2_set_mm,initial_volume_deg,cd_on_stop,F1_N,F2_N,p_MPa,FAR,x2_mm,past_crease,unstable,extrapolated,status\n";
  for (const auto& m : map) {
    const auto& s = m.state;
    o << cell(s.x1_mm) << "," << cell(m.x2_set_mm) << "," << cell(m.angle_deg) << ",";
    if (s.ok) {
      o << (s.on_stop ? 1 : 0) << "," << cell(s.F1_N) << "," << cell(s.F2_N) << "," << cell(s.p_MPa) << ","
        << cell(s.FAR) << "," << cell(s.x2_mm) << "," << (s.past_crease ? 1 : 0) << "," << (s.unstable ? 1 : 0) << "," << (s.extrapolated ? 1 : 0)
        << ",ok\n";
    } else {
      o << ",,,,,,,,,\"" << s.why << "\"\n";
    }
  }
  return o.str();
}

std::string poly_text(const std::vector<double>& c) {
  std::string s;
  for (std::size_t k = c.size(); k-- > 0;) {
    const double v = c[k];
    std::string term = num(std::abs(v), 4);
    if (k >= 2) term += " x1^" + std::to_string(k);
    else if (k == 1) term += " x1";
    if (s.empty()) s = (v < 0 ? "-" : "") + term;
    else s += (v < 0 ? " - " : " + ") + term;
  }
  return s.empty() ? "0" : s;
}

// ---- pictures ----

// One panel as NAME.png and NAME.svg.
void write_figure(const OutputFolder& out, const std::string& name, const plot::Panel& p, int height_px) {
  plot::Figure fig;
  fig.panels = {p};
  fig.height_px = height_px;
  plot::write_png(fig, out.path(name + ".png"));
  plot::write_svg(fig, out.path(name + ".svg"));
}

void far_heat_map(const OutputFolder& out, const AmplifierRun& run) {
  const auto& a = run.analysis;
  const auto& o = run.plan->map;
  plot::Panel p;
  p.title = "FAR = F2 / F1, initial volume 0 deg (model); critical curves: model solid, measured dashed";
  p.x.label = "x1, RD stroke (mm)";
  p.y.label = "x2 set, CD stop (mm)";
  p.legend = plot::LegendPosition::none;
  plot::FieldLayer f;
  f.label = "FAR";
  double vmax = 0;
  for (std::size_t j = 0; j + 1 < o.x2_set_mm.size(); ++j)
    for (std::size_t i = 0; i + 1 < o.x1_mm.size(); ++i) {
      const calib::MapPoint* c[4] = {at(a.map, o.x1_mm[i], o.x2_set_mm[j], 0), at(a.map, o.x1_mm[i + 1], o.x2_set_mm[j], 0),
                                     at(a.map, o.x1_mm[i + 1], o.x2_set_mm[j + 1], 0), at(a.map, o.x1_mm[i], o.x2_set_mm[j + 1], 0)};
      double v[4];
      bool ok = true;
      for (int k = 0; k < 4; ++k) {
        ok = ok && c[k] && c[k]->state.ok && std::isfinite(c[k]->state.FAR);
        v[k] = ok ? std::max(0.0, c[k]->state.FAR) : 0;
      }
      if (!ok) continue;
      const double x0 = o.x1_mm[i], x1 = o.x1_mm[i + 1], y0 = o.x2_set_mm[j], y1 = o.x2_set_mm[j + 1];
      f.triangles.push_back({x0, y0, x1, y0, x1, y1});
      f.values.push_back((v[0] + v[1] + v[2]) / 3);
      f.triangles.push_back({x0, y0, x1, y1, x0, y1});
      f.values.push_back((v[0] + v[2] + v[3]) / 3);
      vmax = std::max({vmax, v[0], v[1], v[2], v[3]});
    }
  f.range = std::make_pair(0.0, vmax > 0 ? vmax : 1.0);
  if (!f.triangles.empty()) p.field = f;
  int color = 0;
  for (const auto& c : a.curves) {
    plot::Series s;
    s.label = "FAR " + num(c.level);
    s.x = c.x1_mm, s.y = c.x2_mm;
    s.style = plot::Style::line_markers;
    s.color = color;
    s.width = 2.0;
    p.series.push_back(s);
    if (run.plan->experiments)
      for (const auto& e : run.plan->experiments->curves)
        if (std::abs(e.level - c.level) < 1e-9) {
          plot::Series d;
          d.color = color;
          d.dash = plot::Dash::dashed;
          for (double x = o.x1_mm.front(); x <= o.x1_mm.back() + 1e-9; x += 0.05) {
            const double y = calib::polyval(e.poly, x);
            if (y >= o.x2_set_mm.front() && y <= o.x2_set_mm.back()) d.x.push_back(x), d.y.push_back(y);
          }
          p.series.push_back(d);
        }
    ++color;
  }
  p.x.range = std::make_pair(o.x1_mm.front(), o.x1_mm.back());
  p.y.range = std::make_pair(o.x2_set_mm.front(), o.x2_set_mm.back());
  write_figure(out, "far_map", p, 480);
}

// FAR (or a force) against x1 for a few stop settings, the measured points beside.
void against_x1(const OutputFolder& out, const AmplifierRun& run) {
  const auto& a = run.analysis;
  const auto& o = run.plan->map;
  std::vector<double> sets;
  for (double s : {0.0, 0.4, 0.8, 1.2})
    for (double x : o.x2_set_mm)
      if (std::abs(x - s) < 1e-9) sets.push_back(x);
  if (sets.empty()) sets = {o.x2_set_mm.front(), o.x2_set_mm.back()};
  plot::Panel pf, p1, p2;
  pf.title = "FAR against the RD stroke (cf. Fig. 18b); markers measured";
  pf.x.label = p1.x.label = p2.x.label = "x1 (mm)";
  pf.y.label = "FAR";
  p1.title = "F1, motor force (cf. Fig. 16)";
  p1.y.label = "F1 (N)";
  p2.title = "F2, force on the stop";
  p2.y.label = "F2 (N)";
  pf.legend = plot::LegendPosition::top_left;
  p1.legend = p2.legend = plot::LegendPosition::top_left;
  int color = 0;
  for (double s : sets) {
    plot::Series sf, s1, s2;
    sf.label = s1.label = s2.label = "x2 set " + num(s) + " mm";
    sf.color = s1.color = s2.color = color;
    for (double x : o.x1_mm) {
      const calib::MapPoint* m = at(a.map, x, s, 0);
      if (!m || !m->state.ok) continue;
      // FAR only where the motor pushes (x1 > 0): at and below 0 F1 is ~0 and the ratio means nothing.
      if (x > 0 && std::isfinite(m->state.FAR)) sf.x.push_back(x), sf.y.push_back(m->state.FAR);
      s1.x.push_back(x), s1.y.push_back(m->state.F1_N);
      s2.x.push_back(x), s2.y.push_back(m->state.F2_N);
    }
    pf.series.push_back(sf), p1.series.push_back(s1), p2.series.push_back(s2);
    if (run.plan->experiments) {
      plot::Series e;
      e.style = plot::Style::markers;
      e.color = color;
      e.marker_size = 1.3;
      for (const auto& q : run.plan->experiments->points)
        if (q.angle_deg == 0 && std::abs(q.x2_set_mm - s) < 1e-9 && std::isfinite(q.FAR)) e.x.push_back(q.x1_mm), e.y.push_back(q.FAR);
      if (!e.x.empty()) pf.series.push_back(e);
    }
    ++color;
  }
  // Room above the curves for the legend (top left, where the curves start low).
  for (plot::Panel* q : {&pf, &p1, &p2}) {
    double lo = 0, hi = 0;
    for (const auto& se : q->series)
      for (double y : se.y) lo = std::min(lo, y), hi = std::max(hi, y);
    q->y.range = std::make_pair(lo, hi + 0.45 * (hi - lo));
  }
  plot::Figure fig;
  fig.panels = {pf, p1, p2};
  fig.columns = 1;
  fig.height_px = 1020;
  plot::write_png(fig, out.path("far_vs_x1.png"));
  plot::write_svg(fig, out.path("far_vs_x1.svg"));
}

// The measurements beside the model as configured (dashed) and with the fitted chamber compliance (solid).
void comparison_plot(const OutputFolder& out, const AmplifierRun& run) {
  const auto& ex = *run.plan->experiments;
  const auto& o = run.plan->map;
  std::vector<double> sets;
  for (const auto& q : ex.points)
    if (q.angle_deg == 0 && std::isfinite(q.FAR) && std::find(sets.begin(), sets.end(), q.x2_set_mm) == sets.end())
      sets.push_back(q.x2_set_mm);
  std::sort(sets.begin(), sets.end());
  plot::Panel p;
  p.title = "FAR beside the measurements (markers): model dashed; with the chamber compliance fitted to F2 at one "
            "point solid";
  p.x.label = "x1 (mm)";
  p.y.label = "FAR";
  p.legend = plot::LegendPosition::top_left;
  int color = 0;
  double top = 0;
  for (double s : sets) {
    plot::Series model, fitted, meas;
    model.color = fitted.color = meas.color = color;
    model.dash = plot::Dash::dashed;
    fitted.label = "x2 set " + num(s) + " mm";
    for (double x : o.x1_mm) {
      const calib::MapPoint* m = at(run.analysis.map, x, s, 0);
      if (x <= 0) continue;  // F1 ~ 0: the ratio means nothing
      if (m && m->state.ok && std::isfinite(m->state.FAR))
        model.x.push_back(x), model.y.push_back(m->state.FAR), top = std::max(top, m->state.FAR);
      const calib::MapPoint* f = at(run.analysis.fitted_map, x, s, 0);
      if (f && f->state.ok && std::isfinite(f->state.FAR))
        fitted.x.push_back(x), fitted.y.push_back(f->state.FAR), top = std::max(top, f->state.FAR);
    }
    meas.style = plot::Style::markers;
    meas.marker_size = 1.4;
    for (const auto& q : ex.points)
      if (q.angle_deg == 0 && q.x2_set_mm == s && std::isfinite(q.FAR))
        meas.x.push_back(q.x1_mm), meas.y.push_back(q.FAR), top = std::max(top, q.FAR);
    p.series.push_back(model);
    if (!fitted.x.empty()) p.series.push_back(fitted);
    p.series.push_back(meas);
    ++color;
  }
  p.y.range = std::make_pair(0.0, 1.45 * top);
  p.x.range = std::make_pair(o.x1_mm.front(), o.x1_mm.back());
  write_figure(out, "comparison", p, 440);
}

void critical_curves_plot(const OutputFolder& out, const AmplifierRun& run) {
  plot::Panel p;
  p.title = "Critical curves FAR = level (cf. Fig. 19): model points and fit solid, measured (Table 5) dashed";
  p.x.label = "x1 (mm)";
  p.y.label = "x2 set (mm)";
  p.legend = plot::LegendPosition::top_left;
  const auto& o = run.plan->map;
  int color = 0;
  for (const auto& c : run.analysis.curves) {
    plot::Series pts, fit;
    pts.label = "FAR " + num(c.level) + " (model)";
    pts.style = plot::Style::markers;
    pts.x = c.x1_mm, pts.y = c.x2_mm;
    pts.color = fit.color = color;
    if (!c.x1_mm.empty())
      for (double x = c.x1_mm.front(); x <= c.x1_mm.back() + 1e-9; x += 0.05)
        fit.x.push_back(x), fit.y.push_back(calib::polyval(c.poly, x));
    p.series.push_back(pts);
    if (!fit.x.empty()) p.series.push_back(fit);
    if (run.plan->experiments)
      for (const auto& e : run.plan->experiments->curves)
        if (std::abs(e.level - c.level) < 1e-9) {
          plot::Series d;
          d.label = "FAR " + num(c.level) + " (measured)";
          d.color = color;
          d.dash = plot::Dash::dashed;
          for (double x = o.x1_mm.front(); x <= o.x1_mm.back() + 1e-9; x += 0.05) {
            const double y = calib::polyval(e.poly, x);
            if (y >= o.x2_set_mm.front() - 0.05 && y <= o.x2_set_mm.back() + 0.05) d.x.push_back(x), d.y.push_back(y);
          }
          p.series.push_back(d);
        }
    ++color;
  }
  p.x.range = std::make_pair(o.x1_mm.front(), o.x1_mm.back());
  p.y.range = std::make_pair(o.x2_set_mm.front() - 0.05, o.x2_set_mm.back() + 0.05);
  write_figure(out, "critical_curves", p, 440);
}

void initial_volume_plot(const OutputFolder& out, const AmplifierRun& run) {
  const auto& o = run.plan->map;
  const double s = o.x2_set_mm.front();
  plot::Panel p;
  p.title = "Forces against x1 for the initial volumes, CD set " + num(s) + " mm (cf. Fig. 20): F1 solid, F2 dashed";
  p.x.label = "x1 (mm)";
  p.y.label = "force (N)";
  p.legend = plot::LegendPosition::top_left;
  int color = 0;
  for (double angle : o.angles_deg) {
    plot::Series f1, f2;
    f1.label = num(angle) + " deg: F1";
    f2.label = num(angle) + " deg: F2";
    f1.color = f2.color = color;
    f2.dash = plot::Dash::dashed;
    for (double x : o.x1_mm) {
      const calib::MapPoint* m = at(run.analysis.map, x, s, angle);
      if (!m || !m->state.ok) continue;
      f1.x.push_back(x), f1.y.push_back(m->state.F1_N);
      f2.x.push_back(x), f2.y.push_back(m->state.F2_N);
    }
    p.series.push_back(f1), p.series.push_back(f2);
    if (run.plan->experiments) {
      plot::Series e;
      e.style = plot::Style::markers;
      e.color = color;
      for (const auto& q : run.plan->experiments->points)
        if (std::abs(q.angle_deg - angle) < 1e-9 && std::abs(q.x2_set_mm - s) < 1e-9) {
          if (std::isfinite(q.F1_N)) e.x.push_back(q.x1_mm), e.y.push_back(q.F1_N);
          if (std::isfinite(q.F2_N)) e.x.push_back(q.x1_mm), e.y.push_back(q.F2_N);
        }
      if (!e.x.empty()) {
        e.label = num(angle) + " deg measured";
        p.series.push_back(e);
      }
    }
    ++color;
  }
  write_figure(out, "initial_volume", p, 440);
}

// ---- the stress over the operating envelope ----

struct EnvelopeStress {
  double max_MPa = 0, x_mm = 0, p_MPa = 0;
  bool past_crease = false;
  double p_lo = 0, p_hi = 0;  // the sampled pressures the envelope covers
};

// The largest stress (outside the exclusion radius) over the samples inside the envelope: strokes the map
// visits and the pressure levels that bracket its pressures. Past-crease stations are reported apart.
EnvelopeStress envelope_stress(const std::vector<calib::ResponseSample>& s, double x_lo, double x_hi, double p_lo,
                               double p_hi, bool with_crease) {
  std::vector<double> levels;
  for (const auto& a : s) levels.push_back(a.p_MPa);
  std::sort(levels.begin(), levels.end());
  levels.erase(std::unique(levels.begin(), levels.end()), levels.end());
  double lo = levels.front(), hi = levels.back();
  for (double l : levels) {
    if (l <= p_lo) lo = l;
    if (l >= p_hi) {
      hi = l;
      break;
    }
  }
  EnvelopeStress e;
  e.p_lo = lo, e.p_hi = hi;
  for (const auto& a : s) {
    if (a.unstable || a.p_MPa < lo - 1e-12 || a.p_MPa > hi + 1e-12) continue;
    if (a.x_mm < x_lo - 1e-9 || a.x_mm > x_hi + 1e-9) continue;
    if (a.past_crease != with_crease) continue;
    if (a.max_von_mises_MPa > e.max_MPa) e.max_MPa = a.max_von_mises_MPa, e.x_mm = a.x_mm, e.p_MPa = a.p_MPa, e.past_crease = a.past_crease;
  }
  return e;
}

}  // namespace

std::string response_csv(const std::vector<calib::ResponseSample>& samples) {
  std::ostringstream o;
  o << "x_mm,p_MPa,F_N,V_mm3,W_mJ,max_von_mises_MPa,past_crease,unstable\n";
  for (const auto& s : samples)
    o << format("%.9g,%.9g,%.9g,%.9g,%.9g,%.6g,%d,%d\n", s.x_mm, s.p_MPa, s.F_N, s.V_mm3, s.W_mJ, s.max_von_mises_MPa,
                s.past_crease ? 1 : 0, s.unstable ? 1 : 0);
  return o.str();
}

std::vector<calib::ResponseSample> read_response_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError("--reuse", "cannot read " + path);
  std::string line;
  std::getline(in, line);
  if (line.rfind("x_mm,p_MPa,F_N,V_mm3,W_mJ", 0) != 0)
    throw InputError("--reuse", path + ":1: not a response file (header x_mm,p_MPa,F_N,V_mm3,W_mJ,...)");
  std::vector<calib::ResponseSample> out;
  for (int n = 2; std::getline(in, line); ++n) {
    if (line.empty()) continue;
    calib::ResponseSample s;
    int crease = 0, unstable = 0;
    if (std::sscanf(line.c_str(), "%lf,%lf,%lf,%lf,%lf,%lf,%d,%d", &s.x_mm, &s.p_MPa, &s.F_N, &s.V_mm3, &s.W_mJ,
                    &s.max_von_mises_MPa, &crease, &unstable) != 8)
      throw InputError("--reuse", path + ":" + std::to_string(n) + ": expected 8 numbers");
    s.past_crease = crease != 0, s.unstable = unstable != 0;
    out.push_back(s);
  }
  return out;
}

// The parts of the amplifier's files: each CSV or JSON, then report.md section by section.
struct Stresses {
  EnvelopeStress s1, s1c, s2;  // the driver's (and past its crease onset), the driven one's
  double allowable = 0;
};

// Critical curves: the points, and the polynomials in the form of Table 5.
void write_curve_files(const OutputFolder& out, const AmplifierRun& run) {
  const calib::Case& c = *run.c;
  const auto& a = run.analysis;
    std::ostringstream o;
    o << "FAR,x1_mm,x2_set_mm\n";
    for (const auto& k : a.curves)
      for (std::size_t i = 0; i < k.x1_mm.size(); ++i) o << cell(k.level) << "," << cell(k.x1_mm[i]) << "," << cell(k.x2_mm[i]) << "\n";
    write_text_atomically(out.path("critical_curves.csv"), o.str());
    json j = json::array();
    for (const auto& k : a.curves) {
      json e;
      e["FAR"] = k.level;
      e["x1_mm"] = k.x1_mm;
      e["x2_set_mm"] = k.x2_mm;
      e["poly_lowest_first"] = k.poly;
      e["expression"] = "x2 = " + poly_text(k.poly);
      e["rms_mm"] = k.rms_mm;
      j.push_back(e);
    }
    json doc;
    doc["tool"] = c.provenance.tool;
    doc["case_hash"] = c.provenance.case_hash;
    doc["curves"] = j;
    write_text_atomically(out.path("critical_curves.json"), doc.dump(2) + "\n");
  
}

// The comparison with measurements.
void write_comparison_csv(const OutputFolder& out, const AmplifierRun& run) {
  const auto& a = run.analysis;
  if (!a.comparison.empty()) {
    std::ostringstream o;
    o << "group,quantity,unit,measured,model,model_fitted_chamber,note\n";
    for (const auto& r : a.comparison)
      o << r.group << ",\"" << r.what << "\"," << r.unit << "," << cell(r.measured) << "," << cell(r.model) << ","
        << cell(r.model_fitted) << ",\"" << r.note << "\"\n";
    write_text_atomically(out.path("comparison.csv"), o.str());
  }
}

// The FE check.
void write_fe_check_csv(const OutputFolder& out, const AmplifierRun& run) {
    std::ostringstream o;
    o << "x1_mm,x2_set_mm,status,p_fe_MPa,p_surface_MPa,F1_fe_N,F1_surface_N,F2_fe_N,F2_surface_N,rel_p,rel_F1,rel_F2,fe_solves\n";
    for (const auto& k : run.checks)
      o << cell(k.x1_mm) << "," << cell(k.x2_set_mm) << "," << (k.ok ? "ok" : "\"" + k.why + "\"") << ","
        << cell(k.ok ? k.fe.p_MPa : NAN) << "," << cell(k.surface.p_MPa) << "," << cell(k.ok ? k.fe.F1_N : NAN) << ","
        << cell(k.surface.F1_N) << "," << cell(k.ok ? k.fe.F2_N : NAN) << "," << cell(k.surface.F2_N) << ","
        << cell(k.ok ? k.rel_p : NAN) << "," << cell(k.ok ? k.rel_F1 : NAN) << "," << cell(k.ok ? k.rel_F2 : NAN) << ","
        << k.fe_solves << "\n";
    write_text_atomically(out.path("fe_check.csv"), o.str());
  
}

// Stresses over the envelope the map visits.
Stresses envelope_stresses(const AmplifierRun& run) {
  const calib::Case& c = *run.c;
  const calib::AmplifierPlan& plan = *run.plan;
  const auto& a = run.analysis;
  double x2_lo = 1e300, x2_hi = -1e300;
  for (const auto& m : a.map)
    if (m.state.ok) x2_lo = std::min(x2_lo, m.state.x2_mm), x2_hi = std::max(x2_hi, m.state.x2_mm);
  Stresses st;
  st.s1 = envelope_stress(run.driver_samples, plan.map.x1_mm.front(), plan.map.x1_mm.back(),
                                            a.p_min_MPa, a.p_max_MPa, false);
  st.s1c = envelope_stress(run.driver_samples, plan.map.x1_mm.front(), plan.map.x1_mm.back(),
                                             a.p_min_MPa, a.p_max_MPa, true);
  st.s2 = envelope_stress(run.driven_samples, -x2_hi, -x2_lo, a.p_min_MPa, a.p_max_MPa, false);
  st.allowable = c.material.strength.allowable();
  return st;
}

// amplifier.json: everything a script reads.
json amplifier_json(const AmplifierRun& run, const Stresses& st) {
  const calib::Case& c = *run.c;
  const calib::AmplifierPlan& plan = *run.plan;
  const auto& a = run.analysis;
  const std::string rd = c.amplifier->driver, cd = c.amplifier->driven;
  json j;
  j["tool"] = c.provenance.tool;
  j["case_hash"] = c.provenance.case_hash;
  j["response_hash"] = run.response_hash;
  if (!run.reused_from.empty()) j["responses_reused_from"] = run.reused_from;
  j["signs"] = "x1: shaft 1 into the liquid; x2: shaft 2 out of it (towards the load); F1 the motor's force, F2 the "
               "force on the load or stop; V_driver(x1, p) + V_driven(-x2, p) + dV0 = C p";
  json ch;
  ch["extra_compliance_mm3_per_MPa"] = plan.chamber.extra_compliance_mm3_per_MPa;
  ch["bulk_modulus_MPa"] = plan.chamber.bulk_modulus_MPa;
  ch["liquid_volume_mm3"] = plan.chamber.liquid_volume_mm3;
  ch["thread_pitch_mm"] = plan.map.shaft.thread_pitch_mm;
  ch["shaft_diameter_mm"] = plan.map.shaft.diameter_mm;
  ch["volume_per_180deg_mm3"] = plan.map.shaft.volume_mm3(180);
  j["chamber"] = ch;
  json est;
  est["grid_MPa"] = run.estimate.grid;
  est["p_max_estimate_MPa"] = run.estimate.p_max_MPa;
  est["how"] = run.estimate.how;
  j["pressures"] = est;
  j["sweep_failures"] = run.sweep_failures;
  auto holdout = [](const std::vector<calib::HoldOutError>& h) {
    json a = json::array();
    for (const auto& e : h)
      a.push_back({{"how", e.how}, {"points", e.points}, {"max_F_N", e.max_F_N}, {"rms_F_N", e.rms_F_N},
                   {"max_V_mm3", e.max_V_mm3}, {"rms_V_mm3", e.rms_V_mm3}});
    return a;
  };
  j["hold_out"] = {{rd, holdout(run.driver_holdout)}, {cd, holdout(run.driven_holdout)}};
  j["map"] = {{"points", a.map.size()}, {"unknown_points", a.unknown_points}, {"p_min_MPa", a.p_min_MPa},
              {"p_max_MPa", a.p_max_MPa}};
  json checks = json::array();
  for (const auto& k : run.checks) {
    json e{{"x1_mm", k.x1_mm}, {"x2_set_mm", k.x2_set_mm}, {"ok", k.ok}};
    if (k.ok) {
      e["fe"] = {{"p_MPa", k.fe.p_MPa}, {"F1_N", k.fe.F1_N}, {"F2_N", k.fe.F2_N}};
      e["surface"] = {{"p_MPa", k.surface.p_MPa}, {"F1_N", k.surface.F1_N}, {"F2_N", k.surface.F2_N}};
      e["rel"] = {{"p", k.rel_p}, {"F1", k.rel_F1}, {"F2", k.rel_F2}};
      e["fe_solves"] = k.fe_solves;
    } else {
      e["why"] = k.why;
    }
    checks.push_back(e);
  }
  j["fe_check"] = checks;
  j["stress"] = {{"allowable_MPa", st.allowable},
                 {rd, {{"max_MPa", st.s1.max_MPa}, {"x_mm", st.s1.x_mm}, {"p_MPa", st.s1.p_MPa},
                       {"max_past_crease_MPa", st.s1c.max_MPa}, {"pass", st.s1.max_MPa <= st.allowable}}},
                 {cd, {{"max_MPa", st.s2.max_MPa}, {"x_mm", st.s2.x_mm}, {"p_MPa", st.s2.p_MPa}, {"pass", st.s2.max_MPa <= st.allowable}}}};
  j["initial_volume"] = {{"dF1_per_180deg_N", jnum(a.dF1_per_180_N)}, {"dF2_per_180deg_N", jnum(a.dF2_per_180_N)}};
  if (a.inverse && a.inverse->ok)
    j["initial_volume"]["inverse"] = {{"dV0_from_F1_mm3", a.inverse->dV0_from_F1_mm3},
                                      {"dV0_from_F2_mm3", a.inverse->dV0_from_F2_mm3},
                                      {"dV0_both_mm3", a.inverse->dV0_both_mm3},
                                      {"one_explains_both", a.inverse->one_explains_both}};
  if (a.fitted_compliance_mm3_per_MPa)
    j["fitted_chamber"] = {{"extra_compliance_mm3_per_MPa", *a.fitted_compliance_mm3_per_MPa}, {"at", a.fitted_at},
                           {"air_volume_at_1bar_mm3", *a.fitted_compliance_mm3_per_MPa * 0.101325}};
  json cmp = json::array();
  for (const auto& r : a.comparison)
    cmp.push_back({{"group", r.group}, {"quantity", r.what}, {"unit", r.unit}, {"measured", jnum(r.measured)},
                   {"model", jnum(r.model)}, {"model_fitted_chamber", jnum(r.model_fitted)}, {"note", r.note}});
  j["comparison"] = cmp;
  return j;
}

void report_model(std::ostream& r, const AmplifierRun& run) {
  const calib::Case& c = *run.c;
  const calib::AmplifierPlan& plan = *run.plan;
  const std::string rd = c.amplifier->driver, cd = c.amplifier->driven;
  r << "# Coupled amplifier: " << rd << " drives " << cd << "\n\n";
  r << c.provenance.tool << ", case " << c.provenance.case_hash << " (input, overrides and the resolved configuration in "
    << "`provenance.json`).";
  if (!run.reused_from.empty()) r << " The FE responses were reused from `" << run.reused_from << "` (same response hash " << run.response_hash << ").";
  r << "\n\n## Model\n\n"
    << "The chamber conserves the liquid: V_" << rd << "(x1, p) + V_" << cd << "(-x2, p) + dV0 = C p, with x1 shaft 1's stroke "
    << "into the liquid, x2 shaft 2's out of it, V each diaphragm's displaced volume (its characterisation's sign), "
    << "C = " << num(plan.chamber.compliance()) << " mm^3/MPa the chamber's own compliance (extra "
    << num(plan.chamber.extra_compliance_mm3_per_MPa) << " mm^3/MPa";
  if (plan.chamber.bulk_modulus_MPa > 0)
    r << ", liquid " << num(plan.chamber.liquid_volume_mm3) << " mm^3 at K = " << num(plan.chamber.bulk_modulus_MPa) << " MPa";
  else r << ", incompressible liquid";
  r << "). Shaft 2 is free under a load of " << num(plan.map.load_N) << " N until it meets the stop at x2_set, then held. "
    << "F1 = F_" << rd << "(x1, p) is the motor's force, F2 = F_" << cd << "(-x2, p) the force on the stop; FAR = F2 / F1. "
    << "The initial volume dV0 = angle / 360 x pitch x pi d^2 / 4 = " << num(plan.map.shaft.volume_mm3(180), 4)
    << " mm^3 per 180 deg (pitch " << num(plan.map.shaft.thread_pitch_mm) << " mm, diameter "
    << num(plan.map.shaft.diameter_mm) << " mm: the paper gives neither; these are assumed, see the inverse below). "
    << "Frictionless, no hysteresis: the model is the average of the forward and return strokes the paper reports.\n\n";
}

void report_surfaces(std::ostream& r, const AmplifierRun& run) {
  const calib::Case& c = *run.c;
  const std::string rd = c.amplifier->driver, cd = c.amplifier->driven;
  r << "## Response surfaces\n\n"
    << "Stroke sweeps of each diaphragm at the pressures " ;
  for (std::size_t i = 0; i < run.estimate.grid.size(); ++i) r << (i ? ", " : "") << num(run.estimate.grid[i]);
  r << " MPa (" << run.estimate.how << "); " << run.driver_samples.size() << " + " << run.driven_samples.size()
    << " FE samples in `" << rd << "_response.csv`, `" << cd << "_response.csv`. Along x a cubic spline per pressure, "
    << "across p a cubic spline through the pressures that reach x (not-a-knot).\n\n";
  if (!run.sweep_failures.empty()) {
    r << "Sweeps that did not complete (their converged stations are used; beyond them the map says unknown):\n\n";
    for (const auto& f : run.sweep_failures) r << "- " << f << "\n";
    r << "\n";
  }
  r << "Interpolation error against FE points left out of the surface (the full surface uses them all, at half the "
       "spacing, so it is more accurate than this):\n\n"
    << "| diaphragm | left out | points | max F error (N) | rms F (N) | max V error (mm^3) | rms V (mm^3) |\n"
    << "|---|---|---|---|---|---|---|\n";
  for (const auto* h : {&run.driver_holdout, &run.driven_holdout})
    for (const auto& e : *h)
      r << "| " << (h == &run.driver_holdout ? rd : cd) << " | " << e.how << " | " << e.points << " | " << num(e.max_F_N, 3)
        << " | " << num(e.rms_F_N, 3) << " | " << num(e.max_V_mm3, 3) << " | " << num(e.rms_V_mm3, 3) << " |\n";
}

void report_fe_check(std::ostream& r, const AmplifierRun& run) {
  r << "\n## The surfaces against the two FE models coupled directly\n\n"
    << "At each point the two FE models are solved at the same chamber pressure, which a secant iteration adjusts until "
       "the volumes balance (each evaluation: both diaphragms pressurised at x = 0, then stroked).\n\n"
    << "| x1 (mm) | x2 set (mm) | p FE (MPa) | p surface | F1 FE (N) | F1 surface | F2 FE (N) | F2 surface | max rel. diff. |\n"
    << "|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& k : run.checks) {
    if (!k.ok) {
      r << "| " << num(k.x1_mm) << " | " << num(k.x2_set_mm) << " | " << k.why << " ||||||||\n";
      continue;
    }
    r << "| " << num(k.x1_mm) << " | " << num(k.x2_set_mm) << " | " << num(k.fe.p_MPa, 5) << " | " << num(k.surface.p_MPa, 5)
      << " | " << num(k.fe.F1_N, 5) << " | " << num(k.surface.F1_N, 5) << " | " << num(k.fe.F2_N, 5) << " | "
      << num(k.surface.F2_N, 5) << " | " << format("%.2f %%", 100 * std::max({k.rel_p, k.rel_F1, k.rel_F2})) << " |\n";
  }
  if (run.checks.empty()) r << "| (no check points configured) ||||||||\n";
}

void report_map(std::ostream& r, const AmplifierRun& run) {
  const calib::AmplifierPlan& plan = *run.plan;
  const auto& a = run.analysis;
  r << "\n## FAR map\n\n"
    << a.map.size() << " points (`far_map.csv`), " << a.unknown_points
    << " outside the characterised responses, " << [&] {
         int n = 0;
         for (const auto& m : a.map) n += m.state.ok && m.state.extrapolated;
         return n;
       }() << " extrapolated beyond a sweep's last station (by at most " << num(plan.extrapolate_mm)
    << " mm, `extrapolated` in the CSV), " << [&] {
         int n = 0;
         for (const auto& m : a.map) n += m.state.ok && m.state.past_crease;
         return n;
       }() << " from stations past a crease onset (`past_crease`), " << [&] {
         int n = 0;
         for (const auto& m : a.map) n += m.state.ok && m.state.unstable;
         return n;
       }() << " from unstable FE equilibria (`unstable`: the tangent had negative modes, as past the RD's crease "
              "bifurcation; a real diaphragm leaves such a state for a creased or wrinkled one); the chamber pressure "
              "over the map: " << num(a.p_min_MPa, 3) << " to "
    << num(a.p_max_MPa, 3) << " MPa.\n\n| x2 set (mm) \\ x1 (mm) |";
  const std::vector<double> xs{1, 2, 3, 4, 5, 6};
  for (double x : xs) r << " " << num(x) << " |";
  r << "\n|---|";
  for (std::size_t i = 0; i < xs.size(); ++i) r << "---|";
  r << "\n";
  for (double s : {0.0, 0.2, 0.4, 0.6, 0.8, 1.0, 1.2}) {
    bool any = false;
    std::ostringstream row;
    row << "| " << num(s) << " |";
    for (double x : xs) {
      const calib::MapPoint* m = at(a.map, x, s, 0);
      if (m && m->state.ok) any = true;
      row << " " << (m && m->state.ok ? num(m->state.FAR, 3) + (m->state.on_stop ? "" : " (free)") : std::string("-")) << " |";
    }
    if (any) r << row.str() << "\n";
  }
  r << "\nFAR at the initial volume 0 deg; \"(free)\": the CD is short of its stop there (F2 = the load).\n\n"
    << "![FAR map](far_map.png)\n\n![FAR and forces against x1](far_vs_x1.png)\n\n";
}

void report_curves(std::ostream& r, const AmplifierRun& run) {
  const auto& a = run.analysis;
  r << "## Critical curves\n\n| FAR | x2 = f(x1) (mm), least squares | points | x1 range (mm) | rms (mm) |\n|---|---|---|---|---|\n";
  for (const auto& k : a.curves) {
    if (k.x1_mm.empty()) {
      r << "| " << num(k.level) << " | the map's FAR does not reach this level on the stop | 0 | | |\n";
      continue;
    }
    r << "| " << num(k.level) << " | x2 = " << poly_text(k.poly) << " | " << k.x1_mm.size() << " | " << num(k.x1_mm.front())
      << "..." << num(k.x1_mm.back()) << " | " << num(k.rms_mm, 3) << " |\n";
  }
  r << "\nBelow a curve FAR is above its level (the CD is held nearer its rest position). `critical_curves.csv`, "
       "`critical_curves.json`.\n\n![critical curves](critical_curves.png)\n\n";
}

void report_initial_volume(std::ostream& r, const AmplifierRun& run) {
  const calib::AmplifierPlan& plan = *run.plan;
  const auto& a = run.analysis;
  r << "## Initial volume\n\nAt x1 = " << num(plan.experiments && plan.experiments->initial_volume ? plan.experiments->initial_volume->x1_mm : plan.map.x1_mm.back())
    << " mm each 180 deg of the replenishment shaft (" << num(plan.map.shaft.volume_mm3(180), 4) << " mm^3) raises F1 by "
    << cell4(a.dF1_per_180_N) << " N and F2 by " << cell4(a.dF2_per_180_N) << " N.";
  if (!std::isfinite(a.dF1_per_180_N))
    r << " (The model as configured has no state there: see the map.)";
  if (a.inverse && !a.inverse->ok) r << " The inverse: " << a.inverse->why << ".";
  if (a.inverse && a.inverse->ok) {
    const auto& v = *a.inverse;
    r << (a.inverse_with_fitted_chamber ? " With the fitted chamber compliance (below), the" : " The")
      << " measured increments (+" << num(v.dF1_target_N) << " N, +" << num(v.dF2_target_N) << " N per 180 deg) ask for "
      << num(v.dV0_from_F1_mm3, 4) << " mm^3 (from F1; then F2 rises " << num(v.dF2_at_F1_fit_N, 3) << " N) and "
      << num(v.dV0_from_F2_mm3, 4) << " mm^3 (from F2; then F1 rises " << num(v.dF1_at_F2_fit_N, 3)
      << " N); the least-squares compromise is " << num(v.dV0_both_mm3, 4) << " mm^3 (+" << num(v.dF1_at_both_N, 3)
      << " N, +" << num(v.dF2_at_both_N, 3) << " N). "
      << (v.one_explains_both ? "One volume explains both." :
          "No one volume explains both: in the model both forces rise with the pressure in the ratio of the effective "
          "areas, while the measured increments are in the ratio " + num(v.dF2_target_N / v.dF1_target_N, 3) + ".");
  }
  r << "\n\n![initial volume](initial_volume.png)\n\n";
}

void report_stress(std::ostream& r, const AmplifierRun& run, const Stresses& st) {
  const calib::Case& c = *run.c;
  const calib::AmplifierPlan& plan = *run.plan;
  const auto& a = run.analysis;
  const std::string rd = c.amplifier->driver, cd = c.amplifier->driven;
  r << "## Stress over the operating envelope\n\nAllowable " << num(st.allowable, 3) << " MPa (tensile strength / safety factor). "
    << "The largest von Mises stress outside the singular corners' exclusion radius over the FE samples the map's states "
       "lie among:\n\n| diaphragm | max (MPa) | at x (mm, sweep frame) | at p (MPa) | pressures covered (MPa) | verdict |\n|---|---|---|---|---|---|\n"
    << "| " << rd << " | " << num(st.s1.max_MPa, 3) << " | " << num(st.s1.x_mm) << " | " << num(st.s1.p_MPa) << " | " << num(st.s1.p_lo)
    << ".." << num(st.s1.p_hi) << " | " << (st.s1.max_MPa <= st.allowable ? "PASS" : "FAIL") << " |\n"
    << "| " << cd << " | " << num(st.s2.max_MPa, 3) << " | " << num(st.s2.x_mm) << " | " << num(st.s2.p_MPa) << " | " << num(st.s2.p_lo)
    << ".." << num(st.s2.p_hi) << " | " << (st.s2.max_MPa <= st.allowable ? "PASS" : "FAIL") << " |\n\n";
  if (st.s1c.max_MPa > 0)
    r << "Past the " << rd << "'s crease onset the stations reach " << num(st.s1c.max_MPa, 3)
      << " MPa (mesh-dependent at the crease tip; not the verdict).\n\n";
  {
    // The paper's CD maximum (5.42 MPa at 1.2 mm) against ours at 1.2 mm under the pressure the map has there.
    const calib::MapPoint* m = at(a.map, plan.map.x1_mm.back(), plan.map.x2_set_mm.back(), 0);
    if (m && m->state.ok) {
      double best = 0, best_p = 0, dist = 1e300;
      for (const auto& q : run.driven_samples)
        if (std::abs(q.x_mm + m->state.x2_mm) < 1e-6 && std::abs(q.p_MPa - m->state.p_MPa) < dist)
          dist = std::abs(q.p_MPa - m->state.p_MPa), best = q.max_von_mises_MPa, best_p = q.p_MPa;
      if (dist < 1e300)
        r << "At x2 = " << num(m->state.x2_mm) << " mm (x1 = " << num(plan.map.x1_mm.back()) << " mm) the map's pressure is "
          << num(m->state.p_MPa, 3) << " MPa; the " << cd << "'s stress at the nearest sampled pressure (" << num(best_p)
          << " MPa) is " << num(best, 3) << " MPa (the paper reports 5.42 MPa for its CD at 1.2 mm).\n\n";
    }
  }
}

void report_measurements(std::ostream& r, const AmplifierRun& run) {
  const calib::AmplifierPlan& plan = *run.plan;
  const auto& a = run.analysis;
  if (plan.experiments) {
    const auto& ex = *plan.experiments;
    r << "## Beside the measurements\n\n" << ex.source << " (`" << ex.path << "`). The model is frictionless and "
      << "elastic and its chamber holds only the diaphragms' compliance and what `[amplifier.chamber]` adds";
    if (a.fitted_compliance_mm3_per_MPa)
      r << "; the last column adds the chamber compliance that makes the model's F2 equal the measured one at "
        << a.fitted_at << ": " << num(*a.fitted_compliance_mm3_per_MPa, 4) << " mm^3/MPa, which air alone would give as "
        << num(*a.fitted_compliance_mm3_per_MPa * 0.101325, 3) << " mm^3 of bubbles at 1 bar (isothermal, dV/dp = V/p)";
    r << ".\n\n| quantity | measured | model | model, fitted chamber | note |\n|---|---|---|---|---|\n";
    for (const auto& q : a.comparison)
      r << "| " << q.what << (q.unit.empty() ? "" : " (" + q.unit + ")") << " | " << cell4(q.measured) << " | "
        << cell4(q.model) << " | " << cell4(q.model_fitted) << " | " << q.note << " |\n";
    r << "\n![beside the measurements](comparison.png)\n\nWhat the model cannot represent, and the data contain:\n\n";
    for (const auto& n : ex.not_modelled) r << "- " << n << "\n";
    r << "\n";
  }
}

void report_files(std::ostream& r, const AmplifierRun& run) {
  const calib::Case& c = *run.c;
  const std::string rd = c.amplifier->driver, cd = c.amplifier->driven;
  r << "## Files\n\n`far_map.csv` (" << "x1_mm, x2_set_mm, initial_volume_deg, cd_on_stop, F1_N, F2_N, p_MPa, FAR, x2_mm, "
    << "past_crease, unstable, extrapolated, status), `critical_curves.csv`/`.json`, `" << rd << "_response.csv`, `" << cd << "_response.csv` "
    << "(x_mm, p_MPa, F_N, V_mm3, W_mJ, max_von_mises_MPa, past_crease, unstable; each diaphragm's own sweep frame), "
    << "`fe_check.csv`, `comparison.csv`, `amplifier.json`, `provenance.json`, the pictures as PNG and SVG.\n";
}

void write_amplifier_files(const OutputFolder& out, const AmplifierRun& run) {
  const calib::Case& c = *run.c;
  const std::string rd = c.amplifier->driver, cd = c.amplifier->driven;
  write_text_atomically(out.path(rd + "_response.csv"), response_csv(run.driver_samples));
  write_text_atomically(out.path(cd + "_response.csv"), response_csv(run.driven_samples));
  write_text_atomically(out.path("far_map.csv"), far_map_csv(run.analysis.map));
  write_curve_files(out, run);
  write_comparison_csv(out, run);
  write_fe_check_csv(out, run);
  const Stresses st = envelope_stresses(run);
  write_text_atomically(out.path("amplifier.json"), amplifier_json(run, st).dump(2) + "\n");
  write_text_atomically(out.path("provenance.json"), c.provenance.to_json().dump(2) + "\n");
  // Pictures.
  far_heat_map(out, run);
  against_x1(out, run);
  critical_curves_plot(out, run);
  initial_volume_plot(out, run);
  if (run.plan->experiments) comparison_plot(out, run);

  std::ostringstream r;
  report_model(r, run);
  report_surfaces(r, run);
  report_fe_check(r, run);
  report_map(r, run);
  report_curves(r, run);
  report_initial_volume(r, run);
  report_stress(r, run, st);
  report_measurements(r, run);
  report_files(r, run);
  write_text_atomically(out.path("report.md"), r.str());
}

std::string amplifier_summary(const AmplifierRun& run, const std::string& out_dir) {
  const auto& a = run.analysis;
  std::ostringstream o;
  o << "diaphragm amplifier: " << run.c->amplifier->driver << " drives " << run.c->amplifier->driven << "\n";
  o << "  map: " << a.map.size() << " points, " << a.unknown_points << " outside the responses; p " << num(a.p_min_MPa, 3)
    << ".." << num(a.p_max_MPa, 3) << " MPa\n";
  const auto& plan = *run.plan;
  const calib::MapPoint* m = at(a.map, plan.map.x1_mm.back(), plan.map.x2_set_mm.front(), 0);
  if (m && m->state.ok)
    o << "  at x1 = " << num(m->state.x1_mm) << " mm, x2 set " << num(m->x2_set_mm) << " mm: F1 = " << num(m->state.F1_N, 4)
      << " N, F2 = " << num(m->state.F2_N, 4) << " N, FAR = " << num(m->state.FAR, 3) << ", p = " << num(m->state.p_MPa, 3)
      << " MPa\n";
  for (const auto& k : a.curves)
    o << "  critical curve FAR = " << num(k.level) << ": " << (k.x1_mm.empty() ? "not reached" : "x2 = " + poly_text(k.poly))
      << "\n";
  for (const auto& k : run.checks)
    o << "  FE check at x1 = " << num(k.x1_mm) << ", x2 set " << num(k.x2_set_mm) << ": "
      << (k.ok ? format("surface within %.2f %% of the coupled FE", 100 * std::max({k.rel_p, k.rel_F1, k.rel_F2})) : k.why)
      << "\n";
  if (a.fitted_compliance_mm3_per_MPa)
    o << "  the measured " << a.fitted_at << " asks for a chamber compliance of " << num(*a.fitted_compliance_mm3_per_MPa, 4)
      << " mm^3/MPa beside the diaphragms (air, housing)\n";
  o << "  wrote " << out_dir << ": far_map.csv, critical_curves.csv/json, response CSVs, fe_check.csv, comparison.csv, "
    << "amplifier.json, report.md, provenance.json, plots\n";
  return o.str();
}

}  // namespace diaphragm::app
