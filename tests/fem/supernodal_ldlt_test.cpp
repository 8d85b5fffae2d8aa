// The multifrontal supernodal LDL^T (fem/supernodal_ldlt.hpp) against dense LU solutions and Eigen's
// simplicial LDL^T, on definite and quasi-definite matrices of a mesh-like pattern, in several orderings,
// with and without relaxed supernodes; its inertia; a zero pivot reported; a refactorisation that reuses
// the analysis.
#include "fem/supernodal_ldlt.hpp"

#include <Eigen/SparseCholesky>
#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>

using diaphragm::fem::SupernodalLdlt;
using SpMat = Eigen::SparseMatrix<double>;

namespace {

// A symmetric quasi-definite matrix [K B; B^T -C] of a 2D grid: K a 5-point Laplacian with two unknowns per
// node plus a random symmetric perturbation that keeps it diagonally dominant, B couples each of np
// "pressure" unknowns to the nodes of a patch, C = c I. np = 0 gives a positive definite matrix.
SpMat grid_system(int nx, int ny, int np, unsigned seed, double c = 0.5) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  const int nu = 2 * nx * ny, n = nu + np;
  std::vector<Eigen::Triplet<double>> t;
  auto sym = [&](int i, int j, double v) {
    t.emplace_back(i, j, v);
    if (i != j) t.emplace_back(j, i, v);
  };
  auto node = [&](int x, int y) { return y * nx + x; };
  for (int y = 0; y < ny; ++y)
    for (int x = 0; x < nx; ++x)
      for (int d = 0; d < 2; ++d) {
        const int i = 2 * node(x, y) + d;
        sym(i, i, 8.0 + u(rng));
        if (d == 0) sym(i, i + 1, u(rng));
        if (x + 1 < nx) sym(i, 2 * node(x + 1, y) + d, -1.0 + u(rng));
        if (y + 1 < ny) sym(i, 2 * node(x, y + 1) + d, -1.0 + u(rng));
        if (x + 1 < nx && y + 1 < ny) sym(i, 2 * node(x + 1, y + 1) + (1 - d), u(rng));
      }
  for (int p = 0; p < np; ++p) {
    const int x0 = static_cast<int>(rng() % (nx - 1)), y0 = static_cast<int>(rng() % (ny - 1));
    for (int dx = 0; dx < 2; ++dx)
      for (int dy = 0; dy < 2; ++dy) sym(nu + p, 2 * node(x0 + dx, y0 + dy) + (dx + dy) % 2, 0.5 + u(rng));
    sym(nu + p, nu + p, -c);
  }
  SpMat A(n, n);
  A.setFromTriplets(t.begin(), t.end());
  A.makeCompressed();
  return A;
}

// The upper triangle of P A P^T for the permutation perm (old -> new).
SpMat permuted_upper(const SpMat& A, const std::vector<int>& perm) {
  std::vector<Eigen::Triplet<double>> t;
  for (int j = 0; j < A.outerSize(); ++j)
    for (SpMat::InnerIterator it(A, j); it; ++it) {
      const int a = perm[it.row()], b = perm[j];
      if (a <= b) t.emplace_back(a, b, it.value());
    }
  SpMat U(A.rows(), A.cols());
  U.setFromTriplets(t.begin(), t.end());
  U.makeCompressed();
  return U;
}

std::vector<int> random_permutation(int n, unsigned seed) {
  std::vector<int> p(n);
  std::iota(p.begin(), p.end(), 0);
  std::shuffle(p.begin(), p.end(), std::mt19937(seed));
  return p;
}

std::vector<int> identity(int n) {
  std::vector<int> p(n);
  std::iota(p.begin(), p.end(), 0);
  return p;
}

double relative_error(const Eigen::VectorXd& x, const Eigen::VectorXd& ref) { return (x - ref).norm() / ref.norm(); }

}  // namespace

// Against a dense LU of the same (permuted) matrix: 1e-11 relative. The matrices are well conditioned
// (diagonally dominant blocks, cond ~ 1e2), so any correct factorisation lands within a few hundred ulps.
TEST(SupernodalLdlt, SolvesDefiniteAndQuasiDefiniteSystemsInAnyOrdering) {
  for (int np : {0, 37}) {
    const SpMat A = grid_system(13, 9, np, 7u + np);
    const int n = static_cast<int>(A.rows());
    for (const auto& perm : {identity(n), random_permutation(n, 3), random_permutation(n, 11)}) {
      const SpMat U = permuted_upper(A, perm);
      const Eigen::MatrixXd dense = Eigen::MatrixXd(SpMat(U.selfadjointView<Eigen::Upper>()));
      const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(n, -1.0, 2.0);
      const Eigen::VectorXd ref = dense.partialPivLu().solve(b);
      for (int relax : {0, 4, 16, 64}) {
        SupernodalLdlt f;
        f.analyze(U, relax);
        ASSERT_TRUE(f.factorize(U)) << "np " << np << " relax " << relax;
        Eigen::VectorXd x;
        f.solve(b, x);
        EXPECT_LT(relative_error(x, ref), 1e-11) << "np " << np << " relax " << relax;
        // Sylvester: as many negative pivots as pressure unknowns (C > 0 and K positive definite).
        const long negative = (f.vector_d().array() < 0).count();
        EXPECT_EQ(negative, np);
        if (relax == 0) {
          EXPECT_GT(f.supernodes(), 1);
        }
      }
    }
  }
}

// The same factor entries as Eigen's simplicial LDL^T of the same ordering would give, in effect: the
// solutions agree to 1e-12 on a larger system where the supernodes are big (a 40 x 40 grid), several
// panels wide.
TEST(SupernodalLdlt, AgreesWithEigensSimplicialLdlt) {
  const SpMat A = grid_system(40, 40, 300, 5u);
  const int n = static_cast<int>(A.rows());
  const SpMat U = permuted_upper(A, random_permutation(n, 5));
  Eigen::SimplicialLDLT<SpMat, Eigen::Upper, Eigen::AMDOrdering<int>> ref(U);
  ASSERT_EQ(ref.info(), Eigen::Success);
  const Eigen::VectorXd b = Eigen::VectorXd::Ones(n);
  const Eigen::VectorXd xr = ref.solve(b);
  // Our solver takes the ordering as given: hand it Eigen's AMD, as the linear solver does.
  Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> pinv;
  const SpMat full = U.selfadjointView<Eigen::Upper>();
  Eigen::AMDOrdering<int>()(full, pinv);
  std::vector<int> perm(n);
  for (int i = 0; i < n; ++i) perm[pinv.indices()[i]] = i;
  const SpMat Up = permuted_upper(full, perm);
  SupernodalLdlt f;
  f.analyze(Up);
  // The top separators make supernodes wider than a panel (32 columns): the blocked path is exercised.
  EXPECT_GT(f.widest_supernode(), 64);
  ASSERT_TRUE(f.factorize(Up));
  Eigen::VectorXd bp(n), xp, x(n);
  for (int i = 0; i < n; ++i) bp[perm[i]] = b[i];
  f.solve(bp, xp);
  for (int i = 0; i < n; ++i) x[i] = xp[perm[i]];
  EXPECT_LT(relative_error(x, xr), 1e-12);
  EXPECT_EQ((f.vector_d().array() < 0).count(), 300);
  EXPECT_EQ((ref.vectorD().array() < 0).count(), 300);
}

// New values on the analysed pattern: the factorisation is redone without a new analysis and solves the new
// system; a matrix of another pattern is refused.
TEST(SupernodalLdlt, RefactorisesNewValuesOnTheSamePattern) {
  const SpMat A1 = grid_system(11, 11, 20, 1u), A2 = grid_system(11, 11, 20, 1u, 2.0);
  const int n = static_cast<int>(A1.rows());
  const SpMat U1 = permuted_upper(A1, identity(n)), U2 = permuted_upper(A2, identity(n));
  ASSERT_EQ(U1.nonZeros(), U2.nonZeros());
  SupernodalLdlt f;
  f.analyze(U1);
  ASSERT_TRUE(f.factorize(U1));
  ASSERT_TRUE(f.factorize(U2));
  const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(n, 0.5, 1.5);
  Eigen::VectorXd x;
  f.solve(b, x);
  const Eigen::VectorXd ref = Eigen::MatrixXd(SpMat(U2.selfadjointView<Eigen::Upper>())).partialPivLu().solve(b);
  EXPECT_LT(relative_error(x, ref), 1e-11);
  const SpMat other = permuted_upper(grid_system(12, 11, 20, 1u), identity(2 * 12 * 11 + 20));
  EXPECT_THROW(f.factorize(other), std::invalid_argument);
}

// LDL^T without pivoting breaks down on a zero pivot (here the (0,0) entry of [[0 1]; [1 0]] inside a larger
// system): reported as a failure, for the caller's LU fallback; a NaN entry likewise.
TEST(SupernodalLdlt, ReportsAZeroOrNonFinitePivot) {
  std::vector<Eigen::Triplet<double>> t{{0, 1, 1.0}, {2, 2, 3.0}, {1, 2, 0.5}, {0, 0, 0.0}, {1, 1, 0.0}};
  SpMat U(3, 3);
  U.setFromTriplets(t.begin(), t.end());
  U.makeCompressed();
  SupernodalLdlt f;
  f.analyze(U);
  EXPECT_FALSE(f.factorize(U));
  SpMat V = U;
  V.coeffRef(0, 0) = 1.0;
  V.coeffRef(1, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(f.factorize(V));
  V.coeffRef(1, 1) = 4.0;
  EXPECT_TRUE(f.factorize(V));
}
