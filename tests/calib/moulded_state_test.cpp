// The rolling diaphragm's moulded natural state (calib/moulded_state.hpp): the prestrain field's properties,
// and the installation solve on the example's RD.
#include "tests/support/program.hpp"
#include "calib/case_config.hpp"
#include "calib/diaphragm_sweep.hpp"
#include "calib/moulded_state.hpp"
#include "fem/point_kernel.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

using namespace diaphragm;

namespace {

mesh::RollingDiaphragm example_rd() {
  mesh::RollingDiaphragm rd;
  rd.bore_diameter = 16, rd.piston_diameter = 10, rd.wall_thickness = 0.7, rd.skirt_length = 6, rd.fillet_radius = 0.3;
  rd.moulded = true;
  return rd;
}

std::string example() { return diaphragm::testing::slurp(std::string(DIAPHRAGM_SOURCE_DIR) + "/examples/hfam.toml"); }

}  // namespace

// Every stretch is isochoric; on the mid-surface of the U the meridian is not stretched (inextensible), on
// the faces it is 1 +- t / (2 rho); the hoop stretch is r / r_moulded with the face on piston and bore the
// hat's inside; across z = zf (U to wall) the hoop stretch is continuous. Exact up to rounding (1e-12).
TEST(MouldedState, TheSkirtMapsOntoAStraightCylinder) {
  const auto rd = example_rd();
  const auto P = calib::moulded_state(rd);
  const double rp = 5, rb = 8, t = 0.7, rm = 6.5, Rm = 6.5, rho = 1.5 - 0.35, zf = -6;
  for (double z : {-6.2, -6.8, -7.3, -3.0, -0.5, 0.3})
    for (double r : {0.5, 4.9, 5.2, 5.5, 5.69, 7.31, 7.5, 7.9, 8.2, 10.0}) {
      const auto p = P(Eigen::Vector2d(r, z));
      EXPECT_NEAR(p.along * p.normal * p.hoop, 1.0, 1e-12) << r << ", " << z;
      EXPECT_NEAR(p.c * p.c + p.s * p.s, 1.0, 1e-12);
    }
  // The U: mid-surface, the liquid (concave) face and the outer face at its bottom.
  const auto mid = P(Eigen::Vector2d(rm, zf - rho)), in = P(Eigen::Vector2d(rm, zf - rho + t / 2)),
             out = P(Eigen::Vector2d(rm, zf - rho - t / 2));
  EXPECT_NEAR(mid.along, 1.0, 1e-12);
  EXPECT_NEAR(in.along, 1 - t / (2 * rho), 1e-12);
  EXPECT_NEAR(out.along, 1 + t / (2 * rho), 1e-12);
  EXPECT_NEAR(in.hoop, rm / (Rm + t / 2), 1e-12);
  EXPECT_NEAR(out.hoop, rm / (Rm - t / 2), 1e-12);
  // The walls: the piston face is the hat's inside; the bore wall is turned inside out.
  EXPECT_NEAR(P(Eigen::Vector2d(rp, -3)).hoop, rp / (Rm - t / 2), 1e-12);
  EXPECT_NEAR(P(Eigen::Vector2d(rb, -3)).hoop, rb / (Rm - t / 2), 1e-12);
  EXPECT_NEAR(P(Eigen::Vector2d(rb - t, -3)).hoop, (rb - t) / (Rm + t / 2), 1e-12);
  // The hoop stretch is continuous from the U into both walls; the meridional one jumps by zeta / rho, as the
  // mounted curvature does (line to arc), off the mid-surface only.
  for (double r : {5.1, 5.5, 5.35, 7.4, 7.65, 7.9}) {
    const auto a = P(Eigen::Vector2d(r, zf - 1e-9)), b = P(Eigen::Vector2d(r, zf + 1e-9));
    EXPECT_NEAR(a.hoop, b.hoop, 1e-8) << r;
    const double zeta = r < rm ? rp + t / 2 - r : r - (rb - t / 2);
    EXPECT_NEAR(a.along - b.along, zeta / rho, 1e-8) << r;
  }
  // The crown is as moulded (the axis included: no 0 / 0).
  const auto axis = P(Eigen::Vector2d(0, 0.3));
  EXPECT_EQ(axis.hoop, 1.0);
  EXPECT_EQ(axis.along, 1.0);
}

// A skirt moulded at the piston wall's mid-surface leaves the piston wall stress-free and stretches the bore
// wall round by (rb - t/2) / (rp + t/2).
TEST(MouldedState, MouldedOnThePistonLeavesThePistonWallAsIs) {
  auto rd = example_rd();
  rd.moulded_diameter = 10.7;
  const auto P = calib::moulded_state(rd);
  EXPECT_NEAR(P(Eigen::Vector2d(5.35, -3)).hoop, 1.0, 1e-12);
  EXPECT_NEAR(P(Eigen::Vector2d(7.65, -3)).hoop, 7.65 / 5.35, 1e-12);
  EXPECT_THROW(
      {
        rd.moulded_diameter = 9;
        rd.validate();
      },
      InputError);
}

// The example's RD with a 0.4 mm wall installs: the natural state steps on at x = 0, the installed state is
// recorded (its stresses, the force on the held piston); the moulded U pulls the bore wall inwards (hoop
// stretch above 1 there) and the sweep goes on from it. With the calibrated 0.70 mm wall the U's bending
// (1 - t / 2 rho = 0.70 on the concave face) creases it during the installation: the sweep fails saying so.
TEST(MouldedState, TheInstallationSolveRecordsTheInstalledStateOrTheCreaseThatStopsIt) {
  auto sweep = [](const std::string& wall) {
    calib::Case c = calib::build_case_from_text(
        example(), "hfam.toml",
        {{"rd.natural_state", "moulded"}, {"rd.wall_thickness", wall}, {"characterise.rd.x_max", "0.5"},
         {"characterise.rd.x_min", "0"}, {"characterise.rd.fit", "[0, 0.5]"}});
    calib::mesh_case(c);
    const calib::DiaphragmCase* d = c.find("rd");
    EXPECT_NE(d, nullptr);
    calib::StrokeSweepOptions o = d->options.sweep;
    o.pressure = 0;
    return calib::sweep_stroke(d->setup, o);
  };
  const calib::SweepResult thin = sweep("0.4");
  ASSERT_TRUE(thin.completed()) << thin.failure->message;
  ASSERT_TRUE(thin.installed);
  EXPECT_GT(thin.installed->max_von_mises_MPa, 0.3);  // a hoop stretch of 1.2 alone is ~1.3 MPa
  EXPECT_LT(thin.installed->max_von_mises_MPa, 30.0);
  EXPECT_NEAR(thin.rows.front().x_mm, 0.0, 1e-12);
  EXPECT_EQ(thin.rows.front().F_N, thin.installed->F_N);
  const calib::SweepResult thick = sweep("0.7009");
  ASSERT_FALSE(thick.completed());
  EXPECT_NE(thick.failure->message.find("creases on installation"), std::string::npos) << thick.failure->message;
  EXPECT_EQ(thick.failure->phase, "install");
}
