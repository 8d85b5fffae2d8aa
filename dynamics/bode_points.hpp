#pragma once
// Bode points from a file, for overlays on the simulated Bode plot (measured data, published values).
// Provisional format until the discrepancy workflow defines the dataset: CSV, '#' comment lines, a header naming
// at least frequency_hz and magnitude_db; phase_deg optional (other columns ignored).
#include <string>
#include <vector>

namespace diaphragm::dynamics {

struct BodePoints {
  std::string label;
  std::vector<double> frequency_hz, magnitude_db, phase_deg;  // phase_deg empty when the file has none
};

// Throws ConfigError "FILE:LINE: ..." for a bad line, a missing column or a frequency <= 0.
BodePoints read_bode_csv(const std::string& path, const std::string& label);

}  // namespace diaphragm::dynamics
