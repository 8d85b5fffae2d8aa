// The Grid Convergence Index arithmetic (calib/gci.hpp) against the worked example of Celik et al. (2008),
// Table 1, and against series with a known order.
#include "calib/gci.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace diaphragm::calib;

namespace {

// Celik Table 1: N1, N2, N3 = 18000, 8000, 4500 cells of a 2D grid (h = (A/N)^(1/2), A = 1: r21 = 1.5,
// r32 = 1.333).
std::vector<GridValue> celik(double phi1, double phi2, double phi3) {
  return {{representative_size(1.0, 18000), phi1},
          {representative_size(1.0, 8000), phi2},
          {representative_size(1.0, 4500), phi3}};
}

}  // namespace

TEST(Gci, CelikTable1MonotonicColumn) {
  // The printed digits: r21 = 1.5, r32 = 1.333, p = 1.53, phi_ext = 6.1685, e_a = 1.5%, e_ext = 1.7%,
  // GCI_fine = 2.2%. Each is checked to the digits printed (half a unit in the last place).
  const GciResult r = grid_convergence_index(celik(6.063, 5.972, 5.863));
  EXPECT_NEAR(r.r21, 1.5, 0.05);
  EXPECT_NEAR(r.r32, 1.333, 0.0005);
  EXPECT_NEAR(r.apparent_order, 1.53, 0.005);
  EXPECT_NEAR(r.extrapolated, 6.1685, 0.00005);
  EXPECT_NEAR(100 * r.approx_rel_error, 1.5, 0.05);
  EXPECT_NEAR(100 * r.extrap_rel_error, 1.7, 0.05);
  EXPECT_NEAR(100 * r.gci_fine, 2.2, 0.05);
  EXPECT_EQ(r.convergence, Convergence::monotonic);
  EXPECT_GT(r.iterations, 1);  // unequal ratios: the fixed-point iteration ran
}

TEST(Gci, OscillatoryConvergenceIsFlagged) {
  // Celik Table 1's third column changes sign between the grids.
  const GciResult r = grid_convergence_index(celik(6.0042, 5.9624, 6.0909));
  EXPECT_EQ(r.convergence, Convergence::oscillatory);
  ASSERT_FALSE(r.warnings.empty());
  EXPECT_NE(r.warnings.front().find("oscillatory"), std::string::npos);
}

TEST(Gci, RecoversAKnownOrderAndLimitWithUnequalRatios) {
  // phi(h) = 2 + 0.3 h^2 sampled at unequal ratios: p = 2 and phi_ext = 2 exactly (the fixed point is the
  // solution of Eq. 3 for an exact power law), GCI = Fs |phi1 - phi2| / (phi1 (r21^2 - 1)).
  std::vector<GridValue> g;
  for (double h : {0.1, 0.17, 0.23, 0.4}) g.push_back({h, 2 + 0.3 * h * h});
  GciOptions o;
  o.expected_order = 2;
  const GciResult r = grid_convergence_index(g, o);
  EXPECT_NEAR(r.apparent_order, 2.0, 1e-9);
  EXPECT_NEAR(r.extrapolated, 2.0, 1e-12);
  EXPECT_TRUE(r.warnings.empty() || r.warnings.front().find("ratio below") != std::string::npos);
  const double e = std::abs((g[0].value - g[1].value) / g[0].value);
  EXPECT_NEAR(r.gci_fine, 1.25 * e / (std::pow(1.7, 2) - 1), 1e-12);
  // An order far from the element's: warned.
  o.expected_order = 3;
  const GciResult w = grid_convergence_index(g, o);
  ASSERT_FALSE(w.warnings.empty());
  EXPECT_NE(w.warnings.back().find("far from the expected"), std::string::npos);
}

TEST(Gci, BadSeriesAreRejected) {
  EXPECT_THROW(grid_convergence_index({{0.1, 1}, {0.2, 2}}), std::invalid_argument);
  EXPECT_THROW(grid_convergence_index({{0.1, 1}, {0.1, 2}, {0.3, 3}}), std::invalid_argument);
  const GciResult same = grid_convergence_index({{0.1, 1}, {0.2, 1}, {0.3, 2}});
  EXPECT_EQ(same.convergence, Convergence::none);
}

// Differences within the solver's tolerance change sign at random: no oscillation is reported for them, and
// the warning says the series has converged to that tolerance.
TEST(Gci, DifferencesWithinTheSolversToleranceAreNotAnOscillation) {
  const std::vector<GridValue> g{{1.0, 3.0}, {1.5, 3.0 + 2e-8}, {2.25, 3.0 - 1e-8}};
  const GciResult r = grid_convergence_index(g);
  EXPECT_EQ(r.convergence, Convergence::oscillatory);
  for (const auto& w : r.warnings) EXPECT_EQ(w.find("oscillatory convergence"), std::string::npos) << w;
  bool said = false;
  for (const auto& w : r.warnings) said = said || w.find("less than the solver's tolerance") != std::string::npos;
  EXPECT_TRUE(said);
}
