// The last check of the solver foundation: the solver runs on meshes from the CGAL mesher and converges under refinement.
// A flat annulus R in [2, 10] mm, 1 mm thick (HNBR 70, K/mu = 1000, P2/P1), clamped at its outer edge
// (u_r = u_z = 0) and bonded at its inner edge to a rigid shaft pushed 0.5 mm axially (displacement
// control); the shaft force is the reaction. There is no closed form at finite strain, so the reference is
// the Richardson extrapolate of the sequence.
//
// Expected rate: for a smooth solution the reaction (the derivative of the energy with respect to the shaft
// displacement) would converge like the energy, h^4 with quadratic elements. Here the clamped and the bonded
// edges meet free faces at right angles, and those corners are stress singularities (Williams 1952) of
// strength r^(lambda - 1), 0.5 < lambda < 1, which caps the rate near h^(2 lambda): between 1 and 2. The meshes
// are not nested, so the sequence also carries mesh-to-mesh noise of ~1e-4 relative (levels 0.7 apart showed
// it: differences of 8.7e-4 and 8.0e-4 in a row); levels a factor 2 apart keep the differences well above it.
// Measured (Release): h = 1, 0.5, 0.25, 0.125 mm -> 46, 170, 681, 2562 elements, F = 0.3249508, 0.3159516,
// 0.3133288, 0.3123756 N; observed order 1.46 from the last three, extrapolate 0.311831 N, the finest level
// 1.75e-3 above it (a run on to h = 0.0625 mm, 10185 elements, gave 0.3119309 N: 3.2e-4 from the extrapolate).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "fem/solve.hpp"
#include "materials/rubber.hpp"
#include "mesh/mesher.hpp"

using namespace diaphragm;

namespace {

mesh::Edge segment(mesh::Vec2 a, mesh::Vec2 b, mesh::Role role) {
  mesh::Edge e;
  e.start = a;
  e.end = b;
  e.tags = mesh::bit(role);
  return e;
}

// Counter-clockwise: underside and top free, outer edge clamped, inner edge on the shaft.
mesh::Profile annulus() {
  using mesh::Role;
  return mesh::Profile{{segment({2, 0}, {10, 0}, Role::free), segment({10, 0}, {10, 1}, Role::clamp),
                        segment({10, 1}, {2, 1}, Role::free), segment({2, 1}, {2, 0}, Role::shaft)}};
}

struct LevelResult {
  double h, force;
  int elements;
};

LevelResult solve_level(double scale) {
  mesh::MeshOptions o;
  o.size = 0.5;
  o.min_elements_through_thickness = 2;  // h = 0.5 mm at scale 1: two elements through the 1 mm wall
  o.level_scale = scale;
  const mesh::MeshResult r = mesh::generate_mesh(annulus(), o);
  fem::Model m;
  m.mesh = std::make_shared<mesh::Mesh>(r.mesh);
  m.material = materials::rubber_from_shore("HNBR70", 70, 0.25).make();
  m.displacements = {{"clamp", fem::kR, 0.0}, {"clamp", fem::kZ, 0.0}};
  m.shaft = fem::RigidShaft{"shaft", false, 0.5};
  fem::SolverSettings s;
  s.newton.residual_rtol = 1e-10;  // far below the discretisation differences examined (>= 1e-5 relative)
  fem::SolvedProblem sp = fem::solve(std::move(m), s);
  EXPECT_TRUE(sp.summary.completed) << sp.summary.failure;
  return {r.element_size, sp.solid->shaft_force(sp.x), static_cast<int>(r.mesh.triangles.size())};
}

// Observed order p of F(h) = F* + C h^p from three levels of unequal ratios: the root of
// (F1 - F2) / (F2 - F3) = (h1^p - h2^p) / (h2^p - h3^p), by bisection on p in (0.1, 10) (the right side
// increases with p for h1 > h2 > h3).
double observed_order(const LevelResult& a, const LevelResult& b, const LevelResult& c) {
  const double q = (a.force - b.force) / (b.force - c.force);
  auto f = [&](double p) { return (std::pow(a.h, p) - std::pow(b.h, p)) / (std::pow(b.h, p) - std::pow(c.h, p)) - q; };
  double lo = 0.1, hi = 10;
  if (f(lo) > 0 || f(hi) < 0) return std::nan("");
  for (int i = 0; i < 100; ++i) {
    const double mid = 0.5 * (lo + hi);
    (f(mid) < 0 ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace

TEST(MeshedAnnulus, ShaftForceConvergesUnderRefinement) {
  std::vector<LevelResult> levels;
  for (double scale : {2.0, 1.0, 0.5, 0.25}) {
    levels.push_back(solve_level(scale));
    std::printf("  h = %.4f mm: %5d elements, shaft force %.8g N\n", levels.back().h, levels.back().elements,
                levels.back().force);
  }
  ASSERT_EQ(levels.size(), 4u);
  for (const auto& l : levels) ASSERT_TRUE(std::isfinite(l.force) && l.force != 0);

  // Differences between successive levels shrink.
  std::vector<double> diff;
  for (std::size_t i = 1; i < levels.size(); ++i) diff.push_back(std::abs(levels[i].force - levels[i - 1].force));
  for (std::size_t i = 1; i < diff.size(); ++i) EXPECT_LT(diff[i], diff[i - 1]) << "level " << i + 1;

  const auto& [a, b, c] = std::tie(levels[1], levels[2], levels[3]);
  const double p = observed_order(a, b, c);
  const double extrapolate = c.force + (c.force - b.force) / (std::pow(b.h / c.h, p) - 1);
  const double error = std::abs(c.force - extrapolate) / std::abs(extrapolate);
  std::printf("  observed order %.2f, Richardson extrapolate %.8g N, finest level off by %.2e\n", p, extrapolate,
              error);
  ASSERT_TRUE(std::isfinite(p)) << "the differences do not fit F* + C h^p";
  // Between the singular-corner rate (about 1) and the smooth-solution rate (4).
  EXPECT_GT(p, 1.0);
  EXPECT_LT(p, 4.5);
  // The finest level's estimated discretisation error is 1.75e-3; 3e-3 leaves room for the mesh noise in p.
  EXPECT_LT(error, 3e-3);
}
