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

Mat3 AxisymmetricSolid::natural_stretch(const Eigen::Vector2d& X) const {
  if (!model_.natural_state) return Mat3::Identity();
  return prestrain_of(model_.natural_state(X), prestrain_factor());
}

std::vector<PointStress> AxisymmetricSolid::quadrature_stresses(const Vector& x) const {
  const Vector u = full_state(x);
  const ElementLayout layout = element_layout();
  std::vector<PointStress> out(qp_.size());
  int dofs[kMaxElementDofs];
  double ue[kMaxElementDofs];
  for (int e = 0; e < n_el_; ++e) {
    const int n = element_dofs(e, dofs);
    for (int i = 0; i < n; ++i) ue[i] = u[dofs[i]];
    for (int q = 0; q < nq_; ++q) {
      const std::size_t i = static_cast<std::size_t>(e) * nq_ + q;
      const Mat3 F = elastic_F(qp_[i], point_F(qp_[i], layout, ue), prestrain_factor());
      const double p = layout.mixed ? point_pressure(qp_[i], layout, ue) : model_.material->pressure(F);
      out[i] = stress_at(F, p);
    }
  }
  return out;
}

std::vector<PointStress> AxisymmetricSolid::nodal_stresses(const Vector& x) const {
  const auto& m = mesh();
  const Vector u = full_state(x);
  const ElementLayout layout = element_layout();
  const bool linear = model_.element == ElementType::DisplacementP1;
  const bool quad = cell_ == mesh::CellShape::quadrilateral;
  const int nn = layout.nn;
  std::vector<PointStress> sum(m.nodes.size());
  std::vector<int> count(m.nodes.size(), 0);
  int dofs[kMaxElementDofs];
  for (int e = 0; e < n_el_; ++e) {
    const int* nodes = element_nodes(e);
    element_dofs(e, dofs);
    for (int node = 0; node < nn; ++node) {
      const double xi = quad ? kQ2NodeCoords[node][0] : kP2NodeCoords[node][0];
      const double eta = quad ? kQ2NodeCoords[node][1] : kP2NodeCoords[node][1];
      const ElementShape sh = element_shape(cell_, linear, xi, eta);
      Eigen::Matrix2d Jac = Eigen::Matrix2d::Zero(), Gu = Eigen::Matrix2d::Zero();
      double R = 0, ur = 0;
      for (int a = 0; a < nn; ++a) {
        const Eigen::Vector2d& X = m.nodes[nodes[a]];
        const Eigen::Vector2d ua(u[dofs[2 * a]], u[dofs[2 * a + 1]]);
        Jac.col(0) += X * sh.dxi[a];
        Jac.col(1) += X * sh.deta[a];
        Gu.col(0) += ua * sh.dxi[a];
        Gu.col(1) += ua * sh.deta[a];
        R += X.x() * sh.N[a];
        ur += ua.x() * sh.N[a];
      }
      const Eigen::Matrix2d gu = Gu * Jac.inverse();
      // On the axis u_r / R -> du_r/dR (u_r = 0 there).
      const double hoop = R > 1e-12 * (Jac.norm() + 1e-300) ? ur / R : gu(0, 0);
      Mat3 F = axisymmetric_F(gu, hoop);
      if (!(F.determinant() > 0)) continue;
      if (model_.natural_state) F = F * natural_stretch(m.nodes[nodes[node]]);
      double p = 0;
      if (layout.mixed) {
        for (int k = 0; k < layout.np; ++k) p += sh.M[k] * u[dofs[2 * nn + k]];
      } else {
        p = model_.material->pressure(F);
      }
      const PointStress s = stress_at(F, p);
      PointStress& t = sum[nodes[node]];
      t.srr += s.srr, t.szz += s.szz, t.stt += s.stt, t.srz += s.srz, t.J += s.J - (count[nodes[node]] == 0 ? 1 : 0),
          t.pressure += s.pressure;
      ++count[nodes[node]];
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
  const int nn = element_layout().nn;
  for (int e = 0; e < n_el_; ++e)
    for (int q = 0; q < nq_; ++q) {
      const std::size_t i = static_cast<std::size_t>(e) * nq_ + q;
      Eigen::Vector2d X = Eigen::Vector2d::Zero();
      for (int a = 0; a < nn; ++a) X += qp_[i].N[a] * m.nodes[element_nodes(e)[a]];
      out[i] = X;
    }
  return out;
}

std::vector<Eigen::Vector2d> AxisymmetricSolid::quadrature_displacements(const Vector& x) const {
  const Vector u = full_state(x);
  std::vector<Eigen::Vector2d> out(qp_.size());
  const int nn = element_layout().nn;
  for (int e = 0; e < n_el_; ++e)
    for (int q = 0; q < nq_; ++q) {
      const std::size_t i = static_cast<std::size_t>(e) * nq_ + q;
      Eigen::Vector2d d = Eigen::Vector2d::Zero();
      for (int a = 0; a < nn; ++a) {
        const int node = element_nodes(e)[a];
        d += qp_[i].N[a] * Eigen::Vector2d(u[2 * node], u[2 * node + 1]);
      }
      out[i] = d;
    }
  return out;
}

double AxisymmetricSolid::min_jacobian(const Vector& x) const {
  double jmin = INFINITY;
  for (const auto& s : quadrature_stresses(x)) jmin = std::min(jmin, s.J);
  return jmin;
}

}  // namespace diaphragm::fem
