#pragma once
// Measured datasets (a fixed format: other tools write it).
//
//   DATASET_DIR/dataset.toml:  name = "..."  and one [[experiment]] per experiment with
//     id           a name for it (unique)
//     kind         "dynamic": a voltage-driven time series (a dataset of "static" experiments is the static
//                  workflow's, calib/static_dataset.hpp; other kinds are skipped with a note)
//     file         a CSV beside dataset.toml
//     frequency_hz the drive's frequency, for sine experiments (optional; without it the record is compared
//                  as a whole, as a transient)
//     other keys are kept as text for the report.
//   and optionally [uncertainty]: NAME = "5%" (relative) or "x3" (within a factor 3), overriding the declared
//   uncertainty of a nominal parameter (dynamics/effects.cpp) for this rig.
//   CSV: a header row of column names with units, then numbers, comma separated. t_s, U_V and x2_mm are
//   required; I_A, x1_mm, F1_N, F2_N optional; other columns are ignored with a note. A few other units of the
//   same quantities are converted: t_ms, U_mV, I_mA, x1_um/x2_um, x1_m/x2_m. Time starts where the drive
//   starts, the system at rest; sampling may differ between files. Lines starting with '#' before the header
//   are skipped (older `diaphragm dynamics` files carry provenance there).
// A folder without dataset.toml that holds `diaphragm dynamics` output (time_<f>Hz.csv) reads as a dataset of
// those sine experiments (noted).
//
// Bad data is a ConfigError naming file, row and column: a missing column, a header name without a unit, a
// time that does not increase, a value that is not a finite number, a file that does not exist.
#include <limits>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace diaphragm::diagnose {

struct Experiment {
  std::string id, kind, file;  // file: the path as resolved (dataset folder / file)
  double frequency_hz = std::numeric_limits<double>::quiet_NaN();
  std::vector<std::pair<std::string, std::string>> extra;  // other keys of the [[experiment]] table, as text
  std::vector<double> t, U;                                // s, V
  std::map<std::string, std::vector<double>> signals;      // "x2_mm" always; "I_A", "x1_mm", "F1_N", "F2_N"
  std::vector<std::string> notes;                          // ignored columns, converted units
  bool periodic() const { return frequency_hz == frequency_hz; }
};

struct Dataset {
  std::string name, dir;
  std::vector<Experiment> experiments;  // in file order
  struct Override {
    std::string name, text, where;  // "Kf", "5%", "DIR/dataset.toml:12"
  };
  std::vector<Override> uncertainty;  // the [uncertainty] table
  std::vector<std::string> notes;
};

// Reads DIR/dataset.toml and its files (or the time_<f>Hz.csv fallback above).
Dataset read_dataset(const std::string& dir);
// Reads one CSV (as above); `id` only for messages.
Experiment read_experiment_csv(const std::string& path);

// The optional measured signals the model can predict, in this order.
const std::vector<std::string>& signal_names();  // x2_mm, I_A, x1_mm, F1_N, F2_N

}  // namespace diaphragm::diagnose
