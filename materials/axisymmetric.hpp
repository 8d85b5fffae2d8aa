#pragma once
// Point laws restricted to axisymmetric deformations without torsion. There F has the block form
//   F = [ F_rR F_rZ 0 ; F_zR F_zZ 0 ; 0 0 F_thth ],
// and so have P, F^-T, C and b: only five components can vary, ordered rR, rZ, zR, zZ, thth (row-major
// 3x3 indices 0, 1, 3, 4, 8). An axisymmetric element needs P on those five and A = dP/dF on their 5x5 block:
// 25 tangent entries instead of 81, which is where the element's time goes.
#include "materials/tensor.hpp"

namespace diaphragm::materials {

using Vec5 = Eigen::Matrix<double, 5, 1>;
using Mat5 = Eigen::Matrix<double, 5, 5>;

// Spatial index i and material index J of each of the five components.
inline constexpr int kAxiRow[5] = {0, 0, 1, 1, 2};
inline constexpr int kAxiCol[5] = {0, 1, 0, 1, 2};

struct AxisymmetricResponse {
  double W = 0;
  Vec5 P = Vec5::Zero();
  Mat5 A = Mat5::Zero();  // written only when a tangent is requested
};

inline Vec5 to_axisymmetric(const Mat3& X) {
  Vec5 v;
  for (int c = 0; c < 5; ++c) v[c] = X(kAxiRow[c], kAxiCol[c]);
  return v;
}

inline Mat5 to_axisymmetric(const Mat9& A) {
  Mat5 a;
  for (int c = 0; c < 5; ++c)
    for (int d = 0; d < 5; ++d) a(c, d) = A(ij(kAxiRow[c], kAxiCol[c]), ij(kAxiRow[d], kAxiCol[d]));
  return a;
}

}  // namespace diaphragm::materials
