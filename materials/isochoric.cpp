#include "materials/isochoric.hpp"

#include "common/error.hpp"
#include "materials/checks.hpp"

#include <cmath>

namespace diaphragm::materials {

// Derivatives used below (derived directly; cf. Holzapfel 2000 sec. 6.4 for the spatial/material forms):
//   dJ/dF = J H,  H = F^-T;   dH_iJ/dF_kL = -H_iL H_kJ;   dI1/dF = 2F;   dI2/dF = 2 (I1 F - F C).
// For a modified invariant Xb = J^-a X (a = 2/3 for I1, 4/3 for I2):
//   dXb/dF   = J^-a (dX - a X H)
//   d2Xb/dF2 = J^-a [ d2X - a (dX (x) H + H (x) dX) + a^2 X H (x) H + a X (H (x)underbar H) ]
// with d2I1 = 2 I(x)bar I and d2I2 = 4 F (x) F + 2 I1 I(x)bar I - 2 (I(x)bar C + F(x)underbar F + b(x)bar I).
IsochoricInvariants::IsochoricInvariants(const Mat3& F_) : F(F_) {
  J = checked_det(F);
  const Mat3 cof = cofactor(F);
  H = cof / J;
  C.noalias() = F.transpose() * F;
  b.noalias() = F * F.transpose();
  FC.noalias() = F * C;
  I1 = C.trace();
  I2 = 0.5 * (I1 * I1 - C.cwiseProduct(C).sum());  // tr(C^2) = C:C since C is symmetric
  const double Jm13 = 1.0 / std::cbrt(J);
  Jm23 = Jm13 * Jm13;
  Jm43 = Jm23 * Jm23;
  Ib1 = Jm23 * I1;
  Ib2 = Jm43 * I2;
  dI2 = 2 * (I1 * F - FC);
  dIb1 = Jm23 * (2 * F - (2.0 / 3.0) * I1 * H);
  dIb2 = Jm43 * (dI2 - (4.0 / 3.0) * I2 * H);
}

void IsochoricInvariants::add_d2Ib1(Mat9& A, double s) const {
  const Mat3 I = Mat3::Identity();
  const double c = s * Jm23;
  const double a = 2.0 / 3.0;
  add_upper(A, 2 * c, I, I);
  add_outer(A, -a * c, 2 * F, H);
  add_outer(A, -a * c, H, 2 * F);
  add_outer(A, a * a * I1 * c, H, H);
  add_lower(A, a * I1 * c, H, H);
}

void IsochoricInvariants::add_d2Ib2(Mat9& A, double s) const {
  const Mat3 I = Mat3::Identity();
  const double c = s * Jm43;
  const double a = 4.0 / 3.0;
  // d2I2
  add_outer(A, 4 * c, F, F);
  add_upper(A, 2 * I1 * c, I, I);
  add_upper(A, -2 * c, I, C);
  add_lower(A, -2 * c, F, F);
  add_upper(A, -2 * c, b, I);
  // the J^-4/3 factor
  add_outer(A, -a * c, dI2, H);
  add_outer(A, -a * c, H, dI2);
  add_outer(A, a * a * I2 * c, H, H);
  add_lower(A, a * I2 * c, H, H);
}

void IsochoricMaterial::evaluate_axisymmetric(const Mat3& F, AxisymmetricResponse& out, bool tangent) const {
  Response full;
  evaluate(F, full, tangent);
  out.W = full.W;
  out.P = to_axisymmetric(full.P);
  if (tangent) out.A = to_axisymmetric(full.A);
}

namespace {
void check_constant(const char* key, double c) {
  if (c >= 0 && std::isfinite(c)) return;
  throw InputError(
      key, "must be finite and >= 0 MPa (negative Mooney-Rivlin constants are not allowed), got " + detail::num(c));
}
}  // namespace

MooneyRivlin::MooneyRivlin(double C10, double C01) : C10_(C10), C01_(C01) {
  check_constant("C10", C10);
  check_constant("C01", C01);
  if (!(C10 + C01 > 0)) throw InputError("C10", "C10 + C01 must be > 0 (the shear modulus 2 (C10 + C01) is zero)");
}

void MooneyRivlin::evaluate(const Mat3& F, Response& out, bool tangent) const {
  const IsochoricInvariants v(F);
  out.W = C10_ * (v.Ib1 - 3) + C01_ * (v.Ib2 - 3);
  out.P = C10_ * v.dIb1 + C01_ * v.dIb2;
  if (tangent) {
    // W is linear in Ib1 and Ib2: only the second derivatives of the invariants contribute.
    out.A.setZero();
    v.add_d2Ib1(out.A, C10_);
    if (C01_ != 0) v.add_d2Ib2(out.A, C01_);
  }
}

void MooneyRivlin::evaluate_axisymmetric(const Mat3& F, AxisymmetricResponse& out, bool tangent) const {
  const IsochoricInvariants v(F);
  out.W = C10_ * (v.Ib1 - 3) + C01_ * (v.Ib2 - 3);
  out.P = to_axisymmetric(Mat3(C10_ * v.dIb1 + C01_ * v.dIb2));
  if (!tangent) return;
  // C10 d2Ib1 + C01 d2Ib2 (see add_d2Ib1 / add_d2Ib2) with like products gathered:
  //   u (I (x)bar I) + h (H (x) H) + (V (x) H + H (x) V) + l (H (x)underbar H)
  //   + 4 c2 (F (x) F) - 2 c2 (I (x)bar C + b (x)bar I + F (x)underbar F),
  // c1 = C10 J^-2/3, c2 = C01 J^-4/3, V = -(4/3) c1 F - (4/3) c2 dI2.
  const double a1 = 2.0 / 3.0, a2 = 4.0 / 3.0;
  const double c1 = C10_ * v.Jm23, c2 = C01_ * v.Jm43;
  const double u = 2 * c1 + 2 * v.I1 * c2;
  const double h = a1 * a1 * v.I1 * c1 + a2 * a2 * v.I2 * c2;
  const double l = a1 * v.I1 * c1 + a2 * v.I2 * c2;
  const Vec5 H = to_axisymmetric(v.H), F5 = to_axisymmetric(F);
  const Vec5 V = to_axisymmetric(Mat3(-2 * a1 * c1 * F - a2 * c2 * v.dI2));
  for (int c = 0; c < 5; ++c) {
    const int i = kAxiRow[c], J = kAxiCol[c];
    for (int d = 0; d < 5; ++d) {
      const int k = kAxiRow[d], L = kAxiCol[d];
      const double ik = i == k ? 1.0 : 0.0, JL = J == L ? 1.0 : 0.0;
      out.A(c, d) = u * ik * JL + h * H[c] * H[d] + V[c] * H[d] + H[c] * V[d] + l * v.H(i, L) * v.H(k, J) +
                    c2 * (4 * F5[c] * F5[d] - 2 * (ik * v.C(J, L) + v.b(i, k) * JL + F(i, L) * F(k, J)));
    }
  }
}

}  // namespace diaphragm::materials
