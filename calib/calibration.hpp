#pragma once
// Geometry calibration and inverse design: the dimensions (or any numeric configuration value)
// that give target coefficients. A least-squares problem over the characterisation call,
//
//   minimise  1/2 sum_j (w_j (m_j(theta) - v_j) / tol_j)^2  +  1/2 sum_k (100 max(0, violation_k))^2
//   over      lo <= theta <= hi
//
// m_j the characterisation's measures (fitted k, b, kv, effective area, kp1, the displacement at a force,
// the force or the stress at a stroke), v_j the targets with their tolerances tol_j (a target is met when
// |m - v| <= tol), g the constraints (the stress check's maximum outside the exclusion radius below the
// allowable, the force rising over the fit window) as one-sided penalty residuals (zero while they hold; see
// calibration_nlp.cpp for why not Ipopt inequalities). Solved by Ipopt (calibration_nlp.cpp) with a
// Gauss-Newton Hessian J^T J; J by finite differences of the whole characterisation.
//
// Every evaluation is an independent, deterministic job: the base configuration text with numeric overrides
// for the parameters (calib/case_config.hpp, the mechanism behind --set), the diaphragms it changes
// characterised. The evaluations of one gradient run on `jobs` threads at once. Within one gradient (and the
// line search that follows it) every mesh is the mesh of the current iterate moved onto the perturbed
// geometry (mesh/morph.hpp), never a fresh one: the topology is fixed, so the objective is smooth between
// those evaluations; the next iterate gets a fresh mesh. A failed solve is an evaluation error (Ipopt
// backtracks), never a number.
#include "calib/case.hpp"
#include "calib/characterise.hpp"
#include "common/config.hpp"

#include <Eigen/Dense>

#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace diaphragm::calib {

// A free parameter: one value written to one or more dotted keys (a flat profile's thickness is two point
// coordinates). Continuous: bounds, start, scale (Ipopt sees value / scale). Discrete (integers such as
// cd.corrugations, choices such as cd.shape): the listed values, each tried with the continuous problem
// solved around it (never relaxed).
struct CalibParameter {
  std::string name;               // the first key, or the table's `name`
  std::vector<std::string> keys;  // dotted configuration keys
  double lo = 0, hi = 0, start = 0, scale = 1;
  std::vector<std::string> values;  // discrete: the values as TOML ("2", "\"sinusoidal\"")
  bool discrete() const { return !values.empty(); }
  std::vector<std::string> diaphragms;  // the diaphragms the keys change (every one for material.*, ...)
};

enum class Quantity { k, b, kv, area, kp1, displacement, force, stress };
struct QuantityName {
  Quantity q;
  const char* name;
  const char* unit;
};
const std::vector<QuantityName>& quantity_names();

struct Target {
  std::string label;  // "k1", "rd k", "rd displacement at 8.7 N"
  Quantity quantity = Quantity::k;
  std::string diaphragm;  // empty for kp1
  double at = 0;          // displacement: the force (N); force, stress: the stroke (mm)
  double value = 0;       // in the quantity's unit
  double tolerance = 0;   // > 0, same unit: met when |m - value| <= tolerance
  double weight = 1;
  std::string unit() const;
};

struct Constraint {
  enum class Kind { stress, monotone } kind = Kind::stress;
  std::string diaphragm;
  std::string label() const;
};

struct CalibrationPlan {
  std::string config_path, config_text;  // the base configuration (the text, so every job reads the same bytes)
  std::vector<Override> overrides;       // --set, applied before every job's own
  // [calibrate] evaluate_with: applied to the evaluations only, after the parameters' (a shorter stroke, a
  // coarser mesh for the search); the calibrated design is characterised without them.
  std::vector<Override> evaluation_overrides;
  std::vector<CalibParameter> parameters;  // continuous ones first, then discrete ones
  std::vector<Target> targets;
  std::vector<Constraint> constraints;
  std::vector<std::string> diaphragms;  // those the targets and constraints need, in the case's order
  std::string driver, driven;           // the amplifier pair's (for kp1, k1, k2, ...), when the targets use it
  int jobs = 1;                         // evaluations at once (threads)
  int threads_per_job = 1;              // assembly threads per evaluation
  int max_iterations = 25;
  double fd_step = 1e-3;       // finite-difference step, a fraction of each parameter's bound range
  bool central = false;        // central instead of forward differences
  bool morph = true;           // fixed topology within a gradient (mesh/morph.hpp)
  bool reference_only = true;  // evaluations sweep the reference pressure only (every target and constraint
                               // but a scanned area needs no more); the calibrated design gets every pressure
  std::size_t continuous() const;
};

// [calibrate] of root (the rest of the file is the base case). Every key checked; ConfigError naming it.
CalibrationPlan read_calibration(ConfigTable& root, const std::string& config_path, std::string config_text,
                                 const std::vector<Override>& overrides);
// Parse, read the plan, and build the case at the start (every input error found before a solve; a key a
// parameter names that the case does not accept is an error naming the parameter). Throws ConfigError.
CalibrationPlan load_calibration(const std::string& config_path, const std::vector<Override>& overrides = {});
CalibrationPlan load_calibration_text(std::string text, const std::string& source_name,
                                      const std::vector<Override>& overrides = {});

// The overrides that set every parameter: the continuous values theta and the discrete choice (an index into
// each discrete parameter's values).
std::vector<Override> parameter_overrides(const CalibrationPlan& plan, const std::vector<double>& theta,
                                          const std::vector<std::size_t>& choice);

// One evaluation's measures.
struct Measures {
  bool ok = false;
  std::string failure;
  std::vector<double> targets;      // per plan.targets
  std::vector<bool> extrapolated;   // a displacement beyond the swept stroke (the force was never reached)
  std::vector<double> constraints;  // per plan.constraints: stress: max_excl / allowable (<= 1); monotone:
                                    // the smallest dF/dx between stations of the fit window (N/mm, >= 0)
};

// The results of one characterisation per diaphragm, and the measures from them.
Measures measure(const CalibrationPlan& plan, const std::vector<const DiaphragmResult*>& runs);

// The case of a point, meshed: the base text with the overrides; with an anchor (a case of the same plan),
// every diaphragm's mesh is the anchor's moved onto the new geometry (a fresh mesh only when the morph cannot
// be done, saying why in `note`). Only the named diaphragms are kept; the amplifier pair only when
// both of its diaphragms are.
Case case_at(const CalibrationPlan& plan, const std::vector<Override>& point, const Case* anchor,
             const std::vector<std::string>& keep, std::string* note = nullptr);

struct TargetOutcome {
  double achieved = 0, residual = 0;  // residual = weight (achieved - value) / tolerance
  bool met = false, extrapolated = false;
};
struct ConstraintOutcome {
  double value = 0;
  bool satisfied = false;
};
struct ParameterOutcome {
  double value = 0;                                         // continuous
  std::string choice;                                       // discrete
  std::string active_bound;                                 // "lower", "upper" or ""
  double sigma = std::numeric_limits<double>::quiet_NaN();  // one standard deviation from the tolerances
};
struct IterationRecord {
  int iteration = 0;
  double objective = 0, constraint_violation = 0;
  long evaluations = 0;
  double seconds = 0;
  std::vector<double> theta;
};
struct Identifiability {
  Eigen::MatrixXd jacobian;         // d r / d theta (residuals per file unit), targets x continuous parameters
  Eigen::VectorXd singular_values;  // of the Jacobian in scaled variables (theta / scale)
  Eigen::MatrixXd correlation;      // of the parameters from (J^T J)^+ (NaN where not determined)
  std::vector<bool> determined;     // a parameter the targets fix (not in the Jacobian's null space)
  double condition = 0;             // largest / smallest singular value
};

struct CalibrationResult {
  bool ok = false;       // a design was found and characterised
  bool all_met = false;  // every target met and every constraint satisfied
  std::string status;    // Ipopt's, in words
  std::vector<ParameterOutcome> parameters;
  std::vector<double> theta;        // continuous values
  std::vector<std::size_t> choice;  // discrete: index per discrete parameter
  std::vector<TargetOutcome> targets;
  std::vector<ConstraintOutcome> constraints;
  Identifiability identifiability;
  std::vector<IterationRecord> history;
  int iterations = 0;
  long evaluations = 0;  // characterisations of one diaphragm
  long failed_evaluations = 0;
  double seconds = 0;
  double objective = 0;
  std::vector<std::string> notes;  // mesh morph fallbacks, discrete choices tried, ...
  std::vector<Override> fitted;    // the overrides that give the calibrated design
};

struct CalibrationObserver {
  std::function<void(const IterationRecord&)> iteration;  // after every Ipopt iteration
  std::function<void(const std::string&)> note;
};

// The whole calibration: every discrete combination, the continuous problem for each, the best. Throws
// ConfigError only for input that cannot be built; solver failures are in the result.
CalibrationResult calibrate(const CalibrationPlan& plan, const CalibrationObserver& observer = {});

// The target Jacobian at theta by finite differences (forward or central as the plan says), with the
// residuals: for tests and the identifiability report. Empty optional when an evaluation fails.
struct Linearisation {
  std::vector<double> residuals, constraints;
  Eigen::MatrixXd J, G;  // d residual / d theta, d constraint / d theta (file units)
  long evaluations = 0;
};
std::optional<Linearisation> linearise(const CalibrationPlan& plan, const std::vector<double>& theta,
                                       const std::vector<std::size_t>& choice, bool central,
                                       std::string* why = nullptr);

// The configuration text with the fitted values: each key's value replaced in place where the key is a plain
// `key = value` line of its table (comments kept), else the whole document re-serialised. Parses as the same
// case with the overrides applied.
std::string text_with_values(const std::string& text, const std::string& source_name,
                             const std::vector<Override>& values);

}  // namespace diaphragm::calib
