// The assembled tangent (load stiffness of follower pressure included) and the load-parameter derivative
// against central finite differences of the assembled residual.
#include "fem/loads.hpp"
#include "fem/axisymmetric_solid.hpp"
#include "fem/verification.hpp"
#include "fd_tangent.hpp"
#include "mesh/structured.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <numbers>
#include <random>

using namespace diaphragm;
using namespace diaphragm::fem;

namespace {

materials::RubberSpec hnbr() { return materials::rubber_from_shore("HNBR70", 70, 0.25); }

// A deformed, off-equilibrium state: the converged state at half load plus a smooth random perturbation.
Vector perturbed_state(AxisymmetricSolid& solid, double t) {
  auto solver = make_umfpack();
  Vector x = Vector::Zero(solid.size());
  LoadSteppingOptions o;
  o.stations = {t};
  step_load(solid, *solver, x, NewtonOptions{}, o, [&](const StepRecord& r, const Vector&) { return r.t < t; });
  solid.set_parameter(t);
  std::mt19937 gen(7);
  std::uniform_real_distribution<double> d(-1, 1);
  for (Eigen::Index i = 0; i < x.size(); ++i) x[i] += 0.01 * d(gen) * std::max(1.0, std::abs(x[i]));
  return x;
}

using test::tangent_error;

std::vector<bool> pressure_flags(const AxisymmetricSolid& solid) { return solid.pressure_equations(); }

Model sphere_model(ElementType el, const std::string& vol = "quadratic") {
  auto r = hnbr();
  r.volumetric = vol;
  Model m;
  m.mesh = std::make_shared<mesh::Mesh>(mesh::annular_sector_mesh(5, 10, 0, std::numbers::pi / 2, 2, 3));
  m.material = r.make();
  m.element = el;
  m.displacements = {{"start", kZ, 0.0}};
  m.loads.push_back(follower_pressure("inner", 1.2));
  return m;
}

}  // namespace

TEST(Tangent, TaylorHoodWithFollowerPressure) {
  AxisymmetricSolid solid(sphere_model(ElementType::TaylorHoodP2P1));
  const Vector x = perturbed_state(solid, 0.6);
  EXPECT_LT(tangent_error(solid, x, pressure_flags(solid), solid.model().material->shear_modulus()), 1e-6);
}

TEST(Tangent, TaylorHoodIncompressible) {
  AxisymmetricSolid solid(sphere_model(ElementType::TaylorHoodP2P1, "incompressible"));
  const Vector x = perturbed_state(solid, 0.6);
  EXPECT_LT(tangent_error(solid, x, pressure_flags(solid), solid.model().material->shear_modulus()), 1e-6);
}

TEST(Tangent, DisplacementP2AndP1) {
  for (ElementType el : {ElementType::DisplacementP2, ElementType::DisplacementP1}) {
    AxisymmetricSolid solid(sphere_model(el, "simo_taylor"));
    const Vector x = perturbed_state(solid, 0.5);
    EXPECT_LT(tangent_error(solid, x, std::vector<bool>(solid.size(), false), 1.0), 1e-6) << to_string(el);
  }
}

TEST(Tangent, PrescribedDisplacementAndRigidLink) {
  // Axial stretch by prescribed displacement, plus a rigid link of the top face's radial dofs.
  auto r = hnbr();
  Model m;
  m.mesh = std::make_shared<mesh::Mesh>(mesh::rectangle_mesh(0, 5, 0, 10, 2, 3));
  m.material = r.make();
  m.displacements = {{"bottom", kZ, 0.0}, {"top", kZ, 4.0}};
  m.loads.push_back(follower_pressure("right", 0.3));
  AxisymmetricSolid solid(m);
  solid.link_dofs("top", kR);
  const Vector x = perturbed_state(solid, 0.7);
  EXPECT_LT(tangent_error(solid, x, pressure_flags(solid), solid.model().material->shear_modulus()), 1e-6);
}

TEST(Tangent, LoadParameterDerivative) {
  // dR/dt (used by the Euler predictor) against central differences in t at fixed x.
  auto r = hnbr();
  Model m;
  m.mesh = std::make_shared<mesh::Mesh>(mesh::rectangle_mesh(0, 5, 0, 10, 2, 3));
  m.material = r.make();
  m.displacements = {{"bottom", kZ, 0.0}, {"top", kZ, 3.0}};
  m.loads.push_back(follower_pressure("right", 0.2));
  m.loads.push_back(dead_traction("top", Eigen::Vector2d(0.05, 0.1)));
  AxisymmetricSolid solid(m);
  const Vector x = perturbed_state(solid, 0.5);
  Vector drdt, rp, rm;
  ASSERT_TRUE(solid.parameter_derivative(x, drdt));
  const double h = 1e-5;
  solid.set_parameter(0.5 + h);
  ASSERT_TRUE(solid.residual(x, rp));
  solid.set_parameter(0.5 - h);
  ASSERT_TRUE(solid.residual(x, rm));
  const Vector fd = (rp - rm) / (2 * h);
  // The residual is smooth in t; central differences with h = 1e-5 are accurate to ~1e-9 relative.
  EXPECT_LT((fd - drdt).lpNorm<Eigen::Infinity>() / drdt.lpNorm<Eigen::Infinity>(), 1e-6);
}
