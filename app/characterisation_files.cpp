#include "app/characterisation_files.hpp"

#include "common/atomic_file.hpp"
#include "common/format.hpp"
#include "dynamics/effects.hpp"
#include "fem/crease.hpp"
#include "dynamics/parameter_file.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <sstream>

namespace diaphragm::app {

namespace {

// report.md: creases (onset, face, stretches), branches stopped past them, the self-contact reached, and the
// installation of a moulded part.
void write_crease_section(std::ostream& rep, const std::string& /*name*/, const calib::DiaphragmCoefficients& co,
                          double patch_mm) {
  const auto& s = co.stress;
  if (s.crease) {
    const auto& f = *s.crease;
    rep << "**Crease** (Hong, Zhao & Suo 2009: the free surface creases where lambda_n / lambda_t = 1 / (lambda_t^2 "
           "lambda_theta) reaches " << format("%.3g", fem::kCreaseStretchRatio) << "; Biot's smooth-surface "
           "instability at " << format("%.3g", fem::kBiotStretchRatio) << "): the " << f.face << " " << f.tag
        << " face from " << (f.ramp ? "p = " + format("%.3g", f.onset) + " MPa" : "x = " + format("%.3g", f.onset) + " mm")
        << " at p = " << num(f.p_MPa) << " MPa, at (r, z) = (" << format("%.3g", f.r_mm) << ", "
        << format("%.3g", f.z_mm) << ") mm (meridional stretch " << format("%.3g", f.lambda_t) << ", hoop "
        << format("%.3g", f.lambda_theta) << ")";
    if (f.biot) rep << "; Biot's threshold from " << format("%.3g", *f.biot) << (f.ramp ? " MPa" : " mm");
    rep << ". Past the onset the smooth states are metastable and the mesh creases at its own scale: the stress "
           "there is read averaged over a patch of radius " << format("%.3g", patch_mm) << " mm (a quarter wall), "
        << format("%.3g", s.max_beyond_crease_patch_MPa) << " MPa (the raw maximum, "
        << format("%.3g", s.max_beyond_crease_MPa) << " MPa, depends on the mesh).";
    if (s.creases.size() > 1) {
      rep << " Onsets per sweep:";
      for (const auto& c : s.creases)
        rep << " p = " << num(c.p_MPa) << " MPa " << (c.ramp ? "at " : "x = ") << format("%.3g", c.onset)
            << (c.ramp ? " MPa" : " mm") << ";";
    }
    rep << "\n\n";
  }
  for (const auto& sw : co.sweeps)
    for (const auto& b : sw.stops)
      rep << "- the " << b.phase << " branch at p = " << num(sw.pressure) << " MPa stopped past the crease at "
          << format("%.3g", b.at) << " mm (of " << format("%.3g", b.target) << "; lambda_n / lambda_t "
          << format("%.3g", b.crease_ratio) << "): " << b.why << "\n\n";
  double len = 0, pen = 0, rel = 0, pr = 0, pz = 0, px = 0, pp = 0;
  for (const auto& sw : co.sweeps)
    for (const auto& r : sw.rows) {
      len = std::max(len, r.self_contact_length_mm);
      if (r.self_penetration_rel > rel)
        rel = r.self_penetration_rel, pen = r.self_penetration_mm, pr = r.self_contact_r_mm, pz = r.self_contact_z_mm,
        px = r.x_mm, pp = r.p_MPa;
    }
  if (len > 0)
    rep << "\n**Self-contact**: the rubber touches itself over up to " << format("%.3g", len)
        << " mm of its section; the deepest penetration " << format("%.2g", pen) << " mm ("
        << format("%.2g", 100 * rel) << " % of the wall) at (r, z) = (" << format("%.3g", pr) << ", "
        << format("%.3g", pz) << ") mm, x = " << format("%.3g", px) << " mm, p = " << num(pp) << " MPa.\n";
  for (const auto& sw : co.sweeps)
    if (sw.installed) {
      const auto& in = *sw.installed;
      rep << "\n**Installation** (moulded natural state stepped on at x = 0, p = 0): the held piston carries "
          << format("%.3g", in.F_N) << " N; von Mises up to " << format("%.3g", in.max_von_mises_MPa) << " MPa at (r, z) = ("
          << format("%.3g", in.max_r_mm) << ", " << format("%.3g", in.max_z_mm) << ") mm; lambda_n / lambda_t "
          << format("%.3g", in.crease_ratio) << "; hoop stretch from " << format("%.3g", in.min_hoop_stretch)
          << ". The x = 0 fields show the installed state.\n";
      break;
    }
}

using calib::LoadCase;

// The stations of a sweep; with_p puts the pressure first (scans and ramps).
std::string curve_csv(const calib::SweepResult& s, bool with_p, bool header = true) {
  std::ostringstream o;
  if (header) {
    if (with_p) o << "p_MPa,";
    o << "x_mm,F_N,V_mm3,max_von_mises_MPa,max_principal_MPa,max_von_mises_excl_MPa,max_r_mm,max_z_mm,"
         "max_at_singular_corner";
    for (const auto& n : s.contact.part_names) o << ",contact_length_" << n << "_mm";
    o << ",max_penetration_mm,min_J,min_J_excl,newton_iterations,snaps_passed,surface_crossings,"
         "self_contact_length_mm,self_penetration_mm,self_penetration_per_wall,crease_ratio,crease_lambda_t,"
         "crease_lambda_theta,crease_r_mm,crease_z_mm,min_hoop_stretch,unstable_modes,beyond_crease_onset\n";
  }
  for (const auto& r : s.rows) {
    if (with_p) o << num(r.p_MPa) << ",";
    o << format("%.6f,%.9g,%.9g,%.6g,%.6g,%.6g,%.4f,%.4f,%d", r.x_mm, r.F_N, r.V_mm3, r.max_von_mises_MPa,
                r.max_principal_MPa, r.max_von_mises_excl_MPa, r.max_r_mm, r.max_z_mm, r.max_at_singular_corner ? 1 : 0);
    for (double l : r.contact_length_mm) o << "," << format("%.4f", l);
    o << format(",%.3e,%.4f,%.4f,%d,%d,%d,%.4f,%.3e,%.3e", r.max_penetration_mm, r.min_J, r.min_J_excl,
                r.newton_iterations, r.snaps_passed, r.surface_crossings, r.self_contact_length_mm,
                r.self_penetration_mm, r.self_penetration_rel);
    o << format(",%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%d,%d\n", r.crease_ratio, r.crease_lambda_t, r.crease_lambda_theta,
                r.crease_r_mm, r.crease_z_mm, r.min_hoop_stretch, r.unstable_modes,
                calib::beyond_crease_onset(s, r) ? 1 : 0);
  }
  return o.str();
}

nlohmann::ordered_json fit_json(const calib::LinearFit& f, const char* slope_unit, const char* icpt_unit,
                                const char* window_key) {
  nlohmann::ordered_json j;
  j["slope"] = f.slope;
  j["slope_unit"] = slope_unit;
  j["intercept"] = f.intercept;
  j["intercept_unit"] = icpt_unit;
  j["rmse"] = f.rmse;
  j[window_key] = {f.x_lo, f.x_hi};
  j["points"] = f.points;
  return j;
}

// characterisation.json's entry of one diaphragm (long: one JSON object written field after field in the
// order docs/output-files.md documents).
nlohmann::ordered_json coefficients_json(const calib::DiaphragmCase& d, const calib::DiaphragmResult& r) {
  const auto& c = r.coefficients;
  nlohmann::ordered_json j;
  const auto& s = c.sweeps.front();
  j["load_case"] = to_string(c.load_case);
  if (c.load_case == LoadCase::stroke) {
    j["force_fit"] = fit_json(c.force_fit, "N/mm", "N", "window_mm");
    j["volume_fit"] = fit_json(c.volume_fit, "mm3/mm", "mm3", "window_mm");
    j["effective_area_from_volume_mm2"] = c.area_from_volume_mm2;
  } else {
    j["held_at_x_mm"] = d.options.ramp.hold_x_mm;
    j["pressure_force_fit"] = fit_json(c.ramp_force_fit, "N/MPa (= mm2)", "N", "window_MPa");
    j["pressure_volume_fit"] = fit_json(c.ramp_volume_fit, "mm3/MPa", "mm3", "window_MPa");
  }
  if (c.area_from_pressure_mm2) j["effective_area_from_pressure_mm2"] = *c.area_from_pressure_mm2;
  if (c.compliance_mm3_per_MPa) j["volume_compliance_mm3_per_MPa"] = *c.compliance_mm3_per_MPa;
  if (d.nominal_effective_area_mm2 > 0) j["nominal_effective_area_mm2"] = d.nominal_effective_area_mm2;
  nlohmann::ordered_json st;
  st["allowable_MPa"] = c.stress.allowable_MPa;
  st["max_von_mises_MPa"] = c.stress.max_MPa;
  st["max_at_x_mm"] = c.stress.max_x_mm;
  st["max_at_rz_mm"] = {c.stress.max_r_mm, c.stress.max_z_mm};
  st["max_at_singular_corner"] = c.stress.max_at_singular_corner;
  st["max_von_mises_outside_exclusion_MPa"] = c.stress.max_excl_MPa;
  st["max_outside_exclusion_at_x_mm"] = c.stress.max_excl_x_mm;
  st["margin"] = c.stress.max_excl_MPa > 0 ? c.stress.margin() : 0.0;
  if (c.stress.limit_stroke_mm) st["limit_reached_at_x_mm"] = *c.stress.limit_stroke_mm;
  if (c.stress.limit_bracket_mm) {
    st["limit_reached_between_x_mm"] = {c.stress.limit_bracket_mm->first, c.stress.limit_bracket_mm->second};
    st["limit_reached_across_jump"] = c.stress.limit_across_jump;
  }
  st["pass"] = c.stress.pass;
  st["checked"] = "stable equilibria before the onset of a crease, every pressure";
  st["max_at_p_MPa"] = c.stress.max_p_MPa;
  st["max_outside_exclusion_at_p_MPa"] = c.stress.max_excl_p_MPa;
  st["unstable_stations_left_out"] = c.stress.unstable_stations;
  auto crease_json = [&](const calib::CreaseFinding& f) {
    nlohmann::ordered_json cj;
    cj[f.ramp ? "onset_p_MPa" : "onset_x_mm"] = f.onset;
    cj[f.ramp ? "between_p_MPa" : "between_x_mm"] = {f.bracket.first, f.bracket.second};
    cj["p_MPa"] = f.p_MPa;
    cj["stretch_ratio"] = f.ratio;
    cj["lambda_t"] = f.lambda_t;
    cj["lambda_theta"] = f.lambda_theta;
    cj["at_rz_mm"] = {f.r_mm, f.z_mm};
    cj["face"] = f.face;
    cj["surface_tags"] = f.tag;
    if (f.biot) cj[f.ramp ? "biot_from_p_MPa" : "biot_from_x_mm"] = *f.biot;
    return cj;
  };
  if (c.stress.crease) {
    nlohmann::ordered_json cr = crease_json(*c.stress.crease);
    cr["threshold_ratio"] = fem::kCreaseStretchRatio;
    cr["biot_ratio"] = fem::kBiotStretchRatio;
    cr["criterion"] = "lambda_n / lambda_t = 1 / (lambda_t^2 lambda_theta) of the free surface (Hong, Zhao & Suo 2009)";
    st["crease"] = cr;
    nlohmann::ordered_json all = nlohmann::ordered_json::array();
    for (const auto& f : c.stress.creases) all.push_back(crease_json(f));
    st["creases"] = all;
    st["max_beyond_crease_outside_exclusion_MPa"] = c.stress.max_beyond_crease_MPa;
    st["max_beyond_crease_patch_averaged_MPa"] = c.stress.max_beyond_crease_patch_MPa;
    st["patch_radius_mm"] = 0.25 * d.setup.wall_thickness_mm;
  }
  if (c.load_case == LoadCase::stroke) {
    st["usable_stroke_mm"] = {c.stress.usable_lo_mm, c.stress.usable_hi_mm};
    st["usable_stroke_limited_by"] = {c.stress.usable_lo_by, c.stress.usable_hi_by};
  }
  st["min_hoop_stretch"] = c.stress.min_hoop_stretch;
  st["wrinkling_warning"] = c.stress.wrinkling_warning;
  nlohmann::ordered_json stops = nlohmann::ordered_json::array();
  for (const auto& sw : c.sweeps)
    for (const auto& b : sw.stops)
      stops.push_back({{"p_MPa", sw.pressure}, {"phase", b.phase}, {"at", b.at}, {"target", b.target},
                       {"stretch_ratio", b.crease_ratio}, {"why", b.why}});
  if (!stops.empty()) st["stopped_at_crease"] = stops;
  for (const auto& sw : c.sweeps)
    if (sw.installed) {
      const auto& in = *sw.installed;
      st["installation"] = {{"natural_state", "moulded"},
                            {"shaft_force_N", in.F_N},
                            {"max_von_mises_MPa", in.max_von_mises_MPa},
                            {"max_at_rz_mm", {in.max_r_mm, in.max_z_mm}},
                            {"max_principal_MPa", in.max_principal_MPa},
                            {"crease_ratio", in.crease_ratio},
                            {"min_hoop_stretch", in.min_hoop_stretch},
                            {"self_contact_length_mm", in.self_contact_length_mm}};
      break;
    }
  st["max_outside_exclusion_at_fold"] = c.stress.max_excl_at_fold;
  if (c.stress.fold_from_x_mm) st["fold_from_x_mm"] = *c.stress.fold_from_x_mm;
  if (c.stress.self_penetration_from_x_mm) {
    st["self_penetration_from_x_mm"] = *c.stress.self_penetration_from_x_mm;
    st["self_penetration_at_rz_mm"] = {c.stress.self_penetration_r_mm, c.stress.self_penetration_z_mm};
  }
  if (c.stress.window_max_excl_MPa) {
    st["max_von_mises_outside_exclusion_in_fit_window_MPa"] = *c.stress.window_max_excl_MPa;
    st["pass_in_fit_window"] = c.stress.window_pass;
  }
  j["stress_check"] = st;
  // Snap-throughs passed on the stable path (fem/load_stepping.hpp): where the stable branch ended in a fold
  // and the diaphragm jumped to the next stable state.
  nlohmann::ordered_json snaps = nlohmann::ordered_json::array();
  for (const auto& sw : c.sweeps)
    for (const auto& sn : sw.snaps)
      snaps.push_back({{"p_MPa", sn.p_MPa},
                       {"x_before_mm", sn.x_before_mm},
                       {"x_mm", sn.x_mm},
                       {"F_before_N", sn.F_before_N},
                       {"F_after_N", sn.F_after_N},
                       {"V_before_mm3", sn.V_before_mm3},
                       {"V_after_mm3", sn.V_after_mm3},
                       {"energy_released_mJ", sn.energy_released_mJ},
                       {"energy_dissipated_by_damping_mJ", sn.energy_dissipated_mJ},
                       {"final_damping", sn.final_damping},
                       {"pseudo_steps", sn.pseudo_steps},
                       {"relaxation_method", sn.relaxation_method}});
  j["snaps"] = snaps;
  j["mesh"] = {{"elements", s.stats.elements},
               {"boundary_elements", static_cast<int>(d.setup.mesh->edges.size())},
               {"nodes", s.stats.nodes},
               {"equations", s.stats.equations}};
  if (c.load_case == LoadCase::stroke)
    j["sweep"] = {{"x_range_mm", {s.rows.empty() ? 0.0 : s.rows.front().x_mm, s.rows.empty() ? 0.0 : s.rows.back().x_mm}},
                  {"stations", s.rows.size()},
                  {"completed", s.completed()}};
  else
    j["ramp"] = {{"p_range_MPa", {s.rows.empty() ? 0.0 : s.rows.front().p_MPa, s.rows.empty() ? 0.0 : s.rows.back().p_MPa}},
                 {"stations", s.rows.size()},
                 {"completed", s.completed()}};
  nlohmann::ordered_json pr = nlohmann::ordered_json::array();
  for (const auto& sw : c.sweeps) pr.push_back(sw.pressure);
  j[c.load_case == LoadCase::stroke ? "pressures_MPa" : "p_max_MPa"] = c.load_case == LoadCase::stroke ? pr : pr[0];
  nlohmann::ordered_json run;
  int steps = 0, its = 0;
  for (const auto& sw : c.sweeps) steps += sw.stats.load_steps, its += sw.stats.newton_iterations;
  run["load_steps"] = steps;
  run["newton_iterations"] = its;
  // How each sweep was stepped: plain, or on the stable path (from the start, or after plain stepping stalled).
  nlohmann::ordered_json stepping = nlohmann::ordered_json::array();
  for (const auto& sw : c.sweeps) {
    nlohmann::ordered_json e = {{c.load_case == LoadCase::stroke ? "p_MPa" : "p_max_MPa", sw.pressure},
                                {"stepping", sw.stepping.path},
                                {"after_plain_stepping_stalled", sw.stepping.after_stall}};
    if (sw.stepping.after_stall) e["plain_stall"] = sw.stepping.plain_stall;
    stepping.push_back(e);
  }
  run["sweeps"] = stepping;
  j["run"] = run;
  return j;
}

nlohmann::ordered_json amplifier_json(const calib::AmplifierResult& a) {
  nlohmann::ordered_json co;
  co["driver"] = a.driver;
  co["driven"] = a.driven;
  co["kv1_mm3_per_mm"] = a.kv1_mm3_per_mm;
  co["kv2_mm3_per_mm"] = a.kv2_mm3_per_mm;
  co["kp1"] = a.kp1;
  co["kp2_nominal"] = a.kp2_nominal;
  co["kp2_fe"] = a.kp2_fe;
  co["kp2_used"] = a.kp2_used == calib::Kp2Source::fe ? "fe" : "nominal";
  return co;
}

// A reference value in a table cell, or "" when the case gives none.
std::string ref(double v, const char* f = "%.5g") { return std::isnan(v) ? "" : format(f, v); }

std::string params_m(const calib::Case& c, const calib::AmplifierResult& a, bool si) {
  const dynamics::PaperValues dyn = dynamics::paper_values(a.dynamic);
  std::ostringstream m;
  m << "% " << c.provenance.tool << " parameter file for the lumped dynamic model (Yang et al. 2025, Table 6)\n";
  m << "% case: " << c.provenance.case_hash << " (provenance.json)\n";
  m << (si ? "% units: SI throughout (N, m, s, kg, V, A): stiffnesses N/m, effective areas m^2 (--units si)\n"
           : "% units: as params.json and the paper's Table 6: stiffnesses N/mm, kv mm^3/mm; the rest SI "
             "(--units si for SI throughout)\n");
  auto mline = [&](const char* k, double v, const char* unit) { m << format("%-4s = %.10g;  %% %s\n", k, v, unit); };
  const double per_mm = si ? 1e3 : 1.0, area = si ? 1e-6 : 1.0;  // N/mm -> N/m, mm^3/mm -> m^3/m
  mline("Kf", dyn.Kf, "N/A"), mline("R", dyn.R, "Ohm"), mline("L", dyn.L, "H"), mline("m1", dyn.m1, "kg");
  mline("m2", dyn.m2, "kg"), mline("Ff1", dyn.Ff1, "N"), mline("Ff2", dyn.Ff2, "N");
  mline("k1", dyn.k1 * per_mm, si ? "N/m (FE)" : "N/mm (FE)");
  mline("k2", dyn.k2 * per_mm, si ? "N/m (FE)" : "N/mm (FE)");
  mline("kp1", dyn.kp1, "- (FE, kv2/kv1)"), mline("kp2", dyn.kp2, "-");
  mline("kv1", a.kv1_mm3_per_mm * area, si ? "m^3/m = m^2 (FE, effective area)" : "mm^3/mm (FE, effective area)");
  mline("kv2", a.kv2_mm3_per_mm * area, si ? "m^3/m = m^2 (FE, effective area)" : "mm^3/mm (FE, effective area)");
  mline("cv1", dyn.cv1, "N*s/m"), mline("cv2", dyn.cv2, "N*s/m"), mline("ks", dyn.ks, "N*s/m");
  return m.str();
}

// report.md of a characterisation (long: one document written top to bottom, its sections in the order a
// reader meets them; each section is a few lines of the same stream).
std::string report(const calib::Case& c, const calib::Result& r, const std::map<std::string, std::string>* captions) {
  const auto& R = c.reference;
  const bool has_ref = !R.empty();
  const std::string& L = R.label;
  std::ostringstream rep;
  rep << "# Diaphragm characterisation\n\n";
  rep << c.provenance.tool << ", case " << c.provenance.case_hash << " (input, overrides and the resolved "
      << "configuration in `provenance.json`). Material " << c.material.name << ": C10 = " << format("%.4f", c.material.C10)
      << ", C01 = " << format("%.4f", c.material.C01) << " MPa, K/mu = " << num(c.material.bulk_ratio) << ".\n\n";
  for (const auto& [k, v] : c.provenance.notes) rep << "- " << k << ": " << v << "\n";
  if (has_ref && !R.source.empty()) rep << "\nReference values (" << L << "): " << R.source << ".\n";
  for (const auto& n : c.reference_notes) rep << "\nNote: " << n << ".\n";
  for (const auto& w : c.warnings) rep << "\n**Warning**: " << w << ".\n";
  for (const auto& d : r.diaphragms) {
    const calib::DiaphragmCase& dc = *c.find(d.name);
    const auto& co = d.coefficients;
    const auto* rd = R.find(d.name);
    const calib::ReferenceValues::Diaphragm none{};
    const auto& rv = rd ? *rd : none;
    rep << "\n## " << d.name << " (" << dc.kind << ", " << to_string(co.load_case) << " load case)\n\n";
    rep << "Geometry:";
    for (std::size_t k = 0; k < dc.geometry.size(); ++k) {
      const auto& f = dc.geometry[k];
      bool set = false;
      for (const auto& ov : c.provenance.overrides) set = set || ov.rfind(d.name + "." + f.name + "=", 0) == 0;
      rep << (k ? ", " : " ") << f.name << " " << f.value << (f.unit.empty() ? "" : " " + f.unit)
          << (set ? " (**--set**)" : "");
    }
    rep << ". Design hash " << dc.design_hash << " (geometry and material: what `[reference." << d.name
        << "] design_hash` binds reference values to).\n\n";
    rep << "| quantity | value | unit | how |" << (has_ref ? " " + L + " |" : "") << "\n|---|---|---|---|"
        << (has_ref ? "---|" : "") << "\n";
    auto row = [&](const std::string& q, const std::string& v, const char* unit, const std::string& how,
                   const std::string& refv) {
      rep << "| " << q << " | " << v << " | " << unit << " | " << how << " |" << (has_ref ? " " + refv + " |" : "") << "\n";
    };
    if (co.load_case == LoadCase::stroke) {
      const auto& ff = co.force_fit;
      const auto& vf = co.volume_fit;
      row("k", format("%.4g", ff.slope), "N/mm", "F = k x + b on [" + num(ff.x_lo) + ", " + num(ff.x_hi) + "] mm, " +
          std::to_string(ff.points) + " stations, RMSE " + format("%.3g", ff.rmse) + " N", ref(rv.k, "%.4g"));
      row("b", format("%.4g", ff.intercept), "N", "", ref(rv.b, "%.4g"));
      row("kv", format("%.4g", vf.slope / 1000), "cm3/mm", "V = kv x + c, RMSE " + format("%.3g", vf.rmse / 1000) + " cm3",
          ref(rv.kv / 1000, "%.4g"));
      row("effective area (dV/dx)", format("%.1f", co.area_from_volume_mm2), "mm2", "the volume fit's slope", "");
    } else {
      row("held at x", num(dc.options.ramp.hold_x_mm), "mm", "", "");
    }
    if (co.area_from_pressure_mm2)
      row("effective area (dF/dp)", format("%.1f", *co.area_from_pressure_mm2), "mm2",
          co.load_case == LoadCase::stroke ? "pressure scan at x = 0" : "pressure ramp at the held shaft", "");
    if (co.compliance_mm3_per_MPa)
      row("volume compliance (-dV/dp)", format("%.4g", *co.compliance_mm3_per_MPa), "mm3/MPa", "", "");
    if (dc.nominal_effective_area_mm2 > 0)
      row("nominal effective area", format("%.1f", dc.nominal_effective_area_mm2), "mm2",
          dc.kind == "custom" ? "as given" : "the builder's formula", "");
    const auto& s = co.stress;
    rep << "\n**Stress check** (von Mises Cauchy stress): allowable " << format("%.3g", s.allowable_MPa)
        << " MPa (strength / safety factor); maximum " << format("%.3g", s.max_MPa) << " MPa at "
        << (co.load_case == LoadCase::stroke ? "x = " + format("%.3g", s.max_x_mm) + " mm" : "the ramp's end")
        << ", (r, z) = (" << format("%.2f", s.max_r_mm) << ", " << format("%.2f", s.max_z_mm) << ")"
        << (s.max_at_singular_corner ? " **at a singular corner: mesh-dependent**" : "")
        << "; outside the exclusion radius " << format("%.3g", s.max_excl_MPa) << " MPa; limit reached "
        << (!s.limit_stroke_mm ? std::string("not within the sweep")
            : s.limit_across_jump
                ? "between the stations at " + format("%.3g", s.limit_bracket_mm->first) + " and " +
                      format("%.3g", s.limit_bracket_mm->second) +
                      " mm, across a jump of the state (a snap or a crease): the stress rises with the jump, so "
                      "the last station below the allowable is " + format("%.3g", *s.limit_stroke_mm) + " mm"
                : "at " + format("%.3g", *s.limit_stroke_mm) + " mm")
        << ": **" << (s.pass ? "PASS" : "FAIL") << "**";
    if (s.window_max_excl_MPa)
      rep << (s.crease || s.unstable_stations > 0 ? " over the stable states before any crease"
                                                   : " over the whole sweep")
          << "; within the fit window (the operating stroke the coefficients come from) "
          << format("%.3g", *s.window_max_excl_MPa) << " MPa: " << (s.window_pass ? "PASS" : "FAIL");
    rep << ".";
    if (s.fold_from_x_mm)
      rep << " **The mesh folds onto itself from x = " << format("%.3g", *s.fold_from_x_mm)
          << " mm** (smallest volume ratio J below " << format("%.2g", calib::StressCheck::kFoldJ)
          << " in a nearly incompressible rubber: elements crushed in a crease, which this model, without "
             "self-contact, cannot resolve)"
          << (s.max_excl_at_fold ? format("; the maximum above sits at such a station (J = %.2f): it is "
                                          "mesh-dependent, not a stress to design to",
                                          s.max_excl_min_J)
                                 : std::string(""))
          << ".";
    if (s.self_penetration_from_x_mm)
      rep << " **The deformed surface passes through itself from x = " << format("%.3g", *s.self_penetration_from_x_mm)
          << " mm** (first at r = " << format("%.3f", s.self_penetration_r_mm) << ", z = "
          << format("%.3f", s.self_penetration_z_mm)
          << " mm, deformed): a crease's flanks have met, and without self-contact in the model they pass "
             "through each other, so that station and those beyond are not physical states.";
    if (!std::isnan(rv.max_von_mises))
      rep << " " << L << ": " << format("%.3g", rv.max_von_mises) << " MPa"
          << (std::isnan(rv.max_at_x) ? "" : " at " + format("%.3g", rv.max_at_x) + " mm") << ".";
    if (co.load_case == LoadCase::stroke)
      rep << " Usable stroke " << format("%.3g", s.usable_lo_mm) << ".." << format("%.3g", s.usable_hi_mm) << " mm ("
          << s.usable_lo_by << " / " << s.usable_hi_by << ").";
    rep << "\n\n";
    write_crease_section(rep, d.name, co, 0.25 * dc.setup.wall_thickness_mm);
    int steps = 0, its = 0;
    for (const auto& sw : co.sweeps) steps += sw.stats.load_steps, its += sw.stats.newton_iterations;
    int n_snaps = 0;
    for (const auto& sw : co.sweeps) n_snaps += static_cast<int>(sw.snaps.size());
    if (n_snaps > 0) {
      rep << "**Snap-through** (the stable equilibrium branch ends in a fold and the diaphragm jumps to the next "
             "stable state; found by relaxation at the fold's stroke, fem/relaxation.hpp: an energy descent, or a "
             "damped flow whose damping dissipates energy):\n\n"
             "| p (MPa) | x before (mm) | x after (mm) | F before (N) | F after (N) | energy released (mJ) | "
             "dissipated by the damping (mJ) | relaxation |\n|---|---|---|---|---|---|---|---|\n";
      for (const auto& sw : co.sweeps)
        for (const auto& sn : sw.snaps)
          rep << "| " << num(sn.p_MPa) << " | " << format("%.4f", sn.x_before_mm) << " | " << format("%.4f", sn.x_mm)
              << " | " << format("%.4g", sn.F_before_N) << " | " << format("%.4g", sn.F_after_N) << " | "
              << format("%.4g", sn.energy_released_mJ) << " | " << format("%.4g", sn.energy_dissipated_mJ) << " | "
              << sn.relaxation_method << " |\n";
      rep << "\nStations past a snap lie on the post-snap branch (`snaps_passed` in the curve CSV).\n\n";
    }
    rep << "Run: " << co.sweeps.front().stats.equations << " equations, " << steps << " load steps, " << its
        << " Newton iterations";
    bool stable = false;
    for (const auto& sw : co.sweeps) stable = stable || sw.stepping.path != "plain";
    if (stable) {
      rep << "; stepping:";
      for (const auto& sw : co.sweeps)
        rep << (&sw == &co.sweeps.front() ? " " : "; ") << sw.stepping.path << " at " << num(sw.pressure) << " MPa"
            << (sw.stepping.after_stall ? " (plain stepping stalled: " + sw.stepping.plain_stall + ")" : "");
    }
    rep << ".\n\n";
    rep << "![" << d.name << " curves](" << d.name << "_curves.png)\n\n![" << d.name << " shapes](" << d.name
        << "_shapes.png)\n";
    if (captions && captions->count(d.name) && !captions->at(d.name).empty()) rep << "\n" << captions->at(d.name) << "\n";
  }
  if (r.amplifier) {
    const auto& a = *r.amplifier;
    const dynamics::PaperValues dyn = dynamics::paper_values(a.dynamic);
    const calib::DiaphragmResult& D = *r.find(a.driver);
    const calib::DiaphragmResult& C = *r.find(a.driven);
    const auto* rr = R.find(a.driver);
    const auto* rc = R.find(a.driven);
    rep << "\n## Coefficients for the dynamic model (" << a.driver << " drives, " << a.driven << " is driven)\n\n";
    rep << "| symbol | value | unit | source |" << (has_ref ? " " + L + " |" : "") << "\n|---|---|---|---|"
        << (has_ref ? "---|" : "") << "\n";
    auto row = [&](const char* k, double v, const char* unit, const std::string& how, double refv) {
      rep << "| " << k << " | " << format("%.4g", v) << " | " << unit << " | " << how << " |"
          << (has_ref ? " " + ref(refv) + " |" : "") << "\n";
    };
    const auto& f1 = D.coefficients.force_fit;
    const auto& f2 = C.coefficients.force_fit;
    row("k1", dyn.k1, "N/mm", a.driver + " fit on [" + num(f1.x_lo) + ", " + num(f1.x_hi) + "] mm, RMSE " +
        format("%.3g", f1.rmse) + " N", rr ? rr->k : NAN);
    row("b1", f1.intercept, "N", "", rr ? rr->b : NAN);
    row("k2", dyn.k2, "N/mm", a.driven + " fit on [" + num(f2.x_lo) + ", " + num(f2.x_hi) + "] mm, RMSE " +
        format("%.3g", f2.rmse) + " N", rc ? rc->k : NAN);
    row("b2", f2.intercept, "N", "", rc ? rc->b : NAN);
    row("kv1", a.kv1_mm3_per_mm / 1000, "cm3/mm", "RMSE " + format("%.3g", D.coefficients.volume_fit.rmse / 1000) + " cm3",
        rr ? rr->kv / 1000 : NAN);
    row("kv2", a.kv2_mm3_per_mm / 1000, "cm3/mm", "RMSE " + format("%.3g", C.coefficients.volume_fit.rmse / 1000) + " cm3",
        rc ? rc->kv / 1000 : NAN);
    row("kp1", a.kp1, "-", "kv2 / kv1", R.kp1);
    row("kp2", dyn.kp2, "-",
        std::string(a.kp2_used == calib::Kp2Source::fe ? "FE effective areas" : "nominal (d1/d2)^2") + "; nominal " +
            format("%.4g", a.kp2_nominal) + ", FE " + format("%.4g", a.kp2_fe),
        R.kp2);
    // The values the FE does not produce, each with where it came from.
    for (const auto& [name, src] : c.amplifier->sources) {
      std::string unit = "-";
      for (const auto& spec : dynamics::parameter_catalogue())
        if (spec.name == name) unit = spec.unit;
      rep << "| " << name << " | " << format("%.4g", a.dynamic.get(name)) << " | " << unit << " | " << src << " |"
          << (has_ref ? " |" : "") << "\n";
    }
    if (c.amplifier->all_defaults())
      rep << "\n**The motor, masses and friction are the built-in defaults** (Yang et al. 2025, Table 6): the file "
             "has no `[dynamic_model]`. Give your amplifier's values there.\n";
  }
  return rep.str();
}

}  // namespace

void write_characterisation_files(const OutputFolder& out, const calib::Case& c, const calib::Result& r,
                                  bool si_units, const std::map<std::string, std::string>* captions) {
  nlohmann::ordered_json all;
  all["tool"] = c.provenance.tool;
  all["case_hash"] = c.provenance.case_hash;
  nlohmann::ordered_json ds;
  for (const auto& d : r.diaphragms) {
    const calib::DiaphragmCase& dc = *c.find(d.name);
    const auto& co = d.coefficients;
    if (co.load_case == LoadCase::stroke) {
      write_text_atomically(out.path(d.name + "_curve.csv"), curve_csv(co.sweeps.front(), false));
      if (co.sweeps.size() > 1) {
        std::string scan;
        for (std::size_t k = 0; k < co.sweeps.size(); ++k) scan += curve_csv(co.sweeps[k], true, k == 0);
        write_text_atomically(out.path(d.name + "_scan.csv"), scan);
      }
    } else {
      write_text_atomically(out.path(d.name + "_pressure.csv"), curve_csv(co.sweeps.front(), true));
    }
    ds[d.name] = coefficients_json(dc, d);
  }
  all["diaphragms"] = ds;
  if (r.amplifier) all["amplifier"] = amplifier_json(*r.amplifier);
  write_text_atomically(out.path("characterisation.json"), all.dump(2) + "\n");

  if (r.amplifier) {
    const auto& a = *r.amplifier;
    nlohmann::ordered_json pj;
    pj["dynamic_model"] = dynamics::to_json(a.dynamic)["dynamic_model"];
    nlohmann::ordered_json co = amplifier_json(a);
    co[a.driver] = ds[a.driver];
    co[a.driven] = ds[a.driven];
    pj["characterisation"] = co;
    nlohmann::ordered_json pv;
    pv["tool"] = c.provenance.tool;
    pv["case_hash"] = c.provenance.case_hash;
    pv["details"] = "provenance.json";
    for (const auto& [k, v] : c.provenance.notes) pv[k] = v;
    nlohmann::ordered_json src;
    const auto& f1 = r.find(a.driver)->coefficients.force_fit;
    const auto& f2 = r.find(a.driven)->coefficients.force_fit;
    src["k1"] = "FE: " + a.driver + " force fit on [" + num(f1.x_lo) + ", " + num(f1.x_hi) + "] mm";
    src["k2"] = "FE: " + a.driven + " force fit on [" + num(f2.x_lo) + ", " + num(f2.x_hi) + "] mm";
    src["kp1"] = "FE: kv2 / kv1";
    src["kp2"] = a.kp2_used == calib::Kp2Source::fe ? "FE: effective areas" : "nominal (d1/d2)^2";
    for (const auto& [name, from] : c.amplifier->sources) src[name] = from;
    pv["sources"] = src;
    pj["provenance"] = pv;
    write_text_atomically(out.path("params.json"), pj.dump(2) + "\n");
    write_text_atomically(out.path("params.m"), params_m(c, a, si_units));
  }
  write_text_atomically(out.path("report.md"), report(c, r, captions));
  write_text_atomically(out.path("provenance.json"), c.provenance.to_json().dump(2) + "\n");
}

std::vector<std::string> failed_design_checks(const calib::Result& r) {
  std::vector<std::string> out;
  for (const auto& d : r.diaphragms) {
    const auto& s = d.coefficients.stress;
    if (!s.pass)
      out.push_back(d.name + " stress check FAIL: " + format("%.3g", s.max_excl_MPa) + " MPa outside the exclusion radius " +
                    "against the allowable " + format("%.3g", s.allowable_MPa) + " MPa");
    if (s.crease)
      out.push_back(d.name + " creases inside its " + (s.crease->ramp ? "pressure ramp, from p = " : "stroke, from x = ") +
                    format("%.3g", s.crease->onset) + (s.crease->ramp ? " MPa" : " mm") + " (usable stroke " +
                    format("%.3g", s.usable_lo_mm) + ".." + format("%.3g", s.usable_hi_mm) + " mm)");
  }
  return out;
}

std::string characterisation_summary(const calib::Case& c, const calib::Result& r, const std::string& out_dir,
                                     bool fields) {
  const auto& R = c.reference;
  auto paren = [&](double v, const char* f = "%.5g") {
    return std::isnan(v) ? std::string() : " (" + R.label + " " + format(f, v) + ")";
  };
  std::ostringstream o;
  o << "diaphragm characterise " << std::filesystem::path(c.provenance.input_path).filename().string();
  for (const auto& ov : c.provenance.overrides) o << " --set " << ov;
  o << "\n";
  for (const auto& n : c.reference_notes) o << "  note: " << n << "\n";
  for (const auto& w : c.warnings) o << "  warning: " << w << "\n";
  for (const auto& d : r.diaphragms) {
    const auto& co = d.coefficients;
    const auto* rv = R.find(d.name);
    if (co.load_case == LoadCase::stroke) {
      o << "  " << d.name << ": k = " << format("%.4g", co.force_fit.slope) << " N/mm" << paren(rv ? rv->k : NAN)
        << ", b = " << format("%.4g", co.force_fit.intercept) << " N, kv = " << format("%.4g", co.volume_fit.slope / 1000)
        << " cm3/mm" << paren(rv ? rv->kv / 1000 : NAN, "%.4g");
      if (co.area_from_pressure_mm2) o << ", A(dF/dp) = " << format("%.1f", *co.area_from_pressure_mm2) << " mm2";
      o << "\n";
    } else {
      o << "  " << d.name << ": held at x = " << num(c.find(d.name)->options.ramp.hold_x_mm)
        << " mm: effective area " << format("%.4g", *co.area_from_pressure_mm2) << " mm2, compliance "
        << format("%.4g", *co.compliance_mm3_per_MPa) << " mm3/MPa\n";
    }
    const auto& s = co.stress;
    o << "  " << d.name << " stress: max " << format("%.3g", s.max_MPa) << " MPa"
      << (s.max_at_singular_corner ? " (singular corner)" : "") << ", outside exclusion " << format("%.3g", s.max_excl_MPa)
      << " MPa, allowable " << format("%.3g", s.allowable_MPa) << " MPa: " << (s.pass ? "PASS" : "FAIL");
    if (s.window_max_excl_MPa)
      o << " (in the fit window " << format("%.3g", *s.window_max_excl_MPa) << " MPa: " << (s.window_pass ? "PASS" : "FAIL")
        << ")";
    if (s.crease || s.unstable_stations > 0) o << " over the stable states before any crease";
    if (co.load_case == LoadCase::stroke)
      o << "; usable stroke " << format("%.3g", s.usable_lo_mm) << ".." << format("%.3g", s.usable_hi_mm) << " mm ("
        << s.usable_lo_by << " / " << s.usable_hi_by << ")";
    if (s.self_penetration_from_x_mm)
      o << "; the surface passes through itself (no self-contact: not physical) from x = "
        << format("%.3g", *s.self_penetration_from_x_mm) << " mm";
    o << "\n";
    if (s.crease) {
      const auto& f = *s.crease;
      o << "  " << d.name << " creases: the " << f.face << " " << f.tag << " face from "
        << (f.ramp ? "p = " + format("%.3g", f.onset) + " MPa" : "x = " + format("%.3g", f.onset) + " mm") << " at p = "
        << num(f.p_MPa) << " MPa (lambda_n/lambda_t " << format("%.3g", f.ratio) << " >= " << format("%.3g", fem::kCreaseStretchRatio)
        << ", hoop " << format("%.3g", f.lambda_theta) << ", at (r, z) = (" << format("%.3g", f.r_mm) << ", "
        << format("%.3g", f.z_mm) << ") mm); past it " << format("%.3g", s.max_beyond_crease_patch_MPa)
        << " MPa averaged over a quarter wall (mesh-dependent at the tip)\n";
    }
    for (const auto& sw : co.sweeps)
      for (const auto& b : sw.stops)
        o << "  " << d.name << " " << b.phase << " at p = " << num(sw.pressure) << " MPa stopped at the crease, x = "
          << format("%.3g", b.at) << " mm (of " << format("%.3g", b.target) << ")\n";
    for (const auto& sw : co.sweeps)
      if (sw.installed) {
        const auto& in = *sw.installed;
        o << "  " << d.name << " installed from its moulded shape (x = 0, p = 0): shaft force " << format("%.3g", in.F_N)
          << " N, max von Mises " << format("%.3g", in.max_von_mises_MPa) << " MPa at (r, z) = ("
          << format("%.3g", in.max_r_mm) << ", " << format("%.3g", in.max_z_mm) << ") mm, lambda_n/lambda_t "
          << format("%.3g", in.crease_ratio) << ", hoop stretch from " << format("%.3g", in.min_hoop_stretch) << "\n";
        break;
      }
    if (s.wrinkling_warning)
      o << "  " << d.name << " warning: hoop stretch " << format("%.2f", s.min_hoop_stretch) << " at x = "
        << format("%.3g", s.min_hoop_x_mm) << " mm on a thin wall: it may wrinkle round the circumference, which "
           "an axisymmetric model cannot show\n";
    for (const auto& sw : co.sweeps)
      for (const auto& sn : sw.snaps)
        o << "  " << d.name << " snaps at p = " << num(sn.p_MPa) << " MPa: x " << format("%.3f", sn.x_before_mm) << " -> "
          << format("%.3f", sn.x_mm) << " mm, F " << format("%.3g", sn.F_before_N) << " -> " << format("%.3g", sn.F_after_N)
          << " N, " << format("%.3g", sn.energy_released_mJ) << " mJ released\n";
  }
  if (r.amplifier) {
    const auto& a = *r.amplifier;
    const auto* r1 = R.find(a.driver);
    const auto* r2 = R.find(a.driven);
    if (c.amplifier && c.amplifier->all_defaults())
      o << "  note: the motor, masses and friction in params.json are the built-in defaults (Yang et al. 2025, "
           "Table 6): the file has no [dynamic_model]\n";
    o << "  amplifier " << a.driver << " -> " << a.driven << ": k1 = " << format("%.4g", a.dynamic.get("k1")) << " N/mm"
      << paren(r1 ? r1->k : NAN) << "   k2 = " << format("%.4g", a.dynamic.get("k2")) << " N/mm" << paren(r2 ? r2->k : NAN)
      << "\n";
    o << "  kv1 = " << format("%.4g", a.kv1_mm3_per_mm / 1000) << " cm3/mm" << paren(r1 ? r1->kv / 1000 : NAN, "%.4g")
      << "   kv2 = " << format("%.4g", a.kv2_mm3_per_mm / 1000) << " cm3/mm" << paren(r2 ? r2->kv / 1000 : NAN, "%.4g")
      << "   kp1 = " << format("%.4g", a.kp1) << paren(R.kp1) << "\n";
    o << "  kp2 = " << format("%.4g", a.dynamic.get("kp2")) << " (" << (a.kp2_used == calib::Kp2Source::fe ? "fe" : "nominal")
      << "; nominal " << format("%.4g", a.kp2_nominal) << ", FE " << format("%.4g", a.kp2_fe) << ")" << paren(R.kp2)
      << "\n";
  }
  o << "  wrote " << out_dir << ": characterisation.json, report.md, provenance.json, curves (CSV) and plots"
    << (r.amplifier ? ", params.json, params.m" : "") << (fields ? ", fields/*.vtu with a .pvd per diaphragm and pressure" : "")
    << "\n";
  return o.str();
}

}  // namespace diaphragm::app
