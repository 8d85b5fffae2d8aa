// Stress output against exact fields: homogeneous uniaxial tension (every point), and the traction
// boundary conditions of the thick cylinder (sigma_rr = -p inside, 0 outside).
#include "fem/loads.hpp"
#include "fem/solve.hpp"
#include "fem/verification.hpp"
#include "mesh/structured.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace diaphragm;
using namespace diaphragm::fem;

TEST(StressOutput, UniaxialTensionIsHomogeneous) {
  auto rubber = materials::rubber_from_shore("HNBR70", 70, 0.25);
  Model m;
  m.mesh = std::make_shared<mesh::Mesh>(mesh::rectangle_mesh(0, 5, 0, 10, 2, 4));
  m.material = rubber.make();
  m.displacements = {{"bottom", kZ, 0.0}, {"top", kZ, 5.0}};  // stretch 1.5
  SolvedProblem sp = solve(m, {});
  ASSERT_TRUE(sp.summary.completed) << sp.summary.failure;
  const double F = sp.solid->reaction(sp.x, "top", kZ);
  const double r = 5 + sp.solid->displacement(sp.x, 4).x();  // node 4: (R = 5, Z = 0), grid corner
  const double szz = F / (M_PI * r * r);                        // true stress
  // Homogeneous deformation: every quadrature point and node carries the same uniaxial Cauchy stress.
  // 1e-8 relative: limited by the Newton tolerance only.
  for (const auto& s : sp.solid->quadrature_stresses(sp.x)) {
    EXPECT_NEAR(s.szz, szz, 1e-8 * szz);
    EXPECT_NEAR(s.srr, 0, 1e-8 * szz);
    EXPECT_NEAR(s.stt, 0, 1e-8 * szz);
    EXPECT_NEAR(s.von_mises, szz, 1e-8 * szz);
    EXPECT_NEAR(s.max_principal, szz, 1e-8 * szz);
  }
  for (const auto& s : sp.solid->nodal_stresses(sp.x)) EXPECT_NEAR(s.szz, szz, 1e-8 * szz);
}

TEST(StressOutput, ThickCylinderSurfaceTractions) {
  auto rubber = materials::rubber_from_shore("HNBR70", 70, 0.25);
  const double p = thick_cylinder_pressure(rubber.mu(), 5, 10, 1.3);
  Model m;
  m.mesh = std::make_shared<mesh::Mesh>(mesh::rectangle_mesh(5, 10, 0, 1, 16, 1));
  m.material = rubber.make();
  m.displacements = {{"bottom", kZ, 0.0}, {"top", kZ, 0.0}};
  m.loads.push_back(follower_pressure("left", p));
  SolvedProblem sp = solve(m, {});
  ASSERT_TRUE(sp.summary.completed) << sp.summary.failure;
  const auto ns = sp.solid->nodal_stresses(sp.x);
  // Recovered nodal sigma_rr satisfies the traction conditions to the discretisation error of the stress
  // (one order below the displacement's, O(h^2) for P2): measured 6e-4 p inside and 7e-5 p outside on 16
  // elements through the wall; 0.5% of p bounds it with margin yet fails for a wrong stress measure (the
  // first Piola-Kirchhoff P_rR differs from sigma_rr by the stretch ratio, 30% here).
  for (int a : sp.solid->tag_nodes("left")) EXPECT_NEAR(ns[a].srr, -p, 0.005 * p) << a;
  for (int a : sp.solid->tag_nodes("right")) EXPECT_NEAR(ns[a].srr, 0.0, 0.005 * p) << a;
}
