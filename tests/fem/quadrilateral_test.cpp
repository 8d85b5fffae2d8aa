// The 9-node quadrilateral family: its shape functions (interpolation, partition of unity, derivatives against
// central differences), the assembled tangent of the Q2/Q1, Q2 and Q1 elements against central differences of
// the residual (as tangent_test.cpp does for the triangles), and meshes the solver does not take.
#include "common/error.hpp"
#include "fem/loads.hpp"
#include "fem/axisymmetric_solid.hpp"
#include "fem/shape.hpp"
#include "fem/verification.hpp"
#include "mesh/structured.hpp"
#include "tests/fem/fd_tangent.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <numbers>
#include <random>

using namespace diaphragm;
using namespace diaphragm::fem;

namespace {

constexpr auto kQuad = mesh::CellShape::quadrilateral;

materials::RubberSpec hnbr() { return materials::rubber_from_shore("HNBR70", 70, 0.25); }

// The converged state at load factor t plus a smooth random perturbation: deformed and off equilibrium.
Vector perturbed_state(AxisymmetricSolid& solid, double t) {
  auto solver = make_umfpack();
  Vector x = Vector::Zero(solid.size());
  LoadSteppingOptions o;
  o.stations = {t};
  step_load(solid, *solver, x, NewtonOptions{}, o, [&](const StepRecord& r, const Vector&) { return r.t < t; });
  solid.set_parameter(t);
  std::mt19937 gen(11);
  std::uniform_real_distribution<double> d(-1, 1);
  for (Eigen::Index i = 0; i < x.size(); ++i) x[i] += 0.01 * d(gen) * std::max(1.0, std::abs(x[i]));
  return x;
}

// The shared finite-difference check (tests/fem/fd_tangent.hpp), mu on the pressure unknowns.
double tangent_error(AxisymmetricSolid& solid, const Vector& x) {
  return test::tangent_error(solid, x, solid.pressure_equations(), solid.model().material->shear_modulus());
}

Model sphere_model(ElementType el, const std::string& vol = "quadratic") {
  auto r = hnbr();
  r.volumetric = vol;
  Model m;
  m.mesh = std::make_shared<mesh::Mesh>(mesh::annular_sector_mesh(5, 10, 0, std::numbers::pi / 2, 2, 3, kQuad));
  m.material = r.make();
  m.element = el;
  m.displacements = {{"start", kZ, 0.0}};
  m.loads.push_back(follower_pressure("inner", 1.2));
  return m;
}

}  // namespace

TEST(QuadShape, InterpolatesPartitionsUnityAndDifferentiates) {
  // N_a(x_b) = delta_ab at the nine nodes; sum N_a = 1 and sum dN_a = 0 everywhere; derivatives against
  // central differences (h = 1e-6: error ~1e-10 for these quadratics).
  for (int b = 0; b < 9; ++b) {
    const Q2Shape s = q2_shape(kQ2NodeCoords[b][0], kQ2NodeCoords[b][1]);
    for (int a = 0; a < 9; ++a) EXPECT_NEAR(s.N[a], a == b ? 1.0 : 0.0, 1e-15) << a << " at node " << b;
  }
  const double h = 1e-6;
  for (const auto& [xi, eta] : {std::pair{0.3, -0.7}, std::pair{-0.45, 0.2}, std::pair{0.9, 0.95}}) {
    const Q2Shape s = q2_shape(xi, eta), px = q2_shape(xi + h, eta), mx = q2_shape(xi - h, eta),
                  py = q2_shape(xi, eta + h), my = q2_shape(xi, eta - h);
    const Q1Shape l = q1_shape(xi, eta);
    double sum = 0, sx = 0, sy = 0, lsum = 0;
    for (int a = 0; a < 9; ++a) {
      sum += s.N[a], sx += s.dxi[a], sy += s.deta[a];
      EXPECT_NEAR(s.dxi[a], (px.N[a] - mx.N[a]) / (2 * h), 1e-8);
      EXPECT_NEAR(s.deta[a], (py.N[a] - my.N[a]) / (2 * h), 1e-8);
    }
    for (int a = 0; a < 4; ++a) lsum += l.N[a];
    EXPECT_NEAR(sum, 1.0, 1e-14);
    EXPECT_NEAR(sx, 0.0, 1e-14);
    EXPECT_NEAR(sy, 0.0, 1e-14);
    EXPECT_NEAR(lsum, 1.0, 1e-14);
  }
}

TEST(QuadTangent, TaylorHoodQ2Q1WithFollowerPressure) {
  AxisymmetricSolid solid(sphere_model(ElementType::TaylorHoodP2P1));
  EXPECT_EQ(solid.element_name(), "q2q1");
  EXPECT_EQ(solid.points_per_element(), 9);
  EXPECT_LT(tangent_error(solid, perturbed_state(solid, 0.6)), 1e-6);
}

TEST(QuadTangent, TaylorHoodQ2Q1Incompressible) {
  AxisymmetricSolid solid(sphere_model(ElementType::TaylorHoodP2P1, "incompressible"));
  EXPECT_LT(tangent_error(solid, perturbed_state(solid, 0.6)), 1e-6);
}

TEST(QuadTangent, DisplacementQ2AndQ1) {
  for (ElementType el : {ElementType::DisplacementP2, ElementType::DisplacementP1}) {
    AxisymmetricSolid solid(sphere_model(el, "simo_taylor"));
    EXPECT_LT(tangent_error(solid, perturbed_state(solid, 0.5)), 1e-6) << solid.element_name();
  }
}

TEST(QuadTangent, PrescribedDisplacementAndRigidLink) {
  // Axial stretch by prescribed displacement, a follower pressure on the side and a rigid link of the top
  // face's radial dofs, on a cylinder touching the axis (u_r = 0 there).
  Model m;
  m.mesh = std::make_shared<mesh::Mesh>(mesh::rectangle_mesh(0, 5, 0, 10, 2, 3, kQuad));
  m.material = hnbr().make();
  m.displacements = {{"bottom", kZ, 0.0}, {"top", kZ, 4.0}};
  m.loads.push_back(follower_pressure("right", 0.3));
  AxisymmetricSolid solid(m);
  solid.link_dofs("top", kR);
  EXPECT_LT(tangent_error(solid, perturbed_state(solid, 0.7)), 1e-6);
}

TEST(QuadMesh, TheSolverTakesOneFamilyPerMesh) {
  mesh::Mesh both = mesh::rectangle_mesh(0, 5, 0, 10, 2, 3, kQuad);
  both.triangles.push_back({0, 1, 2, 3, 4, 5});
  Model m;
  m.mesh = std::make_shared<mesh::Mesh>(both);
  m.material = hnbr().make();
  try {
    AxisymmetricSolid solid(m);
    FAIL() << "a mesh of triangles and quadrilaterals was accepted";
  } catch (const diaphragm::InputError& e) {
    EXPECT_EQ(e.key(), "mesh");
    EXPECT_NE(e.problem().find("one element family"), std::string::npos) << e.problem();
  }
}

TEST(QuadStress, UniformStretchGivesUniformStressAtNodesAndPoints) {
  // A homogeneous deformation is in the Q2 space: every quadrature point and every node sees the same stress.
  SolverSettings s;
  const VerificationCase c = uniaxial_tension_case(hnbr(), {1.3}, 2, 3, s, kQuad);
  ASSERT_TRUE(c.solved) << c.failure;
  const auto& sp = *c.solutions.at(0);
  const auto qs = sp.solid->quadrature_stresses(sp.x);
  const auto ns = sp.solid->nodal_stresses(sp.x);
  ASSERT_EQ(qs.size(), sp.solid->mesh().quads.size() * 9);
  for (const auto& q : qs) EXPECT_NEAR(q.szz, qs.front().szz, 1e-8 * std::abs(qs.front().szz));
  for (const auto& n : ns) EXPECT_NEAR(n.szz, qs.front().szz, 1e-8 * std::abs(qs.front().szz));
  // The quadrature points' displacements interpolate the homogeneous field u_z = 0.3 Z.
  const auto X = sp.solid->quadrature_points();
  const auto U = sp.solid->quadrature_displacements(sp.x);
  for (std::size_t i = 0; i < X.size(); ++i) EXPECT_NEAR(U[i].y(), 0.3 * X[i].y(), 1e-9);
}
