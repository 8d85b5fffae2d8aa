#pragma once
// The foundation's thick cylinder (A = 5, B = 10 mm, inner stretch 1.5, incompressible HNBR 70, plane
// strain between z = 0 and 1) on one row of nr cells through the wall, and the L2 error of u_r along z = 0
// against the closed form u_r = sqrt(R^2 + (1.5^2 - 1) A^2) - R: 3-point Gauss per cell on the quadratic
// interpolant of the row's nodes (structured.hpp numbers them 0 .. 2 nr along z = 0). For the rate of
// quadrilateral_test.cpp and the GCI of grid_convergence_test.cpp. NaN when the solve fails.
#include "fem/loads.hpp"
#include "fem/solve.hpp"
#include "fem/verification.hpp"
#include "materials/rubber.hpp"
#include "mesh/structured.hpp"

#include <cmath>
#include <memory>

namespace diaphragm::testing {

inline double thick_cylinder_ur_l2_error(int nr, mesh::CellShape shape) {
  const double A = 5, B = 10;
  auto rubber = materials::rubber_from_shore("HNBR70", 70, 0.25);
  rubber.bulk_ratio = 1000;
  rubber.volumetric = "incompressible";
  fem::Model m;
  m.mesh = std::make_shared<mesh::Mesh>(mesh::rectangle_mesh(A, B, 0, 1, nr, 1, shape));
  m.material = rubber.make();
  m.displacements = {{"bottom", fem::kZ, 0.0}, {"top", fem::kZ, 0.0}};
  m.loads.push_back(fem::follower_pressure("left", fem::thick_cylinder_pressure(rubber.mu(), A, B, 1.5)));
  fem::SolverSettings s;
  s.newton.residual_rtol = 1e-12;
  const fem::SolvedProblem sp = fem::solve(m, s);
  if (!sp.summary.completed) return std::nan("");
  auto exact_ur = [&](double R) { return std::sqrt(R * R + (1.5 * 1.5 - 1) * A * A) - R; };
  double err2 = 0;
  for (int i = 0; i < nr; ++i) {
    const int a = 2 * i, mid = 2 * i + 1, b = 2 * i + 2;
    const auto& nodes = sp.solid->mesh().nodes;
    const double Ra = nodes[a].x(), Rb = nodes[b].x();
    const double ua = sp.solid->displacement(sp.x, a).x(), um = sp.solid->displacement(sp.x, mid).x(),
                 ub = sp.solid->displacement(sp.x, b).x();
    const double g = std::sqrt(0.6), gs[3] = {-g, 0, g}, gw[3] = {5.0 / 9, 8.0 / 9, 5.0 / 9};
    for (int q = 0; q < 3; ++q) {
      const double t = gs[q];
      const double uh = 0.5 * t * (t - 1) * ua + 0.5 * t * (t + 1) * ub + (1 - t * t) * um;
      const double R = 0.5 * (Ra + Rb) + 0.5 * (Rb - Ra) * t;
      err2 += gw[q] * 0.5 * (Rb - Ra) * std::pow(uh - exact_ur(R), 2);
    }
  }
  return std::sqrt(err2);
}

}  // namespace diaphragm::testing
