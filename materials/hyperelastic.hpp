#pragma once
// A decoupled hyperelastic material: isochoric part + volumetric law, W = W_iso(F) + U(J)
// (Holzapfel 2000, sec. 6.4). Displacement-only elements call evaluate(); mixed u-p elements call
// iso().evaluate() and add their own pressure through pressure_stress / pressure_tangent below.
//
// Units: stresses, moduli and energy densities in MPa; p in MPa (positive in tension).
#include "materials/isochoric.hpp"
#include "materials/volumetric.hpp"

#include <memory>

namespace diaphragm::materials {

// The pressure part of P at a given p: p J F^-T = p cof F (3x3, MPa).
Mat3 pressure_stress(const Mat3& F, double p);
// d(p J F^-T)/dF at fixed p = p J (H_iJ H_kL - H_iL H_kJ), H = F^-T (Mat9, MPa). Uses dJ/dF = J H and
// dH_iJ/dF_kL = -H_iL H_kJ.
Mat9 pressure_tangent(const Mat3& F, double p);
// Both restricted to an axisymmetric F (axisymmetric.hpp), added to out (A only when `tangent`).
void add_pressure_axisymmetric(const Mat3& F, double p, AxisymmetricResponse& out, bool tangent);

class Hyperelastic {
 public:
  // Shares ownership of both parts (they are immutable). Throws std::invalid_argument on a null pointer.
  Hyperelastic(std::shared_ptr<const IsochoricMaterial> iso, std::shared_ptr<const VolumetricLaw> vol);

  const IsochoricMaterial& iso() const { return *iso_; }
  const VolumetricLaw& vol() const { return *vol_; }
  double shear_modulus() const { return iso_->shear_modulus(); }  // MPa
  double bulk_modulus() const { return vol_->bulk_modulus(); }    // MPa

  using Response = PointResponse;
  // W = W_iso + U(J), P = P_iso + U'(J) J F^-T and, when `tangent`, A = A_iso + U'' J^2 H (x) H +
  // pressure_tangent(F, U'). Throws NonPositiveJacobian unless det F > 0; std::logic_error for the
  // incompressible law (it has no U).
  void evaluate(const Mat3& F, Response& out, bool tangent) const;
  // The same restricted to an axisymmetric F (axisymmetric.hpp).
  void evaluate_axisymmetric(const Mat3& F, AxisymmetricResponse& out, bool tangent) const;

  // The displacement-form pressure p = U'(det F).
  double pressure(const Mat3& F) const;

  // Stress measures at F and a given hydrostatic pressure p (mixed elements pass their own p; the
  // displacement form passes pressure(F)):
  //   P = P_iso + p J F^-T;  S = F^-1 P;  tau = P F^T;  sigma = tau / J.
  Mat3 first_piola(const Mat3& F, double p) const;
  Mat3 second_piola(const Mat3& F, double p) const;
  Mat3 kirchhoff(const Mat3& F, double p) const;
  Mat3 cauchy(const Mat3& F, double p) const;

 private:
  std::shared_ptr<const IsochoricMaterial> iso_;
  std::shared_ptr<const VolumetricLaw> vol_;
};

}  // namespace diaphragm::materials
