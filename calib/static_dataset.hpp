#pragma once
// Static (quasi-static) measurements of the coupled amplifier for the discrepancy workflow, and what they are
// compared with: the two diaphragms' response data (`diaphragm amplifier` output).
//
//   DATASET_DIR/dataset.toml:
//     name = "..."
//     [model]  driver_response, driven_response: response CSVs (x_mm,p_MPa,F_N,V_mm3,W_mJ,...) beside it or by
//              a relative path; extrapolate_mm (how far a sweep stopped by a crease is continued, default 0.5);
//              thread_pitch_mm, shaft_diameter_mm (the replenishment shaft: V_per_deg's nominal value);
//              regenerate (text: the command that rebuilds the response files)
//     [uncertainty]  NAME = "5%" or "x3": overrides a nominal parameter's uncertainty
//     [[experiment]]  id, kind = "static", source (where the numbers come from), and either
//       file = "loops.csv", sigma_N: records, one station per row, columns x1_mm, x2_set_mm, F1_N, F2_N and
//              optionally direction (+1 forward, -1 return, 0 or absent: an average) and angle_deg; or
//       quantity = one of
//         "F1_N", "F2_N", "FAR"  at x1_mm, x2_set_mm, angle_deg (averages of both strokes)
//         "hysteresis"           of = "F1_N"|"F2_N": the loop's width (forward minus return) at that point
//         "slope"                of, against = "x1_mm"|"x2_set_mm": the mean over the other variable's values of
//                                the least-squares slopes of the force over the stations (lists x1_mm,
//                                x2_set_mm, angle_deg) at which the CD is on its stop
//         "increment"            of: the force at angle_deg[1] minus at angle_deg[0], at x1_mm, x2_set_mm
//         "critical_x2_mm"       the stop setting at which FAR = level at x1_mm (Table 5's curves)
//       with value, sigma (its uncertainty, one standard deviation), and fit = false (with why) to report a
//       value without fitting it.
// Units: mm, N, degrees, mm^3. Bad input is a ConfigError naming file, line and key.
#include <string>
#include <vector>

#include "calib/static_model.hpp"

namespace diaphragm::calib {

struct StaticObservation {
  std::string experiment;  // its [[experiment]] id
  std::string id;          // unique: the experiment's id, or "id[row]" for a record
  std::string quantity;    // F1_N, F2_N, FAR, hysteresis, slope, increment, critical_x2_mm
  std::string of, against;
  std::vector<double> x1_mm, x2_set_mm, angle_deg;  // one value each for a point
  double direction = 0, level = 0;
  double value = 0, sigma = 1;
  bool fitted = true;
  std::string why_not_fitted, source;
  std::string unit() const;  // of value
};

struct StaticDataset {
  std::string name, dir, file;
  std::string driver_response, driven_response;  // resolved paths
  double extrapolate_mm = 0.5;
  double thread_pitch_mm = 1, shaft_diameter_mm = 10;
  std::string regenerate;
  std::vector<std::pair<std::string, std::string>> uncertainty;  // name, text
  std::vector<StaticObservation> observations;
  std::vector<std::string> notes;
  std::string input_hash;  // of dataset.toml, the record files and the response files
};

// True when DIR/dataset.toml holds kind = "static" experiments (false for dynamic ones or no dataset.toml);
// throws ConfigError when it mixes both kinds.
bool is_static_dataset(const std::string& dir);
StaticDataset read_static_dataset(const std::string& dir);

// What the model predicts for an observation; nothing (and why) when it has no state there.
struct StaticPrediction {
  bool ok = false;
  double value = 0;
  std::string why;
  // Which states it was made from (on or off the stop at each station used): a change of it between two
  // parameter values is a jump, not a derivative.
  long branch = 0;
};
StaticPrediction predict(const StaticModel& m, const StaticObservation& o);

}  // namespace diaphragm::calib
