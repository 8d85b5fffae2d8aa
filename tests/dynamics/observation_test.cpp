// Forward sensitivities (CVODES, ode_integrator.hpp) through observe(): the derivative of every channel with
// respect to a parameter equals the central difference of two whole runs at tight tolerances.
#include "dynamics/observation.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "dynamics/effects.hpp"

using namespace diaphragm;
using namespace diaphragm::dynamics;

namespace {

ObservationRequest request(std::vector<std::string> wrt, std::vector<double> scale) {
  ObservationRequest r;
  // The channels a calibration fits. (The liquid's force with a compliant chamber is (x1 - kp1 x2) / Cf, a
  // small difference of large numbers: differences of whole runs are too noisy to check it this way.)
  r.channels = {Channel::current, Channel::x1, Channel::x2};
  for (int i = 0; i <= 40; ++i) r.times.push_back(0.6 + i * 0.01);  // 3 Hz: two periods after 0.6 s of settling
  r.wrt = std::move(wrt);
  r.scale = std::move(scale);
  return r;
}

IntegratorOptions tight() {
  IntegratorOptions o;
  o.rtol = 1e-10;
  o.atol = 1e-12;
  return o;
}

// d channel / d z by central differences of two runs (theta +- h scale).
std::vector<std::vector<double>> by_differences(const ParameterSet& p, const std::string& name, double scale,
                                                const Excitation& in, const ObservationRequest& r, double h) {
  ParameterSet up = p, down = p;
  up.set(name, p.get(name) + h * scale);
  down.set(name, p.get(name) - h * scale);
  ObservationRequest plain = r;
  plain.wrt.clear(), plain.scale.clear();
  const Observation a = observe(up, {}, in, tight(), plain), b = observe(down, {}, in, tight(), plain);
  std::vector<std::vector<double>> d(a.value.size(), std::vector<double>(a.value[0].size()));
  for (std::size_t c = 0; c < d.size(); ++c)
    for (std::size_t j = 0; j < d[c].size(); ++j) d[c][j] = (a.value[c][j] - b.value[c][j]) / (2 * h);
  return d;
}

}  // namespace

// Paper parameters, an offset parameter (x0 moves the rest state: non-zero initial sensitivities), the
// chamber's compliance (two coordinates), the sensor delay (an observation-time derivative) and a friction
// level at its bound 0 (one-sided). Tolerance: 2e-4 of the largest derivative of the channel, above the
// errors of both (runs differenced with h = 1e-4: truncation ~1e-8 relative, integration 1e-10 / h ~ 1e-6;
// sensitivities under the error test at rtol 1e-8) and far below the size of a wrong derivative.
TEST(Observation, SensitivitiesMatchDifferencesOfWholeRuns) {
  ParameterSet p = paper_parameters();
  for (const char* id : {"initial_volume", "fluid_compliance", "sensor_delay", "coulomb_friction"})
    p = with_effect(p, id);
  p.set("x0", 0.2);
  p.set("Cf", 0.01);
  p.set("Td", 0.002);
  const SineInput in(1, 2, 3.0);
  const std::vector<std::string> names = {"Kf", "kp1", "Ff1", "x0", "Cf", "Td", "Fc", "ks"};
  const std::vector<double> scales = {2.455, 0.43, 0.25, 0.1, 0.003, 0.001, 0.5, 200};
  ObservationRequest r = request(names, scales);
  r.error_control = true;
  // The sensitivities' right-hand sides are difference quotients (rounding ~1e-10 relative): an error test on
  // them asks for no more than 1e-8.
  IntegratorOptions sens;
  sens.rtol = 1e-8;
  sens.atol = 1e-10;
  const Observation o = observe(p, {}, in, sens, r);
  ASSERT_EQ(o.d.size(), names.size());
  EXPECT_GT(o.stats.sensitivity_rhs_evaluations, 0);
  for (std::size_t k = 0; k < names.size(); ++k) {
    // Fc sits at its bound 0: the comparison uses a one-sided difference there too.
    const auto fd = names[k] == "Fc" ? [&] {
      ParameterSet up = p;
      up.set("Fc", 1e-4 * scales[k]);
      ObservationRequest plain = r;
      plain.wrt.clear(), plain.scale.clear();
      const Observation a = observe(up, {}, in, tight(), plain), b = observe(p, {}, in, tight(), plain);
      std::vector<std::vector<double>> d(a.value.size(), std::vector<double>(a.value[0].size()));
      for (std::size_t c = 0; c < d.size(); ++c)
        for (std::size_t j = 0; j < d[c].size(); ++j) d[c][j] = (a.value[c][j] - b.value[c][j]) / 1e-4;
      return d;
    }()
                                     : by_differences(p, names[k], scales[k], in, r, 1e-4);
    for (std::size_t c = 0; c < r.channels.size(); ++c) {
      double big = 0, unit = 0;
      for (double v : fd[c]) big = std::max(big, std::abs(v));
      for (double v : o.value[c]) unit = std::max(unit, std::abs(v));
      // Plus 1e-6 of the channel's size: the integrators' level.
      for (std::size_t j = 0; j < fd[c].size(); ++j)
        EXPECT_NEAR(o.d[k][c][j], fd[c][j], 2e-4 * big + 1e-6 * unit)
            << names[k] << " " << channel_name(r.channels[c]) << " t " << r.times[j];
    }
  }
}

// Values are those of an ordinary run; the sensor delay shifts the displacement channels only.
TEST(Observation, DelayShiftsTheDisplacementsOnly) {
  const SineInput in(1, 2, 5.0);
  ParameterSet p = with_effect(paper_parameters(), "sensor_delay");
  ObservationRequest r = request({}, {});
  const Observation a = observe(p, {}, in, {}, r);
  p.set("Td", 0.01);
  for (double& t : r.times) t += 0.01;
  const Observation b = observe(p, {}, in, {}, r);
  for (std::size_t j = 0; j < r.times.size(); ++j) {
    EXPECT_NEAR(b.value[2][j], a.value[2][j], 1e-7);  // x2(t + 0.01 - 0.01) = x2(t)
    EXPECT_NEAR(b.value[1][j], a.value[1][j], 1e-7);
  }
  EXPECT_GT(std::abs(b.value[0][5] - a.value[0][5]), 1e-3);  // the current is not delayed
}
