// Assembly split over threads gives the same bits as one thread: every entry of r and K sums its element
// contributions in element order, whoever computes them.
#include "fem/loads.hpp"
#include "fem/axisymmetric_solid.hpp"
#include "fem/solve.hpp"
#include "materials/rubber.hpp"
#include "mesh/structured.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <numbers>
#include <random>

using namespace diaphragm;
using namespace diaphragm::fem;

namespace {

Model sphere_model() {
  Model m;
  m.mesh = std::make_shared<mesh::Mesh>(mesh::annular_sector_mesh(5, 10, 0, std::numbers::pi / 2, 5, 9));
  m.material = materials::rubber_from_shore("HNBR70", 70, 0.25).make();
  m.displacements = {{"start", kZ, 0.0}};
  m.loads.push_back(follower_pressure("inner", 1.2));
  return m;
}

bool same_bits(const Vector& a, const Vector& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), sizeof(double) * a.size()) == 0;
}

}  // namespace

TEST(Threads, AssemblyIsBitwiseIndependentOfTheThreadCount) {
  AxisymmetricSolid solid(sphere_model());
  solid.set_parameter(0.8);
  std::mt19937 gen(11);
  std::uniform_real_distribution<double> d(-0.05, 0.05);
  Vector x(solid.size());
  for (Eigen::Index i = 0; i < x.size(); ++i) x[i] = d(gen);
  Vector r1, rn;
  SparseMatrix K1, Kn;
  solid.set_threads(1);
  ASSERT_TRUE(solid.linearize(x, r1, K1));
  for (int threads : {2, 3, 7}) {
    solid.set_threads(threads);
    ASSERT_EQ(solid.threads(), threads);
    ASSERT_TRUE(solid.linearize(x, rn, Kn));
    EXPECT_TRUE(same_bits(r1, rn)) << threads;
    ASSERT_EQ(K1.nonZeros(), Kn.nonZeros());
    EXPECT_EQ(std::memcmp(K1.valuePtr(), Kn.valuePtr(), sizeof(double) * K1.nonZeros()), 0) << threads;
    Vector r;
    ASSERT_TRUE(solid.residual(x, r));
    EXPECT_TRUE(same_bits(r1, r)) << threads;
  }
}

TEST(Threads, SolvedPathIsBitwiseIndependentOfTheThreadCount) {
  std::vector<Vector> results;
  for (int threads : {1, 2}) {
    SolverSettings s;
    s.threads = threads;
    s.linear_solver = "ldlt";
    auto sp = solve(sphere_model(), s);
    ASSERT_TRUE(sp.summary.completed) << sp.summary.failure;
    results.push_back(sp.x);
  }
  EXPECT_TRUE(same_bits(results[0], results[1]));
}

TEST(Threads, InadmissibleStateIsReportedWithThreads) {
  // An inverted element on one thread's share must stop the whole assembly (no hang, no partial result).
  AxisymmetricSolid solid(sphere_model());
  solid.set_threads(2);
  solid.set_parameter(0.5);
  Vector x = Vector::Constant(solid.size(), -50.0);
  Vector r;
  SparseMatrix K;
  EXPECT_FALSE(solid.linearize(x, r, K));
  EXPECT_FALSE(solid.residual(x, r));
}
