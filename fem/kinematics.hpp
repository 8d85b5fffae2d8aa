#pragma once
// Axisymmetric finite-strain kinematics. Components are ordered (r, z, theta); the reference point is
// (R, Z) and the current point (r, z) = (R + u_r, Z + u_z). With no torsion the deformation gradient is
//   F = [ dr/dR  dr/dZ  0 ;  dz/dR  dz/dZ  0 ;  0  0  r/R ]      (Bonet & Wood 2008, Sec. 4.4; hoop stretch r/R)
#include "materials/tensor.hpp"

#include <Eigen/Core>
#include <array>
#include <numbers>

namespace diaphragm::fem {

using materials::Mat3;
using materials::Mat9;

// The axisymmetric weight: a ring of radius R has circumference 2 pi R.
inline constexpr double kTwoPi = 2.0 * std::numbers::pi;

// F from the displacement gradient grad u = [du_r/dR du_r/dZ; du_z/dR du_z/dZ] and the hoop strain u_r / R.
inline Mat3 axisymmetric_F(const Eigen::Matrix2d& grad_u, double ur_over_R) {
  Mat3 F = Mat3::Identity();
  F.topLeftCorner<2, 2>() += grad_u;
  F(2, 2) += ur_over_R;
  return F;
}

// The five components of F an axisymmetric variation can change, as indices into the row-major 3x3 F:
// F_rR (0), F_rZ (1), F_zR (3), F_zZ (4), F_thth (8). P and A = dP/dF are restricted to these.
inline constexpr std::array<int, 5> kAxiComponents{0, 1, 3, 4, 8};

inline double row_major(const Mat3& M, int i) { return M(i / 3, i % 3); }

}  // namespace diaphragm::fem
