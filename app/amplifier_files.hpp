#pragma once
// The amplifier command's result files: the response samples, the FAR map, the critical curves, the FE check,
// the comparison with measurements, report.md, amplifier.json and the pictures (all staged in one folder).
#include "calib/amplifier_study.hpp"
#include "common/output_folder.hpp"

#include <string>
#include <vector>

namespace diaphragm::app {

struct AmplifierRun {
  const calib::Case* c = nullptr;
  const calib::AmplifierPlan* plan = nullptr;
  std::string response_hash;
  std::string reused_from;  // --reuse DIR, or empty
  calib::PressureEstimate estimate;
  std::vector<std::string> sweep_failures;
  std::vector<calib::ResponseSample> driver_samples, driven_samples;
  std::vector<calib::HoldOutError> driver_holdout, driven_holdout;
  calib::AmplifierAnalysis analysis;
  std::vector<calib::CoupledCheck> checks;
  double seconds = 0;
};

// "x_mm,p_MPa,F_N,V_mm3,W_mJ,max_von_mises_MPa,past_crease,unstable" rows, header first.
std::string response_csv(const std::vector<calib::ResponseSample>& samples);
// Throws InputError("--reuse", ...) naming the file and line.
std::vector<calib::ResponseSample> read_response_csv(const std::string& path);

void write_amplifier_files(const OutputFolder& out, const AmplifierRun& run);
// What the command prints on stdout.
std::string amplifier_summary(const AmplifierRun& run, const std::string& out_dir);

}  // namespace diaphragm::app
