#include "tests/diagnose/generator.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <sstream>
#include <stdexcept>

#include "common/format.hpp"
#include "dynamics/amplifier_model.hpp"
#include "dynamics/excitation.hpp"
#include "dynamics/ode_integrator.hpp"

namespace diaphragm::testing {

namespace {
namespace fs = std::filesystem;

double rms(const std::vector<double>& y) {
  double m = 0, s = 0;
  for (double v : y) m += v;
  m /= static_cast<double>(y.size());
  for (double v : y) s += (v - m) * (v - m);
  return std::sqrt(s / static_cast<double>(y.size()));
}
}  // namespace

std::vector<double> write_dataset(const std::string& dir, const DatasetSpec& spec) {
  fs::create_directories(dir);
  const dynamics::DynamicModel model = dynamics::make_amplifier_model(spec.truth);
  const double delay = model.sensor_delay();
  if (!model.sensors().channel.empty())
    throw std::logic_error("write_dataset: give per-channel sensor errors in DatasetSpec, not in the truth");
  auto sensor = [&](const char* name, std::vector<double> y) {
    const double g = spec.gain.count(name) ? spec.gain.at(name) : 0.0;
    const double o = spec.offset.count(name) ? spec.offset.at(name) : 0.0;
    for (double& v : y) v = (1 + g) * v + o;
    return y;
  };
  dynamics::IntegratorOptions tight;
  tight.rtol = 1e-9;
  tight.atol = 1e-11;
  std::mt19937_64 rng(spec.seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::string toml;
  if (!spec.comment.empty()) {
    std::istringstream in(spec.comment);
    for (std::string line; std::getline(in, line);) toml += "# " + line + "\n";
  }
  toml += "name = \"" + spec.name + "\"\n";
  std::vector<double> sigmas;
  for (double f : spec.frequencies) {
    const double T = 1 / f;
    const int settle = std::max(1, static_cast<int>(std::ceil(spec.settle_s * f - 1e-9)));
    const double rate = std::min(spec.samples_per_period * f, spec.max_rate_hz);
    const double t_end = (settle + spec.periods) * T;
    const long n = static_cast<long>(std::floor(t_end * rate + 1e-9));
    std::vector<double> t(static_cast<std::size_t>(n) + 1);
    for (long i = 0; i <= n; ++i) t[static_cast<std::size_t>(i)] = static_cast<double>(i) / rate;
    const dynamics::SineInput drive(spec.offset_v, spec.amplitude_v, f);
    // States at t (current), at t - delay (x1) and at t - delay - x2_delay (x2), in time order.
    std::vector<std::pair<double, std::size_t>> when;  // (time, index * 3 + channel)
    for (std::size_t i = 0; i < t.size(); ++i) {
      when.emplace_back(t[i], 3 * i);
      when.emplace_back(std::max(0.0, t[i] - delay), 3 * i + 1);
      when.emplace_back(std::max(0.0, t[i] - delay - spec.x2_delay_s), 3 * i + 2);
    }
    std::stable_sort(when.begin(), when.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    std::vector<double> I(t.size()), x1(t.size()), x2(t.size());
    dynamics::OdeIntegrator ode(model, drive, tight, 0.0, model.rest_state());
    for (const auto& [tt, k] : when) {
      if (tt > ode.t()) ode.advance(tt);
      const double* y = ode.state().data();
      const std::size_t i = k / 3;
      if (k % 3 == 0) I[i] = y[0];
      else if (k % 3 == 1) x1[i] = model.position(y, 0);
      else x2[i] = model.position(y, 1);
    }
    std::vector<double> U(t.size());
    for (std::size_t i = 0; i < t.size(); ++i) U[i] = drive.voltage(t[i]);
    auto noisy = [&](std::vector<double> y, double rel) {
      const double s = rel * rms(y);
      for (double& v : y) v += s * normal(rng);
      return std::make_pair(y, s);
    };
    const auto [Un, sU] = noisy(U, 0.2 * spec.noise);
    const auto [In, sI] = noisy(sensor("I_A", I), spec.noise);
    const auto [x1n, s1] = noisy(sensor("x1_mm", x1), spec.noise);
    const auto [x2n, s2] = noisy(sensor("x2_mm", x2), spec.noise);
    (void)sU, (void)sI, (void)s1;
    sigmas.push_back(s2);
    const std::string id = "sine_" + num(f) + "Hz";
    std::string csv = "t_s,U_V";
    const bool hasI = std::count(spec.signals.begin(), spec.signals.end(), "I_A") > 0;
    const bool has1 = std::count(spec.signals.begin(), spec.signals.end(), "x1_mm") > 0;
    if (hasI) csv += ",I_A";
    if (has1) csv += ",x1_mm";
    csv += ",x2_mm\n";
    for (std::size_t i = 0; i < t.size(); ++i) {
      csv += format("%.9g,%.9g", t[i], Un[i] + 0.0);
      if (hasI) csv += format(",%.9g", In[i] + 0.0);
      if (has1) csv += format(",%.9g", x1n[i] + 0.0);
      csv += format(",%.9g\n", x2n[i] + 0.0);
    }
    std::ofstream(fs::path(dir) / (id + ".csv"), std::ios::binary) << csv;
    toml += "\n[[experiment]]\nid = \"" + id + "\"\nkind = \"dynamic\"\nfile = \"" + id +
            ".csv\"\nfrequency_hz = " + num(f, 12) + "\namplitude_v = " + num(spec.amplitude_v) +
            "\noffset_v = " + num(spec.offset_v) + "\n";
  }
  std::ofstream(fs::path(dir) / "dataset.toml", std::ios::binary) << toml;
  return sigmas;
}

}  // namespace diaphragm::testing
