#include "calib/response_surface.hpp"

#include "common/error.hpp"
#include "common/format.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <map>

namespace diaphragm::calib {

LinearResponse::LinearResponse(double k, double A, double c, double b) : k_(k), A_(A), c_(c), b_(b) {}

std::optional<ResponseValue> LinearResponse::at(double x, double p) const {
  ResponseValue v;
  v.F = k_ * x + A_ * p + b_;
  v.V = A_ * x - c_ * p;
  v.W = 0.5 * k_ * x * x + b_ * x + 0.5 * c_ * p * p;
  v.F_x = k_, v.F_p = A_, v.V_x = A_, v.V_p = -c_;
  return v;
}
std::pair<double, double> LinearResponse::stroke() const { return {-1e300, 1e300}; }
std::pair<double, double> LinearResponse::pressures() const { return {-1e300, 1e300}; }

// ---- cubic spline (second-derivative form: Press et al., Numerical Recipes, Sec. 3.3) ----

CubicSpline::CubicSpline(std::vector<double> t, std::vector<double> y) : t_(std::move(t)), y_(std::move(y)) {
  const int n = static_cast<int>(t_.size());
  m_.assign(t_.size(), 0.0);
  if (n < 3) return;  // the line through two points (m = 0)
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n, n);
  Eigen::VectorXd r = Eigen::VectorXd::Zero(n);
  for (int i = 1; i + 1 < n; ++i) {
    const double h0 = t_[i] - t_[i - 1], h1 = t_[i + 1] - t_[i];
    M(i, i - 1) = h0, M(i, i) = 2 * (h0 + h1), M(i, i + 1) = h1;
    r[i] = 6 * ((y_[i + 1] - y_[i]) / h1 - (y_[i] - y_[i - 1]) / h0);
  }
  if (n >= 4) {
    // Not-a-knot: the third derivative is continuous at the second and the last-but-one knot.
    const double a0 = t_[1] - t_[0], a1 = t_[2] - t_[1];
    M(0, 0) = a1, M(0, 1) = -(a0 + a1), M(0, 2) = a0;
    const double b0 = t_[n - 2] - t_[n - 3], b1 = t_[n - 1] - t_[n - 2];
    M(n - 1, n - 3) = b1, M(n - 1, n - 2) = -(b0 + b1), M(n - 1, n - 1) = b0;
  } else {
    M(0, 0) = 1, M(n - 1, n - 1) = 1;  // natural
  }
  const Eigen::VectorXd m = M.partialPivLu().solve(r);
  for (int i = 0; i < n; ++i) m_[i] = m[i];
}

std::size_t CubicSpline::piece(double t) const {
  const auto it = std::upper_bound(t_.begin(), t_.end(), t);
  const std::size_t i = it == t_.begin() ? 0 : static_cast<std::size_t>(it - t_.begin()) - 1;
  return std::min(i, t_.size() - 2);
}

double CubicSpline::operator()(double t) const {
  if (t_.size() == 1) return y_[0];
  const std::size_t i = piece(t);
  const double h = t_[i + 1] - t_[i], A = (t_[i + 1] - t) / h, B = 1 - A;
  return A * y_[i] + B * y_[i + 1] + ((A * A * A - A) * m_[i] + (B * B * B - B) * m_[i + 1]) * h * h / 6;
}

double CubicSpline::derivative(double t) const {
  if (t_.size() == 1) return 0;
  const std::size_t i = piece(t);
  const double h = t_[i + 1] - t_[i], A = (t_[i + 1] - t) / h, B = 1 - A;
  return (y_[i + 1] - y_[i]) / h - (3 * A * A - 1) / 6 * h * m_[i] + (3 * B * B - 1) / 6 * h * m_[i + 1];
}

// ---- samples ----

std::vector<ResponseSample> response_samples(const std::vector<SweepResult>& sweeps) {
  std::vector<ResponseSample> out;
  for (const auto& s : sweeps)
    for (const auto& r : s.rows) {
      ResponseSample a;
      a.x_mm = r.x_mm, a.p_MPa = s.pressure, a.F_N = r.F_N, a.V_mm3 = r.V_mm3;
      a.W_mJ = r.stored_energy_mJ;
      a.max_von_mises_MPa = r.max_von_mises_excl_MPa;
      a.past_crease = beyond_crease_onset(s, r);
      a.unstable = r.unstable_modes > 0;
      out.push_back(a);
    }
  std::stable_sort(out.begin(), out.end(), [](const ResponseSample& a, const ResponseSample& b) {
    return a.p_MPa != b.p_MPa ? a.p_MPa < b.p_MPa : a.x_mm < b.x_mm;
  });
  return out;
}

SampledResponse::SampledResponse(const std::vector<ResponseSample>& samples, double extrapolate_mm)
    : extrapolate_(extrapolate_mm) {
  std::map<double, std::vector<const ResponseSample*>> by_p;
  for (const auto& s : samples) by_p[s.p_MPa].push_back(&s);
  for (const auto& [p, rows] : by_p) {
    std::vector<double> x, F, V, W;
    std::vector<char> crease, unstable;
    for (const ResponseSample* r : rows) {
      if (!x.empty() && r->x_mm <= x.back() + 1e-12) continue;  // a repeated station
      x.push_back(r->x_mm), F.push_back(r->F_N), V.push_back(r->V_mm3), W.push_back(r->W_mJ);
      crease.push_back(r->past_crease), unstable.push_back(r->unstable);
    }
    if (x.size() < 2) continue;
    p_.push_back(p);
    F_.emplace_back(x, F), V_.emplace_back(x, V), W_.emplace_back(x, W);
    x_.push_back(x), crease_.push_back(crease), unstable_.push_back(unstable);
  }
  if (p_.size() < 2)
    throw InputError("samples", "a response surface needs stroke sweeps at two pressures or more, each with two "
                                "stations or more");
}

// Whether the stations either side of x on level k (the spline piece it lies on) carry the flag.
bool SampledResponse::flagged(std::size_t k, double x, const std::vector<std::vector<char>>& flags) const {
  const auto& t = x_[k];
  const auto it = std::upper_bound(t.begin(), t.end(), x);
  const std::size_t i = it == t.begin() ? 0 : std::min<std::size_t>(static_cast<std::size_t>(it - t.begin()) - 1, t.size() - 1);
  return flags[k][i] || (i + 1 < t.size() && x > t[i] && flags[k][i + 1]);
}

std::optional<ResponseValue> SampledResponse::at(double x, double p) const {
  constexpr double tol = 1e-9;
  std::vector<double> pk, F, Fx, V, Vx, W;
  bool crease = false, extrapolated = false, unstable = false;
  std::size_t below = p_.size(), above = p_.size();  // the nearest levels either side of p that reach x
  for (std::size_t k = 0; k < p_.size(); ++k) {
    const double lo = F_[k].front(), hi = F_[k].back();
    if (x < lo - extrapolate_ - tol || x > hi + extrapolate_ + tol) continue;
    pk.push_back(p_[k]);
    if (x < lo - tol || x > hi + tol) {
      // Along the end tangent, not the end cubic (which bends away fast).
      const double e = x < lo ? lo : hi;
      F.push_back(F_[k](e) + F_[k].derivative(e) * (x - e)), Fx.push_back(F_[k].derivative(e));
      V.push_back(V_[k](e) + V_[k].derivative(e) * (x - e)), Vx.push_back(V_[k].derivative(e));
      W.push_back(W_[k](e) + W_[k].derivative(e) * (x - e));
      if (p_[k] <= p) extrapolated = true;  // refined below to the levels bracketing p
    } else {
      F.push_back(F_[k](x)), Fx.push_back(F_[k].derivative(x));
      V.push_back(V_[k](x)), Vx.push_back(V_[k].derivative(x));
      W.push_back(W_[k](x));
    }
    if (p_[k] <= p) below = k;
    if (p_[k] >= p && above == p_.size()) above = k;
  }
  if (pk.size() < 2 || p < pk.front() - tol || p > pk.back() + tol) return std::nullopt;
  extrapolated = false;
  for (std::size_t k : {below, above})
    if (k < p_.size()) {
      crease = crease || flagged(k, x, crease_);
      unstable = unstable || flagged(k, x, unstable_);
      if (x < F_[k].front() - tol || x > F_[k].back() + tol) extrapolated = true;
    }
  const CubicSpline sF(pk, F), sFx(pk, Fx), sV(pk, V), sVx(pk, Vx), sW(pk, W);
  ResponseValue v;
  v.F = sF(p), v.F_x = sFx(p), v.F_p = sF.derivative(p);
  v.V = sV(p), v.V_x = sVx(p), v.V_p = sV.derivative(p);
  v.W = sW(p);
  v.past_crease = crease;
  v.extrapolated = extrapolated;
  v.unstable = unstable;
  return v;
}

std::pair<double, double> SampledResponse::stroke() const {
  double lo = 1e300, hi = -1e300;
  for (const auto& s : F_) lo = std::min(lo, s.front()), hi = std::max(hi, s.back());
  return {lo, hi};
}
std::pair<double, double> SampledResponse::pressures() const { return {p_.front(), p_.back()}; }

namespace {

HoldOutError compare(const SampledResponse& surface, const std::vector<const ResponseSample*>& held, std::string how) {
  HoldOutError e;
  e.how = std::move(how);
  double sF = 0, sV = 0;
  for (const ResponseSample* s : held) {
    const auto v = surface.at(s->x_mm, s->p_MPa);
    if (!v) continue;
    const double dF = std::abs(v->F - s->F_N), dV = std::abs(v->V - s->V_mm3);
    ++e.points;
    sF += dF * dF, sV += dV * dV;
    if (dF > e.max_F_N) e.max_F_N = dF, e.max_F_at_x = s->x_mm, e.max_F_at_p = s->p_MPa;
    e.max_V_mm3 = std::max(e.max_V_mm3, dV);
  }
  if (e.points > 0) e.rms_F_N = std::sqrt(sF / e.points), e.rms_V_mm3 = std::sqrt(sV / e.points);
  return e;
}

}  // namespace

std::vector<HoldOutError> hold_out_errors(const std::vector<ResponseSample>& samples) {
  std::vector<HoldOutError> out;
  std::vector<ResponseSample> kept;
  std::vector<const ResponseSample*> held;
  // Every second station of each pressure's sweep (the ends stay, so the domain is the same).
  std::map<double, std::vector<const ResponseSample*>> by_p;
  for (const auto& s : samples) by_p[s.p_MPa].push_back(&s);
  for (const auto& [p, rows] : by_p)
    for (std::size_t i = 0; i < rows.size(); ++i) {
      if (i % 2 == 1 && i + 1 < rows.size()) held.push_back(rows[i]);
      else kept.push_back(*rows[i]);
    }
  try {
    out.push_back(compare(SampledResponse(kept), held, "every second station left out"));
  } catch (const InputError&) {
  }
  // Each interior pressure in turn.
  std::vector<double> levels;
  for (const auto& [p, rows] : by_p) levels.push_back(p);
  for (std::size_t k = 1; k + 1 < levels.size(); ++k) {
    std::vector<ResponseSample> rest;
    for (const auto& s : samples)
      if (s.p_MPa != levels[k]) rest.push_back(s);
    try {
      out.push_back(compare(SampledResponse(rest), by_p[levels[k]], "pressure " + num(levels[k]) + " MPa left out"));
    } catch (const InputError&) {
    }
  }
  return out;
}

}  // namespace diaphragm::calib
