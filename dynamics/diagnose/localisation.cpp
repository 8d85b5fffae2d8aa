#include "dynamics/diagnose/localisation.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "common/format.hpp"

namespace diaphragm::diagnose {

namespace {

constexpr double kPi = std::numbers::pi;

std::string pretty(const std::string& signal) {
  if (signal == "x2_mm") return "the output displacement x2";
  if (signal == "x1_mm") return "the input displacement x1";
  if (signal == "I_A") return "the coil current I";
  if (signal == "F1_N") return "the force F1";
  if (signal == "F2_N") return "the force F2";
  return signal;
}

// Spearman's rank correlation of (x, y).
double rank_correlation(const std::vector<double>& x, const std::vector<double>& y) {
  const std::size_t n = x.size();
  if (n < 3) return 0;
  auto ranks = [](const std::vector<double>& v) {
    std::vector<std::size_t> idx(v.size());
    for (std::size_t i = 0; i < idx.size(); ++i) idx[i] = i;
    std::sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) { return v[a] < v[b]; });
    std::vector<double> r(v.size());
    for (std::size_t i = 0; i < idx.size(); ++i) r[idx[i]] = static_cast<double>(i);
    return r;
  };
  const auto rx = ranks(x), ry = ranks(y);
  double d2 = 0;
  for (std::size_t i = 0; i < n; ++i) d2 += (rx[i] - ry[i]) * (rx[i] - ry[i]);
  return 1 - 6 * d2 / (static_cast<double>(n) * (static_cast<double>(n * n) - 1));
}

// "grows with frequency (0.3 at 0.5 Hz to 4.1 at 10 Hz)", "only at low frequency (...)", "at every frequency".
std::string trend(const std::vector<double>& f, const std::vector<double>& err, const char* unit) {
  std::vector<double> a;
  for (double e : err) a.push_back(std::abs(e));
  const double rho = rank_correlation(f, a);
  const double lo = a.front(), hi = a.back();
  const std::string span = "(" + format("%.2g", err.front()) + " " + unit + " at " + num(f.front()) + " Hz to " +
                           format("%.2g", err.back()) + " " + unit + " at " + num(f.back()) + " Hz)";
  if (rho > 0.6 && hi > 2 * lo) return "grows with frequency " + span;
  if (rho < -0.6 && lo > 2 * hi) return "is largest at low frequency and fades above " + span;
  return "is present at every frequency " + span;
}

}  // namespace

ResidualShape residual_shape(const PreparedExperiment& e, const std::vector<double>& measured,
                             const std::vector<double>& model, const std::vector<double>* motion) {
  ResidualShape s;
  const int G = 256;
  const int H = e.harmonics;
  const double w = 2 * kPi * e.f;
  std::vector<double> r(G), x(G), v(G);
  for (int g = 0; g < G; ++g) {
    const double t = e.window_start + e.T * g / G;
    r[g] = fourier_value(measured, e.f, t) - fourier_value(model, e.f, t);
    x[g] = fourier_value(model, e.f, t) - model[0];
    double d = 0;
    for (int h = 1; h <= H; ++h)
      d += h * w * (-model[2 * h - 1] * std::sin(h * w * t) + model[2 * h] * std::cos(h * w * t));
    v[g] = d;
  }
  double rr = 0, xx = 0, vv = 0, rx = 0, rv = 0, c0 = 0;
  for (int g = 0; g < G; ++g) {
    rr += r[g] * r[g], xx += x[g] * x[g], vv += v[g] * v[g];
    rx += r[g] * x[g], rv += r[g] * v[g], c0 += r[g];
  }
  c0 /= G;
  if (!(rr > 0)) return s;
  // x and v are orthogonal over a period and have zero mean: the three parts separate.
  const double a = xx > 0 ? rx / xx : 0, b = vv > 0 ? rv / vv : 0;
  s.offset = c0 * c0 * G / rr;
  s.gain = a * a * xx / rr;
  s.lag = b * b * vv / rr;
  s.rest = std::max(0.0, 1 - s.offset - s.gain - s.lag);
  s.lag_s = -b;  // measured ~ model(t + b): the measurement lags by -b
  // Reversals: where the shaft's velocity (x2's derivative) is small.
  std::vector<double> vel = v;
  if (motion)
    for (int g = 0; g < G; ++g) {
      const double t = e.window_start + e.T * g / G;
      double d = 0;
      for (int h = 1; h <= H; ++h)
        d += h * w * (-(*motion)[2 * h - 1] * std::sin(h * w * t) + (*motion)[2 * h] * std::cos(h * w * t));
      vel[g] = d;
    }
  double vmax = 0;
  for (double q : vel) vmax = std::max(vmax, std::abs(q));
  double near = 0, all = 0;
  int n_near = 0;
  for (int g = 0; g < G; ++g) {
    const double q = r[g] - c0 - a * x[g] - b * v[g];
    all += q * q;
    if (std::abs(vel[g]) < 0.2 * vmax) near += q * q, ++n_near;
  }
  if (all > 0 && n_near > 0) s.reversal_ratio = (near / n_near) / (all / G);
  return s;
}

namespace {

// Which signals: per signal, whether it agrees with the model (its gap against its noise floor, a sentence
// in `out`); returns those that disagree.
std::vector<std::string> disagreeing_signals(const GapReport& gap, std::vector<std::string>& out) {
  std::vector<std::string> names;
  for (const auto& e : gap.experiments)
    for (const auto& s : e.signals)
      if (std::find(names.begin(), names.end(), s.name) == names.end()) names.push_back(s.name);
  std::vector<std::string> disagree;
  for (const auto& n : names) {
    double g = 0, fl = 0;
    int k = 0;
    for (const auto& e : gap.experiments)
      if (const SignalGap* s = e.signal(n)) g += s->gap, fl += s->noise_floor, ++k;
    g /= k, fl /= k;
    const bool bad = g > 2 * fl && g > fl + 0.5;
    if (bad) disagree.push_back(n);
    out.push_back(std::string(bad ? "Disagrees: " : "Agrees: ") + pretty(n) + ", gap " + format("%.2f", g) +
                  " % against a noise floor of " + format("%.2f", fl) + " % (mean over " + std::to_string(k) +
                  " experiments).");
  }
  return disagree;
}

// The periodic experiments' indices, sorted by frequency.
std::vector<std::size_t> periodic_by_frequency(const std::vector<PreparedExperiment>& ex) {
  std::vector<std::size_t> order;
  for (std::size_t i = 0; i < ex.size(); ++i)
    if (ex[i].periodic) order.push_back(i);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return ex[a].f < ex[b].f; });
  return order;
}

// Which frequencies: how the fundamental's gain and phase errors of signal `n` change with frequency.
void frequency_findings(const std::vector<PreparedExperiment>& ex, const GapReport& gap,
                        const std::vector<std::size_t>& order, const std::string& n, std::vector<std::string>& out) {
  std::vector<double> f, mag, ph;
  for (std::size_t i : order)
    if (const SignalGap* s = gap.experiments[i].signal(n)) {
      f.push_back(ex[i].f);
      mag.push_back(s->magnitude_error_db);
      ph.push_back(s->phase_error_deg);
    }
  if (f.size() < 2) return;
  double mag_max = 0, ph_max = 0;
  for (std::size_t i = 0; i < f.size(); ++i) mag_max = std::max(mag_max, std::abs(mag[i]));
  for (std::size_t i = 0; i < f.size(); ++i) ph_max = std::max(ph_max, std::abs(ph[i]));
  if (mag_max > 0.05)
    out.push_back("In " + pretty(n) + " the gain error of the fundamental " + trend(f, mag, "dB") + ".");
  if (ph_max > 0.5) {
    // A phase error proportional to frequency is a constant time shift: phase = -360 f tau.
    double sff = 0, sfp = 0, spp = 0;
    for (std::size_t i = 0; i < f.size(); ++i) sff += f[i] * f[i], sfp += f[i] * ph[i], spp += ph[i] * ph[i];
    const double k = sfp / sff, r2 = spp > 0 ? (k * k * sff) / spp : 0;
    if (r2 > 0.95 && f.size() >= 3)
      // The error is the model's phase minus the measurement's: positive when the measurement lags.
      out.push_back("In " + pretty(n) + " the phase error is proportional to frequency: the measurement " +
                    (k > 0 ? "lags" : "leads") + " the model by a constant " +
                    format("%.3g", std::abs(k) / 360 * 1e3) + " ms (" + format("%.2g", ph.back()) + " deg at " +
                    num(f.back()) + " Hz).");
    else
      out.push_back("In " + pretty(n) + " the phase error of the fundamental " + trend(f, ph, "deg") + ".");
  }
}

// Which part of the cycle: the residual of signal `name` split into offset, gain error, lag and the rest,
// each experiment weighted by its squared gap, and what stands out in words.
void cycle_findings(const std::vector<PreparedExperiment>& ex, const GapReport& gap,
                    const std::vector<std::vector<std::vector<double>>>& model, const std::vector<std::size_t>& order,
                    const std::string& name, std::vector<std::string>& out) {
  const std::string what = name == "x2_mm" ? "x2" : "the current";
  const std::string unit = name == "x2_mm" ? "mm" : "A";
  double off = 0, gain = 0, lag = 0, rest = 0, wsum = 0, rev = 0, mean_off = 0;
  std::vector<double> lags;
  for (std::size_t i : order) {
    const MeasuredSignal* s = ex[i].signal(name);
    const MeasuredSignal* x2 = ex[i].signal("x2_mm");
    if (!s || !x2) continue;
    const std::size_t c = static_cast<std::size_t>(s - ex[i].signals.data());
    const std::size_t cx = static_cast<std::size_t>(x2 - ex[i].signals.data());
    const ResidualShape r = residual_shape(ex[i], s->coef, model[i][c], &model[i][cx]);
    const double w = std::pow(gap.experiments[i].signal(name)->gap, 2);
    off += w * r.offset, gain += w * r.gain, lag += w * r.lag, rest += w * r.rest;
    rev += w * r.rest * r.reversal_ratio;
    mean_off += s->coef[0] - model[i][c][0];
    wsum += w;
    lags.push_back(r.lag_s);
  }
  if (!(wsum > 0)) return;
  rev = rest > 0 ? rev / rest : 0;  // the reversal ratio, weighted by each experiment's share of the rest
  off /= wsum, gain /= wsum, lag /= wsum, rest /= wsum;
  mean_off /= static_cast<double>(lags.size());
  auto pc = [](double x) { return format("%.0f", 100 * x) + " %"; };
  out.push_back("Over the cycle the residual of " + what + " is " + pc(off) + " offset, " + pc(gain) +
                " gain error, " + pc(lag) + " lag, " + pc(rest) + " other shape.");
  if (off > 0.5)
    out.push_back("An offset: the measured " + what + " sits " + format("%.3g", std::abs(mean_off)) + " " + unit +
                  " " + (mean_off < 0 ? "below" : "above") + " the model on average, at every frequency.");
  if (lag > 0.5) {
    double m = 0, sd = 0;
    for (double l : lags) m += l;
    m /= static_cast<double>(lags.size());
    for (double l : lags) sd += (l - m) * (l - m);
    sd = std::sqrt(sd / static_cast<double>(lags.size()));
    out.push_back(std::abs(sd) < 0.3 * std::abs(m)
                      ? "A constant lag: the measured " + what + " follows the model " +
                            format("%.3g", std::abs(m) * 1e3) + " ms " + (m > 0 ? "late" : "early") +
                            " at every frequency."
                      : "A lag of " + what + " that changes with frequency (" + format("%.3g", lags.front() * 1e3) +
                            " ms at the lowest, " + format("%.3g", lags.back() * 1e3) + " ms at the highest).");
  }
  if (gain > 0.5) out.push_back("A gain error: the residual of " + what + " is in phase with the signal itself.");
  if (rest > 0.3 && rev > 2)
    out.push_back("Locked to velocity reversals: the rest of the residual of " + what + " is " + format("%.1f", rev) +
                  " times larger where the shaft turns round (friction, sticking).");
}

}  // namespace

std::vector<std::string> localise(const std::vector<PreparedExperiment>& ex, const GapReport& gap,
                                  const std::vector<std::vector<std::vector<double>>>& model) {
  std::vector<std::string> out;
  const std::vector<std::string> disagree = disagreeing_signals(gap, out);
  if (disagree.empty()) {
    out.push_back("No signal departs from the model by more than its noise: nothing to localise.");
    return out;
  }
  const std::vector<std::size_t> order = periodic_by_frequency(ex);
  for (const auto& n : disagree) frequency_findings(ex, gap, order, n, out);
  // The displacement's residual over the cycle and, when it disagrees, the current's.
  for (const std::string name : {"x2_mm", "I_A"}) {
    if (std::find(disagree.begin(), disagree.end(), name) == disagree.end()) continue;
    cycle_findings(ex, gap, model, order, name, out);
  }
  return out;
}

}  // namespace diaphragm::diagnose
