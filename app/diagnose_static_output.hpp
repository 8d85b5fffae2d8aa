#pragma once
// What `diaphragm diagnose` writes for a static dataset (calib/static_diagnosis.hpp):
//   diagnosis.json      kind "static", verdict, missing_effect, effects_added, gap_before, gap_recalibrated,
//                       gap_after (RMS of the residuals over the stated uncertainties), the estimates with
//                       95 % intervals, the candidates of every round
//   observations.csv    per observation: measured value and uncertainty, the model as given, recalibrated and
//                       after, the residual after in uncertainties, fitted or why not, the source
//   static_params.json  the static model's parameters after (nominal ones recalibrated, effects added)
//   report.md           the diagnosis in words with static_gaps.png/.svg (each observation's residual before
//                       and after, in uncertainties)
#include <string>

#include "calib/static_diagnosis.hpp"
#include "common/output_folder.hpp"
#include "common/provenance.hpp"

namespace diaphragm::app {

std::string static_summary_text(const calib::StaticDiagnosis& d);
void write_static_diagnosis_files(const OutputFolder& out, const calib::StaticDiagnosis& d,
                                  const calib::StaticDataset& data, const Provenance& prov);

}  // namespace diaphragm::app
