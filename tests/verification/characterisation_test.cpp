// Verification: the characterisation path (mesh -> sweep -> coefficients) against independent
// references, and the rolling diaphragm rolling over its whole stroke.
#include "calib/characterisation.hpp"
#include "fem/crease.hpp"
#include "fem/solve.hpp"
#include "mesh/mesher.hpp"
#include "mesh/rolling_diaphragm.hpp"
#include "mesh/structured.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

using namespace diaphragm;

namespace {

mesh::Edge segment(mesh::Vec2 a, mesh::Vec2 b, mesh::RoleSet tags) {
  mesh::Edge e;
  e.start = a;
  e.end = b;
  e.tags = tags;
  return e;
}

materials::RubberSpec hnbr() { return materials::rubber_from_shore("HNBR70", 70, 0.25); }

}  // namespace

TEST(Characterisation, FlatAnnulusWithRigidCentreAgainstAFineStructuredMesh) {
  // Annulus R 2..10 mm, 1 mm thick, bonded to the shaft inside, clamped outside, liquid below; shaft at
  // 0.5 mm. CGAL mesh at the default-like size through the characterisation sweep, against a structured mesh
  // with 20x smaller elements solved directly: force and displaced volume within 1% (the required bound; the
  // singular corners make the force converge like h^1.5, ~0.45% apart here).
  using mesh::Role;
  mesh::Profile prof{{segment({2, 0}, {10, 0}, mesh::bit(Role::wetted)), segment({10, 0}, {10, 1}, mesh::bit(Role::clamp)),
                      segment({10, 1}, {2, 1}, mesh::bit(Role::free)), segment({2, 1}, {2, 0}, mesh::bit(Role::shaft))}};
  mesh::MeshOptions mo;
  mo.size = 0.25;
  calib::DiaphragmSetup setup;
  setup.name = "annulus";
  setup.mesh = std::make_shared<mesh::Mesh>(mesh::generate_mesh(prof, mo).mesh);
  setup.material = hnbr().make();
  calib::StrokeSweepOptions so;
  so.x_min = 0, so.x_max = 0.5, so.step = 0.5;
  const calib::SweepResult s = calib::sweep_stroke(setup, so);
  ASSERT_TRUE(s.completed()) << s.failure->message;
  ASSERT_EQ(s.rows.size(), 2u);
  const double F = s.rows.back().F_N, V = s.rows.back().V_mm3;

  fem::Model ref;
  auto m = mesh::rectangle_mesh(2, 10, 0, 1, 160, 16);
  // rectangle tags: bottom, right, top, left -> wetted, clamp, free, shaft
  m.tag_names = {"wetted", "clamp", "free", "shaft"};
  ref.mesh = std::make_shared<mesh::Mesh>(std::move(m));
  ref.material = hnbr().make();
  ref.displacements = {{"clamp", fem::kR, 0.0}, {"clamp", fem::kZ, 0.0}};
  ref.shaft = fem::RigidShaft{"shaft", false, 0.5};
  ref.liquid = fem::LiquidPressure{"wetted", 0.0};
  fem::SolvedProblem r = fem::solve(ref, {});
  ASSERT_TRUE(r.summary.completed) << r.summary.failure;
  const double F_ref = r.solid->shaft_force(r.x), V_ref = -r.solid->liquid_volume_change(r.x);
  std::printf("  CGAL %d elements: F = %.6f N, V = %.4f mm^3; structured %zu elements: F = %.6f N, V = %.4f mm^3\n",
              s.stats.elements, F, V, r.solid->mesh().triangles.size(), F_ref, V_ref);
  EXPECT_NEAR(F / F_ref, 1.0, 0.01);
  EXPECT_NEAR(V / V_ref, 1.0, 0.01);
  // The liquid is below and the shaft moves up, away from it: the chamber gains |V|, which lies between the
  // rigid centre's pi 2^2 x and the whole disc's pi 10^2 x.
  EXPECT_LT(V, 0);
  EXPECT_GT(-V, std::numbers::pi * 4 * 0.5);
  EXPECT_LT(-V, std::numbers::pi * 100 * 0.5);
}

TEST(Characterisation, RollingDiaphragmRollsUntilItsConcaveFaceCreases) {
  // The default RD (16 mm bore, 10 mm piston, 0.6 mm wall), -1..6 mm at p = 0: every station up to the crease
  // converges, the convolution touches the piston and the bore at every station off zero, no node penetrates
  // beyond the tolerance, and the displaced volume per stroke is the rolling diaphragm's effective area
  // pi/4 ((D + d)/2)^2 = 132.7 mm^2 within 3% (the classical mean-diameter rule). Rolling bends the bore-side
  // wall into the convolution, compressing its concave face: lambda_n / lambda_t reaches Hong, Zhao & Suo's
  // 2.37 between 4 and 5 mm (2.01 at 4, 2.60 at 5 mm on this mesh), where the crease finding sits; past it
  // the mesh creases at its own scale and the first step that fails ends the branch (a finding, not a failure:
  // the sweep is complete), at 5 mm here.
  mesh::RollingDiaphragm rd;
  mesh::MeshOptions mo;  // default: 0.2 mm, three elements through the 0.6 mm wall
  calib::DiaphragmSetup setup;
  setup.name = "rd";
  setup.mesh = std::make_shared<mesh::Mesh>(mesh::generate_mesh(rd.profile(), mo).mesh);
  setup.rigid = rd.rigid_parts();
  setup.material = hnbr().make();
  setup.wall_thickness_mm = rd.wall_thickness;
  calib::CharacterisationOptions o;
  o.sweep.x_min = -1, o.sweep.x_max = 6, o.sweep.step = 1.0;
  o.pressures = {0.0};
  o.fit_lo = -1, o.fit_hi = 4;
  const calib::DiaphragmCoefficients c = calib::characterise_diaphragm(setup, o, hnbr().strength);
  const auto& s = c.sweeps.front();
  ASSERT_TRUE(s.completed()) << s.failure->message;
  ASSERT_EQ(s.stops.size(), 1u);
  EXPECT_EQ(s.stops[0].phase, "stroke +");
  EXPECT_GE(s.stops[0].crease_ratio, fem::kCreaseStretchRatio);
  EXPECT_GE(s.rows.back().x_mm, 4.0);
  int piston = -1, bore = -1;
  for (std::size_t k = 0; k < s.contact.part_names.size(); ++k) {
    if (s.contact.part_names[k] == "piston") piston = static_cast<int>(k);
    if (s.contact.part_names[k] == "bore") bore = static_cast<int>(k);
  }
  ASSERT_GE(piston, 0);
  ASSERT_GE(bore, 0);
  for (const auto& r : s.rows) {
    EXPECT_LE(r.max_penetration_mm, s.contact.gap_tolerance_mm) << "x = " << r.x_mm;
    EXPECT_EQ(r.surface_crossings, 0) << "x = " << r.x_mm;
    if (r.x_mm == 0) continue;
    EXPECT_GT(r.contact_length_mm[piston], 0.1) << "x = " << r.x_mm;
    EXPECT_GT(r.contact_length_mm[bore], 0.1) << "x = " << r.x_mm;
  }
  EXPECT_NEAR(c.volume_fit.slope / rd.effective_area(), 1.0, 0.03);
  EXPECT_GT(c.force_fit.slope, 0.5);  // a positive elastic slope (N/mm)
  ASSERT_TRUE(c.stress.crease);
  EXPECT_EQ(c.stress.crease->face, "concave");
  EXPECT_GT(c.stress.crease->onset, 4.0);
  EXPECT_LT(c.stress.crease->onset, 5.0);
  EXPECT_NEAR(c.stress.crease->r_mm, rd.bore_diameter / 2 - rd.wall_thickness, 0.05);  // the bore-side wall's face
  EXPECT_EQ(c.stress.usable_hi_by, "crease");
  EXPECT_NEAR(c.stress.usable_hi_mm, c.stress.crease->onset, 1e-12);
}

TEST(Characterisation, ForceControlSweepTracesTheDisplacementControlCurve) {
  // The annulus of the test above, swept both ways: in displacement control to x = +-0.6 mm, then in force
  // control to the forces found there. The force-controlled sweep must land on the same curve: at equal
  // force, the displacements agree within 0.5% (the required bound; both solve the same equations to the
  // Newton tolerance).
  using mesh::Role;
  mesh::Profile prof{{segment({2, 0}, {10, 0}, mesh::bit(Role::wetted)), segment({10, 0}, {10, 1}, mesh::bit(Role::clamp)),
                      segment({10, 1}, {2, 1}, mesh::bit(Role::free)), segment({2, 1}, {2, 0}, mesh::bit(Role::shaft))}};
  mesh::MeshOptions mo;
  mo.size = 0.5;
  calib::DiaphragmSetup setup;
  setup.name = "annulus";
  setup.mesh = std::make_shared<mesh::Mesh>(mesh::generate_mesh(prof, mo).mesh);
  setup.material = hnbr().make();
  calib::StrokeSweepOptions d;
  d.x_min = -0.6, d.x_max = 0.6, d.step = 0.6;
  const calib::SweepResult disp = calib::sweep_stroke(setup, d);
  ASSERT_TRUE(disp.completed()) << disp.failure->message;
  ASSERT_EQ(disp.rows.size(), 3u);
  calib::StrokeSweepOptions f;
  f.force_control = true;
  f.x_min = disp.rows.front().F_N, f.x_max = disp.rows.back().F_N;
  f.step = std::max(-f.x_min, f.x_max);
  const calib::SweepResult force = calib::sweep_stroke(setup, f);
  ASSERT_TRUE(force.completed()) << force.failure->message;
  ASSERT_EQ(force.rows.size(), 3u);
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_NEAR(force.rows[k].F_N, disp.rows[k].F_N, 1e-6 * (1 + std::abs(disp.rows[k].F_N)));
    EXPECT_NEAR(force.rows[k].x_mm, disp.rows[k].x_mm, 5e-3 * std::abs(disp.rows[k].x_mm) + 1e-9) << k;
    EXPECT_NEAR(force.rows[k].V_mm3, disp.rows[k].V_mm3, 5e-3 * std::abs(disp.rows[k].V_mm3) + 1e-9) << k;
  }
}
