#pragma once
// Diaphragm coefficients from stroke sweeps (Yang et al. 2025, Sec. 2.3 and Table 6): the elastic slope k
// and offset b (F = k x + b), the volume slope kv (V = kv x + c), effective areas, volume compliance, and
// the stress check against tensile strength / safety factor. Or, for the pressure-only load case, the
// effective area dF/dp and compliance -dV/dp at a held shaft. One diaphragm; knows nothing of files.
#include "calib/diaphragm_sweep.hpp"
#include "calib/linear_fit.hpp"

#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace diaphragm::calib {

// A crease found on a sweep (fem/crease.hpp): where the free surface's stretch ratio lambda_n / lambda_t
// first reaches the creasing threshold (Hong, Zhao & Suo 2009) going out from the start of the sweep.
struct CreaseFinding {
  double onset = 0;               // stroke (mm; a pressure ramp: MPa) at onset, linear in the ratio between...
  std::pair<double, double> bracket{0, 0};  // ... the last station below and the first at or past the threshold
  double p_MPa = 0;               // the sweep's liquid pressure
  double ratio = 0, lambda_t = 1, lambda_theta = 1;  // at the first station past it
  double r_mm = 0, z_mm = 0;      // where (reference)
  std::string face;               // "concave", "convex" or "flat" (the deformed surface there)
  std::string tag;                // the surface's tags ("wetted", ...)
  std::optional<double> biot;     // the first station at or past Biot's ratio (3.38), where the smooth surface is
                                  // linearly unstable
  bool ramp = false;              // onset and bracket are pressures
};

// The stress check and the findings that bound the usable stroke. Over every sweep (every pressure), and
// only over stations that are states to design to: stable equilibria (SweepRow::unstable_modes <= 0) before
// the onset of a crease on their side (SweepRow beyond_crease_onset). Past the onset the smooth states are
// metastable and the mesh creases at its own scale with a singular tip: those are reported as the crease
// finding, with their stress averaged over a patch of a quarter wall (max_beyond_crease_patch_MPa), never as
// the verdict.
struct StressCheck {
  double allowable_MPa = 0;  // tensile strength / safety factor
  double max_MPa = 0;        // raw maximum over the checked stations (may sit at a singular corner)
  double max_x_mm = 0, max_p_MPa = 0, max_r_mm = 0, max_z_mm = 0;
  bool max_at_singular_corner = false;  // then it is mesh-dependent (grows under refinement)
  double max_excl_MPa = 0;              // maximum outside the exclusion radius: the verdict's measure
  double max_excl_x_mm = 0, max_excl_p_MPa = 0, max_excl_r_mm = 0, max_excl_z_mm = 0;
  // First stroke (from 0) where max_excl reaches the allowable, linear between the two stations that bracket
  // it; and that bracket. Not interpolated when the state jumps between them (a snap passed, or the second
  // station's mesh folds, kFoldJ): the stress there rises with the jump, not along a line, so the limit is
  // only known to lie in the bracket, and limit_stroke_mm is then the last station below the allowable.
  std::optional<double> limit_stroke_mm;
  std::optional<std::pair<double, double>> limit_bracket_mm;
  bool limit_across_jump = false;
  bool pass = false;  // max_excl <= allowable over the checked stations
  // Stroke load case: the same over the checked stations inside the fit window (the operating stroke the
  // coefficients describe), beside the verdict.
  std::optional<double> window_max_excl_MPa;
  bool window_pass = false;
  // Where the mesh folds onto itself (smallest J outside the exclusion radius below kFoldJ in a nearly
  // incompressible rubber: elements crushed, as at a crease's tip): the first such station going outwards from
  // x = 0, over every sweep, and whether the verdict's maximum sits at one (it cannot: those are past a crease).
  static constexpr double kFoldJ = 0.5;
  std::optional<double> fold_from_x_mm;
  bool max_excl_at_fold = false;
  double max_excl_min_J = 1;  // smallest J (outside the exclusion radius) at the station of max_excl
  // The first station where the surface passes through itself (SweepRow::surface_crossings): never with
  // self-contact (such a state is rejected); kept for a model without it.
  std::optional<double> self_penetration_from_x_mm;
  double self_penetration_r_mm = 0, self_penetration_z_mm = 0;
  // Creases: per sweep and side, the first found; `crease` the one nearest the start.
  std::vector<CreaseFinding> creases;
  std::optional<CreaseFinding> crease;
  double max_beyond_crease_MPa = 0, max_beyond_crease_patch_MPa = 0;  // outside the exclusion radius
  // The usable stroke: from x = 0 out to where a crease begins or the allowable is reached, on each side, over
  // every sweep (the nearer wins), and what limits it ("crease", "stress", "sweep end" when neither within the
  // sweep, "crease stop" when a branch ended at a crease before its end). Stroke load case only.
  double usable_lo_mm = 0, usable_hi_mm = 0;
  std::string usable_lo_by = "sweep end", usable_hi_by = "sweep end";
  // Stations left out of the check for an unstable tangent (plain stepping past a bifurcation).
  int unstable_stations = 0;
  // Hoop compression of a thin wall, which an axisymmetric model cannot show buckling into waves round the
  // circumference (wrinkling, "bunching"): the smallest hoop stretch of the free surfaces over the checked
  // stations, where (reference), and whether it calls for the warning (below kWrinkleHoop on a wall thinner
  // than kThinWall of its radius).
  static constexpr double kWrinkleHoop = 0.7, kThinWall = 0.15;
  double min_hoop_stretch = 1;
  double min_hoop_x_mm = 0;
  bool wrinkling_warning = false;
  double margin() const { return allowable_MPa / max_excl_MPa - 1.0; }
};

enum class LoadCase {
  stroke,    // the shaft sweeps its stroke at each liquid pressure
  pressure,  // the shaft is held while the liquid pressure ramps
};
const char* to_string(LoadCase c);

struct CharacterisationOptions {
  LoadCase load_case = LoadCase::stroke;
  // stroke:
  StrokeSweepOptions sweep;                  // stroke and station spacing (the pressure is set per scan)
  std::vector<double> pressures{0.0, 0.02};  // MPa, distinct; the first is the reference for the fits
  double fit_lo = -1, fit_hi = 4;            // mm, the fit window (paper: RD -1..4, CD -0.12..1.2)
  // pressure:
  PressureRampOptions ramp;
  // Throws InputError naming the option ("pressures", "fit", "x_max", "p_step", ...) when the options cannot
  // give a result: no pressure or a repeated one, a fit window outside the sweep or holding fewer than two
  // stations, an empty stroke.
  void validate() const;
};

struct DiaphragmCoefficients {
  std::string name;
  LoadCase load_case = LoadCase::stroke;
  std::vector<SweepResult> sweeps;  // stroke: one per pressure, sweeps[0] at the reference; pressure: the ramp
  // stroke only:
  LinearFit force_fit;   // F = k x + b (N, mm) at the reference pressure
  LinearFit volume_fit;  // V = kv x + c (mm^3, mm)
  // Effective area: stroke: dV/dx (the volume fit's slope, mm^2) and, with two or more pressures, dF/dp at
  // x = 0; pressure: dF/dp over the ramp at the held x. By Maxwell reciprocity dF/dp = dV/dx.
  double area_from_volume_mm2 = 0;
  std::optional<double> area_from_pressure_mm2;
  std::optional<double> compliance_mm3_per_MPa;  // liquid volume gained per MPa (-dV/dp)
  // Stroke: A(x) = dF/dp and -dV/dp along the stroke (at the stations every pressure reached).
  std::vector<double> scan_x_mm, scan_area_mm2, scan_compliance_mm3_per_MPa;
  // Pressure: the fits F = A p + F0 and V = -C p + V0 over the ramp (p in MPa).
  LinearFit ramp_force_fit, ramp_volume_fit;
  StressCheck stress;
};

// The amplifier's stroke ratio kp1 = kv_driven / kv_driver: x1 / x2 at equal displaced volume (Yang et al.
// Eq. 15); 0 where the driver displaces no volume.
inline double stroke_ratio_kp1(const DiaphragmCoefficients& driver, const DiaphragmCoefficients& driven) {
  return driver.volume_fit.slope != 0 ? driven.volume_fit.slope / driver.volume_fit.slope : 0.0;
}

// The sweeps converged, but too few of the strokes they reached lie in the fit window (force control only:
// there the strokes are known after the solve).
class FitError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The sweeps (or the ramp), then the fits and checks. Throws InputError for invalid options. A sweep that
// fails leaves its result incomplete (SweepResult::failure says where) and the coefficients are not computed:
// check every sweep's completed() before using them. Throws FitError as above. The sweeps run one after
// another, stopping at the first that fails; calib::characterise runs them concurrently through the two
// parts below. The observer's on_station and on_restart hear from the first sweep (the reference) only.
DiaphragmCoefficients characterise_diaphragm(const DiaphragmSetup& setup, const CharacterisationOptions& options,
                                             const materials::Strength& strength, const SweepObserver& observer = {});

// The same in two parts, for running the sweeps concurrently. The sweeps are independent (each starts from
// the mounted state with its own solid and solver), so each gives the same result whatever ran beside it.
// The number of sweeps: one per pressure (stroke load case) or the one ramp.
int sweep_count(const CharacterisationOptions& options);
// Sweep k of sweep_count(options). Throws InputError for invalid options.
SweepResult run_sweep(const DiaphragmSetup& setup, const CharacterisationOptions& options, int k,
                      const SweepObserver& observer = {});
// The fits and checks over the sweeps in order k = 0, 1, ...; when one is incomplete, the sweeps after it are
// dropped and nothing is fitted (as characterise_diaphragm would have stopped there). Throws FitError.
DiaphragmCoefficients fit_sweeps(const DiaphragmSetup& setup, const CharacterisationOptions& options,
                                 const materials::Strength& strength, std::vector<SweepResult> sweeps);

}  // namespace diaphragm::calib
