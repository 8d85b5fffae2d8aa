#pragma once
// Where model and measurement disagree, in words a user understands:
//   - which signals: those whose gap is well above their noise floor (more than twice it, and by more than
//     half a percent);
//   - which frequencies: the trend of the fundamental's magnitude and phase errors with frequency (growing
//     with it, only at low frequency, everywhere), and a phase error proportional to frequency read as a
//     constant time lag;
//   - which part of the cycle: the displacement residual over one period split into an offset, a gain error
//     (in phase with the signal), a lag (in phase with its derivative) and the rest; the rest is said to be
//     locked to velocity reversals when it gathers where the velocity is small.
#include <string>
#include <vector>

#include "dynamics/diagnose/diagnose.hpp"

namespace diaphragm::diagnose {

std::vector<std::string> localise(const std::vector<PreparedExperiment>& experiments, const GapReport& gap,
                                  const std::vector<std::vector<std::vector<double>>>& model);

// The x2 residual of one periodic experiment split by its shape (fractions of its mean square).
struct ResidualShape {
  double offset = 0, gain = 0, lag = 0, rest = 0;
  double lag_s = 0;           // the time by which the measurement lags the model (s), from the lag part
  double reversal_ratio = 0;  // mean square of the rest near velocity reversals / overall (1: no preference)
};
// `motion`: the model's x2 coefficients, whose velocity marks the reversals (default: the signal's own).
ResidualShape residual_shape(const PreparedExperiment& e, const std::vector<double>& measured,
                             const std::vector<double>& model, const std::vector<double>* motion = nullptr);

}  // namespace diaphragm::diagnose
