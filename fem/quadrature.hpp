#pragma once
// Quadrature rules on the reference triangle {xi, eta >= 0, xi + eta <= 1}, the square [-1, 1]^2 and on [-1, 1].
// Every triangle point is interior, so no quadrature point of an axisymmetric element lies on the axis
// (R = 0), where the hoop stretch r/R is 0/0.
#include <array>
#include <cmath>
#include <vector>

namespace diaphragm::fem {

struct TrianglePoint {
  double xi, eta, weight;  // weights sum to 1/2 (the reference area)
};

// Radon's 7-point rule, exact for polynomials of degree 5 (Zienkiewicz & Taylor, Vol. 1, Table 5.3).
// Degree 5 integrates the P2 stiffness of straight-sided elements exactly in plane problems and keeps the
// error from the rational axisymmetric weight R small.
inline std::vector<TrianglePoint> triangle_rule_degree5() {
  const double s = std::sqrt(15.0);
  const double a1 = (6.0 - s) / 21.0, b1 = (9.0 + 2.0 * s) / 21.0, w1 = (155.0 - s) / 2400.0;
  const double a2 = (6.0 + s) / 21.0, b2 = (9.0 - 2.0 * s) / 21.0, w2 = (155.0 + s) / 2400.0;
  return {{1.0 / 3.0, 1.0 / 3.0, 9.0 / 80.0}, {a1, a1, w1}, {b1, a1, w1}, {a1, b1, w1},
          {a2, a2, w2}, {b2, a2, w2}, {a2, b2, w2}};
}

// 3-point interior rule (Strang & Fix), exact to degree 2, for linear triangles.
inline std::vector<TrianglePoint> triangle_rule_degree2() {
  return {{1.0 / 6.0, 1.0 / 6.0, 1.0 / 6.0}, {2.0 / 3.0, 1.0 / 6.0, 1.0 / 6.0}, {1.0 / 6.0, 2.0 / 3.0, 1.0 / 6.0}};
}

// Tensor-product Gauss-Legendre rules on the square [-1, 1]^2 (weights sum to 4), every point interior.
struct SquarePoint {
  double xi, eta, weight;
};

// 3 x 3 points, exact to degree 5 in each coordinate: the Q2 stiffness of an affine element (degree 4 per
// coordinate) exactly, the rational axisymmetric weight and curved maps with a small error, as the triangles'
// degree-5 rule. The usual full rule for 9-node elements (Zienkiewicz & Taylor, Vol. 1, Sec. 9.6).
inline std::vector<SquarePoint> square_rule_gauss3() {
  const double a = std::sqrt(0.6), w[3] = {5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0}, s[3] = {-a, 0.0, a};
  std::vector<SquarePoint> out;
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 3; ++i) out.push_back({s[i], s[j], w[i] * w[j]});
  return out;
}

// 2 x 2 points, exact to degree 3 in each coordinate, for bilinear quadrilaterals.
inline std::vector<SquarePoint> square_rule_gauss2() {
  const double a = 1.0 / std::sqrt(3.0);
  return {{-a, -a, 1.0}, {a, -a, 1.0}, {-a, a, 1.0}, {a, a, 1.0}};
}

struct LinePoint {
  double s, weight;  // on [-1, 1], weights sum to 2
};

// 3-point Gauss-Legendre, exact to degree 5.
inline std::vector<LinePoint> line_rule_gauss3() {
  const double a = std::sqrt(0.6);
  return {{-a, 5.0 / 9.0}, {0.0, 8.0 / 9.0}, {a, 5.0 / 9.0}};
}

// 4-point Gauss-Lobatto, exact to degree 5, with points at both ends (-1, -1/sqrt 5, 1/sqrt 5, 1; weights
// 1/6, 5/6, 5/6, 1/6: Abramowitz & Stegun 25.4.32): the self-contact's slave pieces, so that a corner of the
// section (an edge's end) is an integration point of both its edges.
inline std::vector<LinePoint> line_rule_lobatto4() {
  const double a = 1.0 / std::sqrt(5.0);
  return {{-1.0, 1.0 / 6.0}, {-a, 5.0 / 6.0}, {a, 5.0 / 6.0}, {1.0, 1.0 / 6.0}};
}

// 3-point Gauss-Radau with the left end (-1, (1 -+ sqrt 6) / 5; weights 2/9, (16 +- sqrt 6) / 18), exact to
// degree 4; mirror it for the right end (Abramowitz & Stegun 25.4.31). An edge's first and last pieces of the
// self-contact: a point on the edge's end (its corner), none on the cut between pieces.
inline std::vector<LinePoint> line_rule_radau3(bool right_end) {
  const double r6 = std::sqrt(6.0);
  std::vector<LinePoint> r = {{-1.0, 2.0 / 9.0}, {(1.0 - r6) / 5.0, (16.0 + r6) / 18.0}, {(1.0 + r6) / 5.0, (16.0 - r6) / 18.0}};
  if (right_end)
    for (auto& p : r) p.s = -p.s;
  return r;
}

}  // namespace diaphragm::fem
