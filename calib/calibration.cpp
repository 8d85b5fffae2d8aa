#include "calib/calibration.hpp"

#include "calib/case_config.hpp"
#include "common/error.hpp"
#include "common/format.hpp"
#include "mesh/morph.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <fstream>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

namespace diaphragm::calib {

namespace {

// Linear interpolation of y(x) over rows sorted by x; nullopt outside.
template <class Y>
std::optional<double> at_stroke(const std::vector<SweepRow>& rows, double x, Y y) {
  for (std::size_t i = 1; i < rows.size(); ++i) {
    const double x0 = rows[i - 1].x_mm, x1 = rows[i].x_mm;
    if ((x >= x0 && x <= x1) && x1 > x0) {
      const double s = (x - x0) / (x1 - x0);
      return (1 - s) * y(rows[i - 1]) + s * y(rows[i]);
    }
  }
  if (rows.size() == 1 && rows[0].x_mm == x) return y(rows[0]);
  return std::nullopt;
}

// The stroke at which the reference sweep's force first reaches F, walking out from x = 0 in F's direction.
// Beyond the sweep's end: extrapolated with the fitted slope (flagged), nullopt when that slope is not > 0.
std::optional<double> displacement_at(const DiaphragmCoefficients& c, double F, bool& extrapolated) {
  extrapolated = false;
  const auto& rows = c.sweeps.at(0).rows;
  std::size_t i0 = 0;
  while (i0 < rows.size() && rows[i0].x_mm < 0) ++i0;  // the station x = 0 (or the first x >= 0)
  if (i0 == rows.size()) return std::nullopt;
  const int dir = F >= 0 ? 1 : -1;
  const auto reached = [&](const SweepRow& r) { return dir * r.F_N >= dir * F; };
  if (reached(rows[i0]) && rows[i0].F_N == F) return rows[i0].x_mm;
  for (std::size_t k = i0;;) {
    const std::size_t next = dir > 0 ? k + 1 : k - 1;
    if ((dir > 0 && next >= rows.size()) || (dir < 0 && k == 0)) break;
    if (reached(rows[next])) {
      const double f0 = rows[k].F_N, f1 = rows[next].F_N;
      const double s = f1 == f0 ? 1.0 : (F - f0) / (f1 - f0);
      return rows[k].x_mm + s * (rows[next].x_mm - rows[k].x_mm);
    }
    k = next;
  }
  const double slope = c.force_fit.slope;
  if (!(slope > 0)) return std::nullopt;
  extrapolated = true;
  const SweepRow& end = dir > 0 ? rows.back() : rows.front();
  return end.x_mm + (F - end.F_N) / slope;
}

const DiaphragmResult* find_run(const std::vector<const DiaphragmResult*>& runs, const std::string& name) {
  for (const auto* r : runs)
    if (r && r->name == name) return r;
  return nullptr;
}

// The diaphragms a key changes: rd.* the RD, cd.* the CD, profile[i].* the i-th profile, characterise.NAME.*
// that one; anything else (material, solver, contact, mesh) every diaphragm.
std::vector<std::string> diaphragms_of(const std::string& key, const Case& c) {
  auto starts = [&](const std::string& p) { return key.rfind(p, 0) == 0; };
  std::vector<std::string> custom;
  for (const auto& d : c.diaphragms)
    if (d.kind == "custom") custom.push_back(d.name());
  for (const auto& d : c.diaphragms) {
    if ((d.name() == "rd" && d.kind == "rolling" && starts("rd.")) ||
        (d.name() == "cd" && d.kind == "corrugated" && starts("cd.")) || starts("characterise." + d.name() + "."))
      return {d.name()};
  }
  for (std::size_t i = 0; i < custom.size(); ++i)
    if (starts("profile[" + std::to_string(i) + "]")) return {custom[i]};
  std::vector<std::string> all;
  for (const auto& d : c.diaphragms) all.push_back(d.name());
  return all;
}

std::optional<double> value_in_text(const toml::table& doc, const std::string& key) {
  const toml::node_view<const toml::node> v = toml::at_path(doc, key);
  if (const auto d = v.value<double>()) return *d;
  return std::nullopt;
}

}  // namespace

const std::vector<QuantityName>& quantity_names() {
  static const std::vector<QuantityName> q{
      {Quantity::k, "k", "N/mm"},      {Quantity::b, "b", "N"},
      {Quantity::kv, "kv", "mm3/mm"},  {Quantity::area, "area", "mm2"},
      {Quantity::kp1, "kp1", "-"},     {Quantity::displacement, "displacement", "mm"},
      {Quantity::force, "force", "N"}, {Quantity::stress, "stress", "MPa"},
  };
  return q;
}

std::string Target::unit() const {
  for (const auto& q : quantity_names())
    if (q.q == quantity) return q.unit;
  return "";
}

std::string Constraint::label() const {
  return diaphragm + (kind == Kind::stress ? " stress below the allowable" : " force rising over the fit window");
}

std::size_t CalibrationPlan::continuous() const {
  std::size_t n = 0;
  for (const auto& p : parameters)
    if (!p.discrete()) ++n;
  return n;
}

namespace {

// The search's own settings of [calibrate]: parallelism, iterations, differences, the evaluations' overrides.
void read_search_settings(ConfigTable& t, CalibrationPlan& p) {
  p.jobs = static_cast<int>(
      t.get_int("jobs", 1, "evaluations of one gradient run at once (threads)", Range::closed(1, 64)));
  p.threads_per_job =
      static_cast<int>(t.get_int("threads_per_job", 1, "assembly threads per evaluation", Range::closed(1, 64)));
  p.max_iterations = static_cast<int>(
      t.get_int("max_iterations", p.max_iterations, "Ipopt iterations at most", Range::closed(1, 1000)));
  p.fd_step = t.get_number("fd_step", p.fd_step, "finite-difference step, a fraction of each parameter's bound range",
                           Range::closed(1e-7, 0.1));
  p.central = t.get_string("differences", "forward", "finite differences: forward (n + 1 runs) or central (2n + 1)",
                           {"forward", "central"}) == "central";
  p.morph = t.get_bool("morph", true,
                       "keep the mesh topology within a gradient (move the iterate's mesh onto the "
                       "perturbed geometry)");
  p.reference_only = t.get_bool("reference_pressure_only", true,
                                "evaluations sweep the first of each diaphragm's pressures only (the fits, "
                                "displacements and stresses the targets use); areas then come from dV/dx");
  for (const auto& e : t.get_strings("evaluate_with", {},
                                     "KEY=VALUE overrides for the evaluations only (e.g. characterise.rd.x_max=4.5: "
                                     "a shorter stroke for the search); the calibrated design is characterised "
                                     "without them")) {
    try {
      Override o = parse_override(e);
      if (o.key.rfind("calibrate", 0) == 0) t.fail("evaluate_with", "'" + e + "' sets the calibration's own table");
      p.evaluation_overrides.push_back(o);
    } catch (const ConfigError& err) {
      t.fail("evaluate_with", err.what());
    }
  }
}

// One [[calibrate.parameter]]: a continuous one (lo, hi, start, scale) or a discrete one (values, choices).
CalibParameter read_parameter(ConfigTable& pt, std::set<std::string>& seen_keys) {
  CalibParameter c;
  if (pt.has("key") && pt.has("keys")) pt.fail("keys", "give key or keys, not both");
  if (pt.has("keys"))
    c.keys = pt.get_strings("keys", {}, "dotted configuration keys, all set to the value");
  else
    c.keys = {pt.require_string("key", "the dotted configuration key (rd.wall_thickness, cd.thickness, ...)")};
  if (c.keys.empty()) pt.fail("keys", "give at least one key");
  for (const auto& k : c.keys) {
    if (k.rfind("calibrate", 0) == 0) pt.fail("key", "'" + k + "' is the calibration's own table");
    if (!seen_keys.insert(k).second) pt.fail("key", "'" + k + "' is calibrated twice");
  }
  c.name = pt.get_string("name", c.keys.front(), "how reports name the parameter");
  if (pt.has("values") || pt.has("choices")) {
    if (pt.has("values") && pt.has("choices")) pt.fail("choices", "give values or choices, not both");
    for (const char* k : {"lo", "hi", "start", "scale"})
      if (pt.has(k)) pt.fail(k, "not used with a discrete parameter (values / choices are enumerated)");
    if (pt.has("values")) {
      for (double v : pt.get_numbers("values", {}, "integer values to enumerate")) c.values.push_back(num(v, 17));
    } else {
      for (const auto& s : pt.get_strings("choices", {}, "choices to enumerate")) c.values.push_back("\"" + s + "\"");
    }
    if (c.values.empty()) pt.fail(pt.has("values") ? "values" : "choices", "give at least one");
    if (c.values.size() > 8) pt.fail(pt.has("values") ? "values" : "choices", "at most 8 (each is a calibration)");
  } else {
    c.lo = pt.require_number("lo", "lower bound (the key's unit)");
    c.hi = pt.require_number("hi", "upper bound");
    if (!(c.hi > c.lo)) pt.fail("hi", "must be above lo = " + num(c.lo));
    c.start = std::numeric_limits<double>::quiet_NaN();
    if (auto s = pt.optional_number("start", "starting value (default: the file's value at the key)")) c.start = *s;
    c.scale =
        pt.get_number("scale", c.hi - c.lo, "typical size of a change (Ipopt sees value / scale)", Range::positive());
  }
  pt.finish();
  return c;
}

// Every parameter, the continuous ones first, their starts the file's values where not given.
std::vector<CalibParameter> read_parameters(ConfigTable& t, const std::string& config_path,
                                            const std::string& config_text) {
  auto params = t.array_of_tables("parameter");
  if (params.empty()) t.fail("parameter", "missing: give at least one [[calibrate.parameter]] (key, lo, hi)");
  std::vector<CalibParameter> continuous, discrete;
  std::set<std::string> seen_keys;
  for (auto& pt : params) {
    CalibParameter c = read_parameter(pt, seen_keys);
    (c.discrete() ? discrete : continuous).push_back(c);
  }
  toml::table doc;
  try {
    doc = toml::parse(config_text, config_path);
  } catch (const toml::parse_error&) {
  }
  for (std::size_t i = 0; i < continuous.size(); ++i) {
    CalibParameter& c = continuous[i];
    if (std::isnan(c.start)) {
      const auto v = value_in_text(doc, c.keys.front());
      if (!v) params[i].fail("start", "missing: '" + c.keys.front() + "' has no number in the file; give start");
      c.start = *v;
    }
    if (c.start < c.lo || c.start > c.hi)
      params[i].fail("start",
                     "start " + num(c.start) + " lies outside [lo, hi] = [" + num(c.lo) + ", " + num(c.hi) + "]");
  }
  continuous.insert(continuous.end(), discrete.begin(), discrete.end());
  return continuous;
}

// One [[calibrate.target]]: the quantity (or a pair role's alias), where it is measured, value and tolerance.
Target read_target(ConfigTable& tt) {
  Target g;
  std::vector<std::string> all;
  for (const auto& q : quantity_names()) all.push_back(q.name);
  const std::vector<std::string> aliases{"k1", "b1", "kv1", "k2", "b2", "kv2"};
  all.insert(all.end(), aliases.begin(), aliases.end());
  const std::string q = tt.require_string("quantity",
                                          "k, b, kv, area, kp1, displacement, force, stress; k1, b1, kv1 "
                                          "(the pair's driver), k2, b2, kv2 (its driven diaphragm)",
                                          all);
  std::string base = q;
  if (std::find(aliases.begin(), aliases.end(), q) != aliases.end()) {
    base = q.substr(0, q.size() - 1);
    const std::string pair_role = q.back() == '1' ? "driver" : "driven";
    if (tt.has("diaphragm"))
      tt.fail("diaphragm", "'" + q + "' names the pair's " + pair_role + "; use quantity = \"" + base +
                               "\" with a diaphragm instead");
    g.diaphragm = pair_role;  // resolved against the case's pair in load_calibration
  } else if (base != "kp1") {
    g.diaphragm = tt.require_string("diaphragm", "the diaphragm (rd, cd or a profile's name)");
  } else if (tt.has("diaphragm")) {
    tt.fail("diaphragm", "kp1 is the pair's (kv_driven / kv_driver): no diaphragm");
  }
  for (const auto& qn : quantity_names())
    if (base == qn.name) g.quantity = qn.q;
  const bool needs_at =
      g.quantity == Quantity::displacement || g.quantity == Quantity::force || g.quantity == Quantity::stress;
  if (needs_at) {
    g.at = tt.require_number("at", g.quantity == Quantity::displacement ? "the shaft force (N), != 0" : "the stroke (mm)",
                             Range{-1e4, 1e4});
    if (g.quantity == Quantity::displacement && g.at == 0) tt.fail("at", "must not be 0 (the displacement at 0 N is 0)");
  } else if (tt.has("at")) {
    tt.fail("at", "only for displacement (at a force), force and stress (at a stroke)");
  }
  g.value = tt.require_number("value", "the target, in the quantity's unit (mm3/mm for kv, mm2 for area)");
  if (tt.has("tolerance") && tt.has("relative_tolerance"))
    tt.fail("relative_tolerance", "give tolerance or relative_tolerance, not both");
  if (tt.has("tolerance")) {
    g.tolerance = tt.require_number("tolerance", "met when |achieved - value| <= tolerance (the quantity's unit)",
                                    Range::positive());
  } else {
    const double rel = tt.get_number("relative_tolerance", 0.01, "met when |achieved - value| <= this * |value|",
                                     Range::open(0, 10));
    if (g.value == 0) tt.fail("relative_tolerance", "a target of 0 needs an absolute tolerance");
    g.tolerance = rel * std::abs(g.value);
  }
  g.weight = tt.get_number("weight", 1.0, "factor on the residual (achieved - value) / tolerance", Range::positive());
  g.label = tt.get_string("label", "", "how reports name the target");
  tt.finish();
  return g;
}

std::vector<Constraint> parse_constraints(ConfigTable& t, const std::vector<std::string>& names) {
  std::vector<Constraint> out;
  for (const auto& cn : names) {
    const std::size_t dot = cn.rfind('.');
    const std::string kind = dot == std::string::npos ? cn : cn.substr(dot + 1);
    if (kind != "stress" && kind != "monotone")
      t.fail("constraints", "'" + cn + "' is not a constraint; use stress, monotone, NAME.stress or NAME.monotone");
    Constraint c;
    c.kind = kind == "stress" ? Constraint::Kind::stress : Constraint::Kind::monotone;
    c.diaphragm = dot == std::string::npos ? "" : cn.substr(0, dot);  // "" = every targeted diaphragm
    out.push_back(c);
  }
  return out;
}

}  // namespace

CalibrationPlan read_calibration(ConfigTable& root, const std::string& config_path, std::string config_text,
                                 const std::vector<Override>& overrides) {
  CalibrationPlan p;
  p.config_path = config_path;
  p.config_text = std::move(config_text);
  p.overrides = overrides;
  auto t = root.subtable("calibrate");
  if (!t) root.fail("calibrate", "missing: a calibration needs a [calibrate] table with parameters and targets");
  read_search_settings(*t, p);
  const std::vector<std::string> constraint_names =
      t->get_strings("constraints", {}, "stress, monotone (every targeted diaphragm) or NAME.stress, NAME.monotone");
  p.parameters = read_parameters(*t, config_path, p.config_text);
  auto targets = t->array_of_tables("target");
  if (targets.empty()) t->fail("target", "missing: give at least one [[calibrate.target]] (quantity, value)");
  for (auto& tt : targets) p.targets.push_back(read_target(tt));
  p.constraints = parse_constraints(*t, constraint_names);
  t->finish();
  return p;
}

namespace {

// Resolve the plan against the case: pair roles, diaphragm names, the diaphragms each key changes, strokes.
void resolve(CalibrationPlan& p, const Case& c, ConfigTable& root) {
  auto t = root.subtable("calibrate");
  auto targets = t->array_of_tables("target");
  std::vector<std::string> names;
  for (const auto& d : c.diaphragms) names.push_back(d.name());
  std::set<std::string> needed;
  for (std::size_t i = 0; i < p.targets.size(); ++i) {
    Target& g = p.targets[i];
    const std::string qname = [&] {
      for (const auto& q : quantity_names())
        if (q.q == g.quantity) return std::string(q.name);
      return std::string();
    }();
    if (g.diaphragm == "driver" || g.diaphragm == "driven" || g.quantity == Quantity::kp1) {
      if (!c.amplifier)
        targets[i].fail("quantity", "needs an amplifier pair (the file declares none: [amplifier] driver, driven)");
      p.driver = c.amplifier->driver, p.driven = c.amplifier->driven;
      if (g.quantity == Quantity::kp1) {
        needed.insert(c.amplifier->driver), needed.insert(c.amplifier->driven);
        if (g.label.empty()) g.label = "kp1";
        continue;
      }
      const bool driver = g.diaphragm == "driver";
      g.diaphragm = driver ? c.amplifier->driver : c.amplifier->driven;
      if (g.label.empty()) g.label = qname + (driver ? "1" : "2");
    }
    const DiaphragmCase* d = c.find(g.diaphragm);
    if (!d) targets[i].fail("diaphragm", "no diaphragm named '" + g.diaphragm + "'; the file has " + join(names));
    if (d->options.load_case != LoadCase::stroke)
      targets[i].fail("diaphragm",
                      "'" + g.diaphragm + "' has the pressure load case: calibration needs its stroke sweep");
    if (g.quantity == Quantity::force || g.quantity == Quantity::stress) {
      if (d->options.sweep.force_control)
        targets[i].fail("at", "'" + g.diaphragm + "' sweeps under force control: give a displacement target instead");
      if (g.at < d->options.sweep.x_min || g.at > d->options.sweep.x_max)
        targets[i].fail("at", "stroke " + num(g.at) + " mm lies outside the sweep [" + num(d->options.sweep.x_min) +
                                  ", " + num(d->options.sweep.x_max) + "] mm of '" + g.diaphragm + "'");
    }
    if (g.label.empty()) {
      g.label = g.diaphragm + " " + qname;
      if (g.quantity == Quantity::displacement) g.label += " at " + num(g.at) + " N";
      if (g.quantity == Quantity::force || g.quantity == Quantity::stress) g.label += " at " + num(g.at) + " mm";
    }
    needed.insert(g.diaphragm);
  }
  // Constraints: a bare kind applies to every targeted diaphragm.
  std::vector<Constraint> cs;
  for (const auto& con : p.constraints) {
    if (con.diaphragm.empty()) {
      for (const auto& n : names)
        if (needed.count(n)) cs.push_back({con.kind, n});
    } else {
      if (!c.find(con.diaphragm))
        t->fail("constraints", "no diaphragm named '" + con.diaphragm + "'; the file has " + join(names));
      cs.push_back(con);
      needed.insert(con.diaphragm);
    }
  }
  p.constraints = cs;
  for (const auto& n : names)
    if (needed.count(n)) p.diaphragms.push_back(n);
  for (auto& par : p.parameters) {
    std::set<std::string> ds;
    for (const auto& k : par.keys)
      for (const auto& d : diaphragms_of(k, c)) ds.insert(d);
    par.diaphragms.clear();
    for (const auto& n : p.diaphragms)
      if (ds.count(n)) par.diaphragms.push_back(n);
  }
  auto params = t->array_of_tables("parameter");
  for (std::size_t i = 0; i < p.parameters.size(); ++i)
    if (p.parameters[i].diaphragms.empty())
      root.fail("calibrate", "parameter '" + p.parameters[i].name +
                                 "' changes no diaphragm a target or constraint "
                                 "names (" +
                                 join(p.diaphragms) + ")");
}

CalibrationPlan load(std::string text, const std::string& source, const std::vector<Override>& overrides) {
  ConfigTable root = ConfigTable::parse_string(text, source, overrides);
  CalibrationPlan plan = read_calibration(root, source, text, overrides);
  Case c = read_case(root);
  mesh_case(c);  // a mesh the file does not allow is named as `characterise` names it
  resolve(plan, c, root);
  // The start (and each discrete value) must build: a key the case does not accept is named here.
  std::vector<double> theta;
  for (const auto& par : plan.parameters)
    if (!par.discrete()) theta.push_back(par.start);
  std::vector<std::size_t> choice(plan.parameters.size() - plan.continuous(), 0);
  for (std::size_t d = 0; d <= choice.size(); ++d) {
    if (d > 0)
      for (std::size_t v = 1; v < plan.parameters[plan.continuous() + d - 1].values.size(); ++v) {
        std::vector<std::size_t> ch(choice.size(), 0);
        ch[d - 1] = v;
        try {
          (void)case_at(plan, parameter_overrides(plan, theta, ch), nullptr, plan.diaphragms);
        } catch (const ConfigError& e) {
          throw ConfigError(source + ": key 'calibrate.parameter' '" + plan.parameters[plan.continuous() + d - 1].name +
                            "': " + e.what());
        }
      }
    else
      try {
        (void)case_at(plan, parameter_overrides(plan, theta, choice), nullptr, plan.diaphragms);
      } catch (const ConfigError& e) {
        throw ConfigError(source + ": key 'calibrate.parameter': the start cannot be built: " + e.what());
      }
  }
  return plan;
}

}  // namespace

CalibrationPlan load_calibration(const std::string& config_path, const std::vector<Override>& overrides) {
  std::ifstream in(config_path, std::ios::binary);
  if (!in) throw ConfigError(config_path + ": cannot be read");
  std::stringstream ss;
  ss << in.rdbuf();
  return load(ss.str(), config_path, overrides);
}

CalibrationPlan load_calibration_text(std::string text, const std::string& source_name,
                                      const std::vector<Override>& overrides) {
  return load(std::move(text), source_name, overrides);
}

std::vector<Override> parameter_overrides(const CalibrationPlan& plan, const std::vector<double>& theta,
                                          const std::vector<std::size_t>& choice) {
  std::vector<Override> o = plan.overrides;
  std::size_t ci = 0, di = 0;
  for (const auto& par : plan.parameters) {
    for (const auto& k : par.keys) {
      if (par.discrete())
        o.push_back({k, par.values.at(choice.at(di))});
      else
        o.push_back(numeric_override(k, theta.at(ci)));
    }
    par.discrete() ? ++di : ++ci;
  }
  return o;
}

Case case_at(const CalibrationPlan& plan, const std::vector<Override>& point, const Case* anchor,
             const std::vector<std::string>& keep, std::string* note) {
  std::vector<Override> all = point;
  all.insert(all.end(), plan.evaluation_overrides.begin(), plan.evaluation_overrides.end());
  Case c = build_case_from_text(plan.config_text, plan.config_path, all);
  std::vector<DiaphragmCase> kept;
  for (auto& d : c.diaphragms)
    if (std::find(keep.begin(), keep.end(), d.name()) != keep.end()) kept.push_back(std::move(d));
  c.diaphragms = std::move(kept);
  if (c.amplifier && (!c.find(c.amplifier->driver) || !c.find(c.amplifier->driven))) c.amplifier.reset();
  for (auto& d : c.diaphragms) {
    d.setup.solver.threads = plan.threads_per_job;
    if (plan.reference_only && d.options.pressures.size() > 1)  // erase, not resize (gcc 12's bogus -Warray-bounds)
      d.options.pressures.erase(d.options.pressures.begin() + 1, d.options.pressures.end());
    if (!anchor || !plan.morph) continue;
    const DiaphragmCase* a = anchor->find(d.name());
    if (!a) continue;
    mesh::MeshResult base;
    base.mesh = *a->setup.mesh;
    base.profile = a->meshing.profile;
    base.edge_source = a->meshing.edge_source;
    // The profile a fresh mesh would be made on, without making it (the mesher normalizes its input).
    const mesh::Profile target = mesh::normalized(d.meshing.geometry.profile);
    const mesh::MorphResult m = mesh::morph_mesh(base, target);
    if (m.mesh) {
      d.setup.mesh = std::make_shared<mesh::Mesh>(*m.mesh);
      d.meshing.profile = target;
      d.meshing.edge_source = a->meshing.edge_source;
    } else if (note) {
      *note += (note->empty() ? "" : "; ") + d.name() + ": fresh mesh (" + m.why + ")";
    }
  }
  mesh_case(c);  // the diaphragms not morphed
  return c;
}

Measures measure(const CalibrationPlan& plan, const std::vector<const DiaphragmResult*>& runs) {
  Measures m;
  for (const auto& name : plan.diaphragms) {
    const DiaphragmResult* r = find_run(runs, name);
    if (!r) return m.failure = name + ": not run", m;
    if (r->failure) return m.failure = r->failure->message, m;
  }
  for (const Target& g : plan.targets) {
    bool extrapolated = false;
    std::optional<double> v;
    if (g.quantity == Quantity::kp1) {
      const DiaphragmResult* a = find_run(runs, plan.driver);
      const DiaphragmResult* b = find_run(runs, plan.driven);
      if (a && b && a->coefficients.volume_fit.slope != 0) v = stroke_ratio_kp1(a->coefficients, b->coefficients);
    } else {
      const DiaphragmCoefficients& c = find_run(runs, g.diaphragm)->coefficients;
      switch (g.quantity) {
        case Quantity::k:
          v = c.force_fit.slope;
          break;
        case Quantity::b:
          v = c.force_fit.intercept;
          break;
        case Quantity::kv:
          v = c.volume_fit.slope;
          break;
        case Quantity::area:
          v = c.area_from_pressure_mm2 ? *c.area_from_pressure_mm2 : c.area_from_volume_mm2;
          break;
        case Quantity::displacement:
          v = displacement_at(c, g.at, extrapolated);
          break;
        case Quantity::force:
          v = at_stroke(c.sweeps.at(0).rows, g.at, [](const SweepRow& r) { return r.F_N; });
          break;
        case Quantity::stress:
          v = at_stroke(c.sweeps.at(0).rows, g.at, [](const SweepRow& r) { return r.max_von_mises_excl_MPa; });
          break;
        case Quantity::kp1:
          break;
      }
    }
    if (!v || !std::isfinite(*v)) {
      m.failure = g.label + ": cannot be measured (" +
                  (g.quantity == Quantity::displacement ? "the force is never reached and the fitted slope is not > 0"
                                                        : "outside the sweep") +
                  ")";
      return m;
    }
    m.targets.push_back(*v);
    m.extrapolated.push_back(extrapolated);
  }
  for (const Constraint& con : plan.constraints) {
    const DiaphragmCoefficients& c = find_run(runs, con.diaphragm)->coefficients;
    if (con.kind == Constraint::Kind::stress) {
      m.constraints.push_back(c.stress.max_excl_MPa / c.stress.allowable_MPa);
    } else {
      double s = std::numeric_limits<double>::infinity();
      const auto& rows = c.sweeps.at(0).rows;
      const double tol = 1e-9;
      for (std::size_t i = 1; i < rows.size(); ++i)
        if (rows[i - 1].x_mm >= c.force_fit.x_lo - tol && rows[i].x_mm <= c.force_fit.x_hi + tol)
          s = std::min(s, (rows[i].F_N - rows[i - 1].F_N) / (rows[i].x_mm - rows[i - 1].x_mm));
      m.constraints.push_back(std::isfinite(s) ? s : 0.0);
    }
  }
  m.ok = true;
  return m;
}

std::string text_with_values(const std::string& text, const std::string& source_name,
                             const std::vector<Override>& values) {
  // In place: a key "a.b.c" (no index) is the line "c = ..." below the header [a.b].
  std::vector<std::string> lines;
  {
    std::istringstream in(text);
    for (std::string l; std::getline(in, l);) lines.push_back(l);
  }
  bool in_place = true;
  for (const Override& o : values) {
    if (o.key.find('[') != std::string::npos) {
      in_place = false;
      break;
    }
    const std::size_t dot = o.key.rfind('.');
    const std::string table = dot == std::string::npos ? "" : o.key.substr(0, dot);
    const std::string leaf = dot == std::string::npos ? o.key : o.key.substr(dot + 1);
    std::string current;
    bool done = false;
    for (auto& l : lines) {
      const std::size_t a = l.find_first_not_of(" \t");
      if (a == std::string::npos) continue;
      if (l[a] == '[') {
        const std::size_t close = l.find(']', a);
        current = close == std::string::npos ? "" : l.substr(a + 1, close - a - 1);
        if (!current.empty() && current.front() == '[') current = "?";  // arrays of tables: not in place
        continue;
      }
      if (current != table || l.compare(a, leaf.size(), leaf) != 0) continue;
      std::size_t e = l.find_first_not_of(" \t", a + leaf.size());
      if (e == std::string::npos || l[e] != '=') continue;
      const std::size_t vs = l.find_first_not_of(" \t", e + 1);
      if (vs == std::string::npos) continue;
      // The value ends at a comment (values here are numbers or simple strings) or the line's end.
      std::size_t ve = l.find('#', vs);
      std::string comment = ve == std::string::npos ? "" : l.substr(ve);
      std::string value = o.value;
      std::string line = l.substr(0, vs) + value;
      if (!comment.empty()) {
        const std::size_t width = ve;  // keep the comment's column where it fits
        line += std::string(line.size() + 1 < width ? width - line.size() : 1, ' ') + comment;
      }
      l = line;
      done = true;
      break;
    }
    if (!done) {
      in_place = false;
      break;
    }
  }
  if (in_place) {
    std::string out;
    for (const auto& l : lines) out += l + "\n";
    return out;
  }
  // Re-serialised with every value applied (the input's comments are not kept): numbers replace numbers.
  toml::table doc = toml::parse(text, source_name);
  for (const Override& o : values) {
    toml::table v = toml::parse("v = " + o.value);
    toml::node* n = toml::at_path(doc, o.key).node();
    if (!n) throw ConfigError(source_name + ": key '" + o.key + "': not in the file, cannot write the fitted value");
    if (auto* f = n->as_floating_point(); f && v["v"].is_number())
      *f = v["v"].value<double>().value_or(0.0);
    else if (auto* i = n->as_integer(); i && v["v"].is_integer())
      *i = v["v"].value<int64_t>().value_or(0);
    else if (auto* st = n->as_string(); st && v["v"].is_string())
      *st = v["v"].value<std::string>().value_or("");
    else
      throw ConfigError(source_name + ": key '" + o.key + "': the file's value is not of the fitted kind (" + o.value +
                        "); write it as a float (1.0, not 1)");
  }
  std::ostringstream s;
  s << "# Written by diaphragm calibrate: the input with the fitted values (its comments are not kept).\n"
    << doc << "\n";
  return s.str();
}

}  // namespace diaphragm::calib
