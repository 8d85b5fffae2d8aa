#pragma once
// What `diaphragm diagnose` writes:
//   diagnosis.json      missing_effect, effects_added, gap_before, gap_recalibrated, gap_after, noise_floor (percent,
//                       the mean normalised RMS residual of x2 over the experiments), candidates (id, fitted
//                       parameters with 95 % intervals, gap, BIC, verdict reason), and the details behind them
//   params_updated.json the parameter file with the added effects' parameters and the recalibrated values
//                       (readable by `diaphragm dynamics` and by `diagnose` itself)
//   gaps.csv            per experiment and signal: noise floor, gaps and fundamental errors before and after
//   report.md           the diagnosis in words with its pictures: overview.png (gaps per experiment, Bode of x2),
//                       bode.png (measured against the model before, recalibrated and after), ranking.png
//                       (the candidates' gaps by rank), traces_<id>.png
//                       (one period of each experiment with the residuals before and after)
#include <string>
#include <vector>

#include "common/output_folder.hpp"
#include "common/provenance.hpp"
#include "dynamics/diagnose/diagnose.hpp"

namespace diaphragm::app {

// The verdict and the gaps, for stdout.
std::string summary_text(const diagnose::Diagnosis& d);

// Writes every file above except provenance.json into the folder. `params_path`: the given parameter file
// (its other objects are kept in params_updated.json).
// The measured strokes that leave what the parameter file's coefficients are valid for, one line each.
std::vector<std::string> stroke_warnings_of(const diagnose::Diagnosis& d, const std::string& params_path);
void write_diagnosis_files(const OutputFolder& out, const diagnose::Diagnosis& d, const std::string& params_path,
                           const Provenance& prov);

}  // namespace diaphragm::app
