// Energy balance over a steady period and the static limit.
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "dynamics/amplifier_model.hpp"
#include "dynamics/effects.hpp"
#include "dynamics/excitation.hpp"
#include "dynamics/liquid_transmission.hpp"
#include "dynamics/ode_integrator.hpp"

using namespace diaphragm::dynamics;

namespace {

// Energies (J) over the period [n-1, n] T of a sine run from rest: the meters' increments, by term name, plus
// "source", "liquid" and "stored" (the change of L I^2/2 + kinetic + elastic energy).
std::map<std::string, double> period_energies(const ParameterSet& P, const AmplifierOptions& o, double f, int n) {
  const PaperValues p = paper_values(P);
  AmplifierOptions om = o;
  om.energy_meters = true;
  const DynamicModel m = make_amplifier_model(P, om);
  const SineInput in(1, 2, f);
  OdeIntegrator ode(m, in, {}, 0.0, m.initial_state());
  ode.advance((n - 1) / f);
  const std::vector<double> y0 = ode.state();
  ode.advance(n / f);
  const std::vector<double>& y1 = ode.state();
  std::map<std::string, double> E;
  const int o0 = m.meter_offset();
  E["source"] = y1[o0] - y0[o0];
  for (std::size_t k = 0; k < m.terms().size(); ++k) E[m.terms()[k]->name()] = y1[o0 + 1 + k] - y0[o0 + 1 + k];
  E["liquid"] = y1[o0 + 1 + m.terms().size()] - y0[o0 + 1 + m.terms().size()];
  auto stored = [&](const std::vector<double>& y) {
    const double I = y[0], x1 = m.position(y.data(), 0), x2 = m.position(y.data(), 1);
    const double v1 = m.velocity(y.data(), 0), v2 = m.velocity(y.data(), 1);
    // J: H A^2; N mm -> 1e-3 J; (N s^2/mm)(mm/s)^2 = N mm -> 1e-3 J.
    return 0.5 * p.L * I * I + 1e-3 * 0.5 * (p.k1 * x1 * x1 + p.k2 * x2 * x2) +
           1e-3 * 0.5 * 1e-3 * (p.m1 * v1 * v1 + p.m2 * v2 * v2);
  };
  E["stored"] = stored(y1) - stored(y0);
  return E;
}

}  // namespace

// The paper's model (no back-EMF, kp1 kp2 = 1.07) balances per port: the source feeds only the coil
// resistance (the coil force costs no electrical power), and the coil force's work is dissipated by viscous and
// static friction plus what the non-reciprocal liquid absorbs: (kp1 kp2 - 1) times the work it does on the CD.
// Tolerance 0.5 % (required); achieved ~1e-7 (the integrator's tolerance) after 6 periods.
TEST(EnergyBalance, PaperModelBalancesPerPort) {
  const PaperValues p = paper_values(paper_parameters());
  for (double f : {1.0, 10.0}) {
    auto E = period_energies(paper_parameters(), {}, f, 6);
    const double resistive = E["R"];
    EXPECT_NEAR(E["source"] / resistive - 1, 0, 5e-3) << f;
    const double coil_work = -E["Kf"];  // the coil force supplies (negative take-out)
    const double losses = E["cv1"] + E["cv2"] + E["Ff1"] + E["Ff2"];
    EXPECT_GT(losses, 0);
    EXPECT_NEAR((losses + E["liquid"]) / coil_work - 1, 0, 5e-3) << f;
    // The liquid's work on the CD is what the CD dissipates (its spring and mass store nothing over a period).
    const double cd_work = E["cv2"] + E["Ff2"] + E["k2"] + E["m2"];
    EXPECT_NEAR(E["liquid"] / ((p.kp1 * p.kp2 - 1) * cd_work) - 1, 0, 5e-3) << f;
    // Over a steady period the stored energy returns: |change| < 1e-6 of the input.
    EXPECT_LT(std::abs(E["stored"]), 1e-6 * E["source"]) << f;
  }
}

// Required: electrical input = resistive + viscous + friction losses. True for a power-conserving amplifier: a
// coil with back-EMF Ke = Kf (V s/m = N/A) and a reciprocal liquid, kp2 = 1/kp1. 0.5 % (required).
TEST(EnergyBalance, ConservativeAmplifierTurnsInputIntoLosses) {
  ParameterSet P = paper_parameters();
  P.set("kp2", 1 / P.get("kp1"));
  const PaperValues p = paper_values(P);
  for (double f : {0.3, 3.0}) {
    auto E = period_energies(P, {.back_emf = p.Kf}, f, 6);
    const double losses = E["R"] + E["cv1"] + E["cv2"] + E["Ff1"] + E["Ff2"];
    EXPECT_NEAR(losses / E["source"] - 1, 0, 5e-3) << f;
    // The transducer and the liquid pass power on without loss: their take-outs cancel / vanish (1e-6 J).
    EXPECT_NEAR(E["Kf"] + E["Ke"], 0, 1e-6) << f;
    EXPECT_NEAR(E["liquid"], 0, 1e-6) << f;
  }
}

// Required: a constant voltage gives x2 = (Kf U/R)/kp2 / (k2 + k1 kp1/kp2) when friction is off. After 2 s the
// slowest transient (46.6 1/s) has decayed by e^-93; the integrator's atol (1e-10 mm) bounds the rest: 1e-8.
TEST(StaticLimit, ConstantVoltage) {
  const PaperValues p = paper_values(paper_parameters());
  const DynamicModel m = make_amplifier_model(paper_parameters(), {.friction = false});
  for (double U : {1.5, -0.7}) {
    const StepInput in(0, U, 0.0);
    OdeIntegrator ode(m, in, {}, 0.0, m.initial_state());
    ode.advance(2.0);
    const double x2 = m.position(ode.state().data(), 1);
    const double expected = (p.Kf * U / p.R) / p.kp2 / (p.k2 + p.k1 * p.kp1 / p.kp2);
    EXPECT_NEAR(x2, expected, 1e-8) << U;
    EXPECT_NEAR(ode.state()[0], U / p.R, 1e-9);  // I = U/R
  }
}

// A step at t > 0 is a breakpoint: the integrator stops there and restarts, and nothing moves before it.
TEST(StaticLimit, DelayedStepRestartsAtTheBreakpoint) {
  const DynamicModel m = make_amplifier_model(paper_parameters());
  const StepInput in(0, 2, 0.25);
  OdeIntegrator ode(m, in, {}, 0.0, m.initial_state());
  ode.advance(0.25);
  EXPECT_EQ(ode.state()[0], 0.0);
  EXPECT_EQ(ode.stats().restarts, 1);
  ode.advance(0.3);
  EXPECT_GT(ode.state()[1], 0.0);
}
