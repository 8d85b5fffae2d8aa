#include "calib/characterisation.hpp"

#include "common/error.hpp"
#include "common/format.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>
#include <string>

namespace diaphragm::calib {

namespace {

StressCheck check_stress(const SweepResult& s, const materials::Strength& strength) {
  StressCheck c;
  c.allowable_MPa = strength.known() ? strength.allowable() : 0.0;
  for (const auto& r : s.rows) {
    if (r.max_von_mises_MPa > c.max_MPa) {
      c.max_MPa = r.max_von_mises_MPa;
      c.max_x_mm = r.x_mm, c.max_r_mm = r.max_r_mm, c.max_z_mm = r.max_z_mm;
      c.max_at_singular_corner = r.max_at_singular_corner;
    }
    if (r.max_von_mises_excl_MPa > c.max_excl_MPa) {
      c.max_excl_MPa = r.max_von_mises_excl_MPa;
      c.max_excl_x_mm = r.x_mm, c.max_excl_r_mm = r.excl_r_mm, c.max_excl_z_mm = r.excl_z_mm;
      c.max_excl_min_J = r.min_J_excl;
    }
    // The first station going outwards from x = 0, on either side: the smaller |x|.
    auto nearer = [&](const std::optional<double>& from) { return !from || std::abs(r.x_mm) < std::abs(*from); };
    if (r.min_J_excl < StressCheck::kFoldJ && nearer(c.fold_from_x_mm)) c.fold_from_x_mm = r.x_mm;
    if (r.surface_crossings > 0 && nearer(c.self_penetration_from_x_mm)) {
      c.self_penetration_from_x_mm = r.x_mm;
      c.self_penetration_r_mm = r.crossing_r_mm, c.self_penetration_z_mm = r.crossing_z_mm;
    }
  }
  c.max_excl_at_fold = c.max_excl_min_J < StressCheck::kFoldJ;
  if (c.allowable_MPa > 0) {
    c.pass = c.max_excl_MPa <= c.allowable_MPa;
    // First crossing going outwards from x = 0 on either side (the smaller |x|), linear between stations
    // unless the state jumps between them (a snap, or a crease that folds the mesh).
    auto scan = [&](auto begin, auto end) {
      const SweepRow* prev = nullptr;
      for (auto it = begin; it != end; ++it) {
        const SweepRow& r = *it;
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
    const auto zero = std::find_if(s.rows.begin(), s.rows.end(), [](const SweepRow& r) { return r.x_mm >= 0; });
    scan(zero, s.rows.end());
    scan(std::make_reverse_iterator(zero + 1), s.rows.rend());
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
                      const StationCallback& on_station, const SweepProgress& progress, const SweepRestart& on_restart,
                      const FailedStateCallback& on_failed) {
  o.validate();
  if (k < 0 || k >= sweep_count(o)) throw std::out_of_range("run_sweep: no sweep " + std::to_string(k));
  if (o.load_case == LoadCase::pressure)
    return ramp_pressure(setup, o.ramp, on_station, progress, on_restart, on_failed);
  StrokeSweepOptions so = o.sweep;
  so.pressure = o.pressures[static_cast<std::size_t>(k)];
  return sweep_stroke(setup, so, on_station, progress, on_restart, on_failed);
}

DiaphragmCoefficients characterise_diaphragm(const DiaphragmSetup& setup, const CharacterisationOptions& o,
                                             const materials::Strength& strength, const StationCallback& on_station,
                                             const SweepProgress& progress, const SweepRestart& on_restart) {
  o.validate();
  std::vector<SweepResult> sweeps;
  for (int k = 0; k < sweep_count(o); ++k) {
    sweeps.push_back(run_sweep(setup, o, k, k == 0 ? on_station : StationCallback{}, progress,
                               k == 0 ? on_restart : SweepRestart{}));
    if (!sweeps.back().completed) break;
  }
  return fit_sweeps(setup, o, strength, std::move(sweeps));
}

DiaphragmCoefficients fit_sweeps(const DiaphragmSetup& setup, const CharacterisationOptions& o,
                                 const materials::Strength& strength, std::vector<SweepResult> sweeps) {
  DiaphragmCoefficients c;
  c.name = setup.name;
  c.load_case = o.load_case;
  for (auto& s : sweeps) {
    const bool completed = s.completed;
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
    c.stress = check_stress(ramp, strength);
    c.stress.limit_stroke_mm.reset();  // no stroke in this load case
    c.stress.limit_bracket_mm.reset();
    c.stress.limit_across_jump = false;
    return c;
  }
  const SweepResult& ref = c.sweeps.front();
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
  c.stress = check_stress(ref, strength);
  // The same over the fit window (the operating stroke), beside the verdict (StressCheck::window_pass).
  double window_max = 0;
  for (const auto& r : ref.rows)
    if (r.x_mm >= o.fit_lo - 1e-9 && r.x_mm <= o.fit_hi + 1e-9)
      window_max = std::max(window_max, r.max_von_mises_excl_MPa);
  c.stress.window_max_excl_MPa = window_max;
  c.stress.window_pass = c.stress.allowable_MPa > 0 && window_max <= c.stress.allowable_MPa;
  return c;
}

}  // namespace diaphragm::calib
