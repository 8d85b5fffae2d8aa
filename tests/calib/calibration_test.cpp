// Geometry calibration (calib/calibration.hpp): a known answer (a flat annulus whose thickness is recovered
// from the force it produced), finite-difference sensitivities against central ones, an unreachable target
// reported with its active bound, and input errors named.
#include "calib/calibration.hpp"
#include "calib/case_config.hpp"
#include "calib/characterise.hpp"
#include "common/error.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

using namespace diaphragm;

namespace {

// A flat annulus (r 2..8 mm, thickness 1 mm: the z of the two upper corners) bonded to a hub, clamped outside,
// liquid on top; a short stroke at p = 0 (three stations). A coarse mesh: the test is about the calibration.
const std::string kAnnulus = R"(
[[profile]]
name = "ring"
segments = [
  { start = [2.0, 0.0], end = [8.0, 0.0], tags = ["free"] },
  { end = [8.0, 1.0], tags = ["clamp"] },
  { end = [2.0, 1.0], tags = ["wetted"] },
  { end = [2.0, 0.0], tags = ["shaft"] },
]
[profile.mesh]
size = 0.3
min_elements_through_thickness = 0
[characterise.ring]
x_min = 0.0
x_max = 0.2
step = 0.1
pressures = [0.0]
)";

const char* kThickness = R"(
[[calibrate.parameter]]
name = "thickness"
keys = ["profile[0].segments[1].end[1]", "profile[0].segments[2].end[1]"]
lo = 0.6
hi = HI
start = 0.8
)";

std::string with(std::string s, const std::string& what, const std::string& by) {
  const auto i = s.find(what);
  if (i != std::string::npos) s.replace(i, what.size(), by);
  return s;
}

// The force at 0.2 mm stroke of the annulus as built (thickness 1 mm): the target the calibration must reproduce.
double truth_force() {
  calib::Case c = calib::build_case_from_text(kAnnulus, "ring.toml");
  calib::mesh_case(c);
  const calib::Result r = calib::characterise(c);
  EXPECT_TRUE(r.ok());
  return r.diaphragms.at(0).coefficients.sweeps.at(0).rows.back().F_N;
}

std::string plan_text(double force, double hi, const std::string& extra = "") {
  return kAnnulus + with(kThickness, "HI", std::to_string(hi)) +
         "[[calibrate.target]]\nquantity = \"force\"\ndiaphragm = \"ring\"\nat = 0.2\nvalue = " +
         std::to_string(force) + "\nrelative_tolerance = 1e-4\n" + extra;
}

std::string error_of(const std::string& text) {
  try {
    (void)calib::load_calibration_text(text, "bad.toml");
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace

TEST(Calibration, RecoversTheThicknessOfAnAnnulusFromItsForce) {
  // Known answer: the force of the 1 mm annulus as target, start 0.8 mm. The last linearisation is on a
  // fresh mesh of the calibrated geometry, the same mesh as the truth's once the thickness agrees to the
  // mesher's resolution, so the answer is exact up to the stopping test: |r| < 0.01 of a 1e-4 relative
  // tolerance, 1e-6 in force, about 1e-6 in thickness (F ~ t^1..3). 1e-3 is the required bound.
  const double F = truth_force();
  const calib::CalibrationPlan plan = calib::load_calibration_text(plan_text(F, 1.4), "ring.toml");
  ASSERT_EQ(plan.continuous(), 1u);
  ASSERT_EQ(plan.parameters[0].diaphragms, std::vector<std::string>{"ring"});
  const calib::CalibrationResult r = calib::calibrate(plan);
  ASSERT_TRUE(r.ok) << r.status;
  EXPECT_NEAR(r.theta.at(0), 1.0, 1e-3) << r.status;
  EXPECT_TRUE(r.all_met);
  EXPECT_TRUE(r.targets.at(0).met);
  EXPECT_TRUE(r.parameters.at(0).active_bound.empty());
  EXPECT_LE(r.iterations, 15);
  // The fitted values as overrides of both keys.
  ASSERT_EQ(r.fitted.size(), 2u);
  EXPECT_EQ(r.fitted[0].key, "profile[0].segments[1].end[1]");
}

TEST(Calibration, ForwardSensitivitiesAgreeWithCentralOnes) {
  // d(force, kv)/d(thickness) at 0.9 mm by forward and by central differences on the morphed mesh (fixed
  // topology). Forward differences carry the truncation error h f''/2 with h = 1e-3 of the 0.8 mm bound range;
  // relative to f' that is about h / t ~ 1e-3 for a power law in t: 1e-2 allowed. A fresh mesh per point
  // would make the difference of two discretisations, not a derivative.
  const std::string text =
      plan_text(1.0, 1.4, "[[calibrate.target]]\nquantity = \"kv\"\ndiaphragm = \"ring\"\nvalue = 100\n");
  const calib::CalibrationPlan plan = calib::load_calibration_text(text, "ring.toml");
  std::string why;
  const auto fwd = calib::linearise(plan, {0.9}, {}, false, &why);
  ASSERT_TRUE(fwd) << why;
  const auto cen = calib::linearise(plan, {0.9}, {}, true, &why);
  ASSERT_TRUE(cen) << why;
  ASSERT_EQ(fwd->J.rows(), 2);
  for (Eigen::Index j = 0; j < 2; ++j) {
    EXPECT_NE(cen->J(j, 0), 0.0);
    EXPECT_NEAR(fwd->J(j, 0) / cen->J(j, 0), 1.0, 1e-2) << "target " << j;
  }
  EXPECT_GT(cen->J(0, 0), 0);  // a thicker ring is stiffer: more force at the same stroke
}

TEST(Calibration, AnUnreachableTargetIsReportedWithItsActiveBound) {
  // Three times the 1 mm force with the thickness bounded by 1.2 mm: the best is the upper bound, and the
  // result says so instead of claiming the target.
  const double F = truth_force();
  calib::CalibrationPlan plan = calib::load_calibration_text(plan_text(3 * F, 1.2), "ring.toml");
  const calib::CalibrationResult r = calib::calibrate(plan);
  ASSERT_TRUE(r.ok) << r.status;
  EXPECT_FALSE(r.all_met);
  EXPECT_FALSE(r.targets.at(0).met);
  EXPECT_EQ(r.parameters.at(0).active_bound, "upper");
  EXPECT_NEAR(r.theta.at(0), 1.2, 1e-3);
  EXPECT_LT(r.targets.at(0).achieved, 3 * F);
}

TEST(Calibration, InputErrorsNameTheKey) {
  const std::string base = kAnnulus + with(kThickness, "HI", "1.4");
  const std::string target = "[[calibrate.target]]\nquantity = \"k\"\ndiaphragm = \"ring\"\nvalue = 1\n";
  auto has = [](const std::string& s, const std::string& p) { return s.find(p) != std::string::npos; };
  EXPECT_TRUE(has(error_of(kAnnulus), "calibrate")) << error_of(kAnnulus);
  EXPECT_TRUE(has(error_of(base + target + "[calibrate]\nfoo = 1\n"), "calibrate.foo"));
  EXPECT_TRUE(has(error_of(base), "target")) << error_of(base);
  const std::string e1 = error_of(with(base, "hi = 1.4", "hi = 0.5") + target);
  EXPECT_TRUE(has(e1, "hi") && has(e1, "must be above lo")) << e1;
  const std::string e2 = error_of(base + with(target, "\"k\"", "\"stiffness\""));
  EXPECT_TRUE(has(e2, "quantity")) << e2;
  const std::string e3 = error_of(base + with(target, "\"ring\"", "\"rd\""));
  EXPECT_TRUE(has(e3, "no diaphragm named 'rd'")) << e3;
  const std::string e4 = error_of(with(base, "start = 0.8", "start = 2.0") + target);
  EXPECT_TRUE(has(e4, "start") && has(e4, "outside")) << e4;
  const std::string e5 =
      error_of(kAnnulus + "[[calibrate.parameter]]\nkey = \"material.C10\"\nlo = 0.1\nhi = 2\n" + target);
  EXPECT_TRUE(has(e5, "material.C10") && has(e5, "start")) << e5;
  const std::string e6 = error_of(base + "[[calibrate.target]]\nquantity = \"kp1\"\nvalue = 4\n");
  EXPECT_TRUE(has(e6, "amplifier pair")) << e6;
  const std::string e7 = error_of(
      kAnnulus + "[[calibrate.parameter]]\nkey = \"profile[0].mesh.sizes\"\nlo = 0.1\nhi = 2\nstart = 0.5\n" + target);
  EXPECT_TRUE(has(e7, "sizes")) << e7;
}

TEST(Calibration, CalibratedTextKeepsCommentsAndParsesToTheFittedValues) {
  const std::string text = "[rd]   # the RD\nwall_thickness = 0.6   # mm, a guess\nbore_diameter = 16.0\n";
  const std::string out = calib::text_with_values(text, "x.toml", {{"rd.wall_thickness", "0.75"}});
  EXPECT_NE(out.find("wall_thickness = 0.75"), std::string::npos) << out;
  EXPECT_NE(out.find("# mm, a guess"), std::string::npos) << out;
  EXPECT_NE(out.find("bore_diameter = 16.0"), std::string::npos) << out;
  // Indexed keys: re-serialised, values replaced.
  const std::string o2 = calib::text_with_values(kAnnulus, "ring.toml", {{"profile[0].segments[1].end[1]", "1.25"}});
  const calib::Case c = calib::build_case_from_text(o2, "ring2.toml");
  EXPECT_NEAR(c.diaphragms.at(0).meshing.geometry.profile.edges.at(1).end.y(), 1.25, 1e-12);
}

TEST(Calibration, DiscreteValuesAreEnumeratedAndTheBestKept) {
  // The thickness as a discrete parameter (as cd.corrugations would be): each value is evaluated (no
  // continuous parameter left) and the one that reproduces the 1 mm force is kept, exactly.
  const double F = truth_force();
  const std::string text = kAnnulus +
                           "[[calibrate.parameter]]\nname = \"thickness\"\nkeys = [\"profile[0].segments[1].end[1]\", "
                           "\"profile[0].segments[2].end[1]\"]\nvalues = [0.9, 1.0, 1.1]\n"
                           "[[calibrate.target]]\nquantity = \"force\"\ndiaphragm = \"ring\"\nat = 0.2\nvalue = " +
                           std::to_string(F) + "\nrelative_tolerance = 1e-3\n";
  const calib::CalibrationPlan plan = calib::load_calibration_text(text, "ring.toml");
  ASSERT_EQ(plan.continuous(), 0u);
  const calib::CalibrationResult r = calib::calibrate(plan);
  ASSERT_TRUE(r.ok) << r.status;
  EXPECT_EQ(r.parameters.at(0).choice, "1");
  EXPECT_TRUE(r.all_met);
  EXPECT_EQ(r.notes.size(), 3u);  // "tried ..." per value
}
