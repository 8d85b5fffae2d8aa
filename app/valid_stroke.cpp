#include "app/valid_stroke.hpp"

#include "common/format.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <tuple>

namespace diaphragm::app {

std::vector<ValidStroke> valid_strokes(const std::string& params_path) {
  std::vector<ValidStroke> out;
  std::ifstream in(params_path);
  std::stringstream text;
  text << in.rdbuf();
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text.str());
  } catch (const std::exception&) {
    return out;  // the parameter file's reader says what is wrong with it
  }
  if (!j.is_object() || !j.contains("characterisation")) return out;
  const auto& c = j["characterisation"];
  for (const char* role : {"driver", "driven"}) {
    if (!c.contains(role) || !c[role].is_string()) continue;
    const std::string name = c[role];
    if (!c.contains(name)) continue;
    const auto& d = c[name];
    ValidStroke v{std::string(role) == "driver" ? "x1" : "x2", name, NAN, NAN, NAN, NAN};
    if (d.contains("force_fit") && d["force_fit"].contains("window_mm"))
      v.fit_lo = d["force_fit"]["window_mm"][0], v.fit_hi = d["force_fit"]["window_mm"][1];
    if (d.contains("sweep") && d["sweep"].contains("x_range_mm"))
      v.swept_lo = d["sweep"]["x_range_mm"][0], v.swept_hi = d["sweep"]["x_range_mm"][1];
    // The lumped model's x2 is shaft 2 pushed out of the liquid (x1 = kp1 x2, Eq. 15); the characterisation's
    // x pushes each shaft into it: the driven diaphragm's ranges in x2 are its sweep's, mirrored.
    if (v.shaft == "x2") {
      std::tie(v.fit_lo, v.fit_hi) = std::make_pair(-v.fit_hi, -v.fit_lo);
      std::tie(v.swept_lo, v.swept_hi) = std::make_pair(-v.swept_hi, -v.swept_lo);
    }
    out.push_back(v);
  }
  return out;
}

std::vector<std::string> stroke_warnings(const std::vector<ValidStroke>& valid, const std::string& shaft, double lo,
                                         double hi, const std::string& when) {
  std::vector<std::string> out;
  for (const auto& v : valid) {
    if (v.shaft != shaft) continue;
    auto beyond = [&](double a, double b, const char* what) {
      if (std::isnan(a) || (lo >= a - 1e-9 && hi <= b + 1e-9)) return false;
      const double by = std::max(a - lo, hi - b);
      out.push_back(when + ": " + v.shaft + " spans " + format("%.3g", lo) + ".." + format("%.3g", hi) + " mm, " +
                    format("%.3g", by) + " mm beyond the " + v.diaphragm + "'s " + what + " " + format("%.3g", a) + ".." +
                    format("%.3g", b) + " mm");
      return true;
    };
    if (!beyond(v.swept_lo, v.swept_hi, "FE sweep (the model extrapolates the diaphragm there)"))
      beyond(v.fit_lo, v.fit_hi, "fit window (its stiffness was fitted there)");
  }
  return out;
}

std::vector<std::string> stroke_warnings(const std::vector<ValidStroke>& valid, const dynamics::TimeSeriesRecorder& rec,
                                         const std::string& when) {
  std::vector<std::string> out;
  for (const char* shaft : {"x1", "x2"}) {
    const auto x = rec.column(std::string(shaft) + "_mm");
    if (x.empty()) continue;
    for (auto& w : stroke_warnings(valid, shaft, *std::min_element(x.begin(), x.end()),
                                   *std::max_element(x.begin(), x.end()), when))
      out.push_back(std::move(w));
  }
  return out;
}

}  // namespace diaphragm::app
