#include "fem/point_kernel.hpp"

#include <cmath>

namespace diaphragm::fem {

Mat3 point_F(const QuadraturePoint& Q, const ElementLayout& L, const double* ue) {
  Eigen::Matrix2d gu = Eigen::Matrix2d::Zero();
  double ur = 0;
  for (int a = 0; a < L.nn; ++a) {
    const double uR = ue[2 * a], uZ = ue[2 * a + 1];
    gu(0, 0) += uR * Q.dNdR[a];
    gu(0, 1) += uR * Q.dNdZ[a];
    gu(1, 0) += uZ * Q.dNdR[a];
    gu(1, 1) += uZ * Q.dNdZ[a];
    ur += uR * Q.N[a];
  }
  return axisymmetric_F(gu, ur / Q.R);
}

double point_pressure(const QuadraturePoint& Q, const ElementLayout& L, const double* ue) {
  double p = 0;
  if (L.mixed)
    for (int k = 0; k < 3; ++k) p += Q.M[k] * ue[2 * L.nn + k];
  return p;
}

bool add_element_response(const materials::Hyperelastic& mat, const ElementLayout& L, const QuadraturePoint* Qs, int nq,
                          const double* ue, ElementVector& re, ElementMatrix* ke) {
  const int nn = L.nn, nu = 2 * nn;
  const bool mixed = L.mixed, tangent = ke != nullptr;
  const auto& vol = mat.vol();
  materials::PointResponse resp;
  Eigen::Matrix<double, 5, kMaxElementDofs> B;
  for (int q = 0; q < nq; ++q) {
    const QuadraturePoint& Q = Qs[q];
    const Mat3 F = point_F(Q, L, ue);
    const double J = F.determinant();
    if (!(J > 0) || !std::isfinite(J)) return false;
    // B: rows are the five active components of dF, columns the local displacement dofs.
    B.setZero();
    for (int a = 0; a < nn; ++a) {
      B(0, 2 * a) = Q.dNdR[a];      // dF_rR / du_r
      B(1, 2 * a) = Q.dNdZ[a];      // dF_rZ / du_r
      B(4, 2 * a) = Q.N[a] / Q.R;   // dF_thth / du_r (hoop)
      B(2, 2 * a + 1) = Q.dNdR[a];  // dF_zR / du_z
      B(3, 2 * a + 1) = Q.dNdZ[a];  // dF_zZ / du_z
    }
    const double p = point_pressure(Q, L, ue);
    if (mixed) {
      mat.iso().evaluate(F, resp, tangent);
      resp.P += materials::pressure_stress(F, p);
      if (tangent) resp.A += materials::pressure_tangent(F, p);
    } else {
      mat.evaluate(F, resp, tangent);
    }
    Eigen::Matrix<double, 5, 1> P5;
    for (int c = 0; c < 5; ++c) P5[c] = row_major(resp.P, kAxiComponents[c]);
    re.head(nu) += Q.w * B.leftCols(nu).transpose() * P5;
    if (tangent) {
      Eigen::Matrix<double, 5, 5> A5;
      for (int c = 0; c < 5; ++c)
        for (int d = 0; d < 5; ++d) A5(c, d) = resp.A(kAxiComponents[c], kAxiComponents[d]);
      ke->topLeftCorner(nu, nu) += Q.w * B.leftCols(nu).transpose() * A5 * B.leftCols(nu);
    }
    if (mixed) {
      // r_p = int (J - J(p)) M dV0;  K_up = int (J F^-T : dF) M dV0;  K_pp = -int J'(p) M M dV0.
      const Mat3 cof = materials::cofactor(F);  // J F^-T
      Eigen::Matrix<double, 5, 1> g5;
      for (int c = 0; c < 5; ++c) g5[c] = row_major(cof, kAxiComponents[c]);
      const double Jp = vol.J_of_p(p), dJp = vol.dJ_dp(p);
      Eigen::Vector3d M(Q.M[0], Q.M[1], Q.M[2]);
      re.segment<3>(nu) += Q.w * (J - Jp) * M;
      if (tangent) {
        const Eigen::Matrix<double, kMaxElementDofs, 1> bg = B.transpose() * g5;
        ke->block(0, nu, nu, 3) += Q.w * bg.head(nu) * M.transpose();
        ke->block(nu, 0, 3, nu) += Q.w * M * bg.head(nu).transpose();
        ke->block(nu, nu, 3, 3) -= Q.w * dJp * M * M.transpose();
      }
    }
  }
  return true;
}

}  // namespace diaphragm::fem
