#pragma once
// The discrepancy workflow: where do model and measurement disagree, which missing effect explains
// it, and how much does adding it close the gap.
//
//  1. Gap: each experiment simulated with the parameters as given; per signal the RMS residual over the
//     periodic steady state relative to the signal's RMS about its mean (percent), and per frequency the
//     fundamental's magnitude (dB) and phase (deg) error. The noise floor is the same measure of the data's own
//     smooth periodic fit (experiment.hpp): what a perfect model scores.
//  2. Localisation in words (localisation.hpp): which signals, which frequencies, which part of the cycle.
//  3. Candidates: the added effects of dynamics/effects.hpp, each reducing to the given model at zero.
//  4. Calibration (calibration.hpp): first the model alone, recalibrating the nominal parameters the data can
//     identify (each one whose full uncertainty range moves the chi-square by more than 1; the user may name
//     the set), each with its uncertainty as bound and prior; then each candidate: its parameters plus those.
//  5. Selection: BIC = chi^2 + prior + k ln n (k free parameters, n measured samples). A candidate is named
//     only when it beats recalibration by a clear margin (delta BIC >= 10), explains a fair part of what
//     recalibration left unexplained (the excess chi-square over its noise expectation, >= 1/3 of it), every
//     parameter of it is identifiable (its 95 % interval from the Fisher information excludes 0) and the
//     misfit it explains is visible (some fitted signal's gap more than 10 % above its noise floor, so that
//     slight differences of numerics or modelling between simulators are not read as physics); otherwise
//     the verdict is none. Candidates within the margin of the winner are reported as indistinguishable. While
//     one wins and misfit is left, the search repeats with the winner in the model (up to max_effects).
//  6. The winner(s) added, recalibrated: the gap after.
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "dynamics/diagnose/calibration.hpp"
#include "dynamics/diagnose/dataset.hpp"
#include "dynamics/diagnose/experiment.hpp"
#include "dynamics/parameters.hpp"

namespace diaphragm::diagnose {

// How a candidate effect's parameter is searched (physics in dynamics/effects.cpp, search here).
struct CandidateSearch {
  std::string effect, parameter;
  double typical = 1;          // file units: the scale of z
  double lo = 0, hi = 1;       // file units
  bool log = false;            // search log(theta) (a quantity known only to its order of magnitude)
  std::vector<double> starts;  // file units
};
const std::vector<CandidateSearch>& candidate_searches();
const CandidateSearch* find_search(const std::string& parameter);

struct DiagnoseOptions {
  PrepareOptions prepare;
  dynamics::IntegratorOptions integrator;  // set in the constructor: rtol 1e-6, atol 1e-8
  std::vector<std::string> candidates;     // effect ids; empty: every added effect the model does not hold
  std::vector<std::string> recalibrate;    // nominal parameters to recalibrate; empty: identifiability analysis
  std::map<std::string, dynamics::Uncertainty> uncertainty;  // overrides of the declared ones
  int threads = 2;
  double bic_margin = 10;
  double explained_fraction = 1.0 / 3;
  int max_effects = 3;
  // "none" needs every fitted signal's recalibrated gap within this multiple of its noise floor; beyond it,
  // with no candidate named, the verdict is "unexplained". 2: twice the data's own scatter, which a model
  // that fits to the noise does not reach (the suite's explained models score 1.0-1.5).
  double explained_multiple = 2.0;
  // Screening: a candidate first fitted alone (the other parameters held at the reference's values) goes on to
  // the full calibration only when that improves the misfit by at least max(2, this fraction of the
  // reference's excess chi-square); the full fit can only do better, but a candidate that cannot explain the
  // misfit left after recalibration by itself is not the missing effect.
  double screen_fraction = 0.1;
  std::function<void(const std::string&)> progress;  // one line per step (may be empty)
  DiagnoseOptions();
};

// Gap of one model against every experiment.
struct SignalGap {
  std::string name;
  bool fitted = true;
  double gap = 0;                                      // percent: RMS(measured - model) / RMS(measured about its mean)
  double noise_floor = 0;                              // percent
  double magnitude_error_db = 0, phase_error_deg = 0;  // fundamental, model against measurement (periodic only)
};
struct ExperimentGap {
  std::string id;
  double frequency_hz = 0;  // NaN for a transient
  std::vector<SignalGap> signals;
  const SignalGap* signal(const std::string& name) const;
};
struct GapReport {
  std::vector<ExperimentGap> experiments;
  double x2 = 0;           // percent, mean over experiments: the workflow's gap measure
  double noise_floor = 0;  // percent, mean over experiments of x2's floor
};

struct Estimate {
  std::string name, unit;
  double value = 0, sigma = 0, lo = 0, hi = 0;  // 95 % interval [lo, hi]
  double nominal = 0;                           // the given value (0 for an added effect's)
  double prior_sigma = 0;                       // of the nominal value, in its unit (0: no prior)
  // Ended on a bound of its search range (the uncertainty's edge for a nominal parameter): the data pull it
  // further than its prior allows, so its value is the bound's, not an estimate, and its interval is not one.
  bool at_bound = false;
  // The data determine it: the 95 % interval is narrower than the prior's (or, for an added effect, than
  // the value itself).
  bool determined() const;
};

struct ModelFit {
  std::string label;                 // "recalibration", "back_emf", "back_emf + sensor_delay"
  std::vector<std::string> effects;  // added effects in this model
  FitResult fit;
  std::vector<Estimate> estimates;  // every free parameter
  double chi2 = 0, prior = 0, bic = 0;
  int k = 0;  // free parameters
  GapReport gap;
};

struct Candidate {
  std::string id;
  ModelFit model;  // the full calibration, or the screening fit when screened out
  bool screened_out = false;
  double screen_improvement = 0;  // chi-square decrease of the screening fit
  double delta_bic = 0;           // BIC of the reference (recalibration or the last accepted model) minus this one
  double explained = 0;           // fraction of the reference's excess chi-square this removes
  bool identifiable = false;      // every effect parameter's interval excludes 0
  bool wins = false;
  std::string reason;              // the verdict in words
  std::string parameters;          // the effect's: "Ke = 15.01 [14.98, 15.04] V s/m"
  std::vector<std::string> notes;  // e.g. strong correlations with nominal parameters
  // Nominal parameters its parameter is all but interchangeable with (|posterior correlation| > 0.95): a gain
  // on x2 against kp1. What the data show could equally be that parameter beyond its uncertainty.
  std::vector<std::string> mimics;
};

struct Round {
  std::string reference;                       // label of the model the candidates are compared with
  std::vector<Candidate> candidates;           // ranked by BIC
  std::string winner;                          // "" when none won
  std::vector<std::string> indistinguishable;  // other winners within the margin of the winner
  // The winner's look-alikes among the nominal parameters, in words ("kp1 outside its 10 % uncertainty
  // (correlation 1.00)"): only that uncertainty decides between them.
  std::vector<std::string> alternatives;
};

struct Identifiability {
  std::string name;
  double information = 0;      // data's Fisher information on z (the uncertainty range is z in [-1, 1])
  double posterior_ratio = 0;  // posterior sigma / prior sigma (1: the data say nothing)
  bool recalibrated = false;
};

struct Diagnosis {
  std::string dataset;
  std::vector<PreparedExperiment> experiments;
  dynamics::ParameterSet given;
  GapReport before;
  std::vector<std::string> findings_before, findings_recalibrated;  // localisation in words
  std::vector<Identifiability> identifiability;
  std::vector<std::string> correlations;  // "Kf and k1 are not separated by the data (correlation 0.97)"
  ModelFit recalibrated;
  std::vector<Round> rounds;
  std::vector<std::string> effects_added;
  // The verdict, one of three: "named" (effects added and the gap shrank), "none" (the recalibrated model is
  // within DiagnoseOptions::explained_multiple of the noise floor on every fitted signal), "unexplained"
  // (neither: no candidate pays for itself, yet the gap stays well above the noise).
  std::string verdict = "none";
  double worst_ratio = 0;                // the recalibrated model's largest gap / noise floor (at least 0.1 %)
  double explained_multiple = 2;         // the options' bound the verdict used
  std::string worst_signal;              // and on which signal
  std::string missing_effect = "none";  // the first effect added, "none" or "unexplained"
  ModelFit final_model;                 // = recalibrated when none
  dynamics::ParameterSet updated;       // the final model's parameters (given + added effects, recalibrated)
  // [experiment][signal] model coefficients: as given, recalibrated, final (for the report's plots).
  std::vector<std::vector<std::vector<double>>> model_before, model_recalibrated, model_after;
  std::vector<std::string> notes;
  Timing timing;
  double wall_seconds = 0;
  long samples = 0;  // n of the BIC
};

// Throws ConfigError for bad data (prepare), InputError for a bad option; a model that cannot be simulated at
// the given parameters is a std::runtime_error naming the experiment.
Diagnosis diagnose(const Dataset& data, const dynamics::ParameterSet& given, const DiagnoseOptions& options = {});

// A model's label from its added effects: "recalibration", "back_emf + sensor_delay".
std::string label_of(const std::vector<std::string>& effects);
// A BIC difference to what it means (5.80e+06, not 5798260.9); a fraction of misfit as 0..100 %, never -0.
std::string bic_text(double v);
std::string percent_text(double fraction);

// "5%" or "0.05" (relative), "x3" or "factor 3" (a factor); false when the text is neither.
bool parse_uncertainty(const std::string& text, dynamics::Uncertainty& u);

// Gap of the model whose coefficients are `model` ([experiment][signal]).
GapReport gap_report(const std::vector<PreparedExperiment>& experiments,
                     const std::vector<std::vector<std::vector<double>>>& model);

}  // namespace diaphragm::diagnose
