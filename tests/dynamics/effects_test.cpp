// The added effects (effects.hpp): each reduces to the paper's model when its strength is zero, and each does
// what its law says: checked against hand results of the same equations.
#include "dynamics/effects.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "dynamics/amplifier_model.hpp"
#include "dynamics/frequency_response.hpp"
#include "dynamics/linear_model.hpp"
#include "dynamics/liquid_transmission.hpp"
#include "dynamics/time_response.hpp"

using namespace diaphragm;
using namespace diaphragm::dynamics;

namespace {
ParameterSet with(const std::string& id, const std::string& name, double value) {
  ParameterSet p = with_effect(paper_parameters(), id);
  p.set(name, value);
  return p;
}
SinePoint at(const ParameterSet& p, double f, AmplifierOptions o = {}) {
  return sine_steady_state(make_amplifier_model(p, o), SineInput(1, 2, f), {}, {});
}
}  // namespace

// Every added effect at zero strength is the paper's model: the same states, the same result to the bit.
TEST(Effects, EachReducesToThePapersModelAtZero) {
  const SinePoint base = at(paper_parameters(), 3.0);
  for (const std::string& id : added_effect_ids()) {
    const ParameterSet p = with_effect(paper_parameters(), id);
    ASSERT_GT(p.size(), paper_parameters().size()) << id;
    const DynamicModel m = make_amplifier_model(p);
    EXPECT_EQ(m.size(), 3) << id;
    const SinePoint q = at(p, 3.0);
    EXPECT_EQ(q.gain_mm_per_v, base.gain_mm_per_v) << id;
    EXPECT_EQ(q.phase_deg, base.phase_deg) << id;
    EXPECT_EQ(q.mean_x2_mm, base.mean_x2_mm) << id;
  }
}

// fluid_compliance: two coordinates; at any state x1 - kp1 x2 = Cf F2V and F1V = kp2 F2V; as Cf -> 0 the
// response tends to the rigid chamber's (its give is Cf F2V: at Cf = 1e-4 mm/N about 1e-3 of the RD stroke, so
// 1 % and 0.2 deg are loose), and a soft chamber changes it by far more.
TEST(Effects, FluidComplianceIsASpringBetweenTheShafts) {
  const ParameterSet p = with("fluid_compliance", "Cf", 0.02);
  const DynamicModel m = make_amplifier_model(p, {.friction = false});
  ASSERT_EQ(m.dofs(), 2);
  const PaperValues v = paper_values(p);
  const std::vector<double> y = {0.4, 1.3, 0.2, 3.0, -1.0};  // I, x1, x2, x1', x2'
  const ModelEvaluation e = m.evaluate(0, 1.0, y.data());
  const double F1V = liquid_force_F1V(e), F2V = liquid_force_F2V(e);
  EXPECT_NEAR(e.x[0] - v.kp1 * e.x[1], 0.02 * F2V, 1e-12);
  EXPECT_NEAR(F1V, v.kp2 * F2V, 1e-12);
  // The shafts' own balance (Eqs. 1-2) with the liquid's forces as computed.
  EXPECT_NEAR(v.Kf * 0.4 - F1V - v.k1 * 1.3 - v.cv1 * 1e-3 * 3.0, v.m1 * 1e-3 * e.a[0], 1e-9);
  EXPECT_NEAR(F2V - v.k2 * 0.2 - v.cv2 * 1e-3 * -1.0, v.m2 * 1e-3 * e.a[1], 1e-9);

  const SinePoint rigid = at(paper_parameters(), 5.0, {.friction = false});
  const SinePoint stiff = at(with("fluid_compliance", "Cf", 1e-4), 5.0, {.friction = false});
  const SinePoint soft = at(p, 5.0, {.friction = false});
  EXPECT_NEAR(stiff.gain_mm_per_v / rigid.gain_mm_per_v, 1, 1e-2);
  EXPECT_NEAR(stiff.phase_deg, rigid.phase_deg, 0.2);
  EXPECT_GT(std::abs(soft.phase_deg - rigid.phase_deg), 20 * std::abs(stiff.phase_deg - rigid.phase_deg));
  EXPECT_GT(std::abs(soft.gain_mm_per_v / rigid.gain_mm_per_v - 1),
            20 * std::abs(stiff.gain_mm_per_v / rigid.gain_mm_per_v - 1));
  // Linearised: one more mechanical pole pair than the rigid model's.
  EXPECT_EQ(analyse(linearise(m), "").poles.size(), 5u);
}

// fluid_inertia is a mass on shaft 1: the same linear model as m1 + mf (the equivalence the discrepancy
// workflow's priors must break).
TEST(Effects, FluidInertiaIsAMassOnShaftOne) {
  ParameterSet heavier = paper_parameters();
  heavier.set("m1", heavier.get("m1") + 0.05);
  const LinearAnalysis a = analyse(linearise(make_amplifier_model(with("fluid_inertia", "mf", 0.05))), "");
  const LinearAnalysis b = analyse(linearise(make_amplifier_model(heavier)), "");
  ASSERT_EQ(a.poles.size(), b.poles.size());
  for (std::size_t i = 0; i < a.poles.size(); ++i) EXPECT_NEAR(std::abs(a.poles[i] - b.poles[i]), 0, 1e-9);
}

// initial_volume: at rest the shafts sit where the springs balance the pre-fill, x1 = kp1 x2 + x0 and
// k2 x2 + k1 x1 / kp2 = 0; the response is shifted by that and otherwise unchanged (linear diaphragms).
TEST(Effects, InitialVolumeOffsetsTheRestPosition) {
  const double x0 = 0.5;
  const ParameterSet p = with("initial_volume", "x0", x0);
  const PaperValues v = paper_values(p);
  const DynamicModel m = make_amplifier_model(p, {.friction = false});
  const std::vector<double> rest = m.rest_state();
  const double x1 = m.position(rest.data(), 0), x2 = m.position(rest.data(), 1);
  const double K = v.k2 + v.k1 * v.kp1 / v.kp2;
  EXPECT_NEAR(x2, -v.k1 * x0 / (v.kp2 * K), 1e-12);
  EXPECT_NEAR(x1, v.kp1 * x2 + x0, 1e-12);
  const SinePoint a = at(p, 2.0, {.friction = false}), b = at(paper_parameters(), 2.0, {.friction = false});
  EXPECT_NEAR(a.mean_x2_mm - b.mean_x2_mm, x2, 1e-7);
  EXPECT_NEAR(a.amplitude_x2_mm, b.amplitude_x2_mm, 1e-8);
  EXPECT_NEAR(a.phase_deg, b.phase_deg, 1e-5);
}

// back_emf: with the inductance negligible, I = (U - Ke x1') / R, so the coil adds the electrical damping
// Kf Ke / R (N/A V s/m / Ohm = N s/m) to shaft 1: the linearised model equals the paper's with cv1 raised by it.
// 1e-4: the remaining L = 1e-6 H (the smallest the parameter file takes; omega L / R ~ 1e-5 at 10 Hz).
TEST(Effects, BackEmfIsElectricalDampingOnShaftOne) {
  const double Ke = 10;
  const ParameterSet p = with("back_emf", "Ke", Ke);
  const PaperValues v = paper_values(p);
  ParameterSet damped = paper_parameters();
  damped.set("cv1", v.cv1 + v.Kf * Ke / v.R);  // N s/m, the quasi-static limit (L -> 0)
  damped.set("L", 1e-6);
  ParameterSet p0 = p;
  p0.set("L", 1e-6);
  const LinearAnalysis a = analyse(linearise(make_amplifier_model(p0, {.friction = false})), "");
  const LinearAnalysis b = reduced_transfer_function(damped);
  for (double f : {0.3, 3.0, 10.0}) EXPECT_NEAR(std::abs(a.response(f) / b.response(f)), 1, 1e-4) << f;
}

TEST(Effects, SensorDelayIsAPropertyOfTheMeasurement) {
  const DynamicModel m = make_amplifier_model(with("sensor_delay", "Td", 0.004));
  EXPECT_EQ(m.sensor_delay(), 0.004);
  EXPECT_EQ(m.size(), 3);
}

// simulate(): rows at the rate and at t_end; a step settles on the static limit (friction off).
TEST(TimeResponse, StepSettlesOnTheStaticLimit) {
  const ParameterSet p = paper_parameters();
  const DynamicModel m = make_amplifier_model(p, {.friction = false});
  const TimeResponse r = simulate(m, StepInput(0, 1.5, 0), {}, {0, 2.0005, 1000});
  ASSERT_EQ(r.series.rows(), 2002u);  // 0 .. 2 s at 1 kHz, then 2.0005 s
  EXPECT_EQ(r.series.column("t_s").back(), 2.0005);
  EXPECT_NEAR(r.series.column("x2_mm").back(), reduced_transfer_function(p).dc_gain_mm_per_v * 1.5, 1e-8);
  EXPECT_THROW(simulate(m, StepInput(0, 1, 0), {}, {1, 1, 1000}), InputError);
}
