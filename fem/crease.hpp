#pragma once
// Creasing of a compressed free surface, as a finding on the smooth solution. A surface compressed along it
// creases (a self-contacting slit: a subcritical instability) long before the linear surface instability
// Biot found: Hong, Zhao & Suo 2009 (Appl. Phys. Lett. 95:111901) put the plane-strain threshold of an
// incompressible neo-Hookean solid at a compressive strain of 0.35 (lambda_t = 0.65), Biot's at 0.456
// (lambda_t = 0.544). For a uniform stretch lambda_3 along the crease line (a ring crease: the hoop stretch
// lambda_theta = r / R) the in-plane problem maps onto plane strain by a uniform dilation, so the criterion
// is a ratio of the surface's in-plane stretches,
//     lambda_n / lambda_t >= 1 / 0.65^2 = 2.37         (crease),      >= 1 / 0.544^2 = 3.38   (Biot),
// with lambda_t the meridional stretch along the surface and lambda_n = 1 / (lambda_t lambda_theta) the
// normal one of the incompressible solid. Mooney-Rivlin reduces to neo-Hookean in the plane (mu_eff =
// 2 (C10 + C01 lambda_3^2)), so the same thresholds hold. A finite-element mesh without a defect stays on the
// smooth branch up to about Biot's threshold and creases at its own scale beyond it (Cai, Chen, Suo &
// Hayward 2012 seeded defects for that reason): the onset is read from the smooth states, not from the
// mesh's creases. Knows no diaphragm.
#include "fem/axisymmetric_solid.hpp"

#include <Eigen/Core>
#include <vector>

namespace diaphragm::fem {

inline constexpr double kCreaseStretchRatio = 1.0 / (0.65 * 0.65);  // Hong, Zhao & Suo 2009
inline constexpr double kBiotStretchRatio = 1.0 / (0.544 * 0.544);  // Biot 1963 (plane strain, neo-Hookean)

// The most compressed point of the surfaces that can crease (the boundary edges self-contact acts on: not
// clamped, bonded or on the axis), at the Gauss points of their quadratic curves.
struct SurfaceCompression {
  bool found = false;
  double ratio = 1;         // lambda_n / lambda_t = 1 / (lambda_t^2 lambda_theta)
  double lambda_t = 1;      // meridional stretch along the surface
  double lambda_theta = 1;  // hoop stretch r / R
  Eigen::Vector2d X = Eigen::Vector2d::Zero(), x = Eigen::Vector2d::Zero();  // reference and deformed (r, z)
  int edge = -1;            // mesh boundary edge
  // The deformed surface's curvature there, the body on its left: < 0 concave (the inside of a bend),
  // > 0 convex, 0 flat (1/mm).
  double curvature = 0;
  double min_lambda_theta = 1;  // the smallest hoop stretch of those surfaces (for the wrinkling warning)
  Eigen::Vector2d min_hoop_X = Eigen::Vector2d::Zero();
};
// Points closer than `radius` (reference, mm) to one of `exclude` are left out: where a clamped or bonded edge
// ends the surface's strain is singular, and a ratio there says nothing about creasing.
SurfaceCompression surface_compression(const AxisymmetricSolid& solid, const Vector& x,
                                       const std::vector<Eigen::Vector2d>& exclude = {}, double radius = 0);

}  // namespace diaphragm::fem
