#include "mesh/rigid.hpp"

#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "common/error.hpp"
#include "common/format.hpp"

namespace diaphragm::mesh {

namespace {

Vec2 left_normal(const Vec2& d) { return Vec2(-d.y(), d.x()); }

// Outward normal (left of travel) of edge e at parameter s.
Vec2 normal_at(const Edge& e, double s) { return left_normal(tangent_at(e, s)); }

std::string seg_key(std::size_t i, std::string_view field) {
  return "segments[" + std::to_string(i) + "]." + std::string(field);
}

}  // namespace

void RigidPart::validate() const {
  if (surface.empty()) throw InputError("segments", "a rigid part needs at least one edge");
  // Same length scale as Profile::tolerance: 1e-9 of the extent.
  Vec2 lo = surface[0].start, hi = surface[0].start;
  for (const Edge& e : surface)
    for (const Vec2& p : {e.start, e.end}) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
  const double diag = (hi - lo).norm();
  const double tol = std::isfinite(diag) ? std::max(1e-9 * diag, 1e-12) : 1e-12;
  for (std::size_t i = 0; i < surface.size(); ++i) {
    const Edge& e = surface[i];
    if (!e.start.allFinite()) throw InputError(seg_key(i, "start"), "coordinates must be finite numbers");
    if (!e.end.allFinite()) throw InputError(seg_key(i, "end"), "coordinates must be finite numbers");
    if ((e.end - e.start).norm() > tol && i > 0 && (e.start - surface[i - 1].end).norm() > tol)
      throw InputError(seg_key(i, "start"), "gap: start " + point(e.start) + " does not meet the end " +
                                                point(surface[i - 1].end) + " of segments[" + std::to_string(i - 1) +
                                                "]");
    validate_edge_shape(e, i, tol);
  }
}

std::string_view rigid_role_name(RigidRole r) {
  switch (r) {
    case RigidRole::piston:
      return "piston";
    case RigidRole::bore:
      return "bore";
    case RigidRole::flange:
      return "flange";
    case RigidRole::centre_plate:
      return "centre_plate";
  }
  return "?";
}

ClosestPoint RigidPart::closest_point(const Vec2& p) const {
  if (surface.empty()) throw std::logic_error("RigidPart::closest_point: part '" + name + "' has no surface");
  ClosestPoint best;
  double best_d2 = std::numeric_limits<double>::infinity();
  double best_s = 0.0;
  for (std::size_t i = 0; i < surface.size(); ++i) {
    const double s = project(surface[i], p);
    const Vec2 q = point_at(surface[i], s);
    const double d2 = (p - q).squaredNorm();
    // Ties (a shared vertex) go to the first edge; the vertex case below looks at both neighbours anyway.
    if (d2 < best_d2) {
      best_d2 = d2;
      best_s = s;
      best.point = q;
      best.edge = static_cast<int>(i);
    }
  }
  const Edge& e = surface[best.edge];
  Vec2 n = normal_at(e, best_s);
  const std::size_t i = static_cast<std::size_t>(best.edge);
  if (best_s == 0.0 && i > 0) n = (n + normal_at(surface[i - 1], 1.0)).normalized();
  if (best_s == 1.0 && i + 1 < surface.size()) n = (n + normal_at(surface[i + 1], 0.0)).normalized();
  best.normal = n;
  const double d = std::sqrt(best_d2);
  best.distance = (p - best.point).dot(n) < 0 ? -d : d;
  return best;
}

RigidPart RigidPart::translated(const Vec2& d) const {
  RigidPart r = *this;
  for (Edge& e : r.surface) {
    e.start += d;
    e.end += d;
    if (e.centre) *e.centre += d;
  }
  return r;
}

}  // namespace diaphragm::mesh
