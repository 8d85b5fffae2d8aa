// A load added the way docs/architecture.md says a newcomer adds one: a linear spring on the shaft, written as
// a fem::Load in this file alone and registered on the model with one line. It must show up exactly where
// physics puts it: in the shaft force (k x in displacement control), in the equilibrium (force control), in
// the tangent and in the potential energy.
#include "common/error.hpp"
#include "fem/load.hpp"
#include "fem/solve.hpp"
#include "materials/rubber.hpp"
#include "mesh/structured.hpp"

#include "fd_tangent.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>

using namespace diaphragm;
using namespace diaphragm::fem;

namespace {

// The spring pulls the shaft back towards x = 0 with k x (N, k in N/mm): its share of R = f_int - f_ext is
// +k x on the shaft's dof, its tangent k, its potential k x^2 / 2. A force of the state alone: no load history.
class ShaftSpring final : public Load {
 public:
  explicit ShaftSpring(double k) : k_(k) {}
  std::string name() const override { return "spring on the shaft"; }
  LoadHistory history() const override { return LoadHistory::none; }
  void check(const LoadSite& site) const override {
    if (site.shaft_dof < 0) throw InputError("spring", "a spring on the shaft needs a shaft");
  }
  void add(const LoadSite& site, double, LoadAssembly& out) const override {
    const double re = k_ * out.state()[site.shaft_dof], ke = k_;
    out.add(&site.shaft_dof, 1, &re, &ke);
  }
  std::optional<double> potential(const LoadSite& site, const Vector& u, double) const override {
    return 0.5 * k_ * u[site.shaft_dof] * u[site.shaft_dof];
  }

 private:
  double k_;
};

constexpr double kSpring = 3.0;  // N/mm: of the order of the annulus' own stiffness, so both matter

// Flat annulus R in [2, 10], thickness 1: inner edge bonded to the shaft, outer edge clamped.
Model annulus(double value, bool force_control, bool spring) {
  Model m;
  m.mesh = std::make_shared<mesh::Mesh>(mesh::rectangle_mesh(2, 10, 0, 1, 16, 2));
  m.material = materials::rubber_from_shore("HNBR70", 70, 0.25).make();
  m.displacements = {{"right", kR, 0.0}, {"right", kZ, 0.0}};
  m.shaft = RigidShaft{"left", force_control, value};
  if (spring) m.loads.push_back(std::make_shared<ShaftSpring>(kSpring));  // the registration line
  return m;
}

SolvedProblem solved(Model m) {
  SolverSettings s;
  s.newton.residual_rtol = 1e-12;
  SolvedProblem sp = solve(std::move(m), s);
  EXPECT_TRUE(sp.summary.completed) << sp.summary.failure;
  return sp;
}

}  // namespace

TEST(ToyLoad, ASpringOnTheShaftAddsKxToTheShaftForce) {
  // Displacement control: the spring acts on the prescribed shaft dof only, so the rubber's state is the same
  // and the shaft force differs by k x exactly (to round-off of forces of a few N: 1e-9 N).
  const double x = 0.6;
  const SolvedProblem without = solved(annulus(x, false, false)), with = solved(annulus(x, false, true));
  const double F0 = without.solid->shaft_force(without.x), F1 = with.solid->shaft_force(with.x);
  ASSERT_GT(std::abs(F0), 0.1);
  EXPECT_NEAR(F1 - F0, kSpring * x, 1e-9) << "without " << F0 << " N, with " << F1 << " N";
}

TEST(ToyLoad, UnderAForceTheSpringTakesItsShare) {
  // Force control: F = F_rubber(x) + k x at the equilibrium x. The rubber's force at that x, from a
  // displacement-controlled solve without the spring, must be F - k x (to Newton's tolerance: 1e-6 N of 2 N).
  const double F = 2.0;
  const SolvedProblem with = solved(annulus(F, true, true));
  const double x = with.solid->shaft_displacement(with.x);
  const SolvedProblem free = solved(annulus(F, true, false));
  EXPECT_LT(x, free.solid->shaft_displacement(free.x));  // the spring stiffens the shaft
  const SolvedProblem rubber = solved(annulus(x, false, false));
  EXPECT_NEAR(rubber.solid->shaft_force(rubber.x), F - kSpring * x, 1e-6) << "x = " << x << " mm";
}

TEST(ToyLoad, TheSpringsTangentAndEnergyAgreeWithItsResidual) {
  // Off equilibrium in force control (the shaft dof free): the tangent against finite differences of the
  // residual (fd_tangent.hpp, 1e-6) and the residual against central differences of the potential energy
  // (1e-6 relative: truncation and round-off are ~1e-9 at this step).
  AxisymmetricSolid solid(annulus(1.0, true, true));
  solid.set_parameter(1.0);
  Vector x = Vector::Zero(solid.size());
  std::mt19937 rng(3);
  std::normal_distribution<double> n01;
  for (Eigen::Index i = 0; i < x.size(); ++i) x[i] = 1e-2 * n01(rng);
  EXPECT_LT(test::tangent_error(solid, x, solid.pressure_equations(), solid.model().material->shear_modulus()), 1e-6);
  Vector r;
  ASSERT_TRUE(solid.residual(x, r));
  ASSERT_TRUE(solid.potential_energy(x));
  Vector d(solid.size());
  for (Eigen::Index i = 0; i < d.size(); ++i) d[i] = n01(rng);
  const double h = 1e-6 * x.norm() / d.norm();
  const double dE = (*solid.potential_energy(x + h * d) - *solid.potential_energy(x - h * d)) / (2 * h);
  EXPECT_NEAR(dE / r.dot(d), 1.0, 1e-6);
}

TEST(ToyLoad, ASpringWithoutAShaftIsAnInputError) {
  Model m = annulus(0.0, false, true);
  m.shaft.reset();
  EXPECT_THROW(AxisymmetricSolid{m}, InputError);
}
