#pragma once
// Time integration of a DynamicModel under a coil voltage with SUNDIALS CVODES (the library is linked for its
// forward sensitivities, sensitivity.hpp; without them it integrates exactly as CVODE does): variable-order BDF
// (stiff: the friction slope ks and the coil's R/L put eigenvalues at 10^3..10^4 1/s beside a slow mechanical
// mode), Newton iterations with a dense direct solver and CVODE's difference-quotient Jacobian, local error control
//   |e_i| <= rtol |y_i| + atol * scale_i   (scale_i = DynamicModel::state_scales(): 1 A, 1 mm, 10 mm/s, 1 J).
// Deterministic: the step sequence depends only on the model, the input and these options.
#include <memory>
#include <string>
#include <vector>

#include "dynamics/dynamic_model.hpp"
#include "dynamics/excitation.hpp"

namespace diaphragm::dynamics {

struct IntegratorOptions {
  double rtol = 1e-8;        // relative tolerance
  double atol = 1e-10;       // absolute tolerance, times each state's scale
  double max_step = 0;       // s; 0: no limit beyond CVODE's own
  long max_steps = 1000000;  // steps allowed between two outputs
  int max_order = 5;         // BDF order limit (1..5)
  bool kink_roots = false;   // stop at the terms' kinks (friction) and restart CVODE there (see static_friction.hpp)
  void validate() const;     // InputError naming the option
  std::string describe() const;  // one line, for provenance
};

struct IntegratorStats {
  long steps = 0, rhs_evaluations = 0, jacobian_evaluations = 0, error_test_failures = 0, nonlinear_failures = 0,
       restarts = 0, kinks = 0, sensitivity_rhs_evaluations = 0;
  IntegratorStats& operator+=(const IntegratorStats& o);
  std::string brief() const;  // "1234 steps, 2345 rhs, 45 Jacobians, 3 restarts"
};

// Forward sensitivities s_k = dy/dp_k of parameters p_k along the solution (CVODES, staggered corrector). The
// sensitivity equations s_k' = (df/dy) s_k + df/dp_k are evaluated as the directional difference of the
// model's right-hand side along (s_k, e_k),
//   s_k' = [f_k+(y + h_k+ s_k) - f_k-(y - h_k- s_k)] / (h_k+ + h_k-),
// f_k+- the model with p_k + h_k+ and p_k - h_k-: central differences (error O(h^2) against the exact
// derivative), or one-sided at a bound of p_k (h_k- = 0, f_k- the nominal model). The sensitivities are then
// integrated with the states' own error control and step sequence. Scale p_k so that s_k has the units of y
// (the tolerances are the states').
struct SensitivitySystem {
  struct Parameter {
    const DynamicModel* plus = nullptr;   // same state layout as the nominal model; outlives the integrator
    const DynamicModel* minus = nullptr;  // the nominal model for a one-sided difference
    double h_plus = 0, h_minus = 0;       // > 0, >= 0
    std::vector<double> initial;          // s_k(t0), model.size() values
  };
  std::vector<Parameter> parameters;
  bool error_control = false;  // include the sensitivities in the local error test (more steps)
};

// One integration from (t0, y0). The model and the input must outlive the integrator.
class OdeIntegrator {
 public:
  // `sensitivities` (may be null; copied) adds forward sensitivities, read with sensitivities().
  OdeIntegrator(const DynamicModel& model, const Excitation& input, const IntegratorOptions& options, double t0,
                const std::vector<double>& y0, const SensitivitySystem* sensitivities = nullptr);
  ~OdeIntegrator();
  OdeIntegrator(const OdeIntegrator&) = delete;
  OdeIntegrator& operator=(const OdeIntegrator&) = delete;

  // Advance to t_out >= t() and make state() the solution there (CVODE interpolates within its last step, so
  // output times do not constrain the steps). Stops at the input's breakpoints on the way. Throws
  // std::runtime_error naming CVODE's flag and the time when the integration fails.
  void advance(double t_out);
  double t() const { return t_; }
  const std::vector<double>& state() const { return y_; }
  // dy/dp_k at t(), one vector per parameter (empty without sensitivities).
  const std::vector<std::vector<double>>& sensitivities() const { return s_; }
  IntegratorStats stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  double t_;
  std::vector<double> y_;
  std::vector<std::vector<double>> s_;
};

}  // namespace diaphragm::dynamics
