#pragma once
// One measured experiment made ready for comparison with the model.
//
// Sine experiments (frequency_hz given): the analysis window is K whole periods right after a settling time
// (the periodic steady state; at most 4, so that a long record does not lengthen the simulations); each measured signal
// is fitted there by a Fourier series of H harmonics of the drive's frequency (least squares on the raw samples). The
// fit is the signal, its residual the noise: sigma, and the noise floor sigma / RMS. The model is sampled at M points
// per period over the same K periods, averaged per phase and transformed to the same H harmonics, so that model and
// measurement are compared coefficient by coefficient; for N samples spread over whole periods
//   sum_i (x_i - s(t_i))^2 = sum_i (x_i - m(t_i))^2 + N [(m0 - s0)^2 + 1/2 sum_h (dA_h^2 + dB_h^2)]
// (m the measured series, s the model's, orthogonality on whole periods), so weighting the coefficients by
// sqrt(N) / sigma and sqrt(N / 2) / sigma gives the raw samples' chi-square without handling every sample.
// The drive is fitted the same way (5 harmonics) over the whole record, so that its noise does not drive the
// model; a drive that is not periodic at f (residual > 5 % of its RMS) is used as measured, linearly
// interpolated.
//
// Other experiments (no frequency): the whole record is the window, compared at up to 400 bin means (weights
// sqrt(n_bin) / sigma), noise from second differences of the samples.
#include <memory>
#include <string>
#include <vector>

#include "dynamics/diagnose/dataset.hpp"
#include "dynamics/excitation.hpp"
#include "dynamics/observation.hpp"

namespace diaphragm::diagnose {

struct PrepareOptions {
  double settle_s = 0.25;         // at least this long (and one period) excluded before the window
  int max_periods = 4;            // K at most (more: less noise in the coefficients, longer runs)
  int max_harmonics = 20;         // H at most (fewer when the sampling is coarse: 4 H + 1 samples per period)
  double noise_floor_rel = 1e-3;  // sigma used >= this times the signal's RMS (noise-free data: numerical level)
  std::vector<std::string> fit_signals = {"x2_mm", "I_A", "x1_mm"};  // in the objective when measured
};

struct MeasuredSignal {
  std::string name;  // "x2_mm"
  dynamics::Channel channel;
  std::vector<double> coef;    // periodic: mean, A_1, B_1, ..., A_H, B_H; transient: bin means
  std::vector<double> weight;  // per coefficient, 1/units: chi^2 = sum (weight (coef - model))^2
  double sigma = 0;            // noise standard deviation estimated from the data alone
  double residual_ms = 0;      // mean square of the samples about the measured series over the window
  double sigma_used = 0;       // max(sigma, noise_floor_rel RMS)
  double rms = 0;              // RMS of the raw samples about their mean over the window
  long samples = 0;            // raw samples in the window
  bool fitted = true;          // in the objective (else only reported)
  double noise_floor() const { return rms > 0 ? sigma / rms : 0; }  // the gap of a perfect model
};

struct PreparedExperiment {
  const Experiment* data = nullptr;
  bool periodic = false;
  double f = 0, T = 0;  // Hz, s
  double window_start = 0, window_end = 0;
  int periods = 0, harmonics = 0, points_per_period = 0;  // K, H, M
  std::size_t first = 0, last = 0;                        // raw samples of the window: [first, last)
  std::shared_ptr<const dynamics::Excitation> drive;
  std::string drive_note;
  std::vector<double> model_times;  // where the model is sampled
  std::vector<MeasuredSignal> signals;

  // The model's samples at model_times -> its coefficients in the signals' representation (linear).
  std::vector<double> coefficients(const std::vector<double>& samples) const;
  // A series given by coefficients at time t (periodic: the Fourier sum; transient: linear between bins).
  double value(const std::vector<double>& coef, double t) const;
  const MeasuredSignal* signal(const std::string& name) const;
};

// Throws ConfigError naming the file when the record is too short (fewer than two whole periods).
PreparedExperiment prepare(const Experiment& e, const PrepareOptions& o = {});

// Least-squares Fourier coefficients (mean, A_1, B_1, ...) of y(t) at frequency f over the samples.
std::vector<double> fourier_fit(const std::vector<double>& t, const std::vector<double>& y, double f, int H,
                                std::size_t first, std::size_t last);
// The same for several signals sampled at the same times (one normal matrix).
std::vector<std::vector<double>> fourier_fits(const std::vector<double>& t,
                                              const std::vector<const std::vector<double>*>& ys, double f, int H,
                                              std::size_t first, std::size_t last);
double fourier_value(const std::vector<double>& coef, double f, double t);

}  // namespace diaphragm::diagnose
