#pragma once
// Lagrange shape functions. Node order of the 6-node triangle: corners 0, 1, 2, mid-sides 3 (0-1), 4 (1-2),
// 5 (2-0); barycentrics L0 = 1 - xi - eta, L1 = xi, L2 = eta. Quadratic edge: ends a (s = -1), b (s = +1),
// mid-node m (s = 0).
#include "mesh/mesh.hpp"

#include <array>

namespace diaphragm::fem {

struct P2Shape {
  std::array<double, 6> N;
  std::array<double, 6> dxi, deta;
};

inline P2Shape p2_shape(double xi, double eta) {
  const double L0 = 1.0 - xi - eta, L1 = xi, L2 = eta;
  P2Shape s;
  s.N = {L0 * (2 * L0 - 1), L1 * (2 * L1 - 1), L2 * (2 * L2 - 1), 4 * L0 * L1, 4 * L1 * L2, 4 * L2 * L0};
  // dL0/dxi = -1, dL1/dxi = 1, dL2/dxi = 0; dL0/deta = -1, dL1/deta = 0, dL2/deta = 1.
  s.dxi = {-(4 * L0 - 1), 4 * L1 - 1, 0.0, 4 * (L0 - L1), 4 * L2, -4 * L2};
  s.deta = {-(4 * L0 - 1), 0.0, 4 * L2 - 1, -4 * L1, 4 * L1, 4 * (L0 - L2)};
  return s;
}

struct P1Shape {
  std::array<double, 3> N, dxi, deta;
};

inline P1Shape p1_shape(double xi, double eta) {
  return {{1.0 - xi - eta, xi, eta}, {-1.0, 1.0, 0.0}, {-1.0, 0.0, 1.0}};
}

struct EdgeShape {
  std::array<double, 3> N, dN;  // a, b, m
};

inline EdgeShape edge_shape(double s) {
  return {{0.5 * s * (s - 1.0), 0.5 * s * (s + 1.0), 1.0 - s * s}, {s - 0.5, s + 0.5, -2.0 * s}};
}

// The edge's shape functions for a linear (ends only, N_m = 0) or quadratic edge.
inline EdgeShape edge_shape(bool linear, double s) {
  if (!linear) return edge_shape(s);
  return {{0.5 * (1.0 - s), 0.5 * (1.0 + s), 0.0}, {-0.5, 0.5, 0.0}};
}

// Quadrilaterals on [-1, 1]^2. Node order of the 9-node element (mesh/mesh.hpp): corners 0 (-1, -1), 1 (1, -1),
// 2 (1, 1), 3 (-1, 1); mid-sides 4 (0, -1), 5 (1, 0), 6 (0, 1), 7 (-1, 0); centre 8 (0, 0). The biquadratic
// Lagrange functions are products of the 1D quadratic ones, l_-(s) = s (s - 1)/2, l_0 = 1 - s^2,
// l_+ = s (s + 1)/2 (Zienkiewicz & Taylor, Vol. 1, Sec. 6.5).
inline constexpr std::array<std::array<double, 2>, 9> kQ2NodeCoords{
    {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}, {0, -1}, {1, 0}, {0, 1}, {-1, 0}, {0, 0}}};

struct Q2Shape {
  std::array<double, 9> N, dxi, deta;
};

inline Q2Shape q2_shape(double xi, double eta) {
  auto l = [](double s, double c) { return c < 0 ? 0.5 * s * (s - 1) : c > 0 ? 0.5 * s * (s + 1) : 1 - s * s; };
  auto dl = [](double s, double c) { return c < 0 ? s - 0.5 : c > 0 ? s + 0.5 : -2 * s; };
  Q2Shape q;
  for (int a = 0; a < 9; ++a) {
    const double cx = kQ2NodeCoords[a][0], cy = kQ2NodeCoords[a][1];
    q.N[a] = l(xi, cx) * l(eta, cy);
    q.dxi[a] = dl(xi, cx) * l(eta, cy);
    q.deta[a] = l(xi, cx) * dl(eta, cy);
  }
  return q;
}

// Bilinear functions of the four corners (the Q2/Q1 pressure, the Q1 displacement).
struct Q1Shape {
  std::array<double, 4> N, dxi, deta;
};

inline Q1Shape q1_shape(double xi, double eta) {
  Q1Shape q;
  for (int a = 0; a < 4; ++a) {
    const double cx = kQ2NodeCoords[a][0], cy = kQ2NodeCoords[a][1];
    q.N[a] = 0.25 * (1 + cx * xi) * (1 + cy * eta);
    q.dxi[a] = 0.25 * cx * (1 + cy * eta);
    q.deta[a] = 0.25 * (1 + cx * xi) * cy;
  }
  return q;
}

// Reference coordinates of the six nodes (for evaluating fields at nodes).
inline constexpr std::array<std::array<double, 2>, 6> kP2NodeCoords{
    {{0.0, 0.0}, {1.0, 0.0}, {0.0, 1.0}, {0.5, 0.0}, {0.5, 0.5}, {0.0, 0.5}}};

// An element's displacement functions (n of them: P2 6, P1 3, Q2 9, Q1 4, on the element's first n nodes) and
// its pressure functions (the linear or bilinear functions of its corners: 3 or 4) at a reference point.
struct ElementShape {
  int n = 0, np = 0;
  std::array<double, 9> N{}, dxi{}, deta{};
  std::array<double, 4> M{};
};

inline ElementShape element_shape(mesh::CellShape cell, bool linear, double xi, double eta) {
  ElementShape s;
  auto take = [&](const auto& f) {
    s.n = static_cast<int>(f.N.size());
    for (int a = 0; a < s.n; ++a) s.N[a] = f.N[a], s.dxi[a] = f.dxi[a], s.deta[a] = f.deta[a];
  };
  if (cell == mesh::CellShape::quadrilateral) {
    const Q1Shape q1 = q1_shape(xi, eta);
    if (linear)
      take(q1);
    else
      take(q2_shape(xi, eta));
    s.np = 4;
    for (int k = 0; k < 4; ++k) s.M[k] = q1.N[k];
  } else {
    const P1Shape p1 = p1_shape(xi, eta);
    if (linear)
      take(p1);
    else
      take(p2_shape(xi, eta));
    s.np = 3;
    for (int k = 0; k < 3; ++k) s.M[k] = p1.N[k];
  }
  return s;
}

}  // namespace diaphragm::fem
