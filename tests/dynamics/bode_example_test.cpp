// The shipped example (examples/table6_params.json, ks = 2000 N s/m) reproduces the paper's Simulink
// endpoints (Yang et al. 2025, Section 3.3: 0 to -8.24 dB, -21.6 to -80.28 deg over 0.1-10 Hz), and the
// reasons why: the 0.1 Hz value is the mean-level crossing lag of a friction-limited response, the 10 Hz
// magnitude fixes ks.
#include <gtest/gtest.h>

#include "dynamics/amplifier_model.hpp"
#include "dynamics/effects.hpp"
#include "dynamics/frequency_response.hpp"
#include "dynamics/parameter_file.hpp"

using namespace diaphragm::dynamics;

namespace {
BodeResult endpoints(double ks) {
  FrequencySweepOptions sweep;
  sweep.frequencies = {0.1, 10};
  ParameterSet p = paper_parameters();
  p.set("ks", ks);
  return frequency_sweep(make_amplifier_model(p), sweep, {});
}
}  // namespace

TEST(BodeExample, ShippedKsReproducesThePapersEndpoints) {
  const ParameterSet p = read_parameter_file(std::string(DIAPHRAGM_SOURCE_DIR) + "/examples/table6_params.json");
  const BodeResult r = endpoints(p.get("ks"));
  // Values as computed (-21.602 deg, -8.2357 dB, -80.62 deg); tolerances: the paper's rounding (0.01) plus
  // what 1 % in ks moves (0.004 dB); the 10 Hz phase is 0.35 deg off the paper's for any ks (see below).
  EXPECT_NEAR(r.points[0].phase_crossing_deg, -21.6, 0.02);
  EXPECT_NEAR(r.points[1].magnitude_db, -8.24, 0.02);
  EXPECT_NEAR(r.points[1].phase_deg, -80.28, 0.5);
  EXPECT_NEAR(r.points[1].phase_crossing_deg, -80.28, 0.5);
}

// Sensitivity: the 0.1 Hz crossing phase does not depend on ks once friction saturates (ks >~ 1400 N s/m:
// Coulomb friction sets the lag, asin((Ff2 + Ff1/kp2) / (2 V Kf / (R kp2))) plus a small viscous lag), the
// fundamental's phase does; the 10 Hz magnitude falls monotonically with ks; the 10 Hz phase hardly moves.
TEST(BodeExample, KsSensitivity) {
  const BodeResult a = endpoints(1500), b = endpoints(2000), c = endpoints(3000);
  EXPECT_NEAR(a.points[0].phase_crossing_deg, b.points[0].phase_crossing_deg, 0.01);
  EXPECT_NEAR(c.points[0].phase_crossing_deg, b.points[0].phase_crossing_deg, 0.01);
  EXPECT_GT(a.points[0].phase_deg - c.points[0].phase_deg, 1.0);
  EXPECT_LT(a.points[1].magnitude_db, b.points[1].magnitude_db);
  EXPECT_LT(b.points[1].magnitude_db, c.points[1].magnitude_db);
  EXPECT_LT(std::abs(a.points[1].phase_deg - c.points[1].phase_deg), 0.2);
}
