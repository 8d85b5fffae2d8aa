#include "calib/case_config.hpp"

#include "calib/amplifier_study.hpp"
#include "calib/moulded_state.hpp"

#include "dynamics/effects.hpp"
#include "dynamics/parameter_config.hpp"

#include "common/format.hpp"
#include "fem/solver_config.hpp"
#include "materials/library.hpp"
#include "mesh/geometry_config.hpp"

#include <algorithm>
#include <cmath>
#include <set>

namespace diaphragm::calib {

namespace {

StrokeLimit stroke_limit(const mesh::GeometryConfig& g) {
  StrokeLimit l;
  if (g.rolling) {
    // The convolution moves half the stroke: it must stay below the clamp face going up and above the
    // ends of the piston skirt and bore going down (both extend skirt_length below the diaphragm).
    l.hi = 2 * g.rolling->skirt_length;
    l.lo = -2 * g.rolling->skirt_length;
    l.why = "the convolution travels half the stroke within skirt_length = " + num(g.rolling->skirt_length) + " mm";
  } else if (g.corrugated) {
    const double w = 0.5 * (g.corrugated->clamp_diameter - g.corrugated->centre_plate_diameter);
    l.hi = w, l.lo = -w;
    l.why = "a stroke beyond the free annulus width " + num(w) + " mm tears the membrane";
  }
  return l;
}

// The paper's strokes and fit windows (Yang et al. 2025, Sec. 2.3) for the built-in geometries.
CharacterisationOptions default_options(const mesh::GeometryConfig& g) {
  CharacterisationOptions o;
  if (g.kind == "rolling") {
    o.sweep = {-1.0, 6.0, 0.5, 0.0, false};
    o.fit_lo = -1.0, o.fit_hi = 4.0;
  } else if (g.kind == "corrugated") {
    o.sweep = {-0.12, 1.2, 0.06, 0.0, false};
    o.fit_lo = -0.12, o.fit_hi = 1.2;
  }
  return o;
}

// [characterise.<name>]; custom profiles must have one (no stroke is known for them).
CharacterisationOptions read_options(std::optional<ConfigTable> t, const mesh::GeometryConfig& g,
                                     double& exclusion_radius, const StrokeLimit& limit) {
  const bool builtin = g.kind != "custom";
  CharacterisationOptions o = default_options(g);
  auto check_limit = [&](ConfigTable* table) {
    auto bad = [&](const char* key, double v, double lim) {
      const std::string msg = "stroke " + num(v) + " mm is beyond what the geometry allows (" + num(lim) +
                              " mm): " + limit.why;
      if (table) table->fail(key, msg);
      throw ConfigError("the default " + std::string(key) + " of '" + g.name + "': " + msg +
                        "; set it in [characterise." + g.name + "]");
    };
    if (o.load_case == LoadCase::stroke && !o.sweep.force_control) {
      if (o.sweep.x_max > limit.hi) bad("x_max", o.sweep.x_max, limit.hi);
      if (o.sweep.x_min < limit.lo) bad("x_min", o.sweep.x_min, limit.lo);
    }
    if (o.load_case == LoadCase::pressure && !limit.contains(o.ramp.hold_x_mm))
      bad("hold_x", o.ramp.hold_x_mm, o.ramp.hold_x_mm > 0 ? limit.hi : limit.lo);
  };
  if (!t) {
    if (!builtin) throw ConfigError("no [characterise." + g.name + "] table: a custom profile needs its stroke "
                                    "(x_min, x_max, step in mm) or its pressure ramp (load_case = \"pressure\")");
    check_limit(nullptr);
    return o;
  }
  const std::string load_case = t->get_string("load_case", "stroke",
                                              "stroke (the shaft sweeps its stroke) or pressure (the shaft is held "
                                              "while the liquid pressure ramps)",
                                              {"stroke", "pressure"});
  o.load_case = load_case == "pressure" ? LoadCase::pressure : LoadCase::stroke;
  exclusion_radius = t->get_number("exclusion_radius", exclusion_radius,
                                   "stress maxima this close to a bonded/clamped corner are reported apart (mm)",
                                   Range::non_negative());
  if (o.load_case == LoadCase::pressure) {
    for (const char* k : {"control", "x_min", "x_max", "step", "f_min", "f_max", "f_step", "fit", "pressures"})
      if (t->has(k)) t->fail(k, "not used with load_case = \"pressure\" (hold_x, p_max, p_step are)");
    o.ramp.hold_x_mm = t->get_number("hold_x", o.ramp.hold_x_mm, "shaft position held during the ramp (mm)",
                                     Range::closed(-50, 50));
    o.ramp.p_max = t->get_number("p_max", o.ramp.p_max, "largest liquid pressure of the ramp (MPa), != 0",
                                 Range::closed(-1, 10));
    o.ramp.p_step = t->get_number("p_step", o.ramp.p_step, "pressure between stations (MPa)", Range::positive());
  } else {
    for (const char* k : {"hold_x", "p_max", "p_step"})
      if (t->has(k)) t->fail(k, "only with load_case = \"pressure\"");
    const std::string control = t->get_string("control", "displacement",
                                              "shaft control: displacement (x_min, x_max, step in mm) or force "
                                              "(f_min, f_max, f_step in N)",
                                              {"displacement", "force"});
    o.sweep.force_control = control == "force";
    if (o.sweep.force_control) {
      for (const char* k : {"x_min", "x_max", "step"})
        if (t->has(k)) t->fail(k, "with control = \"force\" the sweep is given by f_min, f_max, f_step (N)");
      o.sweep.x_min = t->require_number("f_min", "smallest shaft force (N), <= 0", Range{-1e4, 0});
      o.sweep.x_max = t->require_number("f_max", "largest shaft force (N), >= 0", Range{0, 1e4});
      o.sweep.step = t->require_number("f_step", "spacing of the stations (N)", Range::positive());
    } else {
      for (const char* k : {"f_min", "f_max", "f_step"})
        if (t->has(k)) t->fail(k, "only with control = \"force\"");
      const Range lo{-50, 0}, hi{0, 50};
      if (builtin) {
        o.sweep.x_min = t->get_number("x_min", o.sweep.x_min, "stroke start (mm), <= 0", lo);
        o.sweep.x_max = t->get_number("x_max", o.sweep.x_max, "stroke end (mm), >= 0", hi);
        o.sweep.step = t->get_number("step", o.sweep.step, "spacing of the stations (mm)", Range::positive());
      } else {
        o.sweep.x_min = t->require_number("x_min", "stroke start (mm), <= 0", lo);
        o.sweep.x_max = t->require_number("x_max", "stroke end (mm), >= 0", hi);
        o.sweep.step = t->require_number("step", "spacing of the stations (mm)", Range::positive());
        o.fit_lo = o.sweep.x_min, o.fit_hi = o.sweep.x_max;  // the whole stroke unless a window is given
      }
    }
    const auto fit = t->get_numbers("fit", {o.fit_lo, o.fit_hi}, "fit window [lo, hi] (mm)", Range::closed(-50, 50));
    if (fit.size() != 2) t->fail("fit", "needs two numbers [lo, hi]");
    o.fit_lo = fit[0], o.fit_hi = fit[1];
    o.pressures = t->get_numbers("pressures", o.pressures,
                                 "liquid pressures of the scan (MPa); the first is the reference for the fits",
                                 Range{-1, 10});
  }
  try {
    o.validate();
  } catch (const InputError& e) {
    t->rethrow(e);
  }
  check_limit(&*t);
  t->finish();
  return o;
}

AmplifierPair read_amplifier(ConfigTable& root, const std::vector<mesh::GeometryConfig>& geos, bool& declared) {
  auto has = [&](const std::string& n) {
    return std::any_of(geos.begin(), geos.end(), [&](const auto& g) { return g.name == n; });
  };
  std::vector<std::string> names;
  for (const auto& g : geos) names.push_back(g.name);
  AmplifierPair p;
  declared = has("rd") && has("cd");
  if (auto t = root.subtable("amplifier")) {
    declared = t->get_bool("pair", true, "the diaphragms form an amplifier: kp1, kp2 and the dynamic model's "
                                         "parameter file");
    if (declared) {
      p.driver = t->get_string("driver", has("rd") ? "rd" : "", "the diaphragm on the motor's shaft (shaft 1)", names);
      p.driven = t->get_string("driven", has("cd") ? "cd" : "", "the diaphragm on the load's shaft (shaft 2)", names);
      if (p.driver.empty()) t->fail("driver", "missing: name the diaphragm on the motor's shaft (" + join(names) + ")");
      if (p.driven.empty()) t->fail("driven", "missing: name the diaphragm on the load's shaft (" + join(names) + ")");
      if (p.driver == p.driven) t->fail("driven", "must differ from the driver '" + p.driver + "'");
    }
    // The coupled amplifier's tables are read (and checked) by calib/amplifier_study.hpp, from read_case.
    for (const char* s : {"chamber", "map", "response"}) (void)t->subtable(s);
    t->finish();
  }
  if (auto t = root.subtable("coefficients")) {
    if (!declared) t->fail("kp2", "kp2 needs an amplifier pair ([amplifier] driver, driven)");
    const std::string kp2 = t->get_string("kp2", "nominal",
                                          "which kp2 feeds the dynamic model: nominal (bore ratio squared) or fe "
                                          "(FE effective areas)",
                                          {"nominal", "fe"});
    p.kp2 = kp2 == "fe" ? Kp2Source::fe : Kp2Source::nominal;
    t->finish();
  }
  // Table 6 values the FE does not produce, passed through to the parameter file.
  p.dynamic = dynamics::paper_parameters();
  const auto fe = dynamics::fe_parameter_names();
  for (const auto& name : p.dynamic.names())
    if (std::find(fe.begin(), fe.end(), name) == fe.end())
      p.sources[name] = "built-in default (Yang et al. 2025, Table 6)";
  if (auto t = root.subtable("dynamic_model")) {
    if (!declared)
      t->fail("Kf", "the dynamic model's parameters need an amplifier pair ([amplifier] driver, driven)");
    for (auto& [name, src] : p.sources)
      if (t->has(name)) {
        src = "the configuration file";
        for (const auto& ov : root.overrides())
          if (ov.key == "dynamic_model." + name) src = "--set " + ov.text();
      }
    dynamics::read_parameter_table(*t, p.dynamic, fe);
    t->finish();
  }
  return p;
}

}  // namespace

std::string design_hash(const mesh::GeometryConfig& g, const materials::RubberSpec& m) {
  std::string text;
  for (const auto& f : g.described) text += f.name + "=" + f.value + "\n";
  text += "material C10=" + num(m.C10, 17) + " C01=" + num(m.C01, 17) + " K/mu=" + num(m.bulk_ratio, 17) + " " +
          m.volumetric + "\n";
  return "fnv1a64:" + hash_hex(text);
}

namespace {

ReferenceValues read_reference(ConfigTable& root, const std::vector<mesh::GeometryConfig>& geos, bool paired,
                               const materials::RubberSpec& material, std::vector<std::string>& notes) {
  ReferenceValues ref;
  auto t = root.subtable("reference");
  if (!t) return ref;
  ref.label = t->get_string("label", "reference", "how reports name these values (e.g. paper)");
  ref.source = t->get_string("source", "", "citation");
  const bool compare = t->get_bool("compare", true, "compare the results with these values (false: drop them)");
  const double none = ReferenceValues::none;
  std::vector<std::string> names;
  for (const auto& g : geos) names.push_back(g.name);
  for (const std::string& k : t->keys()) {
    if (k == "label" || k == "source" || k == "compare") continue;
    if (k == "amplifier") {
      auto a = t->subtable(k);
      if (!paired) a->fail("kp1", "the diaphragms form no amplifier pair");
      if (auto v = a->optional_number("kp1", "published kp1", Range::positive())) ref.kp1 = *v;
      if (auto v = a->optional_number("kp2", "published kp2", Range::positive())) ref.kp2 = *v;
      a->finish();
      continue;
    }
    if (std::find(names.begin(), names.end(), k) == names.end())
      t->fail(k, "no diaphragm named '" + k + "'; the file has " + join(names) + " (and [reference.amplifier])");
    auto d = t->subtable(k);
    ReferenceValues::Diaphragm r;
    auto opt = [&](const char* key, double& v, const char* doc) {
      if (auto x = d->optional_number(key, doc)) v = *x;
    };
    opt("k", r.k, "elastic slope (N/mm)");
    opt("b", r.b, "force offset (N)");
    opt("force_rmse", r.force_rmse, "RMSE of the force fit (N)");
    opt("kv", r.kv, "volume slope (mm3/mm)");
    opt("volume_rmse", r.volume_rmse, "RMSE of the volume fit (mm3)");
    opt("max_von_mises", r.max_von_mises, "largest stress (MPa)");
    opt("max_at_x", r.max_at_x, "stroke of the largest stress (mm)");
    const std::string hash = d->get_string("design_hash", "",
                                           "the design (geometry and material) the values belong to: a changed one "
                                           "is not compared (empty: compared with any design, e.g. as targets)");
    (void)none;
    d->finish();
    // The values belong to one design: a different one is not compared with them.
    const mesh::GeometryConfig& g = *std::find_if(geos.begin(), geos.end(), [&](const auto& x) { return x.name == k; });
    const std::string here = design_hash(g, material);
    std::string changed;
    if (!hash.empty() && hash != here) changed = "its design hash is " + here + ", theirs " + hash;
    if (!changed.empty()) {
      notes.push_back(k + ": not compared with the " + ref.label + "'s values, which belong to another design (" +
                      changed + ")");
      continue;
    }
    ref.diaphragms[k] = r;
  }
  t->finish();
  if (!compare) {
    notes.push_back("not compared with the " + ref.label + "'s values (reference.compare = false)");
    return ReferenceValues{};
  }
  // The pair's values belong to both diaphragms' designs.
  if (paired && (!std::isnan(ref.kp1) || !std::isnan(ref.kp2)))
    for (const auto& g : geos)
      if (!ref.find(g.name) && t->has(g.name)) {
        ref.kp1 = ref.kp2 = ReferenceValues::none;
        notes.push_back("amplifier: kp1, kp2 not compared with the " + ref.label + "'s (" + g.name +
                        "'s design differs from theirs)");
        break;
      }
  return ref;
}

}  // namespace

const std::vector<std::string>& case_tables() {
  static const std::vector<std::string> t{"material", "solver", "contact", "mesh", "rd", "cd", "profile",
                                          "characterise", "amplifier", "coefficients", "dynamic_model",
                                          "reference", "grid_study", "calibrate"};
  return t;
}

void check_case_tables(const ConfigTable& root) {
  const auto& known = case_tables();
  for (const std::string& k : root.keys())
    if (std::find(known.begin(), known.end(), k) == known.end())
      root.fail(k, "unknown table or key; a characterisation file holds " + join(known));
}

namespace {

// A geometry's diaphragm as described, not meshed: its setup (material, solver, contact and exclusion radius
// from `common`), nominal values, design hash and how it is meshed. The options are the caller's to set.
DiaphragmCase describe_diaphragm(const mesh::GeometryConfig& g, const DiaphragmSetup& common,
                                 const materials::RubberSpec& spec, const std::string& mesh_key) {
  DiaphragmCase d;
  d.kind = g.kind;
  d.setup = common;
  d.setup.name = g.name;
  d.setup.rigid = g.rigid;
  d.setup.wall_thickness_mm = g.rolling      ? g.rolling->wall_thickness
                              : g.corrugated ? g.corrugated->thickness
                                             : mesh::estimate_thickness(g.profile);
  if (g.rolling && g.rolling->moulded) d.setup.natural_state = moulded_state(*g.rolling);
  d.nominal_diameter_mm = g.rolling ? g.rolling->bore_diameter : g.corrugated ? g.corrugated->clamp_diameter : 0.0;
  d.nominal_effective_area_mm2 = g.nominal_effective_area_mm2;
  d.design_hash = design_hash(g, spec);
  d.geometry = g.described;
  d.meshing.geometry = g;
  d.meshing.key = mesh_key;
  d.meshing.description = mesh::describe_mesh(g.mesh, g.levels);
  return d;
}

}  // namespace

Case read_case(ConfigTable& root) {
  check_case_tables(root);
  Case c;
  c.material = materials::read_material(root);
  DiaphragmSetup common;  // what every diaphragm's setup shares
  common.material = c.material.make();
  common.solver = fem::read_solver(root);
  common.contact = fem::read_contact(root);
  const std::vector<mesh::GeometryConfig> geos = mesh::read_geometries(root);
  std::vector<std::string> names;
  for (const auto& g : geos) names.push_back(g.name);

  auto ch = root.subtable("characterise");
  if (ch)
    for (const std::string& k : ch->keys())
      if (std::find(names.begin(), names.end(), k) == names.end())
        ch->fail(k, "no diaphragm named '" + k + "'; the file has " + join(names));
  int profile_index = 0;
  for (const mesh::GeometryConfig& g : geos) {
    const StrokeLimit limit = stroke_limit(g);
    std::optional<ConfigTable> table;
    if (ch) table = ch->subtable(g.name);
    CharacterisationOptions options;
    common.exclusion_radius = 0.3;
    try {
      options = read_options(table, g, common.exclusion_radius, limit);
      const auto& ps = options.pressures;
      if (options.load_case == LoadCase::stroke && ps.size() > 1 &&
          std::abs(ps.front()) > std::abs(*std::min_element(ps.begin(), ps.end(), [](double a, double b) {
            return std::abs(a) < std::abs(b);
          })))
        c.warnings.push_back("characterise." + g.name + ".pressures: the fits' reference is the first pressure, " +
                             num(ps.front()) + " MPa, not the lowest (list it first to fit at it)");
    } catch (const ConfigError& e) {
      if (!table) root.fail("characterise", e.what());
      throw;
    }
    const std::string mesh_key =
        g.kind == "custom" ? "profile[" + std::to_string(profile_index++) + "].mesh" : g.name + ".mesh";
    DiaphragmCase d = describe_diaphragm(g, common, c.material, mesh_key);
    d.options = std::move(options);
    d.limit = limit;
    c.diaphragms.push_back(std::move(d));
  }
  if (ch) ch->finish();
  bool paired = false;
  AmplifierPair pair = read_amplifier(root, geos, paired);
  if (paired) c.amplifier = pair;
  c.reference = read_reference(root, geos, paired, c.material, c.reference_notes);
  // The amplifier's tables are not part of the case, but a file that `characterise` accepts must be one
  // `amplifier` accepts: checked here, every key, and dropped.
  (void)read_amplifier_plan(root, root.file(), false);
  (void)root.subtable("grid_study");  // a study's plan: read by calib/grid_study.hpp, not part of the case
  (void)root.subtable("calibrate");   // a calibration's problem: read by calib/calibration.hpp
  root.finish();

  c.provenance = make_provenance(root);
  c.provenance.note("solver", fem::describe(common.solver));
  c.provenance.note("material", c.material.name + " C10=" + num(c.material.C10) + " C01=" + num(c.material.C01) +
                                    " MPa K/mu=" + num(c.material.bulk_ratio) + " " + c.material.volumetric);
  return c;
}

void mesh_diaphragm(DiaphragmCase& d) {
  const mesh::GeometryConfig& g = d.meshing.geometry;
  mesh::MeshResult mr;
  try {
    mr = mesh::mesh_geometry(g, g.mesh);
  } catch (const InputError& e) {
    g.rethrow(e);
  }
  d.meshing.profile = std::move(mr.profile);
  d.meshing.edge_source = std::move(mr.edge_source);
  d.setup.mesh = std::make_shared<mesh::Mesh>(std::move(mr.mesh));
  // A section that cannot be clamped or driven is bad input, found before any solve.
  try {
    (void)diaphragm_model(d.setup, 1.0, 0.0);
  } catch (const InputError& e) {
    g.rethrow(InputError("segments", e.problem()));
  }
}

void mesh_case(Case& c) {
  for (DiaphragmCase& d : c.diaphragms)
    if (!d.setup.mesh) mesh_diaphragm(d);
  for (const DiaphragmCase& d : c.diaphragms)
    c.provenance.note("mesh " + d.name(), std::to_string(d.setup.mesh->element_count()) + " domain elements, " +
                                              std::to_string(d.setup.mesh->edges.size()) + " boundary elements, " +
                                              std::to_string(d.setup.mesh->nodes.size()) + " nodes; " +
                                              d.meshing.description);
}

Case build_case(const std::string& config_path, const std::vector<Override>& overrides) {
  ConfigTable root = ConfigTable::parse_file(config_path, overrides);
  return read_case(root);
}

Case build_case_from_text(std::string_view text, const std::string& source_name,
                          const std::vector<Override>& overrides) {
  ConfigTable root = ConfigTable::parse_string(text, source_name, overrides);
  return read_case(root);
}

}  // namespace diaphragm::calib
