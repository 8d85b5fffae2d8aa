// The simulated frequency response: against the analytic transfer function with friction off, its
// independence from the integrator's tolerances, the two phase definitions, determinism.
#include "dynamics/frequency_response.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "common/error.hpp"
#include "dynamics/amplifier_model.hpp"
#include "dynamics/effects.hpp"
#include "dynamics/linear_model.hpp"

using namespace diaphragm;
using namespace diaphragm::dynamics;

namespace {
constexpr double kPi = std::numbers::pi;
const ParameterSet kParams = paper_parameters();
}  // namespace

TEST(FitFundamental, RecoversASinusoidOverWholePeriods) {
  const double w = 2 * kPi * 3.0;
  std::vector<double> t, y;
  for (int i = 0; i < 200; ++i) {  // two periods, 100 samples each
    t.push_back(i / 300.0);
    // A third harmonic is orthogonal to the fundamental on whole periods: it must not leak.
    y.push_back(0.4 + 1.5 * std::cos(w * t.back()) - 0.7 * std::sin(w * t.back()) + 0.3 * std::sin(3 * w * t.back()));
  }
  const Fundamental F = fit_fundamental(t, y, w);
  // Rounding only: 1e-12.
  EXPECT_NEAR(F.mean, 0.4, 1e-12);
  EXPECT_NEAR(F.a, 1.5, 1e-12);
  EXPECT_NEAR(F.b, -0.7, 1e-12);
}

// Required: friction off, the simulated steady-state amplitude and phase equal the analytic transfer function of
// the reduced one-DOF model within 0.1 % and 0.1 deg at every frequency. Achieved: ~1e-7 and ~1e-5 deg (the
// integrator's rtol 1e-8 and the steady-state tolerance 1e-6 bound the error), so a regression shows long
// before the required tolerance is reached; we assert 1e-5 and 1e-3 deg, well inside it.
TEST(FrequencyResponse, FrictionOffMatchesTheAnalyticTransferFunction) {
  const DynamicModel m = make_amplifier_model(kParams, {.friction = false});
  const LinearAnalysis lin = reduced_transfer_function(kParams);
  FrequencySweepOptions sweep;
  const BodeResult r = frequency_sweep(m, sweep, {});
  ASSERT_EQ(r.points.size(), 9u);
  for (const SinePoint& p : r.points) {
    ASSERT_TRUE(p.steady) << p.frequency_hz;
    const double g = std::abs(lin.response(p.frequency_hz)), ph = lin.phase_deg(p.frequency_hz);
    EXPECT_NEAR(p.gain_mm_per_v / g - 1, 0, 1e-5) << p.frequency_hz << " Hz";
    EXPECT_NEAR(p.amplitude_x2_mm / (g * 2.0) - 1, 0, 1e-5) << p.frequency_hz << " Hz";
    EXPECT_NEAR(p.phase_deg, ph, 1e-3) << p.frequency_hz << " Hz";
    // A linear response is a pure sinusoid: both phase definitions agree (Hermite crossing: 1e-3 deg).
    EXPECT_NEAR(p.phase_crossing_deg, p.phase_deg, 1e-3) << p.frequency_hz << " Hz";
    // Mean = the static response to the 1 V offset.
    EXPECT_NEAR(p.mean_x2_mm, lin.dc_gain_mm_per_v * 1.0, 1e-6);
    EXPECT_NEAR(p.magnitude_db, lin.magnitude_db(p.frequency_hz, 0.1), 1e-4);
  }
  EXPECT_EQ(r.points.front().magnitude_db, 0.0);
}

// Required: halving the integrator's tolerances changes the Bode result by less than 0.01 dB. The paper model
// with friction (the stiff case); phases too (0.01 deg). Also CVODE restarted at every friction kink gives the
// same result: root-finding is not needed for accuracy (static_friction.hpp).
TEST(FrequencyResponse, ToleranceStudy) {
  const DynamicModel m = make_amplifier_model(kParams);
  FrequencySweepOptions sweep;
  IntegratorOptions base, half, roots;
  half.rtol = base.rtol / 2;
  half.atol = base.atol / 2;
  roots.kink_roots = true;
  const BodeResult a = frequency_sweep(m, sweep, base), b = frequency_sweep(m, sweep, half),
                   c = frequency_sweep(m, sweep, roots);
  EXPECT_GT(c.stats.kinks, 0);
  for (std::size_t k = 0; k < a.points.size(); ++k) {
    const auto &p = a.points[k], &q = b.points[k], &s = c.points[k];
    EXPECT_LT(std::abs(p.magnitude_db - q.magnitude_db), 0.01) << p.frequency_hz;
    EXPECT_LT(std::abs(p.phase_deg - q.phase_deg), 0.01) << p.frequency_hz;
    EXPECT_LT(std::abs(p.phase_crossing_deg - q.phase_crossing_deg), 0.01) << p.frequency_hz;
    EXPECT_LT(std::abs(p.magnitude_db - s.magnitude_db), 0.01) << p.frequency_hz;
    EXPECT_LT(std::abs(p.phase_deg - s.phase_deg), 0.01) << p.frequency_hz;
    // Reference magnitude (0.1 Hz) too, relative.
    EXPECT_LT(std::abs(a.reference.gain_mm_per_v / b.reference.gain_mm_per_v - 1), 1e-4);
  }
}

TEST(FrequencyResponse, SteadyStateIsDetectedNotAssumed) {
  const DynamicModel m = make_amplifier_model(kParams);
  SteadyStateOptions st;
  st.min_periods = 2;
  const SinePoint loose = sine_steady_state(m, SineInput(1, 2, 10), {}, st);
  st.tolerance = 1e-9;
  const SinePoint tight = sine_steady_state(m, SineInput(1, 2, 10), {}, st);
  EXPECT_TRUE(loose.steady);
  EXPECT_TRUE(tight.steady);
  EXPECT_LT(loose.steady_change, 1e-6);
  EXPECT_LT(tight.steady_change, 1e-9);
  EXPECT_GT(tight.periods, loose.periods);  // a tighter tolerance takes more periods: it is measured
  // Not reached: reported, not hidden.
  st.tolerance = 1e-12;
  st.max_periods = 2;
  EXPECT_FALSE(sine_steady_state(m, SineInput(1, 2, 10), {}, st).steady);
}

// With friction the two phase definitions differ by degrees at 0.1 Hz (required); at 10 Hz much less.
TEST(FrequencyResponse, PhaseDefinitionsDifferWithFriction) {
  const DynamicModel m = make_amplifier_model(kParams);
  FrequencySweepOptions sweep;
  sweep.frequencies = {0.1, 10};
  const BodeResult r = frequency_sweep(m, sweep, {});
  EXPECT_GT(std::abs(r.points[0].phase_deg - r.points[0].phase_crossing_deg), 2.0);
  EXPECT_LT(std::abs(r.points[1].phase_deg - r.points[1].phase_crossing_deg), 0.5);
}

TEST(FrequencyResponse, Deterministic) {
  const DynamicModel m = make_amplifier_model(kParams);
  FrequencySweepOptions sweep;
  sweep.frequencies = {0.3, 7};
  const BodeResult a = frequency_sweep(m, sweep, {}), b = frequency_sweep(m, sweep, {});
  for (std::size_t k = 0; k < a.points.size(); ++k) {
    EXPECT_EQ(a.points[k].magnitude_db, b.points[k].magnitude_db);  // bitwise
    EXPECT_EQ(a.points[k].phase_deg, b.points[k].phase_deg);
    EXPECT_EQ(a.points[k].stats.steps, b.points[k].stats.steps);
  }
}

TEST(FrequencyResponse, ReferenceOutsideTheListIsRunSeparately) {
  const DynamicModel m = make_amplifier_model(kParams);
  FrequencySweepOptions sweep;
  sweep.frequencies = {1, 10};
  const BodeResult r = frequency_sweep(m, sweep, {});
  EXPECT_DOUBLE_EQ(r.reference.frequency_hz, 0.1);
  EXPECT_NEAR(r.points[0].magnitude_db, -1.536, 0.01);  // the 1 Hz value of the 9-frequency sweep
}

// Required: a frequency <= 0 is a clear error naming the key.
TEST(FrequencyResponse, BadFrequenciesAreNamed) {
  const DynamicModel m = make_amplifier_model(kParams);
  FrequencySweepOptions sweep;
  sweep.frequencies = {0.1, 0.0};
  try {
    frequency_sweep(m, sweep, {});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.key(), "frequencies");
    EXPECT_NE(std::string(e.what()).find("element 1 must be > 0 Hz"), std::string::npos) << e.what();
  }
  sweep.frequencies = {1, 1};
  EXPECT_THROW(frequency_sweep(m, sweep, {}), InputError);
  try {
    SineInput(1, 2, -3);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.key(), "frequency");
  }
}
