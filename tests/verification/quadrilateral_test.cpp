// The foundation's verification cases (analytic_test.cpp) with the 9-node quadrilaterals: the Taylor-Hood
// Q2/Q1 element must pass them with the triangles' tolerances, whose reasons are restated beside each check.
#include "tests/support/program.hpp"
#include "calib/case_config.hpp"
#include "fem/loads.hpp"
#include "fem/verification.hpp"
#include "mesh/structured.hpp"
#include "tests/verification/thick_cylinder_error.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <numbers>
#include <vector>

using namespace diaphragm;
using namespace diaphragm::fem;

namespace {

constexpr auto kQuad = mesh::CellShape::quadrilateral;

materials::RubberSpec hnbr(double bulk_ratio = 1000, const std::string& law = "quadratic") {
  auto r = materials::rubber_from_shore("HNBR70", 70, 0.25);
  r.bulk_ratio = bulk_ratio;
  r.volumetric = law;
  return r;
}

void expect_rows(const VerificationCase& c) {
  ASSERT_TRUE(c.solved) << c.failure;
  for (const auto& r : c.rows) {
    std::printf("  %-50s computed %.8g  %s %.8g  rel. error %.2e (tol %.0e)\n", r.quantity.c_str(), r.computed,
                r.reference_name.c_str(), r.reference, r.relative_error(), r.tolerance);
    EXPECT_LE(r.relative_error(), r.tolerance) << r.quantity << " vs " << r.reference_name;
  }
}

}  // namespace

// Case 1: 1e-6 against the exact solution of the same compressible energy (a homogeneous deformation is in
// the Q2 space: only the Newton tolerance remains); 1e-3 against the incompressible formula (K/mu = 1000
// contributes ~5e-4).
TEST(QuadVerification, UniaxialTensionCylinder) {
  const VerificationCase c = uniaxial_tension_case(hnbr(), {1.5, 2.0}, 2, 4, {}, kQuad);
  EXPECT_EQ(c.elements, 8);
  expect_rows(c);
}

// Case 2, 0.3% (the required bound): the compressibility error ~5e-4 dominates the discretisation's.
TEST(QuadVerification, ThickCylinderInternalPressure) { expect_rows(thick_cylinder_case(hnbr(), 1.5, 8, {}, kQuad)); }

// Case 3, 0.3%: as case 2; curved boundaries exact at the nodes (isoparametric Q2, mid-side nodes on the arcs).
TEST(QuadVerification, ThickSphereInternalPressure) { expect_rows(thick_sphere_case(hnbr(), 1.5, 6, 8, {}, kQuad)); }

TEST(QuadVerification, ThickSphereIncompressible) {
  const VerificationCase c = thick_sphere_case(hnbr(1000, "incompressible"), 1.5, 6, 8, {}, kQuad);
  ASSERT_TRUE(c.solved) << c.failure;
  // 2e-4, the triangles' bound: with K = infinity only the discretisation error remains.
  for (const auto& r : c.rows) {
    std::printf("  %-50s rel. error %.2e\n", r.quantity.c_str(), r.relative_error());
    EXPECT_LE(r.relative_error(), 2e-4) << r.quantity;
  }
}

// Case 6, locking: a clamped circular plate (radius 10, thickness 1 mm) under a small uniform load. Q2/Q1
// gives the same centre deflection at K/mu = 1e4 as at 100 (the physical difference through nu is ~0.7%);
// the bilinear displacement quadrilateral on the same mesh locks.
namespace {
double plate_deflection(ElementType el, double bulk_ratio) {
  Model m;
  m.mesh = std::make_shared<mesh::Mesh>(mesh::rectangle_mesh(0, 10, 0, 1, 20, 2, kQuad));
  m.material = hnbr(bulk_ratio).make();
  m.element = el;
  m.displacements = {{"right", kR, 0.0}, {"right", kZ, 0.0}};
  m.loads.push_back(dead_traction("top", Eigen::Vector2d(0, -1e-4)));
  SolverSettings s;
  s.stepping.initial_step = 1.0;
  s.stepping.max_step = 1.0;
  SolvedProblem sp = solve(m, s);
  EXPECT_TRUE(sp.summary.completed) << sp.summary.failure;
  return -sp.solid->displacement(sp.x, 0).y();  // node 0 is (0, 0), the centre of the bottom face
}
}  // namespace

TEST(QuadVerification, Q2Q1DoesNotLockQ1Does) {
  const double th100 = plate_deflection(ElementType::TaylorHoodP2P1, 100);
  const double th1e4 = plate_deflection(ElementType::TaylorHoodP2P1, 1e4);
  const double q1_1e4 = plate_deflection(ElementType::DisplacementP1, 1e4);
  std::printf("  centre deflection (mm): Q2/Q1 K/mu=100 %.6g, 1e4 %.6g; Q1 1e4 %.6g\n", th100, th1e4, q1_1e4);
  EXPECT_NEAR(th1e4 / th100, 1.0, 0.02);
  EXPECT_LT(q1_1e4 / th1e4, 0.5);
}

// Triangles and quadrilaterals converge to the same thick-sphere solution: on the same 8 x 8 grid the two
// inner stretches agree far below either's error bound (each within 2e-4 of the exact 1.5, incompressible).
TEST(QuadVerification, QuadrilateralsAndTrianglesAgree) {
  const auto rubber = hnbr(1000, "incompressible");
  const VerificationCase q = thick_sphere_case(rubber, 1.5, 8, 8, {}, kQuad);
  const VerificationCase t = thick_sphere_case(rubber, 1.5, 8, 8, {});
  ASSERT_TRUE(q.solved && t.solved);
  std::printf("  inner stretch: quadrilaterals %.9f (%d elements), triangles %.9f (%d elements)\n", q.rows[0].computed,
              q.elements, t.rows[0].computed, t.elements);
  EXPECT_NEAR(q.rows[0].computed, t.rows[0].computed, 2e-4);
}

// Case 7 with quadrilaterals: the thick cylinder, incompressible, one row of nr quadrilaterals through the
// wall. Q2 displacements converge as h^3 in L2, P2's formal order (the biquadratic space holds the complete
// quadratics); the L2 error of u_r through the wall is measured as analytic_test.cpp does for the triangles,
// with the same bound (2.7 allows for the pre-asymptotic first halving).
TEST(QuadVerification, ThickCylinderMeshConvergenceRate) {
  std::vector<double> h, e_l2;
  for (int nr : {1, 2, 4, 8}) {
    const double e = diaphragm::testing::thick_cylinder_ur_l2_error(nr, kQuad);
    ASSERT_TRUE(std::isfinite(e)) << nr;
    h.push_back(5.0 / nr);
    e_l2.push_back(e);
  }
  for (std::size_t k = 1; k < h.size(); ++k) {
    const double rate = std::log(e_l2[k - 1] / e_l2[k]) / std::log(2.0);
    std::printf("  h = %.4f mm: L2 error of u_r %.3e, rate %.2f\n", h[k], e_l2[k], rate);
    EXPECT_GT(rate, 2.7) << "halving " << k;
  }
}

TEST(QuadVerification, TheExampleRollingDiaphragmRollsOnQuadrilateralsAsOnTriangles) {
  // The shipped RD (the calibrated 0.7 mm wall) at p = 0 on a mapped mesh of quadrilaterals and on CGAL's
  // triangles of the same size: both roll until their concave face creases, each completes its sweep (the
  // branch stops past the crease, a finding), and over the stroke before the crease (-1..2 mm) their k and
  // kv agree within 1% (0.2% and 0.0% measured): the same physics in two discretisations, well inside the
  // grid studies' 2%. Their surface stretch ratios agree to 1% up to 2 mm (1.62 and 1.61), where the
  // mapped mesh leaves the smooth branch for a crease of its own scale sooner (the ratio passes Hong, Zhao &
  // Suo's 2.37 by 2.5 mm there, by 3 mm on the triangles): the onset lies between 2 and 3.5 mm on both.
  const std::string text = diaphragm::testing::slurp(std::string(DIAPHRAGM_SOURCE_DIR) + "/examples/hfam.toml");
  std::vector<calib::DiaphragmCoefficients> fits;
  for (const char* family : {"triangle", "quadrilateral"}) {
    calib::Case c = calib::build_case_from_text(
        text, "hfam.toml",
        {{"mesh.family", family}, {"characterise.rd.fit", "[-1, 2]"}, {"characterise.rd.x_max", "3.5"},
         {"characterise.rd.pressures", "[0]"}});
    calib::mesh_case(c);
    const calib::DiaphragmCase& d = *c.find("rd");
    fits.push_back(calib::characterise_diaphragm(d.setup, d.options, c.material.strength));
    const auto& s = fits.back().sweeps.front();
    ASSERT_TRUE(s.completed()) << family << ": " << s.failure->message;
    ASSERT_TRUE(fits.back().stress.crease) << family;
    EXPECT_GT(fits.back().stress.crease->onset, 2.0) << family;
    EXPECT_LT(fits.back().stress.crease->onset, 3.5) << family;
  }
  EXPECT_NEAR(fits[1].force_fit.slope / fits[0].force_fit.slope, 1.0, 0.01);
  EXPECT_NEAR(fits[1].volume_fit.slope / fits[0].volume_fit.slope, 1.0, 0.01);
}
