// The static model's parts against closed forms: the moduli's scaling of a response, Boyle's air in the
// chamber (its volume, compliance and energy), the measured force's band and the loop's width.
#include "calib/static_model.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace diaphragm;
using namespace diaphragm::calib;

// Every modulus times s: a linear diaphragm F = k x + A p, V = A x - c p becomes k s, A, c / s (the area is
// geometry). Exact for LinearResponse, to round-off.
TEST(StaticModel, ScaledModuliScaleStiffnessAndComplianceExactly) {
  const LinearResponse base(2.2, 130.5, 340.0), stiffer(2.2 * 1.3, 130.5, 340.0 / 1.3);
  const ScaledResponse scaled(base, 1.3);
  for (double x : {-1.0, 0.5, 4.0})
    for (double p : {-0.02, 0.0, 0.1, 0.3}) {
      const auto a = scaled.at(x, p), b = stiffer.at(x, p);
      ASSERT_TRUE(a && b);
      EXPECT_NEAR(a->F, b->F, 1e-12 * (1 + std::abs(b->F)));
      EXPECT_NEAR(a->V, b->V, 1e-12 * (1 + std::abs(b->V)));
      EXPECT_NEAR(a->F_x, b->F_x, 1e-12);
      EXPECT_NEAR(a->F_p, b->F_p, 1e-10);
      EXPECT_NEAR(a->V_p, b->V_p, 1e-10);
    }
}

// Boyle (isothermal): V_air p_atm = V (p_atm + p), so the freed volume is V_air p / (p_atm + p); its
// derivative by central differences (error ~h^2: 1e-9 relative at h = 1e-5 MPa); the energy is the integral
// of p dV (Simpson, 400 panels: 1e-10 relative).
TEST(StaticModel, TrappedAirFollowsBoyle) {
  Chamber c;
  c.extra_compliance_mm3_per_MPa = 500;
  c.air_volume_mm3 = 400;
  const double pa = Chamber::kAtmosphere_MPa;
  for (double p : {-0.05, 0.0, 0.1, 0.4}) {
    EXPECT_NEAR(c.taken_mm3(p), 500 * p + 400 * p / (pa + p), 1e-9);
    const double h = 1e-5;
    EXPECT_NEAR(c.taken_per_MPa(p), (c.taken_mm3(p + h) - c.taken_mm3(p - h)) / (2 * h), 1e-6 * c.taken_per_MPa(p));
    const int n = 400;
    double integral = 0;
    for (int i = 0; i <= n; ++i) {
      const double q = p * i / n, w = (i == 0 || i == n) ? 1 : (i % 2 ? 4 : 2);
      integral += w * q * c.taken_per_MPa(q);
    }
    integral *= p / n / 3;
    EXPECT_NEAR(c.energy_mJ(p), integral, 1e-9 * (1 + std::abs(integral)));
  }
}

// The measured force: (1 + g)(F + d (Ff + h |F|)) + o; a loop's width 2 (1 + g)(Ff + h |F|); the average
// of both strokes holds no friction.
TEST(StaticModel, FrictionAndHysteresisAreABandAboutTheLoadingCurve) {
  const LinearResponse rd(2.2, 130.5, 340.0), cd(1.12, 574.0, 3634.0);
  dynamics::ParameterSet p;
  p.set("modulus_scale", 1);
  p.set("V_per_deg", 0.2);
  const StaticModel plain(rd, cd, p);
  p.set("Ff1", 1.5);
  p.set("h", 0.05);
  p.set("g_F1", 0.1);
  p.set("o_F1", 0.3);
  const StaticModel rig(rd, cd, p);
  StaticPoint at;
  at.x1_mm = 4;
  at.x2_set_mm = 0.2;
  const double F = *plain.force("F1_N", at);
  EXPECT_NEAR(*rig.force("F1_N", at), 1.1 * F + 0.3, 1e-9);
  EXPECT_NEAR(*rig.hysteresis("F1_N", at), 2 * 1.1 * (1.5 + 0.05 * std::abs(F)), 1e-9);
  at.direction = 1;
  EXPECT_NEAR(*rig.force("F1_N", at), 1.1 * (F + 1.5 + 0.05 * std::abs(F)) + 0.3, 1e-9);
  EXPECT_TRUE(rig.state(at).on_stop);
}
