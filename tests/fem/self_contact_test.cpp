// Self-contact of the section's own boundary (fem/self_contact.hpp): the gap's derivatives, the assembled
// tangent and energy, and the contact patch test.
#include "fem/axisymmetric_solid.hpp"
#include "fem/self_contact.hpp"
#include "fem/solve.hpp"
#include "materials/rubber.hpp"
#include "mesh/structured.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <random>

using namespace diaphragm;
using namespace diaphragm::fem;

namespace {

using mesh::merged;

materials::RubberSpec hnbr() { return materials::rubber_from_shore("HNBR70", 70, 0.25); }


// A mesh of two lone quadratic edges (no elements): slave a-b-m and master c-d-n, facing each other.
mesh::Mesh two_edges() {
  mesh::Mesh m;
  m.nodes = {{4.0, 1.0}, {5.0, 1.04}, {4.5, 0.99}, {5.3, 1.03}, {3.7, 1.01}, {4.5, 1.06}};
  m.edges = {{{0, 1, 2}, 0}, {{3, 4, 5}, 0}};
  return m;
}

}  // namespace

TEST(SelfContactKinematics, GapDerivativesMatchFiniteDifferences) {
  // The slave edge runs in +r (its body above, outward normal down), the master in -r (body below, normal
  // up), both curved and overlapping by about 0.05 mm, so the master's curvature and the variation of the
  // projection point both enter. Central differences with h = cbrt(eps): truncation O(h^2) and round-off
  // O(eps / h) are ~1e-10 here, so 1e-7 (gradient) and 1e-6 (Hessian, relative to its largest entry) leave a
  // wide margin and still catch a missing term (O(1)).
  mesh::Mesh m = two_edges();
  SelfContactSettings s;
  s.near_factor = 0;
  SelfContactGeometry g(m, {0, 1}, false, s);
  std::vector<Eigen::Vector2d> x = m.nodes;
  for (int a = 3; a < 6; ++a) x[a].y() -= 0.15;  // the master moves down into the slave
  std::mt19937 gen(3);
  std::uniform_real_distribution<double> d(-0.01, 0.01);
  for (auto& p : x) p += Eigen::Vector2d(d(gen), d(gen));
  const auto pairs = g.find(x, 1.0, g.segmentation(x, 1.0), nullptr, 0.0);
  ASSERT_FALSE(pairs.empty());
  for (const auto& pair : pairs) {
    const auto k = g.kinematics(pair, x, true);
    EXPECT_NEAR(k.gap, pair.gap, 1e-14);
    const double h = std::cbrt(std::numeric_limits<double>::epsilon());
    auto gap_at = [&](int dof, double delta) {
      auto y = x;
      y[k.nodes[dof / 2]][dof % 2] += delta;
      auto q = pair;
      EXPECT_TRUE(g.reproject(q, y));
      return g.kinematics(q, y, false);
    };
    double err1 = 0, err2 = 0;
    const double scale2 = std::max(1.0, k.d2g.cwiseAbs().maxCoeff());
    for (int j = 0; j < 12; ++j) {
      const auto kp = gap_at(j, h), km = gap_at(j, -h);
      err1 = std::max(err1, std::abs((kp.gap - km.gap) / (2 * h) - k.dg[j]));
      for (int i = 0; i < 12; ++i) err2 = std::max(err2, std::abs((kp.dg[i] - km.dg[i]) / (2 * h) - k.d2g(i, j)));
    }
    EXPECT_LT(err1, 1e-7) << "at s = " << pair.s << " on edge " << pair.edge;
    EXPECT_LT(err2 / scale2, 1e-6) << "at s = " << pair.s << " on edge " << pair.edge;
  }
}

namespace {

// Two annular blocks stacked at z = 1 on non-matching meshes (5 and 7 cells across), the lower one on a
// roller at z = 0, the upper one pressed down by a prescribed displacement of its top face.
Model stacked_blocks(double press, mesh::CellShape shape = mesh::CellShape::triangle) {
  const mesh::Mesh lower = mesh::rectangle_mesh(4, 6, 0, 1, 5, 3, shape);
  const mesh::Mesh upper = mesh::rectangle_mesh(4, 6, 1, 2, 7, 3, shape);
  Model m;
  m.mesh = std::make_shared<mesh::Mesh>(merged(lower, upper, "_upper"));
  m.material = hnbr().make();
  m.displacements = {{"bottom", kZ, 0.0}, {"top_upper", kZ, -press}};
  return m;
}

}  // namespace

TEST(SelfContactPatch, UniformPressureAcrossNonMatchingMeshesActionEqualsReaction) {
  // Uniform compression of two identical rings is a homogeneous state (u_r linear in R, so the hoop stretch
  // r/R is constant and the axisymmetric equations hold exactly): the contact pressure is uniform. The
  // symmetric two-pass formulation passes this patch test on non-matching meshes (a one-pass node-to-segment
  // one does not: Zavarise & De Lorenzis 2009); 1 % is the acceptance's tolerance. Every pair's forces sum to
  // zero (n sum_b M_b - n sum_a N_a), so the axial forces on the two bodies cancel to round-off.
  SolverSettings s;
  s.newton.residual_rtol = 1e-11;
  SolvedProblem sp = solve(stacked_blocks(0.02), s);
  ASSERT_TRUE(sp.summary.completed) << sp.summary.failure;
  const auto st = sp.solid->self_contact_state(sp.x);
  ASSERT_GT(st.active_points, 0);
  double pmin = 1e300, pmax = -1e300, pmean = 0;
  for (const auto& p : st.points) pmin = std::min(pmin, p.pressure), pmax = std::max(pmax, p.pressure), pmean += p.pressure;
  pmean /= static_cast<double>(st.points.size());
  EXPECT_GT(pmean, 0.01);
  EXPECT_LT((pmax - pmin) / pmean, 0.01) << "min " << pmin << " max " << pmax << " MPa";
  // The interface is the whole annulus face: 2 mm long (each face counted once).
  EXPECT_NEAR(st.length_mm, 2.0, 1e-9);
  EXPECT_LE(st.max_penetration_mm, sp.solid->self_gap_tolerance() * (1 + 1e-9));
  // Action and reaction.
  const Vector f = sp.solid->self_contact_force(sp.x);
  const auto& mesh = sp.solid->mesh();
  const int n_lower = static_cast<int>(mesh::rectangle_mesh(4, 6, 0, 1, 5, 3).nodes.size());
  double on_lower = 0, on_upper = 0;
  for (int a = 0; a < static_cast<int>(mesh.nodes.size()); ++a) (a < n_lower ? on_lower : on_upper) += f[2 * a + 1];
  EXPECT_LT(on_lower, -0.1);  // the upper block pushes the lower one down
  EXPECT_NEAR(on_lower + on_upper, 0.0, 1e-12 * std::abs(on_lower));
  // And the supports see the same force: the lower block's roller takes what the contact transmits.
  const double reaction = sp.solid->reaction(sp.x, "bottom", kZ);
  EXPECT_NEAR(std::abs(reaction), std::abs(on_lower), 1e-6 * std::abs(on_lower));
}
TEST(SelfContactPatch, QuadrilateralsToo) {
  // The same on 9-node quadrilaterals (their boundary edges are the same quadratic curves).
  SolverSettings s;
  s.newton.residual_rtol = 1e-11;
  SolvedProblem sp = solve(stacked_blocks(0.02, mesh::CellShape::quadrilateral), s);
  ASSERT_TRUE(sp.summary.completed) << sp.summary.failure;
  const auto st = sp.solid->self_contact_state(sp.x);
  ASSERT_GT(st.active_points, 0);
  double pmin = 1e300, pmax = -1e300;
  for (const auto& p : st.points) pmin = std::min(pmin, p.pressure), pmax = std::max(pmax, p.pressure);
  EXPECT_LT((pmax - pmin) / pmax, 0.01) << "min " << pmin << " max " << pmax << " MPa";
}

TEST(SelfContactTangent, AssembledTangentAndEnergyMatchFiniteDifferences) {
  // At an off-equilibrium state with the interface active (the patch test's, perturbed): the tangent
  // against central differences of the residual, the residual against central differences of the energy.
  // h = cbrt(eps) * scale (see tangent_test.cpp): 1e-6 relative leaves a wide margin over the O(1e-10)
  // truncation and round-off and catches a missing term.
  SolverSettings s;
  SolvedProblem sp = solve(stacked_blocks(0.02), s);
  ASSERT_TRUE(sp.summary.completed) << sp.summary.failure;
  AxisymmetricSolid& solid = *sp.solid;
  Vector x = sp.x;
  std::mt19937 gen(5);
  std::uniform_real_distribution<double> d(-1, 1);
  const auto& is_p = solid.pressure_equations();
  for (Eigen::Index i = 0; i < x.size(); ++i) x[i] += (is_p[i] ? 1e-3 : 2e-4) * d(gen);
  ASSERT_GT(solid.self_contact_state(x).active_points, 0);
  Vector r, rp, rm;
  SparseMatrix J;
  ASSERT_TRUE(solid.linearize(x, r, J));
  const Eigen::MatrixXd K = Eigen::MatrixXd(J);
  const double h = std::cbrt(std::numeric_limits<double>::epsilon());
  double err = 0, gerr = 0;
  const double e0 = *solid.potential_energy(x);
  (void)e0;
  for (Eigen::Index j = 0; j < x.size(); ++j) {
    const double step = h * (is_p[j] ? 1.0 : 0.01);
    Vector xp = x, xm = x;
    xp[j] += step;
    xm[j] -= step;
    ASSERT_TRUE(solid.residual(xp, rp) && solid.residual(xm, rm));
    err = std::max(err, ((rp - rm) / (2 * step) - K.col(j)).cwiseAbs().maxCoeff());
    gerr = std::max(gerr, std::abs((*solid.potential_energy(xp) - *solid.potential_energy(xm)) / (2 * step) - r[j]));
  }
  EXPECT_LT(err / K.cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT(gerr / r.cwiseAbs().maxCoeff(), 1e-6);
}
