// The term-based model: the friction law (Eq. 11), the reduction through the liquid (Eqs. 5, 15), the
// linearisation against the reduced transfer function, and a new effect added as a term with its own state.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "common/error.hpp"
#include "dynamics/amplifier_model.hpp"
#include "dynamics/effects.hpp"
#include "dynamics/frequency_response.hpp"
#include "dynamics/linear_model.hpp"
#include "dynamics/liquid_transmission.hpp"
#include "dynamics/shaft_forces.hpp"
#include "dynamics/static_friction.hpp"
#include "dynamics/voice_coil.hpp"

using namespace diaphragm;
using namespace diaphragm::dynamics;

TEST(StaticFriction, Eq11IsContinuousAndSaturates) {
  const double Ff = 2.5, ks = 2.0;  // N, N s/mm: kink at 1.25 mm/s
  EXPECT_DOUBLE_EQ(smoothed_static_friction(0.5, Ff, ks), 1.0);
  EXPECT_DOUBLE_EQ(smoothed_static_friction(-0.5, Ff, ks), -1.0);
  EXPECT_DOUBLE_EQ(smoothed_static_friction(1.25, Ff, ks), 2.5);
  EXPECT_DOUBLE_EQ(smoothed_static_friction(10, Ff, ks), 2.5);
  EXPECT_DOUBLE_EQ(smoothed_static_friction(-10, Ff, ks), -2.5);
  EXPECT_DOUBLE_EQ(smoothed_static_friction(0, Ff, ks), 0.0);
  // Continuous across the kink: the jump over +-1e-9 mm/s is ks * 1e-9 at most.
  EXPECT_NEAR(smoothed_static_friction(1.25 - 1e-9, Ff, ks), smoothed_static_friction(1.25 + 1e-9, Ff, ks), 3e-9);
  StaticFriction term("Ff1", 0, Ff, ks);
  TermInput in;
  in.v[0] = 1.0;
  double g[2];
  term.kinks(in, g);
  EXPECT_DOUBLE_EQ(g[0], 1.0 - 1.25);
  EXPECT_DOUBLE_EQ(g[1], 1.0 + 1.25);
}

TEST(AmplifierModel, LayoutAndNames) {
  const DynamicModel m = make_amplifier_model(paper_parameters());
  EXPECT_EQ(m.size(), 3);  // I, x2, x2'
  EXPECT_EQ(m.dofs(), 1);
  EXPECT_EQ(m.state_names(), (std::vector<std::string>{"I_A", "x2_mm", "x2_dot_mm_per_s"}));
  EXPECT_EQ(m.kink_count(), 4);
  EXPECT_NE(m.term("Ff1"), nullptr);
  EXPECT_EQ(make_amplifier_model(paper_parameters(), {.friction = false}).term("Ff1"), nullptr);
  const auto sig = m.signal_names();
  for (const char* s : {"FU_N", "F1k_N", "F2k_N", "Fc1_N", "Fc2_N", "Ff1_N", "Ff2_N"})
    EXPECT_NE(std::find(sig.begin(), sig.end(), s), sig.end()) << s;
}

// At any state the evaluated forces satisfy Eqs. 1, 2, 5 and 15 exactly, with the units converted.
TEST(AmplifierModel, ForceBalancesHoldAtAnyState) {
  const PaperValues p = paper_values(paper_parameters());
  const DynamicModel m = make_amplifier_model(paper_parameters());
  for (const auto& y : std::vector<std::vector<double>>{{0.3, 0.2, 5.0}, {-0.1, -0.4, -0.05}, {1.2, 0.9, 40}}) {
    const ModelEvaluation e = m.evaluate(0.0, 2.5, y.data());
    const double F1V = liquid_force_F1V(e), F2V = liquid_force_F2V(e);
    const double x1 = e.x[0], v1 = e.v[0], a1 = e.a[0], x2 = e.x[1], v2 = e.v[1], a2 = e.a[1];
    const double FU = p.Kf * y[0];
    const double Ff1 = smoothed_static_friction(v1, p.Ff1, p.ks * 1e-3),
                 Ff2 = smoothed_static_friction(v2, p.Ff2, p.ks * 1e-3);
    // Relative 1e-12: a handful of roundings of O(10 N) terms.
    const double tol = 1e-12 * 100;
    EXPECT_NEAR(x1, p.kp1 * x2, tol);                                                    // Eq. 15
    EXPECT_NEAR(F1V, p.kp2 * F2V, tol);                                                  // Eq. 5
    EXPECT_NEAR(FU - F1V - p.k1 * x1 - p.cv1 * 1e-3 * v1 - Ff1, p.m1 * 1e-3 * a1, tol);  // Eq. 1
    EXPECT_NEAR(F2V - p.k2 * x2 - p.cv2 * 1e-3 * v2 - Ff2, p.m2 * 1e-3 * a2, tol);       // Eq. 2
    EXPECT_NEAR(e.dI_dt, (2.5 - p.R * y[0]) / p.L, 1e-9);                                // Eq. 4
  }
}

TEST(AmplifierModel, BadParametersAreNamed) {
  ParameterSet p = paper_parameters();
  p.set("m2", -0.1);
  try {
    make_amplifier_model(p);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.key(), "m2");
  }
}

// The numerical linearisation of the term-based model equals the reduced one-DOF transfer function.
TEST(LinearModel, TermModelLinearisesToTheReducedTransferFunction) {
  const ParameterSet P = paper_parameters();
  const PaperValues p = paper_values(P);
  const LinearAnalysis a = reduced_transfer_function(P);
  const LinearAnalysis b = analyse(linearise(make_amplifier_model(P, {.friction = false})), "numerical");
  ASSERT_EQ(a.poles.size(), 3u);
  ASSERT_EQ(b.poles.size(), 3u);
  // Central differences of a linear map are exact up to rounding: relative 1e-8 is loose.
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(std::abs(a.poles[i] - b.poles[i]) / std::abs(a.poles[i]), 0, 1e-8);
  EXPECT_NEAR(a.dc_gain_mm_per_v, b.dc_gain_mm_per_v, 1e-10);
  for (double f : {0.1, 1.0, 10.0, 100.0}) EXPECT_NEAR(std::abs(a.response(f) - b.response(f)), 0, 1e-10);
  // Hand values: poles -R/L = -2720 1/s and the mechanical pair; DC gain Kf / (R kp2 K).
  const double K = p.k2 + p.k1 * p.kp1 / p.kp2;
  EXPECT_NEAR(a.dc_gain_mm_per_v, p.Kf / (p.R * p.kp2 * K), 1e-15);
  EXPECT_NEAR(a.poles[2].real(), -2720, 1e-9);
  // Bandwidth: |G| = DC / sqrt 2 there (bisection to 1e-12 in log f).
  EXPECT_NEAR(std::abs(a.response(a.bandwidth_hz)) / a.dc_gain_mm_per_v, 1 / std::sqrt(2.0), 1e-9);
  // Phase continuous from 0: three poles, so below -180 deg far above the mechanical poles.
  EXPECT_LT(a.phase_deg(200.0), -180.0);
  EXPECT_NEAR(a.phase_deg(1.0), std::arg(a.response(1.0)) * 180 / std::numbers::pi, 1e-9);
}

namespace {

// A new effect as a term with its own state: a first-order displacement sensor, y' = (x2 - y) / tau. It only
// observes, so the core equations and the other terms stay untouched.
class SensorLag final : public Term {
 public:
  explicit SensorLag(double tau) : tau_(tau) {}
  std::string name() const override { return "sensor"; }
  std::string describe() const override { return "first-order sensor lag"; }
  int state_count() const override { return 1; }
  std::vector<std::string> state_names() const override { return {"y_mm"}; }
  std::vector<std::string> signal_names() const override { return {"sensor_mm"}; }
  void evaluate(const TermInput& in, TermOutput& out) const override {
    out.own_rate[0] = (in.x[1] - in.own[0]) / tau_;
    out.signals[0] = in.own[0];
  }

 private:
  double tau_;
};

DynamicModel paper_model_with(std::unique_ptr<Term> extra, const PaperValues& p) {
  std::vector<std::unique_ptr<Term>> t;
  t.push_back(std::make_unique<CoilResistance>(p.R));
  t.push_back(std::make_unique<CoilInductance>(p.L));
  t.push_back(std::make_unique<CoilForce>(p.Kf, 0));
  t.push_back(std::make_unique<ShaftMass>("m1", 0, p.m1 * 1e-3));
  t.push_back(std::make_unique<ShaftMass>("m2", 1, p.m2 * 1e-3));
  t.push_back(std::make_unique<Spring>("k1", "F1k", 0, p.k1));
  t.push_back(std::make_unique<Spring>("k2", "F2k", 1, p.k2));
  t.push_back(std::make_unique<ViscousFriction>("cv1", "Fc1", 0, p.cv1 * 1e-3));
  t.push_back(std::make_unique<ViscousFriction>("cv2", "Fc2", 1, p.cv2 * 1e-3));
  t.push_back(std::move(extra));
  return DynamicModel(std::make_unique<RigidLiquid>(p.kp1, p.kp2), std::move(t));
}

}  // namespace

TEST(DynamicModel, ATermWithItsOwnStatePlugsIn) {
  const PaperValues p = paper_values(paper_parameters());
  const double tau = 0.01;  // s
  const DynamicModel m = paper_model_with(std::make_unique<SensorLag>(tau), p);
  EXPECT_EQ(m.size(), 4);
  EXPECT_EQ(m.state_names().back(), "sensor.y_mm");
  // The linearised model has the extra pole -1/tau, and its output x2 is unchanged.
  const LinearAnalysis a = analyse(linearise(m), "with sensor");
  const LinearAnalysis r = reduced_transfer_function(paper_parameters());
  ASSERT_EQ(a.poles.size(), 4u);
  bool found = false;
  for (auto q : a.poles) found = found || std::abs(q - std::complex<double>(-1 / tau, 0)) < 1e-6;
  EXPECT_TRUE(found);
  EXPECT_NEAR(std::abs(a.response(3.0) - r.response(3.0)), 0, 1e-10);
  // Simulated: the sensor signal lags x2 by atan(w tau) at steady state.
  const SineInput in(1, 2, 5.0);
  double sensor_amp = 0;
  std::vector<double> t, ys;
  const SinePoint pt = sine_steady_state(m, in, {}, {}, [&](double tt, double, const double* y) {
    t.push_back(tt);
    ys.push_back(y[3]);
  });
  ASSERT_TRUE(pt.steady);
  const int N = SteadyStateOptions{}.samples_per_period;
  const std::vector<double> tl(t.end() - 1 - N, t.end() - 1), yl(ys.end() - 1 - N, ys.end() - 1);
  const Fundamental F = fit_fundamental(tl, yl, 2 * std::numbers::pi * 5.0);
  sensor_amp = F.amplitude();
  const double w = 2 * std::numbers::pi * 5.0;
  // Rel. 1e-5: integrator (rtol 1e-8) and steady-state (1e-6) errors with margin.
  EXPECT_NEAR(sensor_amp / pt.amplitude_x2_mm, 1 / std::sqrt(1 + w * w * tau * tau), 1e-5);
}

TEST(DynamicModel, RejectsAModelWithoutInductanceOrMass) {
  std::vector<std::unique_ptr<Term>> t;
  t.push_back(std::make_unique<CoilResistance>(6.8));
  t.push_back(std::make_unique<ShaftMass>("m1", 0, 1e-4));
  t.push_back(std::make_unique<ShaftMass>("m2", 1, 1e-4));
  EXPECT_THROW(DynamicModel(std::make_unique<RigidLiquid>(4, 0.25), std::move(t)), InputError);
  std::vector<std::unique_ptr<Term>> u;
  u.push_back(std::make_unique<CoilInductance>(1e-3));
  EXPECT_THROW(DynamicModel(std::make_unique<RigidLiquid>(4, 0.25), std::move(u)), InputError);
}

namespace {

// Liquid compliance as terms and a transmission, outside the core: the shafts move independently (two
// coordinates, G = H = identity) and a chamber-pressure state couples them, p' = beta/V0 (A1 x1' - A2 x2'),
// forces -A1 p on shaft 1 and +A2 p on shaft 2 (p in MPa = N/mm^2, A in mm^2, V0 in mm^3).
class IndependentShafts final : public Transmission {
 public:
  std::string name() const override { return "shafts"; }
  std::string describe() const override { return "two free shafts"; }
  int dofs() const override { return 2; }
  std::string coordinate_name(int dof) const override { return dof == 0 ? "x1" : "x2"; }
  double G(int shaft, int dof) const override { return shaft == dof ? 1.0 : 0.0; }
  double H(int shaft, int dof) const override { return shaft == dof ? 1.0 : 0.0; }
};

class PressureStateLiquid final : public Term {
 public:
  PressureStateLiquid(double A1, double A2, double beta, double V0) : A1_(A1), A2_(A2), c_(beta / V0) {}
  std::string name() const override { return "liquid_compliance"; }
  std::string describe() const override { return "compressible chamber"; }
  int state_count() const override { return 1; }
  std::vector<std::string> state_names() const override { return {"p_MPa"}; }
  std::vector<double> state_scales() const override { return {0.01}; }
  void evaluate(const TermInput& in, TermOutput& out) const override {
    const double p = in.own[0];
    out.own_rate[0] = c_ * (A1_ * in.v[0] - A2_ * in.v[1]);
    out.force[0] = -A1_ * p;
    out.force[1] = A2_ * p;
  }

 private:
  double A1_, A2_, c_;
};

}  // namespace

// The two-coordinate path of the core, and the claim that liquid compliance plugs in without touching it: with
// a stiff liquid (hydraulic stiffness beta A2^2 / V0 = 1e5 N/mm against the diaphragms' 38 N/mm) the response
// equals the rigid transmission's with the same, reciprocal area ratio (kp1 = A2/A1 = 1/kp2 = 4).
TEST(DynamicModel, LiquidCompliancePlugsInAsATerm) {
  ParameterSet P = paper_parameters();
  P.set("kp2", 0.25);
  P.set("kp1", 4.0);
  const PaperValues p = paper_values(P);
  const double A2 = 572.2, A1 = p.kp2 * A2;  // mm^2 (kv2 = 0.5722 cm^3/mm)
  std::vector<std::unique_ptr<Term>> t;
  t.push_back(std::make_unique<CoilResistance>(p.R));
  t.push_back(std::make_unique<CoilInductance>(p.L));
  t.push_back(std::make_unique<CoilForce>(p.Kf, 0));
  t.push_back(std::make_unique<ShaftMass>("m1", 0, p.m1 * 1e-3));
  t.push_back(std::make_unique<ShaftMass>("m2", 1, p.m2 * 1e-3));
  t.push_back(std::make_unique<Spring>("k1", "F1k", 0, p.k1));
  t.push_back(std::make_unique<Spring>("k2", "F2k", 1, p.k2));
  t.push_back(std::make_unique<ViscousFriction>("cv1", "Fc1", 0, p.cv1 * 1e-3));
  t.push_back(std::make_unique<ViscousFriction>("cv2", "Fc2", 1, p.cv2 * 1e-3));
  t.push_back(std::make_unique<PressureStateLiquid>(A1, A2, 1500.0, 5000.0));
  const DynamicModel compliant(std::make_unique<IndependentShafts>(), std::move(t));
  EXPECT_EQ(compliant.size(), 6);  // I, x1, x2, x1', x2', p
  const DynamicModel rigid = make_amplifier_model(P, {.friction = false});
  const SineInput in(1, 2, 1.0);
  const SinePoint a = sine_steady_state(compliant, in, {}, {}), b = sine_steady_state(rigid, in, {}, {});
  ASSERT_TRUE(a.steady);
  // The liquid's own deflection: 38 / 1e5 ~ 4e-4 of the stroke; 2e-3 and 0.05 deg leave room for it.
  EXPECT_NEAR(a.gain_mm_per_v / b.gain_mm_per_v, 1.0, 2e-3);
  EXPECT_NEAR(a.phase_deg, b.phase_deg, 0.05);
}
