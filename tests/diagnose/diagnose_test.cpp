// The discrepancy workflow on data in which an effect is hidden: a seeded generator makes measured
// datasets from the model with one hidden effect at a realistic size plus measurement noise; the workflow,
// told nothing, must name it, recover its parameter within its 95 % interval, and bring the gap within 1.5
// times the noise floor and below half of the gap before. A control dataset (nominal values a few percent off,
// no effect) must give none; two and three hidden effects must each be found.
//
// The data are short and coarse for the suite's time (four frequencies, two analysed periods, 200 samples per
// period, 0.5 % noise); bench/diagnose_bench.sh runs the nine-frequency case.
#include "dynamics/diagnose/diagnose.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <map>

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
              unsigned seed, double x2_delay_s = 0, const diaphragm::diagnose::DiagnoseOptions& options = {},
              const diaphragm::testing::DatasetSpec& base = {}) {
  diaphragm::testing::DatasetSpec spec = base;
  spec.x2_delay_s = x2_delay_s;
  spec.truth = perturbed(given);
  for (const auto& h : hidden) {
    if (h.effect == "sensor_delay_x2") {  // the generator's own, not the model's sensor
      spec.x2_delay_s = h.value;
      continue;
    }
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

// Several effects at once, each named in its own round with the gap shrinking after each, and the search
// stopping when no further candidate pays for itself (the counts are exact).
// The gap as the worst fitted signal's over its noise floor (each averaged over the experiments): x2's alone
// may rise a little when a round fixes the current.
double worst_gap_over_noise(const diaphragm::diagnose::GapReport& g) {
  std::map<std::string, std::pair<double, double>> sum;
  for (const auto& e : g.experiments)
    for (const auto& s : e.signals)
      if (s.fitted) sum[s.name].first += s.gap, sum[s.name].second += s.noise_floor;
  double worst = 0;
  for (const auto& [name, v] : sum) worst = std::max(worst, v.first / v.second);
  return worst;
}

void expect_rounds_shrink(const Diagnosis& d) {
  double gap = worst_gap_over_noise(d.recalibrated.gap);
  for (std::size_t k = 0; k < d.effects_added.size(); ++k) {
    ASSERT_LT(k, d.rounds.size());
    EXPECT_EQ(d.rounds[k].winner, d.effects_added[k]);
    const auto& w = *std::find_if(d.rounds[k].candidates.begin(), d.rounds[k].candidates.end(),
                                  [&](const auto& c) { return c.id == d.rounds[k].winner; });
    const double now = worst_gap_over_noise(w.model.gap);
    EXPECT_LT(now, gap) << "round " << k + 1 << ": " << w.id;
    gap = now;
  }
}

TEST(Diagnose, TwoHiddenEffectsAreBothFound) {
  const std::vector<Hidden> both = {{"back_emf", "Ke", 15}, {"sensor_delay", "Td", 0.003}};
  const Diagnosis d = run("two", dynamics::paper_parameters(), both, 13);
  expect_found(d, both);
  expect_rounds_shrink(d);
}

// What a rig most often has: a motor with back-EMF and air in the liquid, here with the chamber over-filled.
// (A lagging x2 sensor in place of the pre-fill is not separable from more air at four frequencies and 0.5 %
// noise: a compliance 4 times the truth fits x2's lag to within 1.2 times the noise.)
TEST(Diagnose, ThreeHiddenEffectsAreEachNamed) {
  const std::vector<Hidden> three = {
      {"back_emf", "Ke", 15}, {"fluid_compliance", "Cf", 0.04}, {"initial_volume", "x0", 0.3}};
  const Diagnosis d = run("three", dynamics::paper_parameters(), three, 17);
  expect_found(d, three);
  expect_rounds_shrink(d);
  EXPECT_EQ(d.verdict, "named");
}

// A lag on the x2 sensor alone (4 ms: its own electronics) against candidates none of which can produce it
// (back-EMF, an initial-volume offset): the verdict must not be "none" while the recalibrated gap stays well
// above the noise; it is "unexplained", on x2, by how much. (With the whole library the x2 sensor's own delay
// is named: the next test.)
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

// The same lag with the whole library: the x2 sensor's own delay, not a compliance between the shafts (which
// also delays x2, but the current's and x1's responses with it), and not the delay common to x1 and x2.
TEST(Diagnose, ALagOnOneChannelIsThatChannelsDelay) {
  const Diagnosis d = run("x2_lag_all", dynamics::paper_parameters(), {}, 14, 0.004);
  ASSERT_FALSE(d.effects_added.empty()) << d.verdict;
  EXPECT_EQ(d.effects_added.front(), "sensor_delay_x2");
  EXPECT_EQ(d.effects_added.size(), 1u);
  const auto* e = estimate(d, "Td_x2");
  ASSERT_NE(e, nullptr);
  EXPECT_LE(e->lo, 0.004);
  EXPECT_GE(e->hi, 0.004);
  EXPECT_LE(d.final_model.gap.x2, 1.5 * d.before.noise_floor);
}

// An x1 sensor reading 0.2 mm high: its own offset, not the chamber's pre-fill (which moves x2 and the
// forces too).
TEST(Diagnose, AnOffsetOnOneChannelIsThatChannelsOffset) {
  diaphragm::testing::DatasetSpec spec;
  spec.offset["x1_mm"] = 0.2;
  const Diagnosis d = run("x1_offset", dynamics::paper_parameters(), {}, 15, 0, {}, spec);
  ASSERT_FALSE(d.effects_added.empty()) << d.verdict;
  EXPECT_EQ(d.effects_added.front(), "sensor_offset_x1");
  const auto* e = estimate(d, "o_x1");
  ASSERT_NE(e, nullptr);
  EXPECT_LE(e->lo, 0.2);
  EXPECT_GE(e->hi, 0.2);
}

// A gain error of the x2 sensor (+25 %, beyond kp1's 10 % uncertainty) reads like a smaller kp1: the
// workflow names it, and says that kp1 is the alternative the data cannot rule out.
TEST(Diagnose, AGainOnOneChannelIsNamedWithTheParameterItMimics) {
  diaphragm::testing::DatasetSpec spec;
  spec.gain["x2_mm"] = 0.25;
  const Diagnosis d = run("x2_gain", dynamics::paper_parameters(), {}, 16, 0, {}, spec);
  ASSERT_FALSE(d.effects_added.empty()) << d.verdict;
  EXPECT_EQ(d.effects_added.front(), "sensor_gain_x2");
  ASSERT_FALSE(d.rounds.empty());
  const auto& alt = d.rounds.front().alternatives;
  EXPECT_TRUE(std::any_of(alt.begin(), alt.end(), [](const std::string& a) { return a.rfind("kp1", 0) == 0; }))
      << (alt.empty() ? "no alternatives" : alt.front());
  const auto* e = estimate(d, "g_x2");
  ASSERT_NE(e, nullptr);
  EXPECT_LE(e->lo, 0.25);
  EXPECT_GE(e->hi, 0.25);
}
