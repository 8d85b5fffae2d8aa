#include "calib/characterisation.hpp"

#include "common/error.hpp"
#include "common/format.hpp"
#include "fem/crease.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>
#include <string>

namespace diaphragm::calib {

namespace {

// The creases of one sweep: going out from its start on each side (a ramp: with the pressure), the first
// station at or past the threshold and the station before it.
void find_creases(const SweepResult& s, bool ramp, std::vector<CreaseFinding>& out) {
  for (int side : {+1, -1}) {
    std::vector<const SweepRow*> path;  // in order from the start
    for (const auto& r : s.rows) {
      const double key = ramp ? r.p_MPa : r.x_mm;
      if (ramp ? side > 0 : (side > 0 ? key >= 0 : key <= 0)) path.push_back(&r);
    }
    if (ramp && side < 0) break;
    std::sort(path.begin(), path.end(), [&](const SweepRow* a, const SweepRow* b) {
      return ramp ? std::abs(a->p_MPa) < std::abs(b->p_MPa) : std::abs(a->x_mm) < std::abs(b->x_mm);
    });
    const SweepRow* prev = nullptr;
    for (const SweepRow* r : path) {
      if (r->crease_ratio >= fem::kCreaseStretchRatio) {
        CreaseFinding c;
        c.ramp = ramp;
        const double at = ramp ? r->p_MPa : r->x_mm;
        if (prev) {
          const double a0 = ramp ? prev->p_MPa : prev->x_mm;
          const double f = (fem::kCreaseStretchRatio - prev->crease_ratio) / (r->crease_ratio - prev->crease_ratio);
          c.onset = a0 + std::clamp(f, 0.0, 1.0) * (at - a0);
          c.bracket = {a0, at};
        } else {
          c.onset = at, c.bracket = {at, at};
        }
        c.p_MPa = s.pressure;
        c.ratio = r->crease_ratio, c.lambda_t = r->crease_lambda_t, c.lambda_theta = r->crease_lambda_theta;
        c.r_mm = r->crease_r_mm, c.z_mm = r->crease_z_mm;
        c.face = r->crease_curvature < -1e-9 ? "concave" : r->crease_curvature > 1e-9 ? "convex" : "flat";
        c.tag = r->crease_tag;
        for (const SweepRow* q : path)
          if (std::abs(ramp ? q->p_MPa : q->x_mm) >= std::abs(at) && q->crease_ratio >= fem::kBiotStretchRatio) {
            c.biot = ramp ? q->p_MPa : q->x_mm;
            break;
          }
        out.push_back(c);
        break;
      }
      prev = r;
    }
  }
}

StressCheck check_stress(const std::vector<SweepResult>& sweeps, bool ramp, const materials::Strength& strength,
                         double wall_thickness_mm) {
  StressCheck c;
  c.allowable_MPa = strength.known() ? strength.allowable() : 0.0;
  for (const auto& s : sweeps) find_creases(s, ramp, c.creases);
  for (const auto& f : c.creases)
    if (!c.crease || std::abs(f.onset) < std::abs(c.crease->onset)) c.crease = f;
  // The usable stroke: the sweeps' reach on each side, then cut by creases, stops and the stress limit.
  for (const auto& s : sweeps)
    for (const auto& r : s.rows) c.usable_lo_mm = std::min(c.usable_lo_mm, r.x_mm), c.usable_hi_mm = std::max(c.usable_hi_mm, r.x_mm);
  for (const auto& s : sweeps) {
    double lo = 0, hi = 0;
    for (const auto& r : s.rows) lo = std::min(lo, r.x_mm), hi = std::max(hi, r.x_mm);
    if (lo > c.usable_lo_mm) c.usable_lo_mm = lo, c.usable_lo_by = "sweep end";
    if (hi < c.usable_hi_mm) c.usable_hi_mm = hi, c.usable_hi_by = "sweep end";
  }
  auto cut = [&](double at, const char* why) {
    if (at >= 0 && at < c.usable_hi_mm) c.usable_hi_mm = at, c.usable_hi_by = why;
    if (at <= 0 && at > c.usable_lo_mm) c.usable_lo_mm = at, c.usable_lo_by = why;
  };
  for (const auto& s : sweeps)
    for (const auto& st : s.stops)
      if (!ramp) cut(st.at, "crease stop");
  if (!ramp)
    for (const auto& f : c.creases) cut(f.onset, "crease");
  auto checked = [&](const SweepResult& s, const SweepRow& r) { return r.unstable_modes <= 0 && !beyond_crease_onset(s, r); };
  for (const auto& s : sweeps)
    for (const auto& r : s.rows) {
      // The first station going outwards from x = 0, on either side: the smaller |x|.
      auto nearer = [&](const std::optional<double>& from) { return !from || std::abs(r.x_mm) < std::abs(*from); };
      if (r.min_J_excl < StressCheck::kFoldJ && nearer(c.fold_from_x_mm)) c.fold_from_x_mm = r.x_mm;
      if (r.surface_crossings > 0 && nearer(c.self_penetration_from_x_mm)) {
        c.self_penetration_from_x_mm = r.x_mm;
        c.self_penetration_r_mm = r.crossing_r_mm, c.self_penetration_z_mm = r.crossing_z_mm;
      }
      if (beyond_crease_onset(s, r)) {
        c.max_beyond_crease_MPa = std::max(c.max_beyond_crease_MPa, r.max_von_mises_excl_MPa);
        c.max_beyond_crease_patch_MPa = std::max(c.max_beyond_crease_patch_MPa, r.max_von_mises_patch_MPa);
        continue;
      }
      if (r.unstable_modes > 0) {
        ++c.unstable_stations;
        continue;
      }
      if (r.max_von_mises_MPa > c.max_MPa) {
        c.max_MPa = r.max_von_mises_MPa;
        c.max_x_mm = r.x_mm, c.max_p_MPa = r.p_MPa, c.max_r_mm = r.max_r_mm, c.max_z_mm = r.max_z_mm;
        c.max_at_singular_corner = r.max_at_singular_corner;
      }
      if (r.max_von_mises_excl_MPa > c.max_excl_MPa) {
        c.max_excl_MPa = r.max_von_mises_excl_MPa;
        c.max_excl_x_mm = r.x_mm, c.max_excl_p_MPa = r.p_MPa, c.max_excl_r_mm = r.excl_r_mm,
        c.max_excl_z_mm = r.excl_z_mm;
        c.max_excl_min_J = r.min_J_excl;
      }
      if (r.min_hoop_stretch < c.min_hoop_stretch) {
        c.min_hoop_stretch = r.min_hoop_stretch, c.min_hoop_x_mm = r.x_mm;
        c.wrinkling_warning = r.min_hoop_stretch < StressCheck::kWrinkleHoop && r.min_hoop_r_mm > 0 &&
                              wall_thickness_mm < StressCheck::kThinWall * r.min_hoop_r_mm;
      }
    }
  c.max_excl_at_fold = c.max_excl_min_J < StressCheck::kFoldJ;
  if (c.allowable_MPa > 0) {
    c.pass = c.max_excl_MPa <= c.allowable_MPa;
    // First crossing going outwards from x = 0 on either side (the smaller |x|), over every sweep, linear
    // between checked stations unless the state jumps between them (a snap, or a crease that folds the mesh).
    auto scan = [&](const SweepResult& s, auto begin, auto end) {
      const SweepRow* prev = nullptr;
      for (auto it = begin; it != end; ++it) {
        const SweepRow& r = *it;
        if (!checked(s, r)) break;
        if (prev && prev->max_von_mises_excl_MPa < c.allowable_MPa && r.max_von_mises_excl_MPa >= c.allowable_MPa) {
          const bool jump = r.snaps_passed != prev->snaps_passed || r.min_J_excl < StressCheck::kFoldJ;
          const double f = (c.allowable_MPa - prev->max_von_mises_excl_MPa) /
                           (r.max_von_mises_excl_MPa - prev->max_von_mises_excl_MPa);
          const double xc = jump ? prev->x_mm : prev->x_mm + f * (r.x_mm - prev->x_mm);
          if (!c.limit_stroke_mm || std::abs(xc) < std::abs(*c.limit_stroke_mm)) {
            c.limit_stroke_mm = xc;
            c.limit_bracket_mm = std::pair{prev->x_mm, r.x_mm};
            c.limit_across_jump = jump;
          }
          return;
        }
        prev = &r;
      }
    };
    for (const auto& s : sweeps) {
      const auto zero = std::find_if(s.rows.begin(), s.rows.end(), [](const SweepRow& r) { return r.x_mm >= 0; });
      if (zero == s.rows.end()) continue;
      scan(s, zero, s.rows.end());
      scan(s, std::make_reverse_iterator(zero + 1), s.rows.rend());
    }
    if (c.limit_stroke_mm && !ramp) cut(*c.limit_stroke_mm, "stress");
  }
  return c;
}

}  // namespace

const char* to_string(LoadCase c) { return c == LoadCase::stroke ? "stroke" : "pressure"; }

void CharacterisationOptions::validate() const {
  if (load_case == LoadCase::pressure) {
    if (!std::isfinite(ramp.hold_x_mm)) throw InputError("hold_x", "must be a finite number");
    if (!(std::isfinite(ramp.p_max) && ramp.p_max != 0)) throw InputError("p_max", "must be a finite pressure != 0");
    if (!(ramp.p_step > 0 && ramp.p_step <= std::abs(ramp.p_max)))
      throw InputError("p_step", "must be > 0 and at most |p_max| = " + num(std::abs(ramp.p_max)) + " MPa");
    if (std::abs(ramp.p_max) / ramp.p_step > 10000)
      throw InputError("p_step", "gives more than 10000 stations; use a larger step");
    return;
  }
  const char* lo_key = sweep.force_control ? "f_min" : "x_min";
  const char* hi_key = sweep.force_control ? "f_max" : "x_max";
  const char* step_key = sweep.force_control ? "f_step" : "step";
  if (!(sweep.x_min <= 0)) throw InputError(lo_key, "must be <= 0 (the sweep starts from the mounted state)");
  if (!(sweep.x_max >= 0)) throw InputError(hi_key, "must be >= 0");
  if (!(sweep.x_max > sweep.x_min)) throw InputError(hi_key, "must be > the minimum");
  if (!(sweep.step > 0)) throw InputError(step_key, "must be > 0");
  if ((sweep.x_max - sweep.x_min) / sweep.step > 10000)
    throw InputError(step_key, "gives more than 10000 stations; use a larger step");
  if (pressures.empty()) throw InputError("pressures", "needs at least one pressure");
  for (std::size_t i = 0; i < pressures.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (pressures[i] == pressures[j])
        throw InputError("pressures", "lists " + num(pressures[i]) + " MPa twice: each pressure once");
  if (!(fit_lo < fit_hi)) throw InputError("fit", "lo must be < hi");
  if (!sweep.force_control) {
    if (fit_lo < sweep.x_min - 1e-12 || fit_hi > sweep.x_max + 1e-12)
      throw InputError("fit", "the window [" + num(fit_lo) + ", " + num(fit_hi) + "] mm leaves the sweep [" +
                                  num(sweep.x_min) + ", " + num(sweep.x_max) + "] mm");
    // The stations are 0 and every multiple of step towards both ends (and the ends themselves).
    int inside = 0;
    auto count = [&](double x) { inside += (x >= fit_lo - 1e-9 && x <= fit_hi + 1e-9) ? 1 : 0; };
    count(0.0);
    for (double end : {sweep.x_max, sweep.x_min}) {
      if (end == 0) continue;
      const int n = static_cast<int>(std::ceil(std::abs(end) / sweep.step - 1e-9));
      for (int k = 1; k <= n; ++k) count(end > 0 ? std::min(end, k * sweep.step) : std::max(end, -k * sweep.step));
    }
    if (inside < 2)
      throw InputError("fit", "the window [" + num(fit_lo) + ", " + num(fit_hi) + "] mm holds " +
                                  std::to_string(inside) + " station(s) at step " + num(sweep.step) +
                                  " mm: a line needs two");
  }
}

int sweep_count(const CharacterisationOptions& o) {
  return o.load_case == LoadCase::pressure ? 1 : static_cast<int>(o.pressures.size());
}

SweepResult run_sweep(const DiaphragmSetup& setup, const CharacterisationOptions& o, int k,
                      const SweepObserver& observer) {
  o.validate();
  if (k < 0 || k >= sweep_count(o)) throw std::out_of_range("run_sweep: no sweep " + std::to_string(k));
  if (o.load_case == LoadCase::pressure) return ramp_pressure(setup, o.ramp, observer);
  StrokeSweepOptions so = o.sweep;
  so.pressure = o.pressures[static_cast<std::size_t>(k)];
  return sweep_stroke(setup, so, observer);
}

DiaphragmCoefficients characterise_diaphragm(const DiaphragmSetup& setup, const CharacterisationOptions& o,
                                             const materials::Strength& strength, const SweepObserver& observer) {
  o.validate();
  SweepObserver others = observer;  // the sweeps after the reference: their progress and failure only
  others.on_station = {};
  others.on_restart = {};
  std::vector<SweepResult> sweeps;
  for (int k = 0; k < sweep_count(o); ++k) {
    sweeps.push_back(run_sweep(setup, o, k, k == 0 ? observer : others));
    if (!sweeps.back().completed()) break;
  }
  return fit_sweeps(setup, o, strength, std::move(sweeps));
}

DiaphragmCoefficients fit_sweeps(const DiaphragmSetup& setup, const CharacterisationOptions& o,
                                 const materials::Strength& strength, std::vector<SweepResult> sweeps) {
  DiaphragmCoefficients c;
  c.name = setup.name;
  c.load_case = o.load_case;
  for (auto& s : sweeps) {
    const bool completed = s.completed();
    c.sweeps.push_back(std::move(s));
    if (!completed) return c;
  }
  if (c.sweeps.empty()) return c;
  if (o.load_case == LoadCase::pressure) {
    const SweepResult& ramp = c.sweeps.front();
    std::vector<double> p, F, V;
    for (const auto& r : ramp.rows) p.push_back(r.p_MPa), F.push_back(r.F_N), V.push_back(r.V_mm3);
    const double lo = std::min(0.0, o.ramp.p_max), hi = std::max(0.0, o.ramp.p_max);
    c.ramp_force_fit = fit_line(p, F, lo, hi);
    c.ramp_volume_fit = fit_line(p, V, lo, hi);
    c.area_from_pressure_mm2 = c.ramp_force_fit.slope;
    c.compliance_mm3_per_MPa = -c.ramp_volume_fit.slope;
    c.stress = check_stress(c.sweeps, true, strength, setup.wall_thickness_mm);
    c.stress.limit_stroke_mm.reset();  // no stroke in this load case
    c.stress.limit_bracket_mm.reset();
    c.stress.limit_across_jump = false;
    return c;
  }
  const SweepResult& ref = c.sweeps.front();
  // A branch that stopped at a crease inside the fit window leaves the window without its stations.
  for (const auto& st : ref.stops)
    if (!o.sweep.force_control && st.at > o.fit_lo + 1e-9 && st.at < o.fit_hi - 1e-9)
      throw FitError("the " + st.phase + " branch stopped at a crease at x = " + num(st.at, 4) +
                     " mm, inside the fit window [" + num(o.fit_lo) + ", " + num(o.fit_hi) +
                     "] mm; narrow the window to the stroke before the crease (characterise." + setup.name + ".fit)");
  std::vector<double> x, F, V;
  for (const auto& r : ref.rows) x.push_back(r.x_mm), F.push_back(r.F_N), V.push_back(r.V_mm3);
  try {
    c.force_fit = fit_line(x, F, o.fit_lo, o.fit_hi);
    c.volume_fit = fit_line(x, V, o.fit_lo, o.fit_hi);
  } catch (const std::invalid_argument&) {
    // Only under force control, where the strokes are known after the solve.
    throw FitError("the fit window [" + num(o.fit_lo) + ", " + num(o.fit_hi) +
                   "] mm holds fewer than two of the strokes the forces reached; widen it or change f_min/f_max");
  }
  c.area_from_volume_mm2 = c.volume_fit.slope;
  // Pressure scan: least-squares slope over the pressures at each x every sweep reached.
  if (c.sweeps.size() >= 2) {
    std::map<long, std::vector<std::pair<double, const SweepRow*>>> at;  // x key -> (p, row)
    for (const auto& s : c.sweeps)
      for (const auto& r : s.rows) at[std::lround(r.x_mm * 1e6)].push_back({s.pressure, &r});
    for (const auto& [key, v] : at) {
      if (v.size() != c.sweeps.size()) continue;
      std::vector<double> p, f, vol;
      for (const auto& [pp, r] : v) p.push_back(pp), f.push_back(r->F_N), vol.push_back(r->V_mm3);
      const double lo = *std::min_element(p.begin(), p.end()), hi = *std::max_element(p.begin(), p.end());
      const LinearFit fa = fit_line(p, f, lo, hi), fv = fit_line(p, vol, lo, hi);
      c.scan_x_mm.push_back(key * 1e-6);
      // Reciprocity with V the volume the diaphragm displaces: dF/dp = dV/dx = A (the shaft holding x must
      // push the liquid back). The chamber gains -dV/dp of liquid per MPa as the diaphragm bulges out.
      c.scan_area_mm2.push_back(fa.slope);
      c.scan_compliance_mm3_per_MPa.push_back(-fv.slope);
      if (key == 0) {
        c.area_from_pressure_mm2 = fa.slope;
        c.compliance_mm3_per_MPa = -fv.slope;
      }
    }
  }
  c.stress = check_stress(c.sweeps, false, strength, setup.wall_thickness_mm);
  // The same over the fit window (the operating stroke), beside the verdict (StressCheck::window_pass).
  double window_max = 0;
  for (const auto& s : c.sweeps)
    for (const auto& r : s.rows)
      if (r.x_mm >= o.fit_lo - 1e-9 && r.x_mm <= o.fit_hi + 1e-9 && r.unstable_modes <= 0 && !beyond_crease_onset(s, r))
        window_max = std::max(window_max, r.max_von_mises_excl_MPa);
  c.stress.window_max_excl_MPa = window_max;
  c.stress.window_pass = c.stress.allowable_MPa > 0 && window_max <= c.stress.allowable_MPa;
  return c;
}

}  // namespace diaphragm::calib
