#pragma once
// The discrepancy workflow on static measurements (static_dataset.hpp) against the coupled amplifier's static
// model from the diaphragms' response data (static_model.hpp): no FE run here.
//
//  1. Gap: each fitted observation's residual over its stated uncertainty, (measured - model) / sigma; the gap
//     is their RMS (1: the model agrees to within the uncertainties). A point the model has no state for (the
//     pressure beyond the responses, a stroke past the RD's sweeps) counts as 10 uncertainties off.
//  2. Recalibration: the nominal parameters (the rubber's moduli +-30 %, the replenishment volume per degree
//     within a factor 2) within their uncertainty, Gaussian priors as in the dynamic workflow.
//  3. Candidates: the static effects (static_model.hpp), each 0 = off, each fitted with the nominal
//     parameters (no screening: static fits are cheap, and an effect the recalibration partly absorbed is
//     missed by a fit of the effect alone).
//  4. Selection as the dynamic workflow's (dynamics/diagnose/diagnose.hpp): BIC = chi^2 + prior + k ln n; a
//     candidate is named when it lowers the BIC by 10, explains a third of the excess chi-square (over n), its
//     parameter's 95 % interval excludes 0, and the reference's gap is visibly above the uncertainties (1.1);
//     rounds while one wins (up to max_effects). Verdict: named, none (the recalibrated gap within
//     explained_multiple), unexplained.
// The fits: bounded Levenberg-Marquardt on z (a handful of parameters, residuals cheap), the Jacobian by
// central differences; the covariance (J^T J + prior)^-1 times max(1, chi^2 / dof).
#include <Eigen/Dense>
#include <functional>
#include <string>
#include <vector>

#include "calib/static_dataset.hpp"
#include "dynamics/diagnose/calibration.hpp"
#include "dynamics/diagnose/diagnose.hpp"

namespace diaphragm::calib {

struct StaticDiagnoseOptions {
  std::vector<std::string> candidates;  // effect ids; empty: every added static effect
  int max_effects = 3;
  double bic_margin = 10;
  double explained_fraction = 1.0 / 3;
  double explained_multiple = 2.0;
  double missing_sigmas = 10;  // a point without a state counts as this many uncertainties off
  int threads = 2;
  std::function<void(const std::string&)> progress;
};

struct StaticFit {
  std::string label;
  std::vector<std::string> effects;
  dynamics::ParameterSet params;
  std::vector<diagnose::Estimate> estimates;  // the free parameters
  Eigen::MatrixXd covariance;                 // of the free parameters' z
  std::vector<StaticPrediction> predictions;  // per observation
  double chi2 = 0, prior = 0, bic = 0;
  int k = 0, missing = 0, iterations = 0, evaluations = 0;
  double gap = 0;  // RMS of the fitted observations' residuals over their uncertainties
};

struct StaticCandidate {
  std::string id;
  StaticFit fit;
  bool identifiable = false, wins = false;
  double delta_bic = 0, explained = 0;
  std::string reason, parameters;
  std::vector<std::string> notes, mimics;
};

struct StaticRound {
  std::string reference, winner;
  std::vector<StaticCandidate> candidates;  // by BIC
  std::vector<std::string> indistinguishable, alternatives;
};

struct StaticDiagnosis {
  std::string dataset;
  std::vector<StaticObservation> observations;
  dynamics::ParameterSet given;  // nominal values
  StaticFit before, recalibrated, final_model;
  std::vector<StaticRound> rounds;
  std::vector<std::string> effects_added, notes;
  std::string verdict = "none", missing_effect = "none";
  double explained_multiple = 2;
  long fitted = 0;  // n
  double wall_seconds = 0;
};

// Throws InputError for a bad option.
StaticDiagnosis diagnose_static(const StaticDataset& data, const DiaphragmResponse& driver,
                                const DiaphragmResponse& driven, const StaticDiagnoseOptions& options = {});

// The nominal parameters of a dataset's model (modulus_scale = 1, V_per_deg from its replenishment shaft).
dynamics::ParameterSet nominal_static_parameters(const StaticDataset& data);

}  // namespace diaphragm::calib
