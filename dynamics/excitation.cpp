#include "dynamics/excitation.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <numbers>
#include <sstream>

#include "common/error.hpp"
#include "common/format.hpp"

namespace diaphragm::dynamics {

namespace {
constexpr double kMaxVoltage = 1000;  // V
}  // namespace

namespace {

std::string trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t\r");
  if (a == std::string::npos) return "";
  const auto b = s.find_last_not_of(" \t\r");
  return s.substr(a, b - a + 1);
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, ',')) out.push_back(trim(cell));
  if (!line.empty() && line.back() == ',') out.push_back("");
  return out;
}
}  // namespace

SineInput::SineInput(double offset_v, double amplitude_v, double frequency_hz)
    : offset_(offset_v), amplitude_(amplitude_v), f_(frequency_hz), omega_(2 * std::numbers::pi * frequency_hz) {
  if (!(frequency_hz > 0) || !std::isfinite(frequency_hz))
    throw InputError("frequency", "must be > 0 Hz, got " + num(frequency_hz, 12));
  if (!(amplitude_v >= 0) || !std::isfinite(amplitude_v))
    throw InputError("amplitude", "must be >= 0 V, got " + num(amplitude_v, 12));
  if (!std::isfinite(offset_v)) throw InputError("offset", "must be finite");
}

double SineInput::voltage(double t) const { return offset_ + amplitude_ * std::sin(omega_ * t); }

std::string SineInput::describe() const {
  return "sine U = " + num(offset_, 12) + " + " + num(amplitude_, 12) + " sin(2 pi " + num(f_, 12) + " Hz t) V";
}

FourierInput::FourierInput(double frequency_hz, double c0, std::vector<double> a, std::vector<double> b)
    : f_(frequency_hz), omega_(2 * std::numbers::pi * frequency_hz), c0_(c0), a_(std::move(a)), b_(std::move(b)) {
  if (!(frequency_hz > 0) || !std::isfinite(frequency_hz))
    throw InputError("frequency", "must be > 0 Hz, got " + num(frequency_hz, 12));
  if (a_.size() != b_.size()) throw InputError("harmonics", "needs as many sine as cosine terms");
  bool finite = std::isfinite(c0);
  for (std::size_t k = 0; k < a_.size(); ++k) finite = finite && std::isfinite(a_[k]) && std::isfinite(b_[k]);
  if (!finite) throw InputError("harmonics", "must be finite");
}

double FourierInput::voltage(double t) const {
  double u = c0_;
  for (std::size_t k = 0; k < a_.size(); ++k) {
    const double w = static_cast<double>(k + 1) * omega_ * t;
    u += a_[k] * std::cos(w) + b_[k] * std::sin(w);
  }
  return u;
}

std::string FourierInput::describe() const {
  std::string s = "periodic U = " + num(c0_, 12);
  for (std::size_t k = 0; k < a_.size(); ++k)
    s += " + " + num(a_[k], 12) + " cos(" + std::to_string(k + 1) + " w t) + " + num(b_[k], 12) + " sin(" +
         std::to_string(k + 1) + " w t)";
  return s + " V, w = 2 pi " + num(f_, 12) + " Hz";
}

StepInput::StepInput(double before_v, double after_v, double t_step_s)
    : before_(before_v), after_(after_v), t_step_(t_step_s) {
  if (!std::isfinite(before_v) || !std::isfinite(after_v)) throw InputError("level", "must be finite");
  if (!(t_step_s >= 0) || !std::isfinite(t_step_s)) throw InputError("step_time", "must be >= 0 s");
}

std::vector<double> StepInput::breakpoints() const {
  if (t_step_ > 0) return {t_step_};
  return {};
}

std::string StepInput::describe() const {
  return "step U = " + num(before_, 12) + " V before t = " + num(t_step_, 12) + " s, " + num(after_, 12) + " V after";
}

SeriesInput::SeriesInput(std::vector<double> t_s, std::vector<double> U_v, std::string source)
    : t_(std::move(t_s)), U_(std::move(U_v)), source_(std::move(source)) {
  if (t_.empty() || t_.size() != U_.size()) throw InputError("series", "needs at least one (t_s, U_V) point");
  for (std::size_t i = 0; i < t_.size(); ++i) {
    if (!std::isfinite(t_[i]) || !std::isfinite(U_[i]))
      throw InputError("series", "point " + std::to_string(i) + " is not finite");
    if (i > 0 && !(t_[i] > t_[i - 1]))
      throw InputError("series", "t_s must increase strictly (point " + std::to_string(i) + ")");
  }
}

double SeriesInput::voltage(double t) const {
  if (t <= t_.front()) return U_.front();
  if (t >= t_.back()) return U_.back();
  const auto it = std::upper_bound(t_.begin(), t_.end(), t);
  const std::size_t i = static_cast<std::size_t>(it - t_.begin());  // t_[i-1] <= t < t_[i]
  const double w = (t - t_[i - 1]) / (t_[i] - t_[i - 1]);
  return U_[i - 1] + w * (U_[i] - U_[i - 1]);
}

std::string SeriesInput::describe() const {
  return "series from " + source_ + ": " + std::to_string(t_.size()) + " points, t = " + num(t_.front(), 12) + " .. " +
         num(t_.back(), 12) + " s, linear between points";
}

SeriesInput read_voltage_csv(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path + ": cannot open the voltage series");
  return parse_voltage_csv(in, path);
}

SeriesInput parse_voltage_csv(std::istream& in, const std::string& path) {
  std::string line;
  int lineno = 0, it = -1, iu = -1;
  std::size_t columns = 0;
  std::vector<double> t, U;
  auto fail = [&](const std::string& problem) -> void {
    throw ConfigError(path + ":" + std::to_string(lineno) + ": " + problem);
  };
  while (std::getline(in, line)) {
    ++lineno;
    const std::string s = trim(line);
    if (s.empty() || s[0] == '#') continue;
    const auto cells = split(s);
    if (it < 0) {
      for (std::size_t c = 0; c < cells.size(); ++c) {
        if (cells[c] == "t_s") it = static_cast<int>(c);
        if (cells[c] == "U_V") iu = static_cast<int>(c);
      }
      if (it < 0 || iu < 0) fail("the header must name the columns t_s and U_V, got '" + s + "'");
      columns = cells.size();
      continue;
    }
    if (cells.size() != columns)
      fail("expected " + std::to_string(columns) + " columns, got " + std::to_string(cells.size()));
    double vals[2];
    const int idx[2] = {it, iu};
    for (int k = 0; k < 2; ++k) {
      const std::string& c = cells[static_cast<std::size_t>(idx[k])];
      char* end = nullptr;
      vals[k] = std::strtod(c.c_str(), &end);
      if (c.empty() || end != c.c_str() + c.size() || !std::isfinite(vals[k]))
        fail(std::string("column ") + (k == 0 ? "t_s" : "U_V") + ": not a number: '" + c + "'");
    }
    // A coil driver's voltage: a kilovolt is far beyond any voice-coil amplifier, and what lies beyond makes
    // the integrator fail at t = 0 or return displacements of metres (a file in millivolts or wrongly scaled).
    if (std::abs(vals[1]) > kMaxVoltage)
      fail("column U_V: " + num(vals[1], 12) + " V is beyond the +-" + num(kMaxVoltage, 12) +
           " V a voice-coil driver gives (a file in other units?)");
    if (!t.empty() && !(vals[0] > t.back()))
      fail("t_s must increase strictly, got " + num(vals[0], 12) + " after " + num(t.back(), 12));
    t.push_back(vals[0]);
    U.push_back(vals[1]);
  }
  if (it < 0) throw ConfigError(path + ": empty: expected a header t_s,U_V and rows");
  if (t.empty()) throw ConfigError(path + ": no data rows after the header");
  return SeriesInput(std::move(t), std::move(U), path);
}

}  // namespace diaphragm::dynamics
