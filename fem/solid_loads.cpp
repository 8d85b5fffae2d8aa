// External loads of the axisymmetric solid: follower pressure (with its load stiffness), dead tractions,
// ring forces, the liquid's pressure on the shaft face and the actuator force of a force-controlled shaft.
#include "fem/axisymmetric_solid.hpp"

#include "fem/quadrature.hpp"
#include "fem/shape.hpp"

#include <cmath>
#include <numbers>

namespace diaphragm::fem {

void AxisymmetricSolid::add_loads(const Vector& u, const LoadFactors& lf, Vector& r_full, SparseMatrix* K,
                                  const Vector* dgdt, Vector* kd, double& ext2) const {
  const double factor = lf.general;
  // External work enters the residual with a minus sign: R = f_int - f_ext.
  const auto& m = mesh();
  const bool linear = model_.element == ElementType::DisplacementP1;
  // Follower pressure on the current surface. With the edge traversed with the body on its left, the
  // outward normal times the length element is (t_z, -t_r) ds (t = dx/ds), so
  //   f_ext,a = -int p N_a 2 pi r (t_z, -t_r) ds.
  const auto line = line_rule_gauss3();
  for (const auto& pl : pressures_) {
    const int tag = m.tag_index(pl.tag);
    const double p = (pl.liquid ? lf.liquid : factor) * pl.pressure;
    for (const auto& edge : m.edges) {
      if (!m.edge_has(edge, tag)) continue;
      const int ne = linear ? 2 : 3;
      int ed[6];
      Eigen::Vector2d xc[3];
      for (int a = 0; a < ne; ++a) {
        const int node = edge.nodes[a];
        ed[2 * a] = 2 * node;
        ed[2 * a + 1] = 2 * node + 1;
        xc[a] = m.nodes[node] + Eigen::Vector2d(u[2 * node], u[2 * node + 1]);
      }
      Eigen::Matrix<double, 6, 1> fe = Eigen::Matrix<double, 6, 1>::Zero();
      Eigen::Matrix<double, 6, 6> kp = Eigen::Matrix<double, 6, 6>::Zero();
      for (const auto& lp : line) {
        const EdgeShape sh = edge_shape(linear, lp.s);
        const auto& N = sh.N;
        const auto& dN = sh.dN;
        Eigen::Vector2d xq = Eigen::Vector2d::Zero(), tq = Eigen::Vector2d::Zero();
        for (int a = 0; a < ne; ++a) xq += N[a] * xc[a], tq += dN[a] * xc[a];
        const double r = xq.x(), w = kTwoPi * p * lp.weight;
        for (int a = 0; a < ne; ++a) {
          fe[2 * a] += w * N[a] * r * tq.y();
          fe[2 * a + 1] += w * N[a] * r * (-tq.x());
          for (int b = 0; b < ne; ++b) {
            kp(2 * a, 2 * b) += w * N[a] * N[b] * tq.y();
            kp(2 * a, 2 * b + 1) += w * N[a] * r * dN[b];
            kp(2 * a + 1, 2 * b) += w * (-N[a] * N[b] * tq.x() - N[a] * r * dN[b]);
          }
        }
      }
      ext2 += fe.head(2 * ne).squaredNorm();
      // scatter takes a row-major n x n block (n = 4 for linear edges, 6 for quadratic).
      const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> kr =
          kp.topLeftCorner(2 * ne, 2 * ne);
      scatter(ed, 2 * ne, fe.data(), (K || kd) ? kr.data() : nullptr, r_full, K, dgdt, kd);
    }
  }
  // Dead tractions per reference length: f_ext,a = int t N_a 2 pi R dS.
  for (const auto& tr : model_.tractions) {
    const int tag = m.tag_index(tr.tag);
    for (const auto& edge : m.edges) {
      if (!m.edge_has(edge, tag)) continue;
      const int ne = linear ? 2 : 3;
      for (const auto& lp : line) {
        const EdgeShape sh = edge_shape(linear, lp.s);
        const auto& N = sh.N;
        const auto& dN = sh.dN;
        Eigen::Vector2d X = Eigen::Vector2d::Zero(), T = Eigen::Vector2d::Zero();
        for (int a = 0; a < ne; ++a) X += N[a] * m.nodes[edge.nodes[a]], T += dN[a] * m.nodes[edge.nodes[a]];
        const double w = kTwoPi * X.x() * T.norm() * lp.weight * factor;
        for (int a = 0; a < ne; ++a)
          for (int c = 0; c < 2; ++c) {
            r_full[2 * edge.nodes[a] + c] -= w * N[a] * tr.traction[c];
            ext2 += std::pow(w * N[a] * tr.traction[c], 2);
          }
      }
    }
  }
  for (const auto& f : model_.forces) {
    r_full[2 * f.node + f.component] -= factor * f.force;
    ext2 += std::pow(factor * f.force, 2);
  }
  // The liquid's pressure on the shaft's rigid face inside the wetted surface: f = p d(s pi r^2 z)/du at the
  // closing node (the z part acts on the shaft; the r part on a prescribed dof, a reaction only).
  if (wetted_) {
    const double p = lf.liquid * model_.liquid->pressure;
    for (const auto& c : wetted_->closures()) {
      const double r = m.nodes[c.node].x() + u[2 * c.node], z = m.nodes[c.node].y() + u[2 * c.node + 1];
      const double fz = p * c.sign * std::numbers::pi * r * r, fr = p * c.sign * kTwoPi * r * z;
      r_full[2 * c.node + 1] -= fz;
      r_full[2 * c.node] -= fr;
      ext2 += fz * fz;
    }
  }
  if (shaft_dof_ >= 0 && model_.shaft->force_control) {
    r_full[shaft_dof_] -= lf.shaft * model_.shaft->value;
    ext2 += std::pow(lf.shaft * model_.shaft->value, 2);
  }
}

}  // namespace diaphragm::fem
