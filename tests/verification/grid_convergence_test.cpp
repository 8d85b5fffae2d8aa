// The grid-study arithmetic on a problem with a smooth analytic solution (the foundation's thick-walled
// sphere under internal pressure, incompressible Mooney-Rivlin): the apparent order from the finest three of
// four grids matches the element's formal order within 10%, and the Richardson-extrapolated value is closer
// to the exact one than the finest grid's.
#include "calib/gci.hpp"
#include "fem/verification.hpp"
#include "materials/rubber.hpp"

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
