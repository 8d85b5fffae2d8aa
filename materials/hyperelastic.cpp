#include "materials/hyperelastic.hpp"

#include <stdexcept>

namespace diaphragm::materials {

Mat3 pressure_stress(const Mat3& F, double p) { return p * cofactor(F); }

namespace {
// A += p d(cof F)/dF = p J (H (x) H - H (x)underbar H), from dJ/dF = J H and dH_iJ/dF_kL = -H_iL H_kJ.
void add_pressure_tangent(Mat9& A, const Mat3& cof, double J, double p) {
  const Mat3 H = cof / J;
  add_outer(A, p * J, H, H);
  add_lower(A, -p * J, H, H);
}
}  // namespace

Mat9 pressure_tangent(const Mat3& F, double p) {
  Mat9 A = Mat9::Zero();
  add_pressure_tangent(A, cofactor(F), checked_det(F), p);
  return A;
}

void add_pressure_axisymmetric(const Mat3& F, double p, AxisymmetricResponse& out, bool tangent) {
  const Mat3 cof = cofactor(F);
  const Vec5 c5 = to_axisymmetric(cof);
  out.P += p * c5;
  if (!tangent) return;
  // p J (H (x) H - H (x)underbar H) = p (cof (x) cof - cof (x)underbar cof) / J.
  const double s = p / F.determinant();
  for (int c = 0; c < 5; ++c)
    for (int d = 0; d < 5; ++d)
      out.A(c, d) += s * (c5[c] * c5[d] - cof(kAxiRow[c], kAxiCol[d]) * cof(kAxiRow[d], kAxiCol[c]));
}

Hyperelastic::Hyperelastic(std::shared_ptr<const IsochoricMaterial> iso, std::shared_ptr<const VolumetricLaw> vol)
    : iso_(std::move(iso)), vol_(std::move(vol)) {
  if (!iso_ || !vol_) throw std::invalid_argument("Hyperelastic: null isochoric or volumetric part");
}

void Hyperelastic::evaluate(const Mat3& F, Response& out, bool tangent) const {
  iso_->evaluate(F, out, tangent);  // checks det F > 0
  const Mat3 cof = cofactor(F);     // J H
  const double J = F.row(0).dot(cof.row(0));
  const double p = vol_->dU(J);
  out.W += vol_->U(J);
  out.P += p * cof;
  if (tangent) {
    // d(U'(J) cof F)/dF = U'' cof (x) cof + U' d(cof F)/dF.
    add_outer(out.A, vol_->d2U(J), cof, cof);
    add_pressure_tangent(out.A, cof, J, p);
  }
}

void Hyperelastic::evaluate_axisymmetric(const Mat3& F, AxisymmetricResponse& out, bool tangent) const {
  iso_->evaluate_axisymmetric(F, out, tangent);  // checks det F > 0
  const double J = F.determinant();
  const double p = vol_->dU(J);
  out.W += vol_->U(J);
  add_pressure_axisymmetric(F, p, out, tangent);
  if (tangent) {
    const Vec5 c5 = to_axisymmetric(cofactor(F));
    out.A += vol_->d2U(J) * c5 * c5.transpose();
  }
}

double Hyperelastic::pressure(const Mat3& F) const { return vol_->dU(checked_det(F)); }

Mat3 Hyperelastic::first_piola(const Mat3& F, double p) const {
  Response r;
  iso_->evaluate(F, r, false);
  return r.P + pressure_stress(F, p);
}

Mat3 Hyperelastic::second_piola(const Mat3& F, double p) const {
  // S = F^-1 P; F^-1 = cof^T / J.
  const Mat3 P = first_piola(F, p);
  return (cofactor(F).transpose() * P) / F.determinant();
}

Mat3 Hyperelastic::kirchhoff(const Mat3& F, double p) const { return first_piola(F, p) * F.transpose(); }

Mat3 Hyperelastic::cauchy(const Mat3& F, double p) const { return kirchhoff(F, p) / F.determinant(); }

}  // namespace diaphragm::materials
