// The grid-study arithmetic on problems with a smooth analytic solution (the foundation's thick-walled
// sphere and cylinder under internal pressure, incompressible Mooney-Rivlin): the apparent order from the
// finest three of four grids matches the element's order within 10%, and the Richardson-extrapolated value
// is closer to the exact one than the finest grid's.
#include "calib/gci.hpp"
#include "fem/verification.hpp"
#include "materials/rubber.hpp"
#include "tests/verification/thick_cylinder_error.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

using namespace diaphragm;

TEST(GridConvergence, ThickSphereTrianglesReachTheirFormalOrder) {
  // Inner stretch at the pressure that gives lambda_a = 1.5 exactly, on quarter-annulus meshes of n x n
  // cells of quadratic triangles (refinement ratio 2, curved boundaries on their true arcs). For a smooth
  // solution P2 displacements converge like h^3 (the foundation's L2 rates 2.91-3.13); this point value
  // follows, its pairwise order falling towards 3 as h shrinks (pre-asymptotic on the coarsest grid, which
  // is why four grids are run and the finest three used). The solver's tolerances are set far below the
  // finest grid's error.
  auto rubber = materials::rubber_from_shore("HNBR70", 70, 0.25);
  rubber.volumetric = "incompressible";
  fem::SolverSettings s;
  s.newton.residual_rtol = 1e-12;
  s.newton.residual_atol = 1e-12;
  s.newton.increment_rtol = 1e-12;
  std::vector<calib::GridValue> g;  // fine to coarse
  for (int n : {32, 16, 8, 4}) {
    const fem::VerificationCase c = fem::thick_sphere_case(rubber, 1.5, n, n, s);
    ASSERT_TRUE(c.solved) << c.failure;
    g.push_back({1.0 / n, c.rows.at(0).computed});
  }
  const double exact = 1.5;
  calib::GciOptions o;
  o.expected_order = 3;
  const calib::GciResult r = calib::grid_convergence_index(g, o);
  EXPECT_EQ(r.convergence, calib::Convergence::monotonic);
  EXPECT_NEAR(r.apparent_order, 3.0, 0.3) << "within 10% of the formal order";
  EXPECT_LT(std::abs(r.extrapolated - exact), std::abs(g.front().value - exact));
  EXPECT_TRUE(r.warnings.empty());
  // The GCI brackets the finest grid's true error.
  EXPECT_GT(r.gci_fine, std::abs(g.front().value - exact) / exact);
}

TEST(GridConvergence, ThickSphereQuadrilateralsReachTheirOrder) {
  // The same study with Taylor-Hood Q2/Q1 on n x n cells of 9-node quadrilaterals (one per cell, mid-side
  // nodes on the arcs). The Q2 displacement's formal order is 3 in L2, as P2's (quadrilateral_test.cpp
  // measures it on the thick cylinder), but this is a nodal value of a solution that depends on rho alone,
  // on grid lines of constant rho and theta: there the quadratic Lagrange element is superconvergent at its
  // nodes, like h^(2p) = h^4 (as the 1D quadratic element's nodal values: Douglas & Dupont 1974), and the
  // apparent order the GCI must find is 4 (measured 4.2; the triangles, whose diagonals break the
  // alignment, show P2's 3). UMFPACK alone loses accuracy on the finest incompressible system (zero pressure
  // block) and Newton stalls; the LDL^T with its checked backward error and LU fallback solves it.
  auto rubber = materials::rubber_from_shore("HNBR70", 70, 0.25);
  rubber.volumetric = "incompressible";
  fem::SolverSettings s;
  s.newton.residual_rtol = 1e-12;
  s.newton.residual_atol = 1e-12;
  s.newton.increment_rtol = 1e-12;
  s.linear_solver = "ldlt";
  std::vector<calib::GridValue> g;  // fine to coarse
  for (int n : {32, 16, 8, 4}) {
    const fem::VerificationCase c = fem::thick_sphere_case(rubber, 1.5, n, n, s, mesh::CellShape::quadrilateral);
    ASSERT_TRUE(c.solved) << c.failure;
    EXPECT_EQ(c.elements, n * n);
    g.push_back({1.0 / n, c.rows.at(0).computed});
  }
  const double exact = 1.5;
  calib::GciOptions o;
  o.expected_order = 4;
  const calib::GciResult r = calib::grid_convergence_index(g, o);
  std::printf("  quadrilaterals: apparent order %.3f, extrapolated %.12f, finest %.12f (exact 1.5), GCI_fine %.2e\n",
              r.apparent_order, r.extrapolated, g.front().value, r.gci_fine);
  EXPECT_EQ(r.convergence, calib::Convergence::monotonic);
  EXPECT_NEAR(r.apparent_order, 4.0, 0.4) << "within 10% of the nodal order";
  EXPECT_LT(std::abs(r.extrapolated - exact), std::abs(g.front().value - exact));
  EXPECT_TRUE(r.warnings.empty());
  EXPECT_GT(r.gci_fine, std::abs(g.front().value - exact) / exact);
}

TEST(GridConvergence, ThickCylinderReachesTheFormalOrderInL2ForBothFamilies) {
  // The elements' formal order, 3 for the P2 and the Q2 displacement in L2, on the foundation's thick
  // cylinder: the quantity is the L2 error of u_r through the wall (exact value 0), on 2, 4, 8 and 16 cells,
  // the finest three used. The GCI must find 3 within 10 % and extrapolate closer to 0 than the finest grid,
  // for triangles and for quadrilaterals (the nodal value of the aligned quadrilateral grid above converges
  // faster, at its superconvergent 4).
  for (const auto shape : {mesh::CellShape::triangle, mesh::CellShape::quadrilateral}) {
    const char* family = shape == mesh::CellShape::triangle ? "triangles" : "quadrilaterals";
    std::vector<calib::GridValue> g;  // fine to coarse
    for (int nr : {16, 8, 4, 2}) {
      const double e = diaphragm::testing::thick_cylinder_ur_l2_error(nr, shape);
      ASSERT_TRUE(std::isfinite(e)) << family << ", " << nr;
      g.push_back({5.0 / nr, e});
    }
    calib::GciOptions o;
    o.expected_order = 3;
    const calib::GciResult r = calib::grid_convergence_index(g, o);
    std::printf("  %s, L2 error of u_r: apparent order %.3f, extrapolated %.3e, finest %.3e (exact 0)\n", family,
                r.apparent_order, r.extrapolated, g.front().value);
    EXPECT_EQ(r.convergence, calib::Convergence::monotonic) << family;
    EXPECT_NEAR(r.apparent_order, 3.0, 0.3) << family << ": within 10% of the formal order";
    EXPECT_LT(std::abs(r.extrapolated), std::abs(g.front().value)) << family;
    EXPECT_TRUE(r.warnings.empty()) << family;
  }
}
