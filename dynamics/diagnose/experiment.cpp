#include "dynamics/diagnose/experiment.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numbers>

#include "common/error.hpp"
#include "common/format.hpp"

namespace diaphragm::diagnose {

namespace {

constexpr double kPi = std::numbers::pi;

dynamics::Channel channel_of(const std::string& name) {
  if (name == "I_A") return dynamics::Channel::current;
  if (name == "x1_mm") return dynamics::Channel::x1;
  if (name == "F1_N") return dynamics::Channel::F1;
  if (name == "F2_N") return dynamics::Channel::F2;
  return dynamics::Channel::x2;
}

double rms_about_mean(const std::vector<double>& y, std::size_t a, std::size_t b) {
  double m = 0;
  for (std::size_t i = a; i < b; ++i) m += y[i];
  m /= static_cast<double>(b - a);
  double s = 0;
  for (std::size_t i = a; i < b; ++i) s += (y[i] - m) * (y[i] - m);
  return std::sqrt(s / static_cast<double>(b - a));
}

}  // namespace

std::vector<double> fourier_fit(const std::vector<double>& t, const std::vector<double>& y, double f, int H,
                                std::size_t first, std::size_t last) {
  return fourier_fits(t, {&y}, f, H, first, last).front();
}

std::vector<std::vector<double>> fourier_fits(const std::vector<double>& t,
                                              const std::vector<const std::vector<double>*>& ys, double f, int H,
                                              std::size_t first, std::size_t last) {
  const int n = 2 * H + 1;
  const Eigen::Index m = static_cast<Eigen::Index>(ys.size());
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n, n), r = Eigen::MatrixXd::Zero(n, m);
  Eigen::VectorXd phi(n), yi(m);
  const double w = 2 * kPi * f;
  for (std::size_t i = first; i < last; ++i) {
    phi(0) = 1;
    // cos(h w t), sin(h w t) by the angle-addition recurrence from h = 1.
    const double c1 = std::cos(w * t[i]), s1 = std::sin(w * t[i]);
    double c = c1, s = s1;
    for (int h = 1; h <= H; ++h) {
      phi(2 * h - 1) = c;
      phi(2 * h) = s;
      const double cn = c * c1 - s * s1;
      s = s * c1 + c * s1;
      c = cn;
    }
    A.selfadjointView<Eigen::Lower>().rankUpdate(phi);
    for (Eigen::Index k = 0; k < m; ++k) yi(k) = (*ys[static_cast<std::size_t>(k)])[i];
    r.noalias() += phi * yi.transpose();
  }
  A = A.selfadjointView<Eigen::Lower>();
  const Eigen::MatrixXd x = A.ldlt().solve(r);
  std::vector<std::vector<double>> out;
  for (Eigen::Index k = 0; k < m; ++k) out.emplace_back(x.col(k).data(), x.col(k).data() + n);
  return out;
}

double fourier_value(const std::vector<double>& coef, double f, double t) {
  double v = coef[0];
  const int H = static_cast<int>(coef.size() - 1) / 2;
  const double w = 2 * kPi * f;
  for (int h = 1; h <= H; ++h) v += coef[2 * h - 1] * std::cos(h * w * t) + coef[2 * h] * std::sin(h * w * t);
  return v;
}

std::vector<double> PreparedExperiment::coefficients(const std::vector<double>& samples) const {
  if (!periodic) return samples;
  const int M = points_per_period, K = periods, H = harmonics;
  std::vector<double> s(static_cast<std::size_t>(M), 0.0), c(static_cast<std::size_t>(2 * H + 1), 0.0);
  for (int k = 0; k < K; ++k)
    for (int j = 0; j < M; ++j) s[j] += samples[static_cast<std::size_t>(k * M + j)] / K;
  for (int j = 0; j < M; ++j) c[0] += s[j] / M;
  for (int h = 1; h <= H; ++h)
    for (int j = 0; j < M; ++j) {
      const double a = 2 * kPi * h * j / M;
      c[2 * h - 1] += 2.0 / M * s[j] * std::cos(a);
      c[2 * h] += 2.0 / M * s[j] * std::sin(a);
    }
  return c;
}

double PreparedExperiment::value(const std::vector<double>& coef, double t) const {
  if (periodic) return fourier_value(coef, f, t);
  if (t <= model_times.front()) return coef.front();
  if (t >= model_times.back()) return coef.back();
  const auto it = std::upper_bound(model_times.begin(), model_times.end(), t);
  const std::size_t i = static_cast<std::size_t>(it - model_times.begin());
  const double w = (t - model_times[i - 1]) / (model_times[i] - model_times[i - 1]);
  return coef[i - 1] + w * (coef[i] - coef[i - 1]);
}

const MeasuredSignal* PreparedExperiment::signal(const std::string& name) const {
  for (const auto& s : signals)
    if (s.name == name) return &s;
  return nullptr;
}

namespace {

// A signal's description over the window: its channel, whether it is fitted, its samples and RMS.
MeasuredSignal signal_base(const PreparedExperiment& p, const PrepareOptions& o, const std::string& name,
                           const std::vector<double>& y) {
  MeasuredSignal m;
  m.name = name;
  m.channel = channel_of(name);
  m.fitted = std::find(o.fit_signals.begin(), o.fit_signals.end(), name) != o.fit_signals.end();
  m.samples = static_cast<long>(p.last - p.first);
  m.rms = rms_about_mean(y, p.first, p.last);
  return m;
}

// A periodic experiment's window: the whole periods compared, its raw samples, the harmonics, the model's times.
void place_periodic_window(PreparedExperiment& p, const Experiment& e, const PrepareOptions& o) {
  const std::vector<double>& t = e.t;
  p.f = e.frequency_hz;
  p.T = 1 / p.f;
  const int P = static_cast<int>(std::floor(t.back() / p.T + 1e-6));
  if (P < 2)
    throw ConfigError(e.file + ": " + num(t.back(), 6) + " s of data at " + num(p.f) +
                      " Hz: at least two whole periods are needed (one to settle, one to compare)");
  int S = std::max(1, static_cast<int>(std::ceil(o.settle_s * p.f - 1e-9)));
  S = std::min(S, P - 1);
  // The K whole periods right after the settling time: a long record costs no longer simulations.
  p.periods = std::min(P - S, o.max_periods);
  p.window_start = S * p.T;
  p.window_end = (S + p.periods) * p.T;
  p.first = static_cast<std::size_t>(std::lower_bound(t.begin(), t.end(), p.window_start - 1e-9 * p.T) - t.begin());
  p.last = static_cast<std::size_t>(std::lower_bound(t.begin(), t.end(), p.window_end - 1e-9 * p.T) - t.begin());
  const double per_period = static_cast<double>(p.last - p.first) / p.periods;
  p.harmonics = std::min(o.max_harmonics, static_cast<int>((per_period - 1) / 4));
  if (p.harmonics < 1)
    throw ConfigError(e.file + ": " + num(per_period, 3) + " samples per period at " + num(p.f) +
                      " Hz: at least 5 are needed");
  p.points_per_period = 4 * (p.harmonics + 1);
  for (int k = 0; k < p.periods; ++k)
    for (int j = 0; j < p.points_per_period; ++j)
      p.model_times.push_back(p.window_start + (k + static_cast<double>(j) / p.points_per_period) * p.T);
}

// A periodic experiment's signals as Fourier coefficients over the window, with their noise and weights.
void fit_periodic_signals(PreparedExperiment& p, const Experiment& e, const PrepareOptions& o) {
  const std::vector<double>& t = e.t;
  std::vector<const std::vector<double>*> ys;
  std::vector<std::string> names;
  for (const auto& name : signal_names())
    if (auto it = e.signals.find(name); it != e.signals.end()) ys.push_back(&it->second), names.push_back(name);
  const std::vector<std::vector<double>> fits = fourier_fits(t, ys, p.f, p.harmonics, p.first, p.last);
  for (std::size_t q = 0; q < ys.size(); ++q) {
    auto it = e.signals.find(names[q]);
    MeasuredSignal m = signal_base(p, o, names[q], it->second);
    m.coef = fits[q];
    double ss = 0;
    for (std::size_t i = p.first; i < p.last; ++i) {
      const double r = it->second[i] - fourier_value(m.coef, p.f, t[i]);
      ss += r * r;
    }
    m.residual_ms = ss / static_cast<double>(m.samples);
    m.sigma = std::sqrt(ss / std::max<double>(1.0, static_cast<double>(m.samples - (2 * p.harmonics + 1))));
    m.sigma_used = std::max(m.sigma, o.noise_floor_rel * m.rms);
    if (!(m.sigma_used > 0)) m.sigma_used = 1e-12;
    const double w0 = std::sqrt(static_cast<double>(m.samples)) / m.sigma_used;
    m.weight.assign(m.coef.size(), w0 / std::sqrt(2.0));
    m.weight[0] = w0;
    p.signals.push_back(std::move(m));
  }
}

// A periodic experiment's drive: 5 harmonics over the whole record from t = 0 (sample `start`), or the
// samples themselves when those do not describe it.
void fit_periodic_drive(PreparedExperiment& p, const Experiment& e, std::size_t start) {
  const std::vector<double>& t = e.t;
  const std::size_t n = t.size();
  const int HU = std::min(5, p.harmonics);
  const std::vector<double> u = fourier_fit(t, e.U, p.f, HU, start, n);
  double ss = 0;
  for (std::size_t i = start; i < n; ++i) ss += std::pow(e.U[i] - fourier_value(u, p.f, t[i]), 2);
  const double resid = std::sqrt(ss / static_cast<double>(n - start)), urms = rms_about_mean(e.U, start, n);
  if (resid <= 0.05 * urms) {
    std::vector<double> a, b;
    for (int h = 1; h <= HU; ++h) a.push_back(u[2 * h - 1]), b.push_back(u[2 * h]);
    p.drive = std::make_shared<dynamics::FourierInput>(p.f, u[0], a, b);
    p.drive_note = "drive fitted by " + std::to_string(HU) + " harmonics of " + num(p.f) + " Hz (residual " +
                   format("%.2f", 100 * resid / std::max(urms, 1e-300)) + " % of its RMS)";
  } else {
    p.drive = std::make_shared<dynamics::SeriesInput>(std::vector<double>(t.begin() + start, t.end()),
                                                      std::vector<double>(e.U.begin() + start, e.U.end()), e.file);
    p.drive_note = "drive used as measured: it is not periodic at " + num(p.f) + " Hz (residual " +
                   format("%.1f", 100 * resid / std::max(urms, 1e-300)) + " % of its RMS)";
  }
}

// A transient's window: the whole record from sample `start` on, in at most 400 bins; returns the bins' edges.
std::vector<std::size_t> place_transient_window(PreparedExperiment& p, const Experiment& e, std::size_t start) {
  const std::vector<double>& t = e.t;
  p.first = start;
  p.last = t.size();
  if (p.last - p.first < 8) throw ConfigError(e.file + ": fewer than 8 samples from t = 0 on");
  p.window_start = t[p.first];
  p.window_end = t[p.last - 1];
  const std::size_t N = p.last - p.first, B = std::min<std::size_t>(N, 400);
  std::vector<std::size_t> edges;
  for (std::size_t b = 0; b <= B; ++b) edges.push_back(p.first + b * N / B);
  for (std::size_t b = 0; b < B; ++b) {
    double tm = 0;
    for (std::size_t i = edges[b]; i < edges[b + 1]; ++i) tm += t[i];
    p.model_times.push_back(tm / static_cast<double>(edges[b + 1] - edges[b]));
  }
  return edges;
}

// A transient's signals as bin means, with their noise (from second differences) and weights.
void bin_transient_signals(PreparedExperiment& p, const Experiment& e, const PrepareOptions& o,
                           const std::vector<std::size_t>& edges) {
  const std::size_t N = p.last - p.first, B = edges.size() - 1;
  for (const auto& name : signal_names()) {
    auto it = e.signals.find(name);
    if (it == e.signals.end()) continue;
    const std::vector<double>& y = it->second;
    MeasuredSignal m = signal_base(p, o, name, y);
    double d2 = 0;
    for (std::size_t i = p.first + 1; i + 1 < p.last; ++i) d2 += std::pow(y[i + 1] - 2 * y[i] + y[i - 1], 2);
    m.sigma = std::sqrt(d2 / (6.0 * static_cast<double>(N - 2)));
    m.sigma_used = std::max(m.sigma, o.noise_floor_rel * m.rms);
    if (!(m.sigma_used > 0)) m.sigma_used = 1e-12;
    for (std::size_t b = 0; b < B; ++b) {
      double s = 0;
      for (std::size_t i = edges[b]; i < edges[b + 1]; ++i) s += y[i];
      const double cnt = static_cast<double>(edges[b + 1] - edges[b]);
      m.coef.push_back(s / cnt);
      m.weight.push_back(std::sqrt(cnt) / m.sigma_used);
    }
    p.signals.push_back(std::move(m));
  }
}

// A transient's drive as measured from sample `start` on, averaged over groups of samples down to at most 4000
// points (at 10 kHz over a second: 0.25 ms, near the coil's L/R): its noise would otherwise hold the integrator
// to the sampling rate.
void average_transient_drive(PreparedExperiment& p, const Experiment& e, std::size_t start) {
  const std::vector<double>& t = e.t;
  const std::size_t n = t.size();
  const std::size_t M = n - start, G = std::max<std::size_t>(1, (M + 3999) / 4000);
  std::vector<double> tu, uu;
  for (std::size_t i = start; i < n; i += G) {
    const std::size_t j = std::min(n, i + G);
    double tm = 0, um = 0;
    for (std::size_t k = i; k < j; ++k) tm += t[k], um += e.U[k];
    tu.push_back(G == 1 ? t[i] : tm / static_cast<double>(j - i));
    uu.push_back(um / static_cast<double>(j - i));
  }
  p.drive = std::make_shared<dynamics::SeriesInput>(tu, uu, e.file);
  p.drive_note = "drive as measured" + (G > 1 ? ", averaged over " + std::to_string(G) + " samples" : std::string()) +
                 " (no frequency: compared as a transient)";
}

}  // namespace

PreparedExperiment prepare(const Experiment& e, const PrepareOptions& o) {
  PreparedExperiment p;
  p.data = &e;
  p.periodic = e.periodic();
  const std::vector<double>& t = e.t;
  // Samples before the drive starts (t < 0) are not compared.
  const std::size_t start = static_cast<std::size_t>(std::lower_bound(t.begin(), t.end(), 0.0) - t.begin());
  if (p.periodic) {
    place_periodic_window(p, e, o);
    fit_periodic_signals(p, e, o);
    fit_periodic_drive(p, e, start);
    return p;
  }
  // A transient: the whole record, in bins.
  const std::vector<std::size_t> edges = place_transient_window(p, e, start);
  bin_transient_signals(p, e, o, edges);
  average_transient_drive(p, e, start);
  return p;
}

}  // namespace diaphragm::diagnose
