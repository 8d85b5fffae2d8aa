#pragma once
// The strokes a parameter file's coefficients are valid for (its characterisation: per shaft the fit window
// and the range the FE sweep reached), and the warnings when a simulated or measured stroke leaves them.
#include "dynamics/time_series.hpp"

#include <string>
#include <vector>

namespace diaphragm::app {

struct ValidStroke {
  std::string shaft, diaphragm;  // "x1", "rd"
  double fit_lo, fit_hi, swept_lo, swept_hi;  // mm; NaN where the file does not say
};

// From params.json's "characterisation" (nothing for a file without one, e.g. Table 6's values).
std::vector<ValidStroke> valid_strokes(const std::string& params_path);

// One line per shaft whose stroke [lo, hi] (mm) leaves the FE sweep's range, or else the fit window: which
// shaft, by how much; `when` starts the line ("at 0.1 Hz", "experiment sine_1Hz (measured)").
std::vector<std::string> stroke_warnings(const std::vector<ValidStroke>& valid, const std::string& shaft, double lo,
                                         double hi, const std::string& when);
// The same for the x1_mm and x2_mm columns of a time series.
std::vector<std::string> stroke_warnings(const std::vector<ValidStroke>& valid, const dynamics::TimeSeriesRecorder& rec,
                                         const std::string& when);

}  // namespace diaphragm::app
