// The discrepancy workflow on data in which an effect is hidden: a seeded generator makes measured
// datasets from the model with one hidden effect at a realistic size plus measurement noise; the workflow,
// told nothing, must name it, recover its parameter within its 95 % interval, and bring the gap within 1.5
// times the noise floor and below half of the gap before. A control dataset (nominal values a few percent off,
// no effect) must give none; two hidden effects must both be found.
//
// The data are short and coarse for the suite's time (four frequencies, two analysed periods, 200 samples per
// period, 0.5 % noise); bench/diagnose_bench.sh runs the nine-frequency case.
#include "dynamics/diagnose/diagnose.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "dynamics/effects.hpp"
#include "tests/diagnose/generator.hpp"

namespace fs = std::filesystem;
using namespace diaphragm;
using diaphragm::diagnose::Diagnosis;

namespace {

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("diaphragm_diagnose_test_" + std::to_string(::getpid())) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// The rig as built: Table 6 with the nominal values a few percent off (what recalibration must absorb).
dynamics::ParameterSet perturbed(const dynamics::ParameterSet& given) {
  dynamics::ParameterSet p = given;
  for (const auto& [name, factor] : std::vector<std::pair<std::string, double>>{
           {"Kf", 1.03}, {"R", 0.98}, {"k1", 0.96}, {"k2", 1.04}, {"m2", 1.02}, {"cv1", 1.06}, {"Ff1", 0.95}})
    p.set(name, p.get(name) * factor);
  return p;
}

struct Hidden {
  std::string effect, parameter;
  double value;
};
// Named in test listings (otherwise GoogleTest prints the object's bytes).
void PrintTo(const Hidden& h, std::ostream* os) { *os << h.effect << " (" << h.parameter << " = " << h.value << ")"; }

Diagnosis run(const std::string& name, const dynamics::ParameterSet& given, const std::vector<Hidden>& hidden,
              unsigned seed, double x2_delay_s = 0, const diaphragm::diagnose::DiagnoseOptions& options = {}) {
  diaphragm::testing::DatasetSpec spec;
  spec.x2_delay_s = x2_delay_s;
  spec.truth = perturbed(given);
  for (const auto& h : hidden) {
    spec.truth = dynamics::with_effect(spec.truth, h.effect);
    spec.truth.set(h.parameter, h.value);
  }
  spec.seed = seed;
  spec.name = name;
  const fs::path dir = scratch(name);
  diaphragm::testing::write_dataset(dir.string(), spec);
  return diaphragm::diagnose::diagnose(diaphragm::diagnose::read_dataset(dir.string()), given, options);
}

const diaphragm::diagnose::Estimate* estimate(const Diagnosis& d, const std::string& name) {
  for (const auto& e : d.final_model.estimates)
    if (e.name == name) return &e;
  return nullptr;
}

void expect_found(const Diagnosis& d, const std::vector<Hidden>& hidden) {
  ASSERT_EQ(d.effects_added.size(), hidden.size()) << "verdict " << d.missing_effect;
  for (const auto& h : hidden) {
    EXPECT_NE(std::find(d.effects_added.begin(), d.effects_added.end(), h.effect), d.effects_added.end()) << h.effect;
    const auto* e = estimate(d, h.parameter);
    ASSERT_NE(e, nullptr) << h.parameter;
    EXPECT_LE(e->lo, h.value) << h.parameter << " = " << e->value << " +- " << e->sigma;
    EXPECT_GE(e->hi, h.value) << h.parameter << " = " << e->value << " +- " << e->sigma;
  }
  EXPECT_LE(d.final_model.gap.x2, 1.5 * d.before.noise_floor);
  EXPECT_LT(d.final_model.gap.x2, 0.5 * d.before.x2);
}

}  // namespace

class HiddenEffect : public ::testing::TestWithParam<Hidden> {};

TEST_P(HiddenEffect, IsNamedRecoveredAndClosesTheGap) {
  const Hidden h = GetParam();
  dynamics::ParameterSet given = dynamics::paper_parameters();
  // Friction misjudged: the given Ff1 is 0.6 N, the rig has 2 N more (beyond the factor 3 recalibration allows).
  if (h.effect == "coulomb_friction") given.set("Ff1", 0.6);
  const Diagnosis d = run(h.effect, given, {h}, 11);
  EXPECT_EQ(d.missing_effect, h.effect);
  expect_found(d, {h});
}

// Realistic sizes: a back-EMF of 60 % of the ideal motor's, trapped air that lets the chamber give ~0.1 mm,
// liquid weighing a quarter of the RD shaft, 2 N of unaccounted friction, 0.3 mm of RD stroke pre-filled,
// a 3 ms sensor lag.
INSTANTIATE_TEST_SUITE_P(Diagnose, HiddenEffect,
                         ::testing::Values(Hidden{"back_emf", "Ke", 15}, Hidden{"fluid_compliance", "Cf", 0.04},
                                           Hidden{"fluid_inertia", "mf", 0.05}, Hidden{"coulomb_friction", "Fc", 2.0},
                                           Hidden{"initial_volume", "x0", 0.3}, Hidden{"sensor_delay", "Td", 0.003}),
                         [](const auto& info) { return info.param.effect; });

TEST(Diagnose, ControlDatasetIsExplainedByRecalibration) {
  const Diagnosis d = run("control", dynamics::paper_parameters(), {}, 12);
  EXPECT_EQ(d.missing_effect, "none");
  EXPECT_TRUE(d.effects_added.empty());
  EXPECT_LE(d.recalibrated.gap.x2, 1.5 * d.before.noise_floor);
}

TEST(Diagnose, TwoHiddenEffectsAreBothFound) {
  const std::vector<Hidden> both = {{"back_emf", "Ke", 15}, {"sensor_delay", "Td", 0.003}};
  const Diagnosis d = run("two", dynamics::paper_parameters(), both, 13);
  expect_found(d, both);
}

// A lag on the x2 sensor alone (4 ms: its own electronics) against candidates none of which can produce it
// (back-EMF, an initial-volume offset): the verdict must not be "none" while the recalibrated gap stays well
// above the noise; it is "unexplained", on x2, by how much. (With the whole library a compliance between the
// shafts, which also makes x2 lag, is named instead: telling a sensor's lag from physics is the per-channel
// candidates' job.)
TEST(Diagnose, AGapNoCandidateExplainsIsUnexplainedNotNone) {
  diaphragm::diagnose::DiagnoseOptions o;
  o.candidates = {"back_emf", "initial_volume"};
  const Diagnosis d = run("x2_lag", dynamics::paper_parameters(), {}, 14, 0.004, o);
  EXPECT_TRUE(d.effects_added.empty()) << d.effects_added.front();
  EXPECT_EQ(d.verdict, "unexplained");
  EXPECT_EQ(d.missing_effect, "unexplained");
  EXPECT_EQ(d.worst_signal, "x2_mm");
  EXPECT_GT(d.worst_ratio, d.explained_multiple);
  EXPECT_GT(d.recalibrated.gap.x2, d.explained_multiple * d.before.noise_floor);
  EXPECT_FALSE(d.findings_recalibrated.empty());  // where, for the report
}
