#pragma once
// The assembled tangent against central finite differences of the assembled residual, for the fem tests.
#include "fem/axisymmetric_solid.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <vector>

namespace diaphragm::fem::test {

// max |J - J_fd| / max |J|. Central differences with h = cbrt(eps) * scale (mu on pressure unknowns):
// truncation O(h^2) and round-off O(eps / h) are both ~1e-11 relative, so 1e-6 leaves a wide margin and
// still catches any wrong term (a missing term is O(1) relative).
inline double tangent_error(AxisymmetricSolid& solid, const Vector& x, const std::vector<bool>& is_pressure, double mu) {
  Vector r, rp, rm;
  SparseMatrix J;
  EXPECT_TRUE(solid.linearize(x, r, J));
  const Eigen::MatrixXd Jd(J);
  Eigen::MatrixXd Jfd(J.rows(), J.cols());
  const double h0 = std::cbrt(std::numeric_limits<double>::epsilon());
  for (Eigen::Index j = 0; j < x.size(); ++j) {
    const double h = h0 * (is_pressure[j] ? mu : 1.0);
    Vector xp = x, xm = x;
    xp[j] += h;
    xm[j] -= h;
    EXPECT_TRUE(solid.residual(xp, rp));
    EXPECT_TRUE(solid.residual(xm, rm));
    Jfd.col(j) = (rp - rm) / (2 * h);
  }
  return (Jd - Jfd).cwiseAbs().maxCoeff() / Jd.cwiseAbs().maxCoeff();
}

}  // namespace diaphragm::fem::test
