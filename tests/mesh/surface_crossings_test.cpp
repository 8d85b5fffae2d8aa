// The boundary self-crossing check (mesh/surface_crossings.hpp) on a structured strip: none in the
// reference state or a smooth bend; a fold whose far end is pushed back through the strip crosses the
// boundary, where the construction says; chords that share a node never count.
#include "mesh/structured.hpp"
#include "mesh/surface_crossings.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace diaphragm::mesh;

namespace {
std::vector<Eigen::Vector2d> map_nodes(const Mesh& m, auto&& f) {
  std::vector<Eigen::Vector2d> out;
  for (const auto& X : m.nodes) out.push_back(f(X));
  return out;
}
}  // namespace

TEST(SurfaceCrossings, NoneInTheReferenceStateOrASmoothBend) {
  const Mesh m = rectangle_mesh(1, 11, 0, 1, 20, 2);  // a strip r in [1, 11], z in [0, 1]
  EXPECT_EQ(surface_crossings(m, m.nodes).count, 0);
  // Bent round a quarter circle about (1, 11): smooth, nothing overlaps.
  const auto bent = map_nodes(m, [](const Eigen::Vector2d& X) {
    const double a = (X.x() - 1) / 10 * M_PI / 2, rho = 11 - X.y();
    return Eigen::Vector2d(1 + rho * std::sin(a), 11 - rho * std::cos(a));
  });
  EXPECT_EQ(surface_crossings(m, bent).count, 0);
}

TEST(SurfaceCrossings, AStripFoldedBackThroughItselfCrosses) {
  const Mesh m = rectangle_mesh(1, 11, 0, 1, 20, 2);
  // The part r > 6 folded back over the rest, 1.5 too far down: its lower face passes through the strip's
  // upper face (z = 1) and its lower face (z = 0) for r from 2 to 6.
  const auto folded = map_nodes(m, [](const Eigen::Vector2d& X) {
    if (X.x() <= 6) return X;
    return Eigen::Vector2d(12 - X.x(), 2.0 - X.y() - 1.5 + 0.3 * (X.x() - 6));
  });
  const SurfaceCrossings c = surface_crossings(m, folded);
  EXPECT_GT(c.count, 0);
  ASSERT_TRUE(c.first.has_value());
  EXPECT_GE(c.first->x(), 1.0);
  EXPECT_LE(c.first->x(), 6.0 + 1e-12);
  EXPECT_THROW(surface_crossings(m, std::vector<Eigen::Vector2d>(3)), std::invalid_argument);
}
