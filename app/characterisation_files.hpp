#pragma once
// The files of a characterisation (everything but pictures and fields): curves and scans as CSV (header
// first, units in the column names), characterisation.json (fits, areas, compliance, stress check, run
// statistics of every diaphragm), for an amplifier pair params.json and params.m (the dynamic model's
// parameters), report.md, provenance.json; and the summary printed on stdout.
#include "calib/characterise.hpp"
#include "common/output_folder.hpp"

#include <map>
#include <string>
#include <vector>

namespace diaphragm::app {

// Every file above into the staging folder (the report links the curve and shape plots beside it).
// si_units: params.m in SI throughout (N/m, m^2) instead of the paper's N/mm and mm^3/mm.
// captions: per diaphragm, the line under its shape plot (write_shape_plots).
void write_characterisation_files(const OutputFolder& out, const calib::Case& c, const calib::Result& r,
                                  bool si_units = false, const std::map<std::string, std::string>* captions = nullptr);
// A few lines: per diaphragm its coefficients and stress check, then the pair's (with the reference values
// in parentheses where the case gives them).
std::string characterisation_summary(const calib::Case& c, const calib::Result& r, const std::string& out_dir,
                                     bool fields);
// The design checks that failed, one line each ("rd stress check FAIL: ...", "rd creases from x = ..."): what
// --strict turns into exit code 3.
std::vector<std::string> failed_design_checks(const calib::Result& r);

}  // namespace diaphragm::app
