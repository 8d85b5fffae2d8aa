// The coupled amplifier's static model (calib/amplifier.hpp) against closed forms, and its response
// surfaces (calib/response_surface.hpp) against functions they must reproduce.
#include "calib/amplifier.hpp"
#include "calib/response_surface.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace diaphragm::calib {
namespace {

// Two linear diaphragms of the reference design's size (k, A, c of the main job's RD and CD).
const LinearResponse kRd(2.2, 130.5, 340.0, 0.0);
const LinearResponse kCd(1.12, 574.0, 3634.0, 0.0);

// Closed form: held at x2 = s, p = (A1 x1 - A2 s + dV0) / (c1 + c2 + C), F2 = -k2 s + A2 p; free under a load
// L, x2 = (A2 p - L) / k2 and p = (A1 x1 + A2 L / k2 + dV0) / (A2^2 / k2 + c1 + c2 + C).
struct Closed {
  double p, x2, F1, F2;
};
Closed closed(double x1, std::optional<double> stop, double L, double dV0, double C) {
  const double k1 = 2.2, A1 = 130.5, c1 = 340, k2 = 1.12, A2 = 574, c2 = 3634;
  const double pf = (A1 * x1 + A2 * L / k2 + dV0) / (A2 * A2 / k2 + c1 + c2 + C);
  const double x2f = (A2 * pf - L) / k2;
  if (stop && x2f > *stop) {
    const double p = (A1 * x1 - A2 * *stop + dV0) / (c1 + c2 + C);
    return {p, *stop, k1 * x1 + A1 * p, -k2 * *stop + A2 * p};
  }
  return {pf, x2f, k1 * x1 + A1 * pf, L};
}

// Linear diaphragms: every map point (free or on the stop, with initial volume, a load and a soft chamber)
// equals the closed form to 1e-9 relative (the Newton iteration converges to round-off on a linear system).
TEST(Amplifier, LinearDiaphragmsGiveTheClosedFormEverywhereOnTheMap) {
  Chamber ch;
  ch.extra_compliance_mm3_per_MPa = 1500;
  ch.bulk_modulus_MPa = 2000, ch.liquid_volume_mm3 = 5e4;
  const double C = ch.compliance();
  MapOptions o;
  for (int i = 0; i <= 14; ++i) o.x1_mm.push_back(-1 + 0.5 * i);
  for (int i = 0; i <= 12; ++i) o.x2_set_mm.push_back(0.1 * i);
  o.angles_deg = {0, 180, 360};
  o.load_N = 1.5;
  const auto map = far_map(kRd, kCd, ch, o);
  ASSERT_EQ(map.size(), 15u * 13u * 3u);
  int held = 0, free = 0;
  for (const auto& m : map) {
    ASSERT_TRUE(m.state.ok) << m.state.why;
    const Closed e = closed(m.state.x1_mm, m.x2_set_mm, o.load_N, o.shaft.volume_mm3(m.angle_deg), C);
    EXPECT_NEAR(m.state.p_MPa, e.p, 1e-9 * std::max(1e-3, std::abs(e.p)));
    EXPECT_NEAR(m.state.x2_mm, e.x2, 1e-9 * std::max(1.0, std::abs(e.x2)));
    EXPECT_NEAR(m.state.F1_N, e.F1, 1e-9 * std::max(1.0, std::abs(e.F1)));
    EXPECT_NEAR(m.state.F2_N, e.F2, 1e-9 * std::max(1.0, std::abs(e.F2)));
    (m.state.on_stop ? held : free)++;
  }
  EXPECT_GT(held, 100);  // both regimes are exercised
  EXPECT_GT(free, 20);
}

// With dV0 = 0, shaft 2 free and unloaded and a driven diaphragm with no stiffness, the liquid carries no
// pressure and F1 is the driver's own characterisation.
TEST(Amplifier, NoVolumeChangeLeavesThePressureAtZero) {
  const LinearResponse soft(0.0, 574.0, 3634.0);
  for (double x1 : {-1.0, 0.0, 2.5, 6.0}) {
    OperatingPoint op;
    op.x1_mm = x1;
    const AmplifierState s = solve_static(kRd, soft, Chamber{}, op);
    ASSERT_TRUE(s.ok) << s.why;
    EXPECT_NEAR(s.p_MPa, 0.0, 1e-12);
    EXPECT_NEAR(s.F1_N, kRd.at(x1, 0)->F, 1e-10);
    EXPECT_NEAR(s.x2_mm, 130.5 * x1 / 574.0, 1e-10);  // the driven takes what the driver displaces
  }
  // And at x1 = 0 with the stiff driven one too.
  const AmplifierState s = solve_static(kRd, kCd, Chamber{}, OperatingPoint{});
  EXPECT_NEAR(s.p_MPa, 0.0, 1e-14);
  EXPECT_NEAR(s.F1_N, 0.0, 1e-12);
}

// On the stop, F2 falls as the stop is set further out at a fixed x1 (less liquid to pressurise), and FAR with it.
TEST(Amplifier, OnTheStopF2FallsAsTheSetDisplacementRises) {
  MapOptions o;
  o.x1_mm = {6.0};
  for (int i = 0; i <= 12; ++i) o.x2_set_mm.push_back(0.1 * i);
  const auto map = far_map(kRd, kCd, Chamber{}, o);
  for (std::size_t i = 1; i < map.size(); ++i) {
    ASSERT_TRUE(map[i].state.on_stop);
    EXPECT_LT(map[i].state.F2_N, map[i - 1].state.F2_N);
    EXPECT_LT(map[i].state.FAR, map[i - 1].state.FAR);
  }
}

// Energy along a quasi-static path (x1 from 0 to 6 mm, CD held at 0.3 mm from where it meets the stop):
// the motor's work equals the work on the load plus the energy stored in both diaphragms and the chamber.
// Trapezoidal work over 600 steps: its error is O(h^2) on smooth forces, far below the 1 % asked.
TEST(Amplifier, TheMotorsWorkIsStoredOrDoneOnTheLoad) {
  Chamber ch;
  ch.extra_compliance_mm3_per_MPa = 2000;
  const int n = 600;
  double work1 = 0, work2 = 0;
  AmplifierState prev;
  {
    OperatingPoint op;
    op.x2_stop_mm = 0.3, op.load_N = 0.5;
    prev = solve_static(kRd, kCd, ch, op);
  }
  const AmplifierState first = prev;
  for (int i = 1; i <= n; ++i) {
    OperatingPoint op;
    op.x1_mm = 6.0 * i / n, op.x2_stop_mm = 0.3, op.load_N = 0.5;
    const AmplifierState s = solve_static(kRd, kCd, ch, op, &prev);
    ASSERT_TRUE(s.ok) << s.why;
    work1 += 0.5 * (s.F1_N + prev.F1_N) * (s.x1_mm - prev.x1_mm);
    work2 += 0.5 * (s.F2_N + prev.F2_N) * (s.x2_mm - prev.x2_mm);
    prev = s;
  }
  const double stored = (prev.W1_mJ + prev.W2_mJ + prev.liquid_energy_mJ) -
                        (first.W1_mJ + first.W2_mJ + first.liquid_energy_mJ);
  EXPECT_NEAR(work1, work2 + stored, 1e-4 * work1);
  EXPECT_GT(work2, 0);  // the load was pushed while free
}

// A cubic spline reproduces a cubic exactly (not-a-knot) with its derivative.
TEST(ResponseSurface, TheSplineIsExactOnCubics) {
  std::vector<double> t{-1, -0.4, 0, 0.7, 1.5, 2.0, 3.1}, y;
  auto f = [](double x) { return 0.3 * x * x * x - x * x + 2 * x - 0.5; };
  for (double x : t) y.push_back(f(x));
  const CubicSpline s(t, y);
  for (double x = -1; x <= 3.1; x += 0.037) {
    EXPECT_NEAR(s(x), f(x), 1e-11);
    EXPECT_NEAR(s.derivative(x), 0.9 * x * x - 2 * x + 2, 1e-10);
  }
}

// Samples of a smooth (x, p) response on uneven per-pressure strokes: the surface is exact where the
// function is cubic in each variable, knows its domain, and its hold-out errors are at round-off.
TEST(ResponseSurface, SampledSurfaceReproducesABicubicResponseAndItsDerivatives) {
  auto F = [](double x, double p) { return 2 * x + 0.1 * x * x * x + 130 * p + 40 * p * x - 300 * p * p * p; };
  auto V = [](double x, double p) { return 130 * x + 40 * p * x * x / 2 - 340 * p + 100 * p * p; };
  std::vector<ResponseSample> s;
  const std::vector<double> ps{-0.02, 0, 0.01, 0.05, 0.1, 0.15};
  for (double p : ps)
    for (double x = -1; x <= (p == 0 ? 5.5 : 6.0) + 1e-9; x += 0.25) {
      ResponseSample a;
      a.x_mm = x, a.p_MPa = p, a.F_N = F(x, p), a.V_mm3 = V(x, p);
      s.push_back(a);
    }
  const SampledResponse r(s);
  for (double x : {-0.9, 0.13, 3.3, 5.9})
    for (double p : {-0.015, 0.004, 0.07, 0.149}) {
      const auto v = r.at(x, p);
      ASSERT_TRUE(v);
      EXPECT_NEAR(v->F, F(x, p), 1e-9);
      EXPECT_NEAR(v->V, V(x, p), 1e-8);
      EXPECT_NEAR(v->F_x, 2 + 0.3 * x * x + 40 * p, 1e-8);
      EXPECT_NEAR(v->F_p, 130 + 40 * x - 900 * p * p, 1e-7);
      EXPECT_NEAR(v->V_p, 20 * x * x - 340 + 200 * p, 1e-7);
    }
  EXPECT_FALSE(r.at(6.5, 0.05));   // beyond every sweep
  EXPECT_FALSE(r.at(2.0, 0.2));    // above the highest pressure
  EXPECT_TRUE(r.at(5.8, 0.005));   // p = 0 stops at 5.5 mm: its neighbours still bracket 0.005 MPa
  for (const auto& e : hold_out_errors(s)) {
    EXPECT_GT(e.points, 0) << e.how;
    EXPECT_LT(e.max_F_N, 1e-8) << e.how;
  }
}

// Critical curves of linear diaphragms: FAR = level on the stop solves in closed form for x2,
// x2 = (A2 p - FAR F1) / k2 with p from the held balance: a line in x1, which the fit reproduces.
TEST(Amplifier, CriticalCurveOfLinearDiaphragmsIsTheClosedFormLine) {
  std::vector<double> x1;
  for (int i = 0; i <= 12; ++i) x1.push_back(0.5 * i);
  const CriticalCurve c = critical_curve(kRd, kCd, Chamber{}, 2.0, x1, 0.0, 1.2, 1);
  ASSERT_GE(c.x1_mm.size(), 5u);
  // FAR(x1, s) = 2: (-k2 s + A2 p) = 2 (k1 x1 + A1 p), p = (A1 x1 - A2 s) / c.
  const double k1 = 2.2, A1 = 130.5, k2 = 1.12, A2 = 574, cc = 340 + 3634;
  for (std::size_t i = 0; i < c.x1_mm.size(); ++i) {
    const double x = c.x1_mm[i];
    // (A2 - 2 A1) (A1 x - A2 s) / c - k2 s = 2 k1 x  ->  s
    const double a = (A2 - 2 * A1) / cc;
    const double s = (a * A1 * x - 2 * k1 * x) / (a * A2 + k2);
    EXPECT_NEAR(c.x2_mm[i], s, 1e-8);
  }
  EXPECT_LT(c.rms_mm, 1e-8);
}

TEST(Amplifier, TheInitialVolumeInverseFindsTheVolumeThatGaveTheIncrements) {
  OperatingPoint op;
  op.x1_mm = 6, op.x2_stop_mm = 0.0;
  const AmplifierState a = solve_static(kRd, kCd, Chamber{}, op);
  op.dV0_mm3 = 60;
  const AmplifierState b = solve_static(kRd, kCd, Chamber{}, op);
  const VolumeInverse v = volume_for_increments(kRd, kCd, Chamber{}, 6, 0, b.F1_N - a.F1_N, b.F2_N - a.F2_N);
  ASSERT_TRUE(v.ok) << v.why;
  EXPECT_NEAR(v.dV0_from_F1_mm3, 60, 1e-6);
  EXPECT_NEAR(v.dV0_from_F2_mm3, 60, 1e-6);
  EXPECT_NEAR(v.dV0_both_mm3, 60, 1e-5);
  EXPECT_TRUE(v.one_explains_both);
  // Increments in the wrong ratio for this pair: the two volumes differ and the verdict says so.
  const VolumeInverse w = volume_for_increments(kRd, kCd, Chamber{}, 6, 0, 2.7, 8.1);
  ASSERT_TRUE(w.ok);
  EXPECT_FALSE(w.one_explains_both);  // A2/A1 = 4.4, the increments' ratio 3.0
}

TEST(Amplifier, TheChamberComplianceForAMeasuredForceReproducesIt) {
  const auto C = compliance_for_force(kRd, kCd, Chamber{}, 6, 0, 44.1);
  ASSERT_TRUE(C);
  Chamber ch;
  ch.extra_compliance_mm3_per_MPa = *C;
  OperatingPoint op;
  op.x1_mm = 6, op.x2_stop_mm = 0.0;
  EXPECT_NEAR(solve_static(kRd, kCd, ch, op).F2_N, 44.1, 1e-6);
  EXPECT_FALSE(compliance_for_force(kRd, kCd, Chamber{}, 6, 0, 1e4));  // more than the stiffest chamber gives
}

}  // namespace
}  // namespace diaphragm::calib
