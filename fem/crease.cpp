#include "fem/crease.hpp"

#include "fem/quadrature.hpp"
#include "fem/shape.hpp"

#include <cmath>

namespace diaphragm::fem {

SurfaceCompression surface_compression(const AxisymmetricSolid& solid, const Vector& x,
                                       const std::vector<Eigen::Vector2d>& exclude, double radius) {
  SurfaceCompression out;
  const auto& m = solid.mesh();
  const auto& free = solid.free_surface_edges();
  const std::vector<Eigen::Vector2d> pos = solid.deformed_nodes(x);
  const bool natural = solid.has_natural_state() && solid.prestrain_factor() != 0;
  for (std::size_t k = 0; k < m.edges.size(); ++k) {
    if (!free[k]) continue;
    const auto& n = m.edges[k].nodes;
    for (const auto& lp : line_rule_gauss3()) {
      const EdgeShape sh = edge_shape(lp.s);
      Eigen::Vector2d X = Eigen::Vector2d::Zero(), T = X, T2 = X, p = X, t = X;
      for (int a = 0; a < 3; ++a) {
        X += sh.N[a] * m.nodes[n[a]], T += sh.dN[a] * m.nodes[n[a]];
        p += sh.N[a] * pos[n[a]], t += sh.dN[a] * pos[n[a]];
      }
      T2 = pos[n[0]] + pos[n[1]] - 2 * pos[n[2]];  // d2x/ds2, deformed
      if (!(X.x() > 1e-9)) continue;  // on the axis the hoop stretch is 0/0
      bool near_corner = false;
      for (const auto& c : exclude) near_corner = near_corner || (X - c).norm() < radius;
      if (near_corner) continue;
      double lt = t.norm() / T.norm(), lth = p.x() / X.x();
      if (natural) {
        // Stretches from the natural state: the reference tangent T is P0 T_natural, the hoop P0_thth.
        const Mat3 P0 = solid.natural_stretch(X);
        lt = t.norm() / (P0.topLeftCorner<2, 2>().inverse() * T).norm();
        lth *= P0(2, 2);
      }
      if (lth < out.min_lambda_theta) out.min_lambda_theta = lth, out.min_hoop_X = X;
      if (!(lt > 0 && lth > 0)) continue;
      const double ratio = 1.0 / (lt * lt * lth);
      if (!out.found || ratio > out.ratio) {
        out.found = true;
        out.ratio = ratio, out.lambda_t = lt, out.lambda_theta = lth;
        out.X = X, out.x = p, out.edge = static_cast<int>(k);
        // Signed curvature of the deformed curve, positive turning left (towards the body: convex).
        out.curvature = (t.x() * T2.y() - t.y() * T2.x()) / std::pow(t.norm(), 3);
      }
    }
  }
  return out;
}

}  // namespace diaphragm::fem
