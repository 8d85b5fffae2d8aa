// The symmetric indefinite solver (LDL^T with its LU fallback) against UMFPACK on the systems of the
// verification models, its fallback where LDL^T without pivoting breaks down (K = infinity), and the
// inertia it reports.
#include "fem/loads.hpp"
#include "fem/axisymmetric_solid.hpp"
#include "fem/verification.hpp"
#include "mesh/structured.hpp"

#include <gtest/gtest.h>

#include <numbers>
#include <random>

using namespace diaphragm;
using namespace diaphragm::fem;

namespace {

materials::RubberSpec hnbr(const std::string& vol = "quadratic") {
  auto r = materials::rubber_from_shore("HNBR70", 70, 0.25);
  r.volumetric = vol;
  return r;
}

// The thick sphere of verification case 3 (quarter section, follower pressure inside).
Model sphere_model(const std::string& vol) {
  Model m;
  m.mesh = std::make_shared<mesh::Mesh>(mesh::annular_sector_mesh(5, 10, 0, std::numbers::pi / 2, 4, 6));
  m.material = hnbr(vol).make();
  m.displacements = {{"start", kZ, 0.0}};
  m.loads.push_back(follower_pressure("inner", 1.2));
  return m;
}

// The cylinder of verification case 1: stretched by a prescribed displacement (a symmetric system).
Model cylinder_model(const std::string& vol) {
  Model m;
  m.mesh = std::make_shared<mesh::Mesh>(mesh::rectangle_mesh(0, 5, 0, 10, 3, 6));
  m.material = hnbr(vol).make();
  m.displacements = {{"bottom", kZ, 0.0}, {"top", kZ, 5.0}};
  return m;
}

// The converged state at load t (solved with UMFPACK).
Vector converged_state(AxisymmetricSolid& solid, double t) {
  auto lu = make_umfpack();
  Vector x = Vector::Zero(solid.size());
  LoadSteppingOptions o;
  o.stations = {t};
  const auto sum =
      step_load(solid, *lu, x, NewtonOptions{}, o, [&](const StepRecord& r, const Vector&) { return r.t < t; });
  EXPECT_TRUE(sum.completed) << sum.failure;
  solid.set_parameter(t);
  return x;
}

// max relative difference of the LDL^T and UMFPACK solutions of J x = b for a random b.
double solve_difference(const SparseMatrix& J, LinearSolver& ldlt) {
  auto lu = make_umfpack();
  std::mt19937 gen(3);
  std::uniform_real_distribution<double> d(-1, 1);
  Vector b(J.rows());
  for (Eigen::Index i = 0; i < b.size(); ++i) b[i] = d(gen);
  Vector x1, x2;
  EXPECT_TRUE(lu->factorize(J));
  EXPECT_TRUE(lu->solve(b, x1));
  EXPECT_TRUE(ldlt.factorize(J));
  EXPECT_TRUE(ldlt.solve(b, x2));
  return (x1 - x2).norm() / x1.norm();
}

}  // namespace

// 1e-10: both are backward stable direct solves of systems with condition numbers ~1e4-1e6 here, so the
// solutions agree to ~1e-16 * cond; an error in the permutation, the triangle read or the fallback is O(1).
TEST(LinearSolver, LdltAgreesWithUmfpackOnTheVerificationSystems) {
  for (const char* vol : {"quadratic", "simo_taylor"}) {
    for (int which = 0; which < 2; ++which) {
      AxisymmetricSolid solid(which == 0 ? cylinder_model(vol) : sphere_model(vol));
      const Vector x = converged_state(solid, 0.7);
      Vector r;
      SparseMatrix J;
      ASSERT_TRUE(solid.linearize(x, r, J));
      auto ldlt = make_ldlt_with_fallback();
      EXPECT_LT(solve_difference(J, *ldlt), 1e-10) << vol << " " << which;
      // A quasi-definite system: LDL^T itself, no fallback.
      EXPECT_EQ(ldlt->stats().fallbacks, 0) << vol << " " << which;
      EXPECT_TRUE(ldlt->inertia().known());
    }
  }
}

TEST(LinearSolver, LdltSolvesTheVerificationCases) {
  SolverSettings s;
  s.linear_solver = "ldlt";
  auto c = uniaxial_tension_case(hnbr(), {1.5, 2.0}, 2, 4, s);
  ASSERT_TRUE(c.solved) << c.failure;
  for (const auto& row : c.rows) EXPECT_LE(row.relative_error(), row.tolerance) << row.quantity;
  auto sphere = thick_sphere_case(hnbr(), 1.5, 6, 8, s);
  ASSERT_TRUE(sphere.solved) << sphere.failure;
  for (const auto& row : sphere.rows) EXPECT_LE(row.relative_error(), row.tolerance) << row.quantity;
}

// The system with its pressure equations numbered first (a numbering as valid as ours).
SparseMatrix pressure_first(const SparseMatrix& J, const std::vector<bool>& is_pressure) {
  Eigen::VectorXi perm(J.rows());
  int k = 0;
  for (Eigen::Index i = 0; i < J.rows(); ++i)
    if (is_pressure[i]) perm[i] = k++;
  for (Eigen::Index i = 0; i < J.rows(); ++i)
    if (!is_pressure[i]) perm[i] = k++;
  const Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> P(perm);
  SparseMatrix Jp = P * J * P.transpose();
  Jp.makeCompressed();
  return Jp;
}

// K = infinity: the pressure block of the mixed system is zero. With the pressures numbered first the
// minimum-degree ordering eliminates a pressure before the displacements it couples with, so LDL^T without
// pivoting meets an exact zero pivot: the solver must notice and hand the system to the LU, with the same
// answer. For a finite K the same numbering factorises (quasi-definite: any symmetric ordering works).
TEST(LinearSolver, FallbackToLuAtAZeroPivotWhenIncompressible) {
  for (const char* vol : {"incompressible", "quadratic"}) {
    AxisymmetricSolid solid(cylinder_model(vol));
    const Vector x = converged_state(solid, 0.5);
    Vector r;
    SparseMatrix J;
    ASSERT_TRUE(solid.linearize(x, r, J));
    auto ldlt = make_ldlt_with_fallback();
    EXPECT_LT(solve_difference(pressure_first(J, solid.pressure_equations()), *ldlt), 1e-10) << vol;
    const bool incompressible = std::string(vol) == "incompressible";
    EXPECT_EQ(ldlt->stats().fallbacks, incompressible ? 1 : 0) << vol;
    EXPECT_EQ(ldlt->inertia().known(), !incompressible) << vol << ": an LU has no inertia";
    EXPECT_EQ(ldlt->name(), incompressible ? "ldlt (umfpack fallback)" : "ldlt") << vol;
  }
}

// In our numbering a corner's pressure follows its displacements, they share one pattern and the ordering
// eliminates them together, displacements first: LDL^T of the incompressible system then exists. Whichever
// path the solver takes, the answer is UMFPACK's.
TEST(LinearSolver, IncompressibleSystemsAgreeWithUmfpack) {
  for (int which = 0; which < 2; ++which) {
    AxisymmetricSolid solid(which == 0 ? cylinder_model("incompressible") : sphere_model("incompressible"));
    const Vector x = converged_state(solid, 0.5);
    Vector r;
    SparseMatrix J;
    ASSERT_TRUE(solid.linearize(x, r, J));
    auto ldlt = make_ldlt_with_fallback();
    EXPECT_LT(solve_difference(J, *ldlt), 1e-10) << which;
  }
}

// Unsymmetric systems go to the LU too.
TEST(LinearSolver, FallbackToLuWhenUnsymmetric) {
  SparseMatrix A(3, 3);
  A.insert(0, 0) = 4, A.insert(0, 1) = 1, A.insert(1, 0) = 2, A.insert(1, 1) = 3, A.insert(2, 2) = 1;
  A.makeCompressed();
  auto ldlt = make_ldlt_with_fallback();
  EXPECT_LT(solve_difference(A, *ldlt), 1e-14);
  EXPECT_EQ(ldlt->stats().fallbacks, 1);
}

// Sylvester's law of inertia on the mixed system at the reference state: the displacement block is positive
// definite, the Schur complement of the pressure block negative definite, so exactly one negative pivot per
// pressure equation. A past-the-limit-point state would show more.
TEST(LinearSolver, InertiaOfTheMixedSystem) {
  AxisymmetricSolid solid(cylinder_model("quadratic"));
  solid.set_parameter(0.0);
  Vector r;
  SparseMatrix J;
  ASSERT_TRUE(solid.linearize(Vector::Zero(solid.size()), r, J));
  auto ldlt = make_ldlt_with_fallback();
  ASSERT_TRUE(ldlt->factorize(J));
  int n_pressure = 0;
  for (bool p : solid.pressure_equations()) n_pressure += p;
  const Inertia in = ldlt->inertia();
  EXPECT_EQ(in.negative, n_pressure);
  EXPECT_EQ(in.positive, solid.size() - n_pressure);
  EXPECT_EQ(in.zero, 0);
}
