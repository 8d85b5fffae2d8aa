// The natural state (fem/prestrain.hpp): the material sees F_e = F P0^a. Tangent and residual against central
// differences of the residual and of the energy with a prestrain that varies and rotates from point to point;
// a ring moulded at one radius and held at another against the closed-form hoop stress.
#include "fem/loads.hpp"
#include "fem/axisymmetric_solid.hpp"
#include "materials/rubber.hpp"
#include "fd_tangent.hpp"
#include "mesh/structured.hpp"

#include <gtest/gtest.h>

#include <limits>

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <random>

using namespace diaphragm;
using namespace diaphragm::fem;

namespace {

materials::RubberSpec hnbr() { return materials::rubber_from_shore("HNBR70", 70, 0.25); }

// A smooth field of isochoric stretches with axes turning with position (none of its entries special).
Prestrain varying(const Eigen::Vector2d& X) {
  Prestrain p;
  p.active = true;
  p.along = 1.0 + 0.15 * std::sin(X.y());
  p.hoop = 1.0 - 0.1 * std::cos(0.7 * X.x());
  p.normal = 1.0 / (p.along * p.hoop);
  const double phi = 0.3 * X.x() + 0.2 * X.y();
  p.c = std::cos(phi), p.s = std::sin(phi);
  return p;
}

// The same with a natural state of another volume (det P0 = 1.08 - 0.06 cos Z: grown or shrunk rubber, the
// moulded hat carried point for point onto a mounted mesh of another thickness).
Prestrain varying_volume(const Eigen::Vector2d& X) {
  Prestrain p = varying(X);
  p.normal *= 1.08 - 0.06 * std::cos(X.y());
  return p;
}

Model block(ElementType el) {
  auto r = hnbr();
  Model m;
  m.mesh = std::make_shared<mesh::Mesh>(mesh::rectangle_mesh(2, 5, 0, 4, 2, 3));
  m.material = r.make();
  m.element = el;
  m.displacements = {{"bottom", kZ, 0.0}, {"top", kZ, 0.5}};
  m.loads.push_back(follower_pressure("right", 0.1));
  m.natural_state = varying;
  return m;
}

// An off-equilibrium state with O(0.05) displacement gradients.
Vector random_state(const AxisymmetricSolid& solid) {
  std::mt19937 gen(11);
  std::uniform_real_distribution<double> d(-1, 1);
  Vector x(solid.size());
  const auto pres = solid.pressure_equations();
  for (Eigen::Index i = 0; i < x.size(); ++i) x[i] = pres[i] ? 0.3 * d(gen) : 0.05 * d(gen);
  return x;
}

// The largest difference between the residual and the central-difference gradient of the energy, over the
// residual's largest entry (infinity where either cannot be evaluated).
double energy_gradient_error(const AxisymmetricSolid& solid, const Vector& x) {
  Vector r;
  if (!solid.residual(x, r) || !solid.potential_energy(x)) return std::numeric_limits<double>::infinity();
  const double h = 1e-6;
  double err = 0;
  for (Eigen::Index j = 0; j < x.size(); ++j) {
    Vector xp = x, xm = x;
    xp[j] += h, xm[j] -= h;
    err = std::max(err, std::abs((*solid.potential_energy(xp) - *solid.potential_energy(xm)) / (2 * h) - r[j]));
  }
  return err / r.lpNorm<Eigen::Infinity>();
}

}  // namespace

// Against central differences (fd_tangent.hpp: 1e-6 catches a wrong or missing term of L^T A L).
TEST(Prestrain, TangentMatchesFiniteDifferences) {
  for (ElementType el : {ElementType::TaylorHoodP2P1, ElementType::DisplacementP2}) {
    AxisymmetricSolid solid(block(el));
    solid.set_prestrain_scale(0.7);
    solid.set_parameter(0.6);
    const Vector x = random_state(solid);
    EXPECT_LT(test::tangent_error(solid, x, solid.pressure_equations(), solid.model().material->shear_modulus()), 1e-6)
        << to_string(el);
  }
}

// The residual is the gradient of the energy with the same prestrain (W at F P0^a): the stress and the
// energy see the same natural state. Relative 1e-6 for the same reason as above.
TEST(Prestrain, ResidualIsTheEnergysGradient) {
  auto m = block(ElementType::DisplacementP2);
  m.loads.clear();  // the follower pressure has no potential on an open face
  AxisymmetricSolid solid(m);
  solid.set_prestrain_scale(1.0);
  solid.set_parameter(0.6);
  const Vector x = random_state(solid);
  EXPECT_LT(energy_gradient_error(solid, x), 1e-6);
}

// A natural state of another volume: the mixed element constrains J_e = J det P0^a, the natural state's
// volume; residual, tangent and energy agree (central differences, 1e-6 as above), for both elements.
TEST(Prestrain, ANaturalStateOfAnotherVolumeIsConsistent) {
  for (ElementType el : {ElementType::TaylorHoodP2P1, ElementType::DisplacementP2}) {
    auto m = block(el);
    m.loads.clear();  // the follower pressure has no potential on an open face
    m.natural_state = varying_volume;
    AxisymmetricSolid solid(m);
    solid.set_prestrain_scale(0.8);
    solid.set_parameter(0.6);
    const Vector x = random_state(solid);
    EXPECT_LT(test::tangent_error(solid, x, solid.pressure_equations(), solid.model().material->shear_modulus()), 1e-6)
        << to_string(el);
    EXPECT_LT(energy_gradient_error(solid, x), 1e-6) << to_string(el);
  }
}

// A block whose natural state has another volume (P0 = diag(1.1, 0.95, 1.1) in r, z, theta: det 1.15) is
// stress-free where the mesh is deformed by P0^-1: the mixed element's pressure holds the natural state's
// volume (J_e = J det P0 = 1 there), not the mesh's. Zero residual to round-off (1e-10 of mu times the area).
TEST(Prestrain, ABlockIsStressFreeInANaturalStateOfAnotherVolume) {
  const double lr = 1.1, lz = 0.95;
  for (ElementType el : {ElementType::TaylorHoodP2P1, ElementType::DisplacementP2}) {
    auto m = block(el);
    m.loads.clear();
    m.natural_state = [&](const Eigen::Vector2d&) {
      Prestrain p;
      p.active = true, p.along = lr, p.normal = lz, p.hoop = lr, p.c = 1, p.s = 0;
      return p;
    };
    m.displacements = {{"bottom", kZ, 0.0}, {"top", kZ, 4 * (1 / lz - 1)}};
    AxisymmetricSolid solid(m);
    solid.set_prestrain_scale(1.0);
    solid.set_parameter(1.0);
    Vector x = Vector::Zero(solid.size());
    const auto& nodes = solid.mesh().nodes;
    for (int n = 0; n < static_cast<int>(nodes.size()); ++n)
      for (int c = 0; c < 2; ++c)
        if (const int eq = solid.equation(2 * n + c); eq >= 0) x[eq] = nodes[n][c] * (1 / (c == 0 ? lr : lz) - 1);
    Vector r;
    ASSERT_TRUE(solid.residual(x, r));
    EXPECT_LT(r.lpNorm<Eigen::Infinity>(), 1e-10 * solid.model().material->shear_modulus() * 12) << to_string(el);
  }
}

// Without a natural state, or at scale 0, nothing changes: bit for bit the residual of the plain solid.
TEST(Prestrain, ScaleZeroIsTheStressFreeMesh) {
  auto with = block(ElementType::TaylorHoodP2P1);
  auto without = with;
  without.natural_state = nullptr;
  AxisymmetricSolid a(with), b(without);
  a.set_prestrain_scale(0.0);
  a.set_parameter(0.4), b.set_parameter(0.4);
  const Vector x = random_state(a);
  Vector ra, rb;
  ASSERT_TRUE(a.residual(x, ra));
  ASSERT_TRUE(b.residual(x, rb));
  EXPECT_EQ((ra - rb).cwiseAbs().maxCoeff(), 0.0);
}

// A thin ring (mean radius R = 10 mm, 0.2 mm wide, 1 mm high) moulded at R_m = R / 1.1 and held at R: the
// prestrain is the moulded-to-mounted stretch, P0 = diag(lambda^-1/2, lambda^-1/2, lambda) with lambda = 1.1
// (radial, axial, hoop), the faces r = R -+ 0.1 held radially (a ring on a mandrel in a sleeve), the bottom
// axially, the top free. The stress is uniaxial hoop tension, the closed form of the incompressible
// Mooney-Rivlin law
//   sigma_thth = 2 (lambda^2 - 1/lambda) (C10 + C01 / lambda)      (Holzapfel 2000, sec. 6.5)
// = 0.5457 MPa for HNBR 70. Tolerance 1 %: the ring's finite width (the prestrain is uniform, but R varies by
// 1 % across it, so the held faces carry +-1 % of radial reaction) and K / mu = 1000 (0.1 %).
TEST(Prestrain, RingMouldedAtOneRadiusAndHeldAtAnother) {
  const double R = 10, lam = 1.1;
  auto spec = hnbr();
  Model m;
  m.mesh = std::make_shared<mesh::Mesh>(mesh::rectangle_mesh(R - 0.1, R + 0.1, 0, 1, 2, 6));
  m.material = spec.make();
  m.element = ElementType::TaylorHoodP2P1;
  m.displacements = {{"left", kR, 0.0}, {"right", kR, 0.0}, {"bottom", kZ, 0.0}};
  m.natural_state = [lam](const Eigen::Vector2d&) {
    Prestrain p;
    p.active = true;
    p.along = p.normal = 1 / std::sqrt(lam);
    p.hoop = lam;
    return p;
  };
  AxisymmetricSolid solid(m);
  solid.set_prestrain_scale(-1);  // installed by stepping the natural state on with t
  auto ls = make_umfpack();
  Vector x = Vector::Zero(solid.size());
  LoadSteppingOptions o;
  o.predictor = false;
  const auto sum = step_load(solid, *ls, x, NewtonOptions{}, o);
  ASSERT_TRUE(sum.completed) << sum.failure;
  const double closed = 2 * (lam * lam - 1 / lam) * (spec.C10 + spec.C01 / lam);
  EXPECT_NEAR(closed, 0.5457, 5e-4);
  double mean = 0, side = 0;
  const auto s = solid.quadrature_stresses(x);
  for (const auto& q : s) mean += q.stt / static_cast<double>(s.size()), side = std::max(side, std::abs(q.szz));
  EXPECT_NEAR(mean, closed, 0.01 * closed);
  EXPECT_LT(side, 0.02 * closed);  // no axial stress: the top is free
  // The same ring meshed in its natural state (at R_m) and stretched onto R by displacement: the same stress
  // from a mesh that is stress-free where it starts (an independent route to the closed form).
  Model n = m;
  n.natural_state = nullptr;
  const double Rm = R / lam, wn = 0.2 * std::sqrt(lam), hn = std::sqrt(lam);
  n.mesh = std::make_shared<mesh::Mesh>(mesh::rectangle_mesh(Rm - wn / 2, Rm + wn / 2, 0, hn, 2, 6));
  n.displacements = {{"left", kR, R - 0.1 - (Rm - wn / 2)}, {"right", kR, R + 0.1 - (Rm + wn / 2)}, {"bottom", kZ, 0.0}};
  AxisymmetricSolid stretched(n);
  Vector y = Vector::Zero(stretched.size());
  const auto sum2 = step_load(stretched, *ls, y, NewtonOptions{}, LoadSteppingOptions{});
  ASSERT_TRUE(sum2.completed) << sum2.failure;
  double mean2 = 0;
  const auto s2 = stretched.quadrature_stresses(y);
  for (const auto& q : s2) mean2 += q.stt / static_cast<double>(s2.size());
  EXPECT_NEAR(mean2, mean, 0.01 * closed);
  std::printf("  ring hoop stress: closed form %.4f, prestrained %.4f, stretched mesh %.4f MPa (max axial %.2g)\n", closed,
              mean, mean2, side);
}
