#pragma once
// Measured datasets made from the model with hidden effects, for the discrepancy workflow's tests, benchmark
// and example: the truth model's response to U = offset + amplitude sin(2 pi f t) from rest, the displacement
// channels read through the truth's sensor delay, every channel with Gaussian noise (seeded, so the same
// options give the same files), written in the dataset format (dynamics/diagnose/dataset.hpp).
// Independent of the workflow's own machinery: it integrates with OdeIntegrator directly at tight tolerances.
#include <map>
#include <string>
#include <vector>

#include "dynamics/parameters.hpp"

namespace diaphragm::testing {

struct DatasetSpec {
  dynamics::ParameterSet truth;                       // the model the data come from (hidden effects included)
  std::vector<double> frequencies = {0.5, 2, 5, 10};  // Hz
  double offset_v = 1, amplitude_v = 2;               // the paper's -1..3 V
  double settle_s = 0.25;                             // recorded before the periods that count
  int periods = 2;                                    // whole periods recorded after the settling time
  int samples_per_period = 200;                       // per file; the sampling rate differs between files
  double max_rate_hz = 10000;                         // at most (the paper sampled at 10 kHz)
  double noise = 0.005;                               // noise sigma / the channel's RMS (voltage: 0.2 of it)
  std::vector<std::string> signals = {"I_A", "x1_mm", "x2_mm"};
  double x2_delay_s = 0;  // an extra lag of the x2 sensor alone (its electronics), on top of the model's
  // Per channel ("x1_mm"): a gain error (reads (1 + g) times the signal) and an offset, applied here, not
  // through the model's sensor parameters (which the truth must not hold: write_dataset throws).
  std::map<std::string, double> gain, offset;
  unsigned seed = 1;
  std::string name = "synthetic";
  std::string comment;  // '#' lines at the top of dataset.toml (how the data were made)
};

// Writes DIR/dataset.toml and DIR/<id>.csv; returns the noise sigma of x2 per experiment (mm).
std::vector<double> write_dataset(const std::string& dir, const DatasetSpec& spec);

}  // namespace diaphragm::testing
