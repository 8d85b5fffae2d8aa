#pragma once
// A diaphragm's static response as smooth functions of shaft stroke and liquid pressure: the shaft force
// F(x, p), the displaced liquid volume V(x, p) and the stored energy W(x, p), with their first derivatives,
// as the coupled amplifier needs them (calib/amplifier.hpp). Either given in closed form (LinearResponse:
// the paper's lumped model, and the tests' exact reference) or interpolated from FE stroke sweeps at a few
// pressures (SampledResponse). Units: mm, MPa, N, mm^3, mJ (= N mm). Signs as the sweeps': x > 0 pushes the
// shaft into the liquid, V > 0 is liquid displaced by the diaphragm, F is the force the shaft exerts on it.
#include "calib/diaphragm_sweep.hpp"

#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace diaphragm::calib {

struct ResponseValue {
  double F = 0, V = 0, W = 0;      // N, mm^3, mJ
  double F_x = 0, F_p = 0;         // N/mm, N/MPa (mm^2)
  double V_x = 0, V_p = 0;         // mm^3/mm, mm^3/MPa
  bool past_crease = false;        // interpolated from a station past the onset of a crease
  bool extrapolated = false;       // beyond a sweep's last station (SampledResponse's extrapolation)
  bool unstable = false;           // interpolated from a station whose tangent had negative modes
};

class DiaphragmResponse {
 public:
  virtual ~DiaphragmResponse() = default;
  // Nothing outside the domain the response is known on (stroke() x pressures()).
  virtual std::optional<ResponseValue> at(double x_mm, double p_MPa) const = 0;
  virtual std::pair<double, double> stroke() const = 0;     // mm
  virtual std::pair<double, double> pressures() const = 0;  // MPa
};

// F = k x + A p + b, V = A x - c p (Maxwell: dF/dp = dV/dx = A), W = k x^2 / 2 + b x + c p^2 / 2 (so that
// dW = F dx - p dV). Any (x, p).
class LinearResponse : public DiaphragmResponse {
 public:
  LinearResponse(double k_N_per_mm, double area_mm2, double compliance_mm3_per_MPa, double offset_N = 0);
  std::optional<ResponseValue> at(double x_mm, double p_MPa) const override;
  std::pair<double, double> stroke() const override;
  std::pair<double, double> pressures() const override;

 private:
  double k_, A_, c_, b_;
};

// A cubic spline through (t_i, y_i), t strictly increasing: not-a-knot end conditions from four points
// (exact for cubics), natural with three, the straight line with two. Value and first derivative; outside
// [t_0, t_n] the end pieces are continued (callers check their domain).
class CubicSpline {
 public:
  CubicSpline() = default;
  CubicSpline(std::vector<double> t, std::vector<double> y);
  double operator()(double t) const;
  double derivative(double t) const;
  bool empty() const { return t_.empty(); }
  double front() const { return t_.front(); }
  double back() const { return t_.back(); }

 private:
  std::size_t piece(double t) const;
  std::vector<double> t_, y_, m_;  // knots, values, second derivatives at the knots
};

// One FE sample: a station of a stroke sweep at a held pressure.
struct ResponseSample {
  double x_mm = 0, p_MPa = 0, F_N = 0, V_mm3 = 0, W_mJ = 0;
  double max_von_mises_MPa = 0;  // outside the exclusion radius of the singular corners
  bool past_crease = false;  // at or past the onset of a crease on its side (beyond_crease_onset)
  bool unstable = false;     // the tangent had negative modes there
};

// The samples of stroke sweeps (any pressures, each its own stroke range), in a deterministic order: by
// pressure, then stroke. Unstable stations (equilibria whose tangent has negative modes: plain stepping past
// a bifurcation, e.g. the RD's crease) are kept and flagged, as the surfaces flag what they interpolate from them.
std::vector<ResponseSample> response_samples(const std::vector<SweepResult>& sweeps);

// Interpolation of stroke sweeps at a few pressures: along x a cubic spline per pressure through that sweep's
// stations (F, V, W), across p a cubic spline through the pressures whose sweep reaches x; derivatives in x
// from the first, in p from the second. Known where at least two pressures reach x, between the lowest and the
// highest of them. Deterministic (no fitting by iteration). With extrapolate_mm > 0 a sweep also counts as
// reaching x up to that far beyond its end stations, continued along its end tangent (a sweep that stopped
// short of the stroke, at a crease); such values are flagged.
class SampledResponse : public DiaphragmResponse {
 public:
  // Throws InputError("samples", ...) with fewer than two pressures of two stations each.
  explicit SampledResponse(const std::vector<ResponseSample>& samples, double extrapolate_mm = 0);
  std::optional<ResponseValue> at(double x_mm, double p_MPa) const override;
  std::pair<double, double> stroke() const override;
  std::pair<double, double> pressures() const override;
  // The pressures and, for each, its stations' stroke range.
  const std::vector<double>& levels() const { return p_; }
  std::pair<double, double> reach(std::size_t level) const { return {F_[level].front(), F_[level].back()}; }

 private:
  std::vector<double> p_;
  double extrapolate_ = 0;
  std::vector<CubicSpline> F_, V_, W_;
  // Per level: the stations and their flags (past a crease onset, unstable).
  std::vector<std::vector<double>> x_;
  std::vector<std::vector<char>> crease_, unstable_;
  bool flagged(std::size_t level, double x, const std::vector<std::vector<char>>& flags) const;
};

// How well a sampled surface predicts FE points it was not built from: every second station of each sweep
// left out (the surface from the rest, evaluated at those), and each interior pressure left out in turn. The
// full surface, built from every sample, is at least as accurate as these figures (half the spacing).
struct HoldOutError {
  int points = 0;
  double max_F_N = 0, rms_F_N = 0, max_V_mm3 = 0, rms_V_mm3 = 0;
  double max_F_at_x = 0, max_F_at_p = 0;
  std::string how;  // "every second station", "pressure 0.05 MPa left out", ...
};
std::vector<HoldOutError> hold_out_errors(const std::vector<ResponseSample>& samples);

}  // namespace diaphragm::calib
