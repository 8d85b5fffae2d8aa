#pragma once
// Calibration of the model's parameters to measured experiments: maximum a posteriori with Ipopt.
//
//   minimise  1/2 sum_e,s,c (w (m - s(z)))^2  +  1/2 sum_i (z_i / sigma_i)^2   over  lo <= z <= hi
//
// m, w the measured coefficients and weights (experiment.hpp), s(z) the model's, z the free parameters in
// scaled form (FreeParameter: a nominal value with its uncertainty maps to z in [-1, 1] with the Gaussian prior
// sigma 0.5: the uncertainty range is the Ipopt bound and two prior standard deviations). The gradient is
// exact up to the forward sensitivities' accuracy (dynamics/observation.hpp), the Hessian Gauss-Newton
// (J^T J plus the prior's), which Ipopt takes as the Lagrangian's Hessian: a bounded Gauss-Newton method with
// Ipopt's globalisation. Each evaluation runs every experiment, spread over threads (the model is rebuilt per
// run; nothing is shared but const data), deterministic whatever the thread count.
#include <Eigen/Dense>
#include <string>
#include <vector>

#include "dynamics/diagnose/experiment.hpp"
#include "dynamics/ode_integrator.hpp"
#include "dynamics/parameters.hpp"

namespace diaphragm::diagnose {

// How a free parameter varies: theta(z), z in [lo, hi].
struct FreeParameter {
  std::string name;
  enum class Map { linear, log } map = Map::linear;
  double theta0 = 0;       // theta at z = 0
  double scale = 1;        // linear: theta = theta0 + scale z; log: theta = theta0 exp(scale z)
  double lo = -1, hi = 1;  // bounds on z
  double start = 0;        // starting z
  double prior_sigma = 0;  // > 0: Gaussian prior N(0, prior_sigma^2) on z; 0: none (an added effect)
  double theta(double z) const;
  double dtheta_dz(double z) const;
  // From a declared nominal value and its uncertainty (relative: linear; factor: log).
  static FreeParameter nominal(const std::string& name, double value, const dynamics::Uncertainty& u);
  // An added effect's parameter searched over [lo, hi] (theta's units) from `start`, z in units of `typical`
  // (log: decades of theta / typical); no prior.
  static FreeParameter search(const std::string& name, double typical, double lo, double hi, bool log, double start);
};

// Wall-clock seconds spent, for the benchmark's split.
struct Timing {
  double simulation = 0;    // runs without derivatives
  double gradients = 0;     // runs with forward sensitivities
  double optimisation = 0;  // Ipopt itself (its linear algebra and logic), i.e. fit time minus evaluations
  long runs = 0, sensitivity_runs = 0;
  Timing& operator+=(const Timing& o);
};

struct FitProblem {
  const std::vector<PreparedExperiment>* experiments = nullptr;
  dynamics::ParameterSet base;  // every parameter of the model; the free ones are set from z
  std::vector<FreeParameter> free;
  dynamics::IntegratorOptions integrator;
  int threads = 2;
  int max_iterations = 30;
  dynamics::ParameterSet parameters(const std::vector<double>& z) const;  // base with theta(z)
};

struct Evaluation {
  bool ok = true;
  std::string error;      // why a run failed (the integrator's message), when !ok
  double chi2 = 0;        // of the data (fitted signals)
  double prior = 0;       // sum (z / sigma)^2
  std::vector<double> r;  // weighted residuals, fitted signals
  Eigen::MatrixXd J;      // dr/dz (empty without derivatives)
  // [experiment][signal]: the model's coefficients for every measured signal (fitted or not).
  std::vector<std::vector<std::vector<double>>> model;
  double objective() const { return 0.5 * (chi2 + prior); }
};

// Runs every experiment at z; with `derivatives`, also J (forward sensitivities).
Evaluation evaluate(const FitProblem& p, const std::vector<double>& z, bool derivatives, Timing* timing = nullptr);

struct FitResult {
  bool ok = false;
  std::string status;  // Ipopt's, or why the evaluation failed
  int iterations = 0, evaluations = 0;
  std::vector<double> z;
  dynamics::ParameterSet params;
  Evaluation at;                    // at the optimum, with J
  long residuals = 0;               // entries of r
  Eigen::MatrixXd covariance;       // posterior covariance of z: (J^T J + prior)^-1 times max(1, chi2 / dof)
  std::vector<double> sigma_theta;  // one standard deviation of each free parameter, in its file unit
  double inflation = 1;             // max(1, chi2 / dof)
};

// One Ipopt run from each start (the free parameters' `start`, then each extra start vector); the best.
FitResult fit(const FitProblem& p, const std::vector<std::vector<double>>& extra_starts = {}, Timing* timing = nullptr);

}  // namespace diaphragm::diagnose
