#include "mesh/corrugated_diaphragm.hpp"
#include "mesh/param_checks.hpp"

#include <cmath>
#include <numbers>
#include <sstream>

#include "common/error.hpp"

namespace diaphragm::mesh {

namespace {

constexpr double kPi = std::numbers::pi;

using diaphragm::num;
using detail::require_dimension;
using detail::require_non_negative;
using detail::require_positive;
using detail::require_coordinate;
using detail::require_count;

Edge line(const Vec2& a, const Vec2& b, RoleSet tags = 0) { return {a, b, 0.0, std::nullopt, false, tags}; }
Edge arc(const Vec2& a, const Vec2& b, const Vec2& c, bool ccw, RoleSet tags = 0) {
  const double R = (a - c).norm();
  return {a, b, ccw ? R : -R, c, false, tags};
}

// Arc through three points (from p0 via pm to p1), or a segment when they are collinear to rounding.
Edge arc_through(const Vec2& p0, const Vec2& pm, const Vec2& p1) {
  const Vec2 a = pm - p0, b = p1 - p0;
  const double cr = a.x() * b.y() - a.y() * b.x();
  if (std::abs(cr) <= 1e-12 * a.norm() * b.norm()) return line(p0, p1);
  // Circumcentre relative to p0.
  const double a2 = a.squaredNorm(), b2 = b.squaredNorm();
  const Vec2 c = p0 + Vec2(b.y() * a2 - a.y() * b2, a.x() * b2 - b.x() * a2) / (2 * cr);
  return arc(p0, p1, c, cr > 0);
}

// Open polyline with every interior vertex rounded by a tangent arc of radius rho.
std::vector<Edge> fillet_polyline(const std::vector<Vec2>& pts, double rho) {
  std::vector<Edge> out;
  Vec2 cur = pts.front();
  for (std::size_t i = 1; i + 1 < pts.size(); ++i) {
    const Vec2 u1 = (pts[i] - pts[i - 1]).normalized(), u2 = (pts[i + 1] - pts[i]).normalized();
    const double turn = std::atan2(u1.x() * u2.y() - u1.y() * u2.x(), u1.dot(u2));  // > 0 left
    const double T = rho * std::tan(std::abs(turn) / 2);
    const Vec2 p1 = pts[i] - T * u1, p2 = pts[i] + T * u2;
    if ((p1 - cur).norm() > 1e-12) out.push_back(line(cur, p1));
    const Vec2 n1(-u1.y(), u1.x());
    out.push_back(arc(p1, p2, p1 + (turn > 0 ? rho : -rho) * n1, turn > 0));
    cur = p2;
  }
  if ((pts.back() - cur).norm() > 1e-12) out.push_back(line(cur, pts.back()));
  return out;
}

}  // namespace

std::string_view shape_name(CorrugationShape s) {
  switch (s) {
    case CorrugationShape::sinusoidal:
      return "sinusoidal";
    case CorrugationShape::circular_arc:
      return "circular_arc";
    case CorrugationShape::trapezoidal:
      return "trapezoidal";
  }
  return "?";
}

std::optional<CorrugationShape> shape_from_name(std::string_view name) {
  for (auto s : {CorrugationShape::sinusoidal, CorrugationShape::circular_arc, CorrugationShape::trapezoidal})
    if (shape_name(s) == name) return s;
  return std::nullopt;
}

std::pair<double, double> CorrugatedDiaphragm::corrugated_zone() const {
  return {centre_plate_diameter / 2 + inner_flat, clamp_diameter / 2 - outer_flat};
}

void CorrugatedDiaphragm::validate() const {
  detail::require_diameter(clamp_diameter, "clamp_diameter");
  detail::require_diameter(centre_plate_diameter, "centre_plate_diameter");
  require_dimension(thickness, "thickness");
  require_non_negative(inner_flat, "inner_flat");
  require_non_negative(outer_flat, "outer_flat");
  require_positive(clamp_width, "clamp_width");
  require_non_negative(fillet_radius, "fillet_radius");
  require_positive(plate_thickness, "plate_thickness");
  require_coordinate(corrugation_depth, "corrugation_depth");
  require_count(corrugations, 0, 50, "corrugations");
  require_count(pieces_per_wave, 2, 256, "pieces_per_wave");
  if (!std::isfinite(flank_angle)) throw InputError("flank_angle", "must be a finite number");
  require_non_negative(corrugation_fillet, "corrugation_fillet");
  if (!(centre_plate_diameter < clamp_diameter))
    throw InputError("centre_plate_diameter", "must be smaller than clamp_diameter (" + num(clamp_diameter) +
                                                  " mm), got " + num(centre_plate_diameter) + " mm");
  // The membrane must be thinner than half the annulus it spans: a thicker one is a wrong thickness, not a
  // corrugation that does not fit.
  if (!(thickness < 0.25 * (clamp_diameter - centre_plate_diameter)))
    throw InputError("thickness", num(thickness) + " mm is too thick for the " +
                                      num(0.5 * (clamp_diameter - centre_plate_diameter)) +
                                      " mm annulus between centre plate and clamp (it must be less than half of it)");
  if (!(fillet_radius < centre_plate_diameter / 2))
    throw InputError("fillet_radius",
                     "must be smaller than the centre plate radius, got " + num(fillet_radius) + " mm");
  if (!(clamp_width > fillet_radius))
    throw InputError("clamp_width", "must exceed fillet_radius (" + num(fillet_radius) +
                                        " mm) so something is clamped, got " + num(clamp_width) + " mm");
  if (corrugations == 0) return;

  const auto zone = corrugated_zone();
  const double ra = zone.first, rb = zone.second;
  const double w = rb - ra, lambda = w / corrugations, a = std::abs(corrugation_depth), t = thickness;
  if (!(w > 0))
    throw InputError("inner_flat", "inner_flat + outer_flat (" + num(inner_flat + outer_flat) +
                                       " mm) leave no room for corrugations between the plate (r = " +
                                       num(centre_plate_diameter / 2) +
                                       ") and the clamp (r = " + num(clamp_diameter / 2) + ")");
  const std::string fit =
      std::to_string(corrugations) + " corrugations of depth " + num(a) + " mm in " + num(w) + " mm";
  switch (shape) {
    case CorrugationShape::sinusoidal: {
      if (pieces_per_wave < 2)
        throw InputError("pieces_per_wave", "must be >= 2, got " + std::to_string(pieces_per_wave));
      // Smallest bend radius of z = a/2 (1 - cos(2 pi x / lambda)) is at crest and trough.
      const double rho_min = 1.0 / (0.5 * a * std::pow(2 * kPi / lambda, 2));
      if (!(rho_min > t / 2))
        throw InputError("corrugation_depth",
                         fit + " do not fit: the mid-surface bends to radius " + num(rho_min) +
                             " mm, less than half the thickness; reduce corrugation_depth or corrugations");
      break;
    }
    case CorrugationShape::circular_arc: {
      if (!(a < lambda / 2))
        throw InputError("corrugation_depth", fit +
                                                  " do not fit: circular-arc waves need a depth below half the "
                                                  "wavelength (" +
                                                  num(lambda / 2) + " mm); reduce corrugation_depth or corrugations");
      const double phi = 2 * std::atan(2 * a / lambda), rho = lambda / 4 / std::sin(phi);
      if (!(rho > t / 2))
        throw InputError("corrugation_depth",
                         fit + " do not fit: the arcs' radius " + num(rho) +
                             " mm is less than half the thickness; reduce corrugation_depth, corrugations or thickness");
      break;
    }
    case CorrugationShape::trapezoidal: {
      if (!(flank_angle > 0 && flank_angle < 90))
        throw InputError("flank_angle", "must be in (0, 90) degrees, got " + num(flank_angle));
      require_non_negative(corrugation_fillet, "corrugation_fillet");
      if (!(corrugation_fillet > t / 2))
        throw InputError("corrugation_fillet", "must exceed half the thickness (" + num(t / 2) +
                                                   " mm) so the inner face of each bend keeps a radius, got " +
                                                   num(corrugation_fillet));
      const double th = flank_angle * kPi / 180, run = a / std::tan(th), T = corrugation_fillet * std::tan(th / 2);
      if (!(lambda / 2 - run > 0))
        throw InputError("corrugation_depth", fit + " do not fit: flanks at " + num(flank_angle) + " degrees need " +
                                                  num(2 * run) + " mm per wave, the wavelength is " + num(lambda) +
                                                  " mm");
      if (!(a / std::sin(th) >= 2 * T && lambda / 2 - run >= 2 * T))
        throw InputError("corrugation_fillet", fit + ": fillets of " + num(corrugation_fillet) +
                                                   " mm do not fit on the flanks and flats; reduce corrugation_fillet");
      break;
    }
  }
}

namespace {

// Mid-surface of the corrugated zone as edges from (ra, z0) to (rb, z0), for the exact shapes.
std::vector<Edge> mid_curve(const CorrugatedDiaphragm& cd, double z0) {
  const auto zone = cd.corrugated_zone();  // (no structured binding: lambdas below capture them)
  const double ra = zone.first, rb = zone.second;
  const int n = cd.corrugations;
  const double lambda = (rb - ra) / n, d = cd.corrugation_depth, sg = d > 0 ? 1.0 : -1.0, a = std::abs(d);
  std::vector<Edge> out;
  if (cd.shape == CorrugationShape::circular_arc) {
    // Concave quarter (centre beyond the flat), convex crest, concave quarter; tangent at every joint.
    const double phi = 2 * std::atan(2 * a / lambda), rho = lambda / 4 / std::sin(phi);
    for (int k = 0; k < n; ++k) {
      const double x0 = ra + k * lambda;
      const Vec2 p0(x0, z0), p1(x0 + lambda / 4, z0 + d / 2), p2(x0 + 3 * lambda / 4, z0 + d / 2), p3(x0 + lambda, z0);
      out.push_back(arc(p0, p1, Vec2(x0, z0 + sg * rho), sg > 0));
      out.push_back(arc(p1, p2, Vec2(x0 + lambda / 2, z0 + d - sg * rho), sg < 0));
      out.push_back(arc(p2, p3, Vec2(x0 + lambda, z0 + sg * rho), sg > 0));
    }
    out.back().end = Vec2(rb, z0);
  } else {
    const double th = cd.flank_angle * kPi / 180, run = a / std::tan(th), q = (lambda / 2 - run) / 2;
    std::vector<Vec2> pts{Vec2(ra, z0)};
    for (int k = 0; k < n; ++k) {
      const double x0 = ra + k * lambda;
      pts.push_back(Vec2(x0 + q, z0));
      pts.push_back(Vec2(x0 + q + run, z0 + d));
      pts.push_back(Vec2(x0 + lambda - q - run, z0 + d));
      pts.push_back(Vec2(x0 + lambda - q, z0));
    }
    pts.push_back(Vec2(rb, z0));
    out = fillet_polyline(pts, cd.corrugation_fillet);
  }
  return out;
}

// One face of the corrugated zone (offset d_off to the left of +r travel, i.e. +z), from ra to rb.
std::vector<Edge> corrugated_face(const CorrugatedDiaphragm& cd, double z0, double d_off) {
  const auto zone = cd.corrugated_zone();  // (no structured binding: lambdas below capture them)
  const double ra = zone.first, rb = zone.second;
  if (cd.shape != CorrugationShape::sinusoidal) {
    std::vector<Edge> face;
    for (const Edge& e : mid_curve(cd, z0)) face.push_back(offset(e, d_off));
    face.front().start = Vec2(ra, z0 + d_off);
    face.back().end = Vec2(rb, z0 + d_off);
    for (std::size_t i = 0; i + 1 < face.size(); ++i) face[i + 1].start = face[i].end;
    return face;
  }
  // Arc spline through points of the exact offset of the sinusoidal mid-surface: thickness is exact (normal to
  // the mid-surface) at every joint and arc midpoint.
  const int n = cd.corrugations, m = n * cd.pieces_per_wave;
  const double lambda = (rb - ra) / n, d = cd.corrugation_depth, k = 2 * kPi / lambda;
  auto P = [&](double x) {
    const double zp = 0.5 * d * k * std::sin(k * (x - ra));
    const Vec2 nrm = Vec2(-zp, 1.0) / std::sqrt(1 + zp * zp);
    return Vec2(Vec2(x, z0 + 0.5 * d * (1 - std::cos(k * (x - ra)))) + d_off * nrm);
  };
  std::vector<Edge> face;
  Vec2 prev(ra, z0 + d_off);
  for (int i = 0; i < m; ++i) {
    const double x0 = ra + (rb - ra) * i / m, x1 = ra + (rb - ra) * (i + 1) / m;
    const Vec2 next = i + 1 == m ? Vec2(rb, z0 + d_off) : P(x1);
    face.push_back(arc_through(prev, P(0.5 * (x0 + x1)), next));
    prev = next;
  }
  return face;
}

}  // namespace

Profile CorrugatedDiaphragm::profile() const {
  validate();
  const double t = thickness, rf = fillet_radius;
  const double r_bond = centre_plate_diameter / 2 - rf, r_clamp = clamp_diameter / 2 + rf;
  const double r_out = clamp_diameter / 2 + clamp_width;
  const auto [ra, rb] =
      corrugations > 0 ? corrugated_zone() : std::pair{centre_plate_diameter / 2, centre_plate_diameter / 2};
  const RoleSet shaft = bit(Role::shaft), contact = bit(Role::contact), wetted = bit(Role::wetted),
                clamp = bit(Role::clamp), free = bit(Role::free), axis = bit(Role::axis);
  std::vector<Edge> e;
  auto push = [&](Edge x) {
    if ((x.end - x.start).norm() > 1e-12) e.push_back(x);
  };
  // Underside, outwards.
  push(line(Vec2(0, 0), Vec2(r_bond, 0), shaft));
  if (corrugations > 0) {
    push(line(Vec2(r_bond, 0), Vec2(ra, 0), contact));
    for (Edge x : corrugated_face(*this, t / 2, -t / 2)) {
      x.tags = free;
      push(x);
    }
    push(line(Vec2(rb, 0), Vec2(r_clamp, 0), contact));
  } else {
    push(line(Vec2(r_bond, 0), Vec2(r_clamp, 0), contact));
  }
  push(line(Vec2(r_clamp, 0), Vec2(r_out, 0), clamp));
  push(line(Vec2(r_out, 0), Vec2(r_out, t), free));
  // Top side, inwards.
  push(line(Vec2(r_out, t), Vec2(r_clamp, t), clamp));
  if (corrugations > 0) {
    push(line(Vec2(r_clamp, t), Vec2(rb, t), wetted | contact));
    const std::vector<Edge> top = corrugated_face(*this, t / 2, t / 2);
    for (auto it = top.rbegin(); it != top.rend(); ++it) {
      Edge x = reversed(*it);
      x.tags = wetted;
      push(x);
    }
    push(line(Vec2(ra, t), Vec2(0, t), wetted));
  } else {
    push(line(Vec2(r_clamp, t), Vec2(clamp_diameter / 2 - outer_flat, t), wetted | contact));
    push(line(Vec2(clamp_diameter / 2 - outer_flat, t), Vec2(0, t), wetted));
  }
  push(line(Vec2(0, t), Vec2(0, 0), axis));
  try {
    return normalized(Profile{std::move(e)});
  } catch (const InputError& err) {
    // Only reachable for corrugations whose faces run into each other away from the checked bends.
    throw InputError("corrugation_depth", "the corrugated faces intersect (" + err.problem() +
                                              "); reduce corrugation_depth or corrugations");
  }
}

std::vector<RigidPart> CorrugatedDiaphragm::rigid_parts() const {
  validate();
  const double t = thickness, rf = fillet_radius, H = plate_thickness;
  const double rp = centre_plate_diameter / 2, rc = clamp_diameter / 2, r_out = rc + clamp_width + 1.0;
  std::vector<RigidPart> parts;
  auto chain = [](std::vector<Edge> edges) {
    std::vector<Edge> out;
    for (Edge& x : edges)
      if ((x.end - x.start).norm() > 1e-12) out.push_back(x);
    return out;
  };
  // Body to the right of travel.
  parts.push_back(
      {"centre_plate", RigidRole::centre_plate, true,
       chain({line(Vec2(0, 0), Vec2(rp - rf, 0)),
              rf > 0 ? arc(Vec2(rp - rf, 0), Vec2(rp, -rf), Vec2(rp - rf, -rf), false) : line(Vec2(rp, 0), Vec2(rp, 0)),
              line(Vec2(rp, -rf), Vec2(rp, -H))})});
  parts.push_back(
      {"lower_clamp", RigidRole::flange, false,
       chain({line(Vec2(rc, -H), Vec2(rc, -rf)),
              rf > 0 ? arc(Vec2(rc, -rf), Vec2(rc + rf, 0), Vec2(rc + rf, -rf), false) : line(Vec2(rc, 0), Vec2(rc, 0)),
              line(Vec2(rc + rf, 0), Vec2(r_out, 0))})});
  parts.push_back({"upper_clamp", RigidRole::flange, false,
                   chain({line(Vec2(r_out, t), Vec2(rc + rf, t)),
                          rf > 0 ? arc(Vec2(rc + rf, t), Vec2(rc, t + rf), Vec2(rc + rf, t + rf), false)
                                 : line(Vec2(rc, t), Vec2(rc, t)),
                          line(Vec2(rc, t + rf), Vec2(rc, t + H))})});
  return parts;
}

double CorrugatedDiaphragm::effective_area() const {
  const double D = clamp_diameter, d = centre_plate_diameter;
  return kPi / 12 * (D * D + D * d + d * d);
}

double CorrugatedDiaphragm::mid_surface(double r) const {
  if (corrugations == 0) return 0.0;
  const auto zone = corrugated_zone();
  const double ra = zone.first, rb = zone.second;
  if (r <= ra || r >= rb) return 0.0;
  if (shape == CorrugationShape::sinusoidal) {
    const double lambda = (rb - ra) / corrugations;
    return 0.5 * corrugation_depth * (1 - std::cos(2 * kPi * (r - ra) / lambda));
  }
  for (const Edge& e : mid_curve(*this, 0.0)) {
    if (r < std::min(e.start.x(), e.end.x()) || r > std::max(e.start.x(), e.end.x())) continue;
    if (!e.is_arc()) return e.start.y() + (r - e.start.x()) / (e.end.x() - e.start.x()) * (e.end.y() - e.start.y());
    const ArcGeometry g = arc_geometry(e);
    const double h = std::sqrt(std::max(0.0, g.radius * g.radius - (r - g.centre.x()) * (r - g.centre.x())));
    // The arc's side of its centre: the midpoint of the arc tells.
    const double side = point_at(e, 0.5).y() > g.centre.y() ? 1.0 : -1.0;
    return g.centre.y() + side * h;
  }
  return 0.0;
}

std::vector<FieldInfo> CorrugatedDiaphragm::describe() const {
  return {
      {"clamp_diameter", num(clamp_diameter), "mm", "inner diameter of the clamp rings"},
      {"centre_plate_diameter", num(centre_plate_diameter), "mm", "rigid centre plate diameter"},
      {"thickness", num(thickness), "mm", "thickness normal to the mid-surface"},
      {"corrugations", std::to_string(corrugations), "", "number of waves (0 = flat)"},
      {"corrugation_depth", num(corrugation_depth), "mm", "peak-to-valley of the mid-surface (> 0 towards +z)"},
      {"shape", std::string(shape_name(shape)), "", "sinusoidal, circular_arc or trapezoidal"},
      {"inner_flat", num(inner_flat), "mm", "flat annulus next to the centre plate"},
      {"outer_flat", num(outer_flat), "mm", "flat annulus next to the clamp"},
      {"clamp_width", num(clamp_width), "mm", "clamped rim width beyond clamp_diameter / 2"},
      {"fillet_radius", num(fillet_radius), "mm", "edge radius of the centre plate and clamp rings"},
      {"flank_angle", num(flank_angle), "deg", "trapezoidal flank inclination"},
      {"corrugation_fillet", num(corrugation_fillet), "mm", "trapezoidal bend radius of the mid-surface"},
      {"pieces_per_wave", std::to_string(pieces_per_wave), "", "sinusoidal: arcs per wave per face"},
      {"plate_thickness", num(plate_thickness), "mm", "axial extent of the rigid plate and rings"},
  };
}

}  // namespace diaphragm::mesh
