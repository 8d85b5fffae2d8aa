#include "fem/contact.hpp"

#include <cmath>

namespace diaphragm::fem {

GapEvaluation evaluate_gap(const mesh::RigidPart& part, const Eigen::Vector2d& y) {
  const mesh::ClosestPoint cp = part.closest_point(y);
  GapEvaluation g;
  g.gap = cp.distance;
  g.normal = cp.normal;
  const mesh::Edge& e = part.surface[cp.edge];
  if (e.is_arc()) {
    const double tol = 1e-12 * (1.0 + mesh::length(e));
    const bool interior = (cp.point - e.start).norm() > tol && (cp.point - e.end).norm() > tol;
    if (interior) {
      // n = sigma (y - c) / |y - c|: dn/dy = sigma (I - n n^T) / |y - c| = sigma t t^T / |y - c|.
      const Eigen::Vector2d c = mesh::arc_geometry(e).centre;
      const Eigen::Vector2d v = y - c;
      const double rho = v.norm();
      if (rho > 0) {
        const double sigma = g.normal.dot(v) >= 0 ? 1.0 : -1.0;
        const Eigen::Vector2d t(-g.normal.y(), g.normal.x());
        g.dn_dx = sigma * t * t.transpose() / rho;
      }
    }
  }
  return g;
}

double smoothed_contact_pressure(double s, double delta, double& ds) {
  if (s <= 0) {
    ds = 0;
    return 0;
  }
  if (s >= 2 * delta) {
    ds = 1;
    return s - delta;
  }
  ds = s / (2 * delta);
  return s * s / (4 * delta);
}

double smoothed_contact_potential(double s, double delta) {
  if (s <= 0) return 0;
  return s < 2 * delta ? s * s * s / (12 * delta) : 0.5 * (s - delta) * (s - delta) + delta * delta / 6;
}

}  // namespace diaphragm::fem
