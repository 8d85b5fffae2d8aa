#include "mesh/geometry.hpp"

// GCC 12 warns falsely about std::string concatenation (GCC bug 105329).
#pragma GCC diagnostic ignored "-Wrestrict"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <vector>
#include <stdexcept>

#include "common/error.hpp"
#include "common/format.hpp"

namespace diaphragm::mesh {

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kTwoPi = 2.0 * std::numbers::pi;

double cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }
Vec2 left_normal(const Vec2& d) { return Vec2(-d.y(), d.x()); }

std::string seg_key(std::size_t i, std::string_view field) {
  std::string k = "segments[" + std::to_string(i) + "]";
  if (!field.empty()) k += "." + std::string(field);
  return k;
}

// Angle in [0, 2 pi).
double wrap_positive(double x) {
  x = std::fmod(x, kTwoPi);
  if (x < 0) x += kTwoPi;
  return x;
}

// Parameter s in [0, 1] of polar angle phi on the arc (with a small angular tolerance beyond the ends), or
// nullopt when phi lies outside the arc.
std::optional<double> angle_param(const ArcGeometry& a, double phi, double tol_angle) {
  const double span = std::abs(a.sweep);
  const double d = a.sweep > 0 ? wrap_positive(phi - a.start_angle) : wrap_positive(a.start_angle - phi);
  if (d <= span + tol_angle) return std::min(d / span, 1.0 + tol_angle / span);
  if (kTwoPi - d <= tol_angle) return -(kTwoPi - d) / span;
  return std::nullopt;
}

// The resolved geometry of an arc given by its ends and signed radius, with or without a centre. Assumes the
// radius checks of validate() pass (a half-chord slightly longer than the radius is treated as equal).
ArcGeometry resolve_arc(const Edge& e) {
  ArcGeometry g;
  Vec2 c;
  if (e.centre) {
    c = *e.centre;
    g.radius = 0.5 * ((e.start - c).norm() + (e.end - c).norm());
  } else {
    const Vec2 chord = e.end - e.start;
    const double half = 0.5 * chord.norm();
    const double R = std::abs(e.radius);
    const double h = std::sqrt(std::max(0.0, R * R - half * half));
    // A counter-clockwise minor arc has its centre to the left of the chord; a major arc or a clockwise one
    // flips the side.
    const double side = ((e.radius > 0) != e.large_arc) ? 1.0 : -1.0;
    c = 0.5 * (e.start + e.end) + side * h * left_normal(chord / chord.norm());
    g.radius = R;
  }
  g.centre = c;
  const Vec2 da = e.start - c, db = e.end - c;
  g.start_angle = std::atan2(da.y(), da.x());
  const double end_angle = std::atan2(db.y(), db.x());
  double sweep = wrap_positive(end_angle - g.start_angle);
  if (e.radius > 0) {
    if (sweep == 0.0) sweep = kTwoPi;
  } else {
    sweep = sweep == 0.0 ? -kTwoPi : sweep - kTwoPi;
  }
  g.sweep = sweep;
  return g;
}

// --- intersections ------------------------------------------------------------------------------------------

struct Hit {
  Vec2 point;
  bool overlap = false;  // the two edges share a piece of positive length
};

void segment_segment(const Edge& e, const Edge& f, double tol, std::vector<Hit>& out) {
  const Vec2 p = e.start, r = e.end - e.start, q = f.start, s = f.end - f.start;
  const double rr = r.norm(), ss = s.norm();
  const double denom = cross(r, s);
  if (std::abs(denom) <= 1e-12 * rr * ss) {
    if (std::abs(cross(q - p, r)) / rr > tol) return;  // parallel, apart
    // Collinear: the overlap of the two parameter intervals along e.
    const double t0 = (q - p).dot(r) / (rr * rr), t1 = (q + s - p).dot(r) / (rr * rr);
    const double lo = std::max(0.0, std::min(t0, t1)), hi = std::min(1.0, std::max(t0, t1));
    if ((hi - lo) * rr > tol) {
      out.push_back({p + 0.5 * (lo + hi) * r, true});
    } else if (hi - lo >= -tol / rr) {
      out.push_back({p + lo * r, false});
    }
    return;
  }
  const double t = cross(q - p, s) / denom, u = cross(q - p, r) / denom;
  if (t >= -tol / rr && t <= 1 + tol / rr && u >= -tol / ss && u <= 1 + tol / ss) out.push_back({p + t * r, false});
}

void segment_arc(const Edge& e, const ArcGeometry& g, double tol, std::vector<Hit>& out) {
  const Vec2 p = e.start, d = e.end - e.start;
  const double len = d.norm();
  const Vec2 u = d / len;
  const Vec2 f = p - g.centre;
  const double foot = -f.dot(u);              // distance along the line to the foot of the perpendicular
  const double dist = std::abs(cross(u, f));  // distance of the line from the centre
  if (dist > g.radius + tol) return;
  const double half = std::sqrt(std::max(0.0, g.radius * g.radius - dist * dist));
  const double ts[2] = {foot - half, foot + half};
  for (int k = 0; k < (half > 0 ? 2 : 1); ++k) {
    const double t = ts[k];
    if (t < -tol || t > len + tol) continue;
    const Vec2 x = p + t * u;
    const Vec2 rel = x - g.centre;
    if (angle_param(g, std::atan2(rel.y(), rel.x()), tol / g.radius)) out.push_back({x, false});
  }
}

void arc_arc(const ArcGeometry& a, const ArcGeometry& b, double tol, std::vector<Hit>& out) {
  const Vec2 dc = b.centre - a.centre;
  const double d = dc.norm();
  if (d <= tol && std::abs(a.radius - b.radius) <= tol) {
    // Same circle: an overlap when the middle of either arc lies on the other; otherwise touching ends.
    auto on = [&](const ArcGeometry& g, double phi) { return angle_param(g, phi, tol / g.radius).has_value(); };
    auto inner = [&](const ArcGeometry& g, double phi) {
      const auto s = angle_param(g, phi, 0.0);
      const double margin = tol / (g.radius * std::abs(g.sweep));
      return s && *s > margin && *s < 1 - margin;
    };
    const double am = a.start_angle + 0.5 * a.sweep, bm = b.start_angle + 0.5 * b.sweep;
    const double a0 = a.start_angle, a1 = a.start_angle + a.sweep, b0 = b.start_angle, b1 = b.start_angle + b.sweep;
    auto at = [](const ArcGeometry& g, double phi) {
      return Vec2(g.centre + g.radius * Vec2(std::cos(phi), std::sin(phi)));
    };
    if (on(b, am) || on(a, bm) || inner(b, a0) || inner(b, a1) || inner(a, b0) || inner(a, b1)) {
      out.push_back({at(a, am), true});
      return;
    }
    for (double phi : {a0, a1})
      if (on(b, phi)) out.push_back({at(a, phi), false});
    return;
  }
  if (d <= tol || d > a.radius + b.radius + tol || d < std::abs(a.radius - b.radius) - tol) return;
  const double x = (d * d + a.radius * a.radius - b.radius * b.radius) / (2 * d);
  const double h = std::sqrt(std::max(0.0, a.radius * a.radius - x * x));
  const Vec2 ex = dc / d, ey = left_normal(ex);
  for (int k = 0; k < (h > 0 ? 2 : 1); ++k) {
    const Vec2 pt = a.centre + x * ex + (k == 0 ? h : -h) * ey;
    const Vec2 ra = pt - a.centre, rb = pt - b.centre;
    if (angle_param(a, std::atan2(ra.y(), ra.x()), tol / a.radius) &&
        angle_param(b, std::atan2(rb.y(), rb.x()), tol / b.radius))
      out.push_back({pt, false});
  }
}

std::vector<Hit> intersections(const Edge& e, const Edge& f, double tol) {
  std::vector<Hit> out;
  if (!e.is_arc() && !f.is_arc()) {
    segment_segment(e, f, tol, out);
  } else if (!e.is_arc()) {
    segment_arc(e, resolve_arc(f), tol, out);
  } else if (!f.is_arc()) {
    segment_arc(f, resolve_arc(e), tol, out);
  } else {
    arc_arc(resolve_arc(e), resolve_arc(f), tol, out);
  }
  return out;
}

// Smallest ray parameter t > t_min with origin + t dir on edge e, or +inf.
// The bounding box of an edge: a segment's ends; an arc's ends and the points of its circle at 0, 90, 180 and
// 270 degrees that the arc passes (a broad phase for the O(n^2) pair and ray tests below).
void edge_box(const Edge& e, const ArcGeometry* arc, Vec2& lo, Vec2& hi) {
  lo = e.start.cwiseMin(e.end), hi = e.start.cwiseMax(e.end);
  if (!arc) return;
  for (int k = 0; k < 4; ++k) {
    const double phi = k * 0.5 * std::numbers::pi;
    if (!angle_param(*arc, phi, 0.0)) continue;
    const Vec2 q = arc->centre + arc->radius * Vec2(std::cos(phi), std::sin(phi));
    lo = lo.cwiseMin(q), hi = hi.cwiseMax(q);
  }
}

double ray_hit(const Vec2& origin, const Vec2& dir, const Edge& e, double t_min, double tol,
               const ArcGeometry* arc = nullptr) {
  double best = std::numeric_limits<double>::infinity();
  if (!e.is_arc()) {
    const Vec2 s = e.end - e.start;
    const double denom = cross(dir, s);
    if (std::abs(denom) <= 1e-14 * s.norm()) return best;
    const Vec2 w = e.start - origin;
    const double t = cross(w, s) / denom, u = cross(w, dir) / denom;
    if (t > t_min && u >= 0 && u <= 1) best = t;
    return best;
  }
  const ArcGeometry g = arc ? *arc : arc_geometry(e);
  const Vec2 f = origin - g.centre;
  const double b = f.dot(dir), c = f.squaredNorm() - g.radius * g.radius;
  const double disc = b * b - c;
  if (disc < 0) return best;
  const double sq = std::sqrt(disc);
  for (double t : {-b - sq, -b + sq}) {
    if (t <= t_min || t >= best) continue;
    const Vec2 rel = origin + t * dir - g.centre;
    if (angle_param(g, std::atan2(rel.y(), rel.x()), tol / g.radius)) best = t;
  }
  return best;
}

}  // namespace

// --- roles ----------------------------------------------------------------------------------------------------

std::string_view role_name(Role r) { return kRoleNames[static_cast<int>(r)]; }

std::optional<Role> role_from_name(std::string_view name) {
  for (int i = 0; i < kRoleCount; ++i)
    if (kRoleNames[i] == name) return static_cast<Role>(i);
  return std::nullopt;
}

std::string role_names(RoleSet s) {
  std::string out;
  for (int i = 0; i < kRoleCount; ++i)
    if (s & (RoleSet{1} << i)) {
      if (!out.empty()) out += "+";
      out += kRoleNames[i];
    }
  return out;
}

// --- edges ----------------------------------------------------------------------------------------------------

ArcGeometry arc_geometry(const Edge& e) {
  if (!e.is_arc()) throw std::invalid_argument("arc_geometry: straight edge");
  return resolve_arc(e);
}

double length(const Edge& e) {
  if (!e.is_arc()) return (e.end - e.start).norm();
  const ArcGeometry g = resolve_arc(e);
  return g.radius * std::abs(g.sweep);
}

Vec2 point_at(const Edge& e, double s) {
  if (s == 0.0) return e.start;
  if (s == 1.0) return e.end;
  if (!e.is_arc()) return e.start + s * (e.end - e.start);
  const ArcGeometry g = resolve_arc(e);
  const double phi = g.start_angle + s * g.sweep;
  return g.centre + g.radius * Vec2(std::cos(phi), std::sin(phi));
}

Vec2 tangent_at(const Edge& e, double s) {
  if (!e.is_arc()) return (e.end - e.start).normalized();
  const ArcGeometry g = resolve_arc(e);
  const double phi = g.start_angle + s * g.sweep;
  const Vec2 t(-std::sin(phi), std::cos(phi));
  return g.sweep > 0 ? t : Vec2(-t);
}

double curvature(const Edge& e) {
  if (!e.is_arc()) return 0.0;
  const ArcGeometry g = resolve_arc(e);
  return (e.radius > 0 ? 1.0 : -1.0) / g.radius;
}

Edge reversed(const Edge& e) {
  Edge r = e;
  std::swap(r.start, r.end);
  r.radius = -e.radius;
  return r;
}

Edge offset(const Edge& e, double d) {
  Edge o = e;
  if (!e.is_arc()) {
    const Vec2 n = left_normal((e.end - e.start).normalized());
    o.start = e.start + d * n;
    o.end = e.end + d * n;
    return o;
  }
  const ArcGeometry g = resolve_arc(e);
  // The left normal of a counter-clockwise arc points to its centre.
  const double R = g.radius - (e.radius > 0 ? d : -d);
  if (!(R > 0))
    throw std::invalid_argument("offset: arc of radius " + num(g.radius) + " mm collapses at offset " + num(d));
  o.centre = g.centre;
  o.start = g.centre + (R / g.radius) * (e.start - g.centre);
  o.end = g.centre + (R / g.radius) * (e.end - g.centre);
  o.radius = e.radius > 0 ? R : -R;
  return o;
}

double project(const Edge& e, const Vec2& p) {
  if (!e.is_arc()) {
    const Vec2 d = e.end - e.start;
    return std::clamp((p - e.start).dot(d) / d.squaredNorm(), 0.0, 1.0);
  }
  const ArcGeometry g = resolve_arc(e);
  const Vec2 rel = p - g.centre;
  if (const auto s = angle_param(g, std::atan2(rel.y(), rel.x()), 0.0)) return std::clamp(*s, 0.0, 1.0);
  return (p - e.start).squaredNorm() <= (p - e.end).squaredNorm() ? 0.0 : 1.0;
}

// --- profile --------------------------------------------------------------------------------------------------

double Profile::tolerance() const {
  if (edges.empty()) return 1e-12;
  Vec2 lo = edges[0].start, hi = edges[0].start;
  for (const Edge& e : edges)
    for (const Vec2& p : {e.start, e.end}) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
  const double diag = (hi - lo).norm();
  return std::isfinite(diag) ? std::max(1e-9 * diag, 1e-12) : 1e-12;
}

void validate_edge_shape(const Edge& e, std::size_t i, double tol) {
  const double chord = (e.end - e.start).norm();
  if (chord <= tol)
    throw InputError(seg_key(i, "end"), "edge has zero length (end equals start " + point(e.start) + ")");
  if (!std::isfinite(e.radius)) throw InputError(seg_key(i, "radius"), "radius must be a finite number");
  if (!e.is_arc()) {
    if (e.centre)
      throw InputError(seg_key(i, "centre"), "a centre is given but radius = 0 (straight edge); give the signed radius");
    return;
  }
  const double R = std::abs(e.radius);
  if (e.centre) {
    if (!e.centre->allFinite()) throw InputError(seg_key(i, "centre"), "coordinates must be finite numbers");
    const double ra = (e.start - *e.centre).norm(), rb = (e.end - *e.centre).norm();
    const double rtol = 1e-6 * R + tol;
    if (std::abs(ra - R) > rtol || std::abs(rb - R) > rtol)
      throw InputError(seg_key(i, "radius"), "inconsistent arc: start is " + num(ra) + " mm and end " + num(rb) +
                                                 " mm from the centre " + point(*e.centre) + ", but |radius| = " + num(R) +
                                                 " mm");
  } else if (R < 0.5 * chord * (1 - 1e-9)) {
    throw InputError(seg_key(i, "radius"), "|radius| = " + num(R) + " mm is less than half the chord (" +
                                               num(0.5 * chord) + " mm) from start to end");
  }
}

void Profile::validate() const {
  const std::size_t n = edges.size();
  if (n < 2) throw InputError("segments", "a closed profile needs at least two edges, got " + std::to_string(n));
  const double tol = tolerance();

  for (std::size_t i = 0; i < n; ++i) {
    const Edge& e = edges[i];
    for (const auto& [p, field] : {std::pair{e.start, "start"}, std::pair{e.end, "end"}}) {
      if (!p.allFinite()) throw InputError(seg_key(i, field), "coordinates must be finite numbers");
      if (p.x() < -tol)
        throw InputError(seg_key(i, field), "point " + point(p) + " has r < 0; the section must lie in r >= 0");
    }
    if (e.tags == 0)
      throw InputError(seg_key(i, "tags"),
                       "edge has no tag; give one or more of axis, clamp, shaft, wetted, contact, free");
    if (e.tags >> kRoleCount) throw InputError(seg_key(i, "tags"), "unknown role bits");
    validate_edge_shape(e, i, tol);
    if (!e.is_arc()) continue;
    const ArcGeometry g = resolve_arc(e);
    if (angle_param(g, kPi, 0.0) && g.centre.x() - g.radius < -tol)
      throw InputError(seg_key(i, "radius"),
                       "the arc bulges to r = " + num(g.centre.x() - g.radius) + " mm; the section must lie in r >= 0");
  }

  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t j = (i + 1) % n;
    const double gap = (edges[i].end - edges[j].start).norm();
    if (gap > tol)
      throw InputError(seg_key(i, "end"), "open profile: end " + point(edges[i].end) + " does not meet the start " +
                                              point(edges[j].start) + " of segments[" + std::to_string(j) + "] (gap " +
                                              num(gap) + " mm)");
    // A cusp (the chain turning back on itself) encloses no area at the vertex and cannot be meshed.
    if (tangent_at(edges[i], 1.0).dot(tangent_at(edges[j], 0.0)) < -1 + 1e-12)
      throw InputError(seg_key(j, "start"), "cusp: the profile turns back on itself at " + point(edges[j].start));
  }

  // Crossing or touching edges. Points within `near` of a vertex two edges share are their joint, not a crossing.
  // An overlap is the more telling diagnosis, so it wins over a crossing found earlier.
  const double near = 1e3 * tol;
  std::optional<InputError> crossing;
  // Broad phase: every pair of edges is a candidate (O(n^2): a CD of 4 waves x 224 pieces spent most of a
  // second here in arc-arc tests); a pair whose bounding boxes (edge_box), grown by 10 tol, do
  // not overlap cannot meet within tol and is skipped.
  std::vector<Vec2> lo(n), hi(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Edge& e = edges[i];
    const ArcGeometry g = e.is_arc() ? resolve_arc(e) : ArcGeometry{};
    edge_box(e, e.is_arc() ? &g : nullptr, lo[i], hi[i]);
    lo[i] -= Vec2::Constant(10 * tol), hi[i] += Vec2::Constant(10 * tol);
  }
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) {
      if ((lo[i].array() > hi[j].array()).any() || (lo[j].array() > hi[i].array()).any()) continue;
      std::vector<Vec2> shared;
      if (j == i + 1) shared.push_back(edges[i].end);
      if (i == 0 && j == n - 1) shared.push_back(edges[0].start);
      for (const Hit& h : intersections(edges[i], edges[j], tol)) {
        const bool joint = !h.overlap && std::any_of(shared.begin(), shared.end(),
                                                     [&](const Vec2& v) { return (h.point - v).norm() <= near; });
        if (joint) continue;
        const std::string where =
            " segments[" + std::to_string(i) + "] at " + point(h.point) + "; the profile must not intersect itself";
        if (h.overlap) throw InputError(seg_key(j, ""), "overlaps" + where);
        if (!crossing) crossing.emplace(seg_key(j, ""), "crosses or touches" + where);
      }
    }
  if (crossing) throw *crossing;

  const double a = area(*this);
  if (std::abs(a) <= tol * tol) throw InputError("segments", "the profile encloses no area");
}

Profile normalized(const Profile& p) {
  p.validate();
  Profile q = p;
  const double tol = q.tolerance();
  // Snap near-axis coordinates to r = 0 and make shared vertices bitwise equal, so the mesher sees one point
  // per vertex and nothing at r < 0.
  for (Edge& e : q.edges)
    if (std::abs(e.start.x()) <= tol) e.start.x() = 0.0;
  for (std::size_t i = 0; i < q.edges.size(); ++i) q.edges[i].end = q.edges[(i + 1) % q.edges.size()].start;
  for (Edge& e : q.edges) {
    if (e.is_arc()) {
      const ArcGeometry g = resolve_arc(e);
      e.centre = g.centre;
      e.radius = e.radius > 0 ? g.radius : -g.radius;
      e.large_arc = std::abs(g.sweep) > kPi;
    } else if (e.start.x() == 0.0 && e.end.x() == 0.0) {
      e.tags |= bit(Role::axis);
    }
  }
  if (area(q) < 0) {
    std::vector<Edge> rev;
    for (auto it = q.edges.rbegin(); it != q.edges.rend(); ++it) rev.push_back(reversed(*it));
    q.edges = std::move(rev);
  }
  return q;
}

double area(const Profile& p) {
  double twice = 0.0;
  for (const Edge& e : p.edges) {
    const Vec2 a = e.start, b = e.end;
    if (!e.is_arc()) {
      twice += cross(a, b);
    } else {
      const ArcGeometry g = resolve_arc(e);
      const Vec2 c = g.centre;
      twice += g.radius * g.radius * g.sweep + c.x() * (b.y() - a.y()) - c.y() * (b.x() - a.x());
    }
  }
  return 0.5 * twice;
}

double volume_of_revolution(const Profile& p) {
  // int r dA = oint r^2 / 2 dz (Green's theorem, counter-clockwise).
  double m = 0.0;
  for (const Edge& e : p.edges) {
    const Vec2 a = e.start, b = e.end;
    if (!e.is_arc()) {
      m += (b.y() - a.y()) * (a.x() * a.x() + a.x() * b.x() + b.x() * b.x()) / 6.0;
    } else {
      const ArcGeometry g = resolve_arc(e);
      const double R = g.radius, cr = g.centre.x(), t0 = g.start_angle, t1 = g.start_angle + g.sweep;
      auto F = [&](double t) {
        const double s = std::sin(t);
        return cr * cr * s + 2 * cr * R * (0.5 * t + 0.25 * std::sin(2 * t)) + R * R * (s - s * s * s / 3.0);
      };
      m += 0.5 * R * (F(t1) - F(t0));
    }
  }
  return 2.0 * kPi * m;
}

double tag_length(const Profile& p, Role r) {
  double L = 0.0;
  for (const Edge& e : p.edges)
    if (has(e.tags, r)) L += length(e);
  return L;
}

std::vector<Vec2> polygonize(const Edge& e, double chord_tolerance) {
  if (!e.is_arc()) return {e.start, e.end};
  const ArcGeometry g = resolve_arc(e);
  // Sagitta R (1 - cos(dphi / 2)) <= tol; at most a quarter turn per chord.
  double dphi = kPi / 2;
  if (chord_tolerance > 0 && chord_tolerance < g.radius)
    dphi = std::min(dphi, 2.0 * std::acos(1.0 - chord_tolerance / g.radius));
  const int m = std::max(1, static_cast<int>(std::ceil(std::abs(g.sweep) / dphi - 1e-12)));
  std::vector<Vec2> pts;
  pts.reserve(m + 1);
  for (int k = 0; k <= m; ++k) pts.push_back(point_at(e, static_cast<double>(k) / m));
  return pts;
}

std::vector<Vec2> polygonize(const Profile& p, double chord_tolerance) {
  std::vector<Vec2> poly;
  for (const Edge& e : p.edges) {
    std::vector<Vec2> pts = polygonize(e, chord_tolerance);
    poly.insert(poly.end(), pts.begin(), pts.end() - 1);
  }
  return poly;
}

double estimate_thickness(const Profile& p) {
  const std::size_t n = p.edges.size();
  const double tol = p.tolerance();
  const double spacing = 1e9 * tol / 400.0;  // the bounding-box diagonal / 400
  // Every sample casts a ray against every edge: O(n^2) ray tests (a CD of 4 waves x 224 pieces took 1.4 s,
  // 14 s under the fuzzer's instrumentation). The arcs are resolved once, and an edge whose bounding box
  // (edge_box) lies farther from the sample than the nearest hit so far is skipped: the rays
  // are unit, so a hit is at least that far. Same result, far fewer tests.
  std::vector<ArcGeometry> arcs(n);
  std::vector<Vec2> lo(n), hi(n);
  for (std::size_t j = 0; j < n; ++j) {
    const Edge& e = p.edges[j];
    if (e.is_arc()) arcs[j] = arc_geometry(e);
    edge_box(e, e.is_arc() ? &arcs[j] : nullptr, lo[j], hi[j]);
  }
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) {
    const Edge& e = p.edges[i];
    const int m = std::clamp(static_cast<int>(std::ceil(length(e) / spacing)), 3, 200);
    for (int k = 0; k < m; ++k) {
      const double s = (k + 0.5) / m;
      const Vec2 x = point_at(e, s);
      const Vec2 dir = left_normal(tangent_at(e, s));
      for (std::size_t j = 0; j < n; ++j) {
        if (j == (i + 1) % n || (j + 1) % n == i) continue;
        if (j == i && !e.is_arc()) continue;
        const Vec2 out = (lo[j] - x).cwiseMax(x - hi[j]).cwiseMax(0.0);
        if (out.norm() >= best) continue;
        best = std::min(best, ray_hit(x, dir, p.edges[j], 1e3 * tol, tol, p.edges[j].is_arc() ? &arcs[j] : nullptr));
      }
    }
  }
  return std::isfinite(best) ? best : 0.0;
}

}  // namespace diaphragm::mesh
