#pragma once
// The coupled amplifier predicted from the diaphragms' geometry (Yang et al. 2025, Sec. 3.3): FE stroke
// sweeps of both diaphragms over a grid of liquid pressures (each sweep an independent, deterministic job),
// the response surfaces through them, the FAR map, the critical curves, the initial volume, a check of the
// surfaces against the two FE models coupled directly, and the comparison with measured static data.
// Knows nothing of the command line or of files beyond its configuration and the dataset it names.
#include "calib/amplifier.hpp"
#include "calib/case.hpp"
#include "common/config.hpp"

#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace diaphragm::calib {

// The paper's static measurements (or a user's), from a dataset file: data, never code.
struct StaticExperiments {
  std::string source, path;
  struct Point {
    double x1_mm = 0, x2_set_mm = 0;
    double FAR = ReferenceValues::none, F1_N = ReferenceValues::none, F2_N = ReferenceValues::none;
    double angle_deg = 0;
    std::string note;
  };
  std::vector<Point> points;
  struct Slopes {  // average least-squares slopes over the points with the CD on its stop
    double F1_vs_x1 = ReferenceValues::none, F2_vs_x1 = ReferenceValues::none;  // N/mm, over x2_set_range
    std::array<double, 2> x2_set_range{0, 0.8};
    double F1_vs_x2 = ReferenceValues::none, F2_vs_x2 = ReferenceValues::none;  // N/mm, over x1_set_range
    std::array<double, 2> x1_set_range{2, 6};
  } slopes;
  struct Curve {
    double level = 0;
    std::vector<double> poly;  // x2 = sum poly[k] x1^k, lowest power first
  };
  std::vector<Curve> curves;
  struct InitialVolume {
    double x1_mm = 6, x2_set_mm = 0;
    double dF1_per_180_N = ReferenceValues::none, dF2_per_180_N = ReferenceValues::none;
  };
  std::optional<InitialVolume> initial_volume;
  std::vector<std::string> not_modelled;  // what the data hold that a frictionless elastic model cannot show
};
// Throws ConfigError naming the file and key.
StaticExperiments read_static_experiments(const std::string& path);

struct AmplifierPlan {
  Chamber chamber;
  MapOptions map;
  std::vector<double> far_levels{1.0, 1.5, 2.0};
  std::vector<int> curve_orders{4, 2, 3};  // per level (the paper's Table 5 orders)
  // The response grid: explicit pressures (MPa) or, when empty, estimated (see estimate_pressures).
  std::vector<double> pressures;
  double probe_pressure_MPa = 0.01;
  double pressure_margin = 1.3;
  double extrapolate_mm = 0.5;  // how far a sweep that stopped short (a crease) is continued along its tangent
  double driver_step_mm = 0.25, driven_step_mm = 0.1;
  std::array<double, 2> driver_stroke{0, 0}, driven_stroke{0, 0};  // mm, in the amplifier's x1, x2
  // The FE coupled check: (x1, x2_set) points, dV0 = 0.
  std::vector<std::array<double, 2>> check_points;
  std::optional<StaticExperiments> experiments;
  int jobs = 0;  // sweeps at once (0: one per core)
};

// [amplifier.chamber], [amplifier.map], [amplifier.response] of root; ConfigError naming the key. The
// experiments file is relative to the configuration's folder; it is read when load_experiments (the
// characterisation checks the tables without it).
AmplifierPlan read_amplifier_plan(ConfigTable& root, const std::string& config_path, bool load_experiments = true);

// One FE sweep of the response grid: which diaphragm, at which pressure, over which stroke (sweep frame).
struct ResponseJob {
  std::string diaphragm;  // the pair's driver or driven
  bool driver = true;
  double pressure_MPa = 0;
  double x_min = 0, x_max = 0, step = 0;  // mm, the diaphragm's own sweep frame
  std::string id() const;                 // "rd_p0.05MPa"
};

// The estimate of the pressures the map reaches (stated in the report): the driver's volume at the end of its
// stroke plus the largest initial volume, over the two diaphragms' volume compliances at a held shaft and the
// chamber's, from the probe sweeps at 0 and probe_pressure; and the grid it gives.
struct PressureEstimate {
  double kv1_mm3_per_mm = 0, c1_mm3_per_MPa = 0, c2_mm3_per_MPa = 0, chamber_mm3_per_MPa = 0;
  double volume_mm3 = 0, p_max_MPa = 0;
  std::vector<double> grid;
  std::string how;
};

struct ResponseData {
  std::vector<SweepResult> driver, driven;  // by pressure
  std::vector<std::string> failures;        // sweeps that did not complete (their converged stations are kept)
  PressureEstimate estimate;
  int jobs_run = 0;
};

// Runs the probe sweeps, estimates the grid (unless explicit), runs the rest; sweeps run `plan.jobs` at once,
// each deterministic, so the data do not depend on the number or the order. progress(line) after each job.
ResponseData run_response_sweeps(const Case& c, const AmplifierPlan& plan,
                                 const std::function<void(const std::string&)>& progress = {});

// The grid of jobs for given pressures (exposed for tests and for an array job).
std::vector<ResponseJob> response_jobs(const Case& c, const AmplifierPlan& plan, const std::vector<double>& pressures);
SweepResult run_response_job(const Case& c, const ResponseJob& job);

// The coupled FE check at one point: the two FE models joined through the chamber pressure, solved for the
// volume balance by a secant iteration on p in which every evaluation is the two diaphragms' FE solves at
// (x1, p) and (-x2_set, p) (each pressurised at x = 0, then stroked): the same equilibrium a monolithic
// solve with the pressure as a global unknown finds, since the diaphragms interact only through p and V.
struct CoupledCheck {
  double x1_mm = 0, x2_set_mm = 0;
  bool ok = false;
  std::string why;
  AmplifierState fe, surface;
  int fe_solves = 0;
  double rel_F1 = 0, rel_F2 = 0, rel_p = 0;  // |surface - FE| / |FE|
};
CoupledCheck coupled_fe_check(const Case& c, const AmplifierPlan& plan, const DiaphragmResponse& driver,
                              const DiaphragmResponse& driven, double x1_mm, double x2_set_mm);

// ---- the analysis: the map and what is read from it ----

// One line of the comparison with measured data: the measured value, the model's (frictionless, no
// hysteresis, the chamber as configured) and the model's with the chamber compliance that explains the
// largest measured F2 (when the data hold one).
struct ComparisonRow {
  std::string group;  // "FAR", "slope", "critical curve", "initial volume"
  std::string what;   // "FAR at x1 = 6, x2_set = 0 mm"
  std::string unit;
  double measured = ReferenceValues::none, model = ReferenceValues::none, model_fitted = ReferenceValues::none;
  std::string note;
};

struct AmplifierAnalysis {
  std::vector<MapPoint> map;            // every angle, stop setting and x1 (far_map)
  std::vector<CriticalCurve> curves;    // per FAR level, at angle 0
  double p_min_MPa = 0, p_max_MPa = 0;  // over the map's solved points
  int unknown_points = 0;               // map points outside the responses (ok = false)
  // The initial volume at (x1, x2_set) of the data (default 6, 0): the model's increments per 180 degrees
  // with the configured shaft, and the volume that would explain the measured ones.
  double dF1_per_180_N = ReferenceValues::none, dF2_per_180_N = ReferenceValues::none;
  std::optional<VolumeInverse> inverse;
  bool inverse_with_fitted_chamber = false;  // the inverse used the fitted chamber compliance
  // The extra chamber compliance with which the model's F2 equals the largest measured F2 (at angle 0).
  std::optional<double> fitted_compliance_mm3_per_MPa;
  std::vector<MapPoint> fitted_map;  // the map at angle 0 with that chamber (empty without)
  std::string fitted_at;  // "x1 = 6 mm, x2_set = 0 mm, F2 = 44.1 N"
  std::vector<ComparisonRow> comparison;
};

AmplifierAnalysis analyse_amplifier(const AmplifierPlan& plan, const DiaphragmResponse& driver,
                                    const DiaphragmResponse& driven);

}  // namespace diaphragm::calib
