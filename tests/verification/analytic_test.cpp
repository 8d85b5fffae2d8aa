// Verification cases 1-3, 6 and 7 against closed-form solutions. Tolerances and their reasons are
// stated beside each check.
#include "fem/loads.hpp"
#include "fem/verification.hpp"
#include "mesh/structured.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

using namespace diaphragm;
using namespace diaphragm::fem;

namespace {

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

// Case 1. Tolerances on the rows: 1e-6 against the exact solution of the same compressible energy (a
// homogeneous deformation is in the P2 space, so only the Newton tolerance remains); 1e-3 against the
// incompressible formula (K/mu = 1000 gives an error ~5e-4 at these stretches).
TEST(Verification, UniaxialTensionCylinder) { expect_rows(uniaxial_tension_case(hnbr(), {1.5, 2.0}, 2, 4, {})); }

TEST(Verification, UniaxialTensionDisplacementElementsToo) {
  // The displacement-only P2 element also reproduces the homogeneous solution exactly (compressible).
  SolverSettings s;
  s.element = ElementType::DisplacementP2;
  s.linear_solver = "cholmod";
  auto c = uniaxial_tension_case(hnbr(), {1.5}, 2, 4, s);
  ASSERT_TRUE(c.solved) << c.failure;
  EXPECT_LE(c.rows[0].relative_error(), 1e-6);
}

// Case 2, tolerance 0.3% (the required bound): the K/mu = 1000 compressibility error is ~5e-4, the discretisation
// error of 8 quadratic elements through the wall ~1e-5.
TEST(Verification, ThickCylinderInternalPressure) { expect_rows(thick_cylinder_case(hnbr(), 1.5, 8, {})); }

// Case 3, tolerance 0.3%: as case 2; the curved boundaries are exact at the nodes (isoparametric P2).
TEST(Verification, ThickSphereInternalPressure) { expect_rows(thick_sphere_case(hnbr(), 1.5, 6, 8, {})); }

// The incompressible limit (K = infinity) needs no bulk modulus at all in the mixed element.
TEST(Verification, ThickSphereIncompressible) {
  auto c = thick_sphere_case(hnbr(1000, "incompressible"), 1.5, 6, 8, {});
  ASSERT_TRUE(c.solved) << c.failure;
  // 2e-4: with K = infinity only the discretisation error remains (measured ~1e-5 at this mesh).
  for (const auto& r : c.rows) EXPECT_LE(r.relative_error(), 2e-4) << r.quantity;
}

// Case 6: locking. A clamped circular plate (radius 10, thickness 1 mm) under a small uniform load, centre
// deflection. The mixed element gives the same deflection at K/mu = 1e4 as at K/mu = 100 (the physical
// difference through nu is ~0.7%); the linear displacement triangle on the same mesh locks.
namespace {
double plate_deflection(ElementType el, double bulk_ratio) {
  Model m;
  m.mesh = std::make_shared<mesh::Mesh>(mesh::rectangle_mesh(0, 10, 0, 1, 20, 2));
  m.material = hnbr(bulk_ratio).make();
  m.element = el;
  m.displacements = {{"right", kR, 0.0}, {"right", kZ, 0.0}};
  m.loads.push_back(dead_traction("top", Eigen::Vector2d(0, -1e-4)));  // small: deflection ~1% of the thickness
  SolverSettings s;
  s.stepping.initial_step = 1.0;
  s.stepping.max_step = 1.0;
  SolvedProblem sp = solve(m, s);
  EXPECT_TRUE(sp.summary.completed) << sp.summary.failure;
  return -sp.solid->displacement(sp.x, 0).y();  // node 0 is (0, 0), the centre of the bottom face
}
}  // namespace

TEST(Verification, MixedElementDoesNotLockLinearTriangleDoes) {
  const double th100 = plate_deflection(ElementType::TaylorHoodP2P1, 100);
  const double th1e4 = plate_deflection(ElementType::TaylorHoodP2P1, 1e4);
  const double p1_100 = plate_deflection(ElementType::DisplacementP1, 100);
  const double p1_1e4 = plate_deflection(ElementType::DisplacementP1, 1e4);
  const double p2_1e4 = plate_deflection(ElementType::DisplacementP2, 1e4);
  std::printf("  centre deflection (mm): P2/P1 K/mu=100 %.6g, 1e4 %.6g; P1 K/mu=100 %.6g, 1e4 %.6g; P2 1e4 %.6g\n",
              th100, th1e4, p1_100, p1_1e4, p2_1e4);
  EXPECT_NEAR(th1e4 / th100, 1.0, 0.02);
  // Locking: the linear triangle at K/mu = 1e4 is stiffer than the mixed element by far more than 2%.
  EXPECT_LT(p1_1e4 / th1e4, 0.5);
}

// Case 7: mesh convergence of case 2, incompressible so that the closed form is the exact solution of the
// discretised problem's continuum. P2 displacements converge as h^3 in L2; we measure the L2 error of u_r
// through the wall and the error of the inner stretch.
TEST(Verification, ThickCylinderMeshConvergenceRate) {
  const double A = 5, B = 10;
  auto rubber = hnbr(1000, "incompressible");
  const double p = thick_cylinder_pressure(rubber.mu(), A, B, 1.5);
  std::vector<double> h, e_l2, e_la;
  for (int nr : {1, 2, 4, 8}) {
    Model m;
    m.mesh = std::make_shared<mesh::Mesh>(mesh::rectangle_mesh(A, B, 0, 1, nr, 1));
    m.material = rubber.make();
    m.displacements = {{"bottom", kZ, 0.0}, {"top", kZ, 0.0}};
    m.loads.push_back(follower_pressure("left", p));
    SolverSettings s;
    s.newton.residual_rtol = 1e-12;
    SolvedProblem sp = solve(m, s);
    ASSERT_TRUE(sp.summary.completed) << sp.summary.failure;
    // Exact: r(R)^2 = R^2 + (la^2 - 1) A^2 (incompressible plane strain), la = 1.5.
    auto exact_ur = [&](double R) { return std::sqrt(R * R + (1.5 * 1.5 - 1) * A * A) - R; };
    // L2 error over the wall by 3-point Gauss per element along R, interpolating the P2 solution on z = 0.
    double err2 = 0;
    const auto& mesh = sp.solid->mesh();
    for (int i = 0; i < nr; ++i) {
      // Nodes along z = 0 of the structured grid are 0 .. 2 nr.
      const int a = 2 * i, mid = 2 * i + 1, b = 2 * i + 2;
      const double Ra = mesh.nodes[a].x(), Rb = mesh.nodes[b].x();
      const double ua = sp.solid->displacement(sp.x, a).x(), um = sp.solid->displacement(sp.x, mid).x(),
                   ub = sp.solid->displacement(sp.x, b).x();
      const double g = std::sqrt(0.6);
      const double gs[3] = {-g, 0, g}, gw[3] = {5.0 / 9, 8.0 / 9, 5.0 / 9};
      for (int q = 0; q < 3; ++q) {
        const double s_ = gs[q];
        const double uh = 0.5 * s_ * (s_ - 1) * ua + 0.5 * s_ * (s_ + 1) * ub + (1 - s_ * s_) * um;
        const double R = 0.5 * (Ra + Rb) + 0.5 * (Rb - Ra) * s_;
        err2 += gw[q] * 0.5 * (Rb - Ra) * std::pow(uh - exact_ur(R), 2);
      }
    }
    h.push_back((B - A) / nr);
    e_l2.push_back(std::sqrt(err2));
    e_la.push_back(std::abs((A + sp.solid->displacement(sp.x, 0).x()) / A - 1.5));
  }
  for (std::size_t k = 0; k < h.size(); ++k) {
    std::printf("  h = %.4f mm: L2 error of u_r %.3e, inner stretch error %.3e", h[k], e_l2[k], e_la[k]);
    if (k > 0)
      std::printf("  rates %.2f, %.2f", std::log(e_l2[k - 1] / e_l2[k]) / std::log(2.0),
                  std::log(e_la[k - 1] / e_la[k]) / std::log(2.0));
    std::printf("\n");
  }
  // Expected L2 rate 3 for quadratic elements; 2.7 allows for the pre-asymptotic first halving.
  for (std::size_t k = 1; k < h.size(); ++k)
    EXPECT_GT(std::log(e_l2[k - 1] / e_l2[k]) / std::log(2.0), 2.7) << "halving " << k;
}
