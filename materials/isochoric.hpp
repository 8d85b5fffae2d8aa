#pragma once
// The isochoric (deviatoric) part of a decoupled hyperelastic law, W = W_iso(Ib1, Ib2) + U(J)
// (Holzapfel 2000, sec. 6.4: F = J^1/3 Fbar, eq. 6.79; Cbar = J^-2/3 C). The volumetric part U(J) is a separate
// object (volumetric.hpp); Hyperelastic (hyperelastic.hpp) adds the two.
//
// Units: moduli, stresses and energy densities in MPa (N/mm^2 = mJ/mm^3).
#include "materials/axisymmetric.hpp"
#include "materials/tensor.hpp"

#include <string>

namespace diaphragm::materials {

// A stateless point law W_iso(F) on the full 3x3 deformation gradient (the axisymmetric element builds F
// with F_theta-theta = r/R and zeros in the theta row and column). Implementations are immutable and so
// may be shared between threads.
class IsochoricMaterial {
 public:
  virtual ~IsochoricMaterial() = default;
  using Response = PointResponse;
  // W_iso(F), P = dW_iso/dF and, when `tangent`, A = dP/dF (otherwise out.A is left as it was).
  // Throws NonPositiveJacobian unless det F > 0.
  virtual void evaluate(const Mat3& F, Response& out, bool tangent) const = 0;
  // The same restricted to an axisymmetric F (axisymmetric.hpp): P and A on the five active components.
  // The default evaluates the full law and restricts; laws override it with a direct evaluation.
  virtual void evaluate_axisymmetric(const Mat3& F, AxisymmetricResponse& out, bool tangent) const;
  virtual double shear_modulus() const = 0;  // small-strain mu, MPa
  virtual std::string name() const = 0;
};

// The modified invariants Ib1 = J^-2/3 I1, Ib2 = J^-4/3 I2 of C = F^T F and their derivatives with
// respect to F, computed once per point and shared by energy, stress and tangent. Any isochoric law
// W(Ib1, Ib2) gets
//   P = W_1 dIb1 + W_2 dIb2,
//   A = W_1 d2Ib1 + W_2 d2Ib2 + W_11 dIb1(x)dIb1 + W_12 (dIb1(x)dIb2 + dIb2(x)dIb1) + W_22 dIb2(x)dIb2.
// The derivative formulas are in isochoric.cpp.
struct IsochoricInvariants {
  explicit IsochoricInvariants(const Mat3& F);  // throws NonPositiveJacobian unless det F > 0

  void add_d2Ib1(Mat9& A, double s) const;  // A += s d2Ib1/dFdF
  void add_d2Ib2(Mat9& A, double s) const;  // A += s d2Ib2/dFdF

  Mat3 F, C, b, FC;  // C = F^T F, b = F F^T, FC = F C
  Mat3 H;            // F^-T
  double J, I1, I2;
  double Jm23, Jm43;  // J^-2/3, J^-4/3
  double Ib1, Ib2;
  Mat3 dI2;         // dI2/dF = 2 (I1 F - F C)
  Mat3 dIb1, dIb2;  // dIb1/dF, dIb2/dF
};

// Mooney-Rivlin, decoupled form: W = C10 (Ib1 - 3) + C01 (Ib2 - 3) (Holzapfel 2000, sec. 6.5; Bonet &
// Wood 2008, ch. 6 "nearly incompressible"). With C01 = 0 it is neo-Hookean. Small-strain shear modulus
// mu = 2 (C10 + C01) (Yang et al. 2025, Eq. 18).
class MooneyRivlin final : public IsochoricMaterial {
 public:
  // C10, C01 in MPa. Throws InputError: key "C10" or "C01" for a negative or non-finite constant (negative
  // constants are not allowed, although some fits produce them: they lose stability at large strain),
  // key "C10" when C10 + C01 <= 0.
  MooneyRivlin(double C10, double C01);
  void evaluate(const Mat3& F, Response& out, bool tangent) const override;
  // F must have the axisymmetric block form; the tangent in one pass over its 25 entries.
  void evaluate_axisymmetric(const Mat3& F, AxisymmetricResponse& out, bool tangent) const override;
  double shear_modulus() const override { return 2 * (C10_ + C01_); }
  std::string name() const override { return "mooney_rivlin"; }
  double C10() const { return C10_; }
  double C01() const { return C01_; }

 private:
  double C10_, C01_;
};

}  // namespace diaphragm::materials
