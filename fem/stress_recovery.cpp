// Stress recovery of the axisymmetric solid: Cauchy stress measures at the quadrature points (through the
// point kernel shared with assembly) and averaged at the nodes.
#include "fem/axisymmetric_solid.hpp"

#include "fem/shape.hpp"

#include <algorithm>
#include <cmath>

namespace diaphragm::fem {

PointStress AxisymmetricSolid::stress_at(const Mat3& F, double p) const {
  const Mat3 s = model_.material->cauchy(F, p);
  PointStress ps;
  ps.srr = s(0, 0), ps.szz = s(1, 1), ps.stt = s(2, 2), ps.srz = 0.5 * (s(0, 1) + s(1, 0));
  const double d1 = ps.srr - ps.szz, d2 = ps.szz - ps.stt, d3 = ps.stt - ps.srr;
  ps.von_mises = std::sqrt(0.5 * (d1 * d1 + d2 * d2 + d3 * d3) + 3.0 * ps.srz * ps.srz);
  const double c = 0.5 * (ps.srr + ps.szz), rad = std::hypot(0.5 * (ps.srr - ps.szz), ps.srz);
  ps.max_principal = std::max(c + rad, ps.stt);
  ps.J = F.determinant();
  ps.pressure = p;
  return ps;
}

std::vector<PointStress> AxisymmetricSolid::quadrature_stresses(const Vector& x) const {
  const auto& m = mesh();
  const Vector u = full_state(x);
  const ElementLayout layout = element_layout();
  std::vector<PointStress> out(qp_.size());
  int dofs[kMaxElementDofs];
  double ue[kMaxElementDofs];
  for (std::size_t e = 0; e < m.triangles.size(); ++e) {
    const int n = element_dofs(static_cast<int>(e), dofs);
    for (int i = 0; i < n; ++i) ue[i] = u[dofs[i]];
    for (int q = 0; q < nq_; ++q) {
      const QuadraturePoint& Q = qp_[e * nq_ + q];
      const Mat3 F = point_F(Q, layout, ue);
      const double p = layout.mixed ? point_pressure(Q, layout, ue) : model_.material->pressure(F);
      out[e * nq_ + q] = stress_at(F, p);
    }
  }
  return out;
}

std::vector<PointStress> AxisymmetricSolid::nodal_stresses(const Vector& x) const {
  const auto& m = mesh();
  const Vector u = full_state(x);
  const bool mixed = model_.element == ElementType::TaylorHoodP2P1;
  const bool linear = model_.element == ElementType::DisplacementP1;
  const int nn = linear ? 3 : 6;
  std::vector<PointStress> sum(m.nodes.size());
  std::vector<int> count(m.nodes.size(), 0);
  int dofs[kMaxElementDofs];
  for (std::size_t e = 0; e < m.triangles.size(); ++e) {
    const auto& tri = m.triangles[e];
    element_dofs(static_cast<int>(e), dofs);
    for (int node = 0; node < nn; ++node) {
      const double xi = kP2NodeCoords[node][0], eta = kP2NodeCoords[node][1];
      double N[6], dxi[6], deta[6];
      if (linear) {
        const P1Shape s = p1_shape(xi, eta);
        for (int a = 0; a < 3; ++a) N[a] = s.N[a], dxi[a] = s.dxi[a], deta[a] = s.deta[a];
      } else {
        const P2Shape s = p2_shape(xi, eta);
        for (int a = 0; a < 6; ++a) N[a] = s.N[a], dxi[a] = s.dxi[a], deta[a] = s.deta[a];
      }
      Eigen::Matrix2d Jac = Eigen::Matrix2d::Zero(), Gu = Eigen::Matrix2d::Zero();
      double R = 0, ur = 0;
      for (int a = 0; a < nn; ++a) {
        const Eigen::Vector2d& X = m.nodes[tri[a]];
        const Eigen::Vector2d ua(u[dofs[2 * a]], u[dofs[2 * a + 1]]);
        Jac.col(0) += X * dxi[a];
        Jac.col(1) += X * deta[a];
        Gu.col(0) += ua * dxi[a];
        Gu.col(1) += ua * deta[a];
        R += X.x() * N[a];
        ur += ua.x() * N[a];
      }
      const Eigen::Matrix2d gu = Gu * Jac.inverse();
      // On the axis u_r / R -> du_r/dR (u_r = 0 there).
      const double hoop = R > 1e-12 * (Jac.norm() + 1e-300) ? ur / R : gu(0, 0);
      const Mat3 F = axisymmetric_F(gu, hoop);
      if (!(F.determinant() > 0)) continue;
      double p = 0;
      if (mixed) {
        const P1Shape p1 = p1_shape(xi, eta);
        for (int k = 0; k < 3; ++k) p += p1.N[k] * u[dofs[2 * nn + k]];
      } else {
        p = model_.material->pressure(F);
      }
      const PointStress s = stress_at(F, p);
      PointStress& t = sum[tri[node]];
      t.srr += s.srr, t.szz += s.szz, t.stt += s.stt, t.srz += s.srz, t.J += s.J - (count[tri[node]] == 0 ? 1 : 0),
          t.pressure += s.pressure;
      ++count[tri[node]];
    }
  }
  for (std::size_t a = 0; a < sum.size(); ++a) {
    if (count[a] == 0) continue;
    PointStress& s = sum[a];
    const double c = count[a];
    s.srr /= c, s.szz /= c, s.stt /= c, s.srz /= c, s.J /= c, s.pressure /= c;
    const double d1 = s.srr - s.szz, d2 = s.szz - s.stt, d3 = s.stt - s.srr;
    s.von_mises = std::sqrt(0.5 * (d1 * d1 + d2 * d2 + d3 * d3) + 3.0 * s.srz * s.srz);
    const double cc = 0.5 * (s.srr + s.szz), rad = std::hypot(0.5 * (s.srr - s.szz), s.srz);
    s.max_principal = std::max(cc + rad, s.stt);
  }
  return sum;
}

std::vector<Eigen::Vector2d> AxisymmetricSolid::quadrature_points() const {
  const auto& m = mesh();
  std::vector<Eigen::Vector2d> out(qp_.size());
  const int nn = model_.element == ElementType::DisplacementP1 ? 3 : 6;
  for (std::size_t e = 0; e < m.triangles.size(); ++e)
    for (int q = 0; q < nq_; ++q) {
      Eigen::Vector2d X = Eigen::Vector2d::Zero();
      for (int a = 0; a < nn; ++a) X += qp_[e * nq_ + q].N[a] * m.nodes[m.triangles[e][a]];
      out[e * nq_ + q] = X;
    }
  return out;
}

double AxisymmetricSolid::min_jacobian(const Vector& x) const {
  double jmin = INFINITY;
  for (const auto& s : quadrature_stresses(x)) jmin = std::min(jmin, s.J);
  return jmin;
}

}  // namespace diaphragm::fem
