#include "mesh/quality.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <numbers>
#include <sstream>

namespace diaphragm::mesh {

namespace {

using Vec2 = Eigen::Vector2d;
constexpr double kPi = std::numbers::pi;

double cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

// Jacobian of the 6-node map at (xi, eta); corners 0-2, mid-sides 3 (0-1), 4 (1-2), 5 (2-0).
double det_j(const Mesh& m, const std::array<int, 6>& t, double xi, double eta) {
  const double L1 = 1 - xi - eta, L2 = xi, L3 = eta;
  const double dxi[6] = {-(4 * L1 - 1), 4 * L2 - 1, 0.0, 4 * (L1 - L2), 4 * L3, -4 * L3};
  const double deta[6] = {-(4 * L1 - 1), 0.0, 4 * L3 - 1, -4 * L2, 4 * L2, 4 * (L1 - L3)};
  Vec2 gx(0, 0), ge(0, 0);
  for (int k = 0; k < 6; ++k) {
    gx += dxi[k] * m.nodes[t[k]];
    ge += deta[k] * m.nodes[t[k]];
  }
  return cross(gx, ge);
}

Vec2 map_point(const Mesh& m, const std::array<int, 6>& t, double xi, double eta) {
  const double L1 = 1 - xi - eta, L2 = xi, L3 = eta;
  const double N[6] = {L1 * (2 * L1 - 1), L2 * (2 * L2 - 1), L3 * (2 * L3 - 1), 4 * L1 * L2, 4 * L2 * L3, 4 * L3 * L1};
  Vec2 x(0, 0);
  for (int k = 0; k < 6; ++k) x += N[k] * m.nodes[t[k]];
  return x;
}

// Radon's 7-point rule, degree 5, weights summing to the reference area 1/2.
struct QP {
  double xi, eta, w;
};
const std::array<QP, 7>& triangle_rule() {
  static const std::array<QP, 7> rule = [] {
    const double s = std::sqrt(15.0);
    const double a = (6 - s) / 21, b = (6 + s) / 21, wa = (155 - s) / 2400, wb = (155 + s) / 2400;
    return std::array<QP, 7>{
        QP{1.0 / 3, 1.0 / 3, 9.0 / 80}, QP{a, a, wa},        QP{1 - 2 * a, a, wa}, QP{a, 1 - 2 * a, wa}, QP{b, b, wb},
        QP{1 - 2 * b, b, wb},           QP{b, 1 - 2 * b, wb}};
  }();
  return rule;
}

// Jacobian of the 9-node map at (xi, eta) in [-1, 1]^2 and the mapped point (node order of Mesh::quads).
constexpr double kQ2Coords[9][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}, {0, -1}, {1, 0}, {0, 1}, {-1, 0}, {0, 0}};
double lagrange(double s, double c) { return c < 0 ? 0.5 * s * (s - 1) : c > 0 ? 0.5 * s * (s + 1) : 1 - s * s; }
double dlagrange(double s, double c) { return c < 0 ? s - 0.5 : c > 0 ? s + 0.5 : -2 * s; }

double det_j(const Mesh& m, const std::array<int, 9>& q, double xi, double eta) {
  Vec2 gx(0, 0), ge(0, 0);
  for (int k = 0; k < 9; ++k) {
    gx += dlagrange(xi, kQ2Coords[k][0]) * lagrange(eta, kQ2Coords[k][1]) * m.nodes[q[k]];
    ge += lagrange(xi, kQ2Coords[k][0]) * dlagrange(eta, kQ2Coords[k][1]) * m.nodes[q[k]];
  }
  return cross(gx, ge);
}

Vec2 map_point(const Mesh& m, const std::array<int, 9>& q, double xi, double eta) {
  Vec2 x(0, 0);
  for (int k = 0; k < 9; ++k) x += lagrange(xi, kQ2Coords[k][0]) * lagrange(eta, kQ2Coords[k][1]) * m.nodes[q[k]];
  return x;
}

// 3 x 3 Gauss-Legendre on [-1, 1]^2 (degree 5 per coordinate), weights summing to 4.
const std::array<QP, 9>& square_rule() {
  static const std::array<QP, 9> rule = [] {
    const double a = std::sqrt(0.6), p[3] = {-a, 0, a}, w[3] = {5.0 / 9, 8.0 / 9, 5.0 / 9};
    std::array<QP, 9> r;
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 3; ++i) r[3 * j + i] = {p[i], p[j], w[i] * w[j]};
    return r;
  }();
  return rule;
}

double edge_length(const Mesh& m, const BoundaryEdge& e) {
  // 8-point Gauss-Legendre on [0, 1] of |x'(tau)| for x = a (1-t)(1-2t) + b t(2t-1) + m 4t(1-t).
  static const double x8[4] = {0.1834346424956498, 0.5255324099163290, 0.7966664774136267, 0.9602898564975363};
  static const double w8[4] = {0.3626837833783620, 0.3137066458778873, 0.2223810344533745, 0.1012285362903763};
  const Vec2 a = m.nodes[e.nodes[0]], b = m.nodes[e.nodes[1]], c = m.nodes[e.nodes[2]];
  double L = 0.0;
  for (int k = 0; k < 4; ++k)
    for (double sgn : {-1.0, 1.0}) {
      const double t = 0.5 * (1 + sgn * x8[k]);
      L += 0.5 * w8[k] * (a * (4 * t - 3) + b * (4 * t - 1) + c * (4 - 8 * t)).norm();
    }
  return L;
}

}  // namespace

double jacobian_ratio(const Mesh& mesh, const std::array<int, 6>& t) {
  static const double pts[7][2] = {{0, 0}, {1, 0}, {0, 1}, {0.5, 0}, {0.5, 0.5}, {0, 0.5}, {1.0 / 3, 1.0 / 3}};
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const auto& p : pts) {
    const double d = det_j(mesh, t, p[0], p[1]);
    lo = std::min(lo, d);
    hi = std::max(hi, d);
  }
  return hi > 0 ? lo / hi : -1.0;
}

double jacobian_ratio(const Mesh& mesh, const std::array<int, 9>& q) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const auto& p : kQ2Coords) {
    const double d = det_j(mesh, q, p[0], p[1]);
    lo = std::min(lo, d);
    hi = std::max(hi, d);
  }
  return hi > 0 ? lo / hi : -1.0;
}

double mesh_area(const Mesh& mesh) {
  double A = 0.0;
  for (const auto& t : mesh.triangles)
    for (const QP& q : triangle_rule()) A += q.w * det_j(mesh, t, q.xi, q.eta);
  for (const auto& c : mesh.quads)
    for (const QP& q : square_rule()) A += q.w * det_j(mesh, c, q.xi, q.eta);
  return A;
}

double mesh_volume(const Mesh& mesh) {
  double V = 0.0;
  for (const auto& t : mesh.triangles)
    for (const QP& q : triangle_rule()) V += q.w * map_point(mesh, t, q.xi, q.eta).x() * det_j(mesh, t, q.xi, q.eta);
  for (const auto& c : mesh.quads)
    for (const QP& q : square_rule()) V += q.w * map_point(mesh, c, q.xi, q.eta).x() * det_j(mesh, c, q.xi, q.eta);
  return 2 * kPi * V;
}

double mesh_tag_length(const Mesh& mesh, int tag) {
  double L = 0.0;
  for (const BoundaryEdge& e : mesh.edges)
    if (mesh.edge_has(e, tag)) L += edge_length(mesh, e);
  return L;
}

namespace {

// Every element as the polygon of its corners (3 or 4, counter-clockwise): triangles first, then quadrilaterals.
struct Cell {
  std::array<int, 4> c;
  int n;
};
std::vector<Cell> element_cells(const Mesh& m) {
  std::vector<Cell> cells;
  for (const auto& t : m.triangles) cells.push_back({{t[0], t[1], t[2], -1}, 3});
  for (const auto& t : m.quads) cells.push_back({{t[0], t[1], t[2], t[3]}, 4});
  return cells;
}

// The elements' angles, edges, areas, aspect and Jacobian ratios into q (their extremes, the mean aspect
// ratio, the inverted count).
void assess_elements(const Mesh& m, const std::vector<Cell>& cells, QualityReport& q) {
  double sum_ar = 0;
  for (std::size_t i = 0; i < cells.size(); ++i) {
    const Cell& cell = cells[i];
    const int n = cell.n;
    Vec2 p[4] = {Vec2::Zero(), Vec2::Zero(), Vec2::Zero(), Vec2::Zero()};
    double len[4];
    for (int k = 0; k < n; ++k) p[k] = m.nodes[cell.c[k]];
    for (int k = 0; k < n; ++k) len[k] = (p[(k + 1) % n] - p[k]).norm();
    // Area of the corner polygon (the quadrilateral's as two triangles on the diagonal 0-2).
    double A = 0.5 * cross(p[1] - p[0], p[2] - p[0]);
    if (n == 4) A += 0.5 * cross(p[2] - p[0], p[3] - p[0]);
    for (int k = 0; k < n; ++k) {
      // Angle at corner k between the edges to its two neighbours.
      const Vec2 u = p[(k + 1) % n] - p[k], v = p[(k + n - 1) % n] - p[k];
      const double ang = std::atan2(std::abs(cross(u, v)), u.dot(v)) * 180 / kPi;
      q.min_angle = std::min(q.min_angle, ang);
      q.max_angle = std::max(q.max_angle, ang);
      q.min_edge = std::min(q.min_edge, len[k]);
      q.max_edge = std::max(q.max_edge, len[k]);
    }
    double ar = 0, jr = 0;
    if (n == 3) {
      const double lmax = std::max({len[0], len[1], len[2]});
      const double inradius = 2 * A / (len[0] + len[1] + len[2]);
      ar = lmax / (2 * std::sqrt(3.0) * inradius);
      jr = jacobian_ratio(m, m.triangles[i]);
    } else {
      // The lines joining opposite edge midpoints: the longer over the shorter (1 for a square).
      const double a = (0.5 * (p[1] + p[2]) - 0.5 * (p[3] + p[0])).norm();
      const double b = (0.5 * (p[2] + p[3]) - 0.5 * (p[0] + p[1])).norm();
      ar = std::max(a, b) / std::min(a, b);
      jr = jacobian_ratio(m, m.quads[i - m.triangles.size()]);
    }
    q.max_aspect_ratio = std::max(q.max_aspect_ratio, ar);
    sum_ar += ar;
    q.min_area = std::min(q.min_area, A);
    q.min_jacobian_ratio = std::min(q.min_jacobian_ratio, jr);
    if (!(jr > 0)) ++q.inverted;
  }
  if (!cells.empty()) q.mean_aspect_ratio = sum_ar / cells.size();
}

// Each cell's bounding box: rmin, rmax, zmin, zmax (what a ray is tested against before clipping).
using Box = std::array<double, 4>;
std::vector<Box> cell_boxes(const Mesh& m, const std::vector<Cell>& cells) {
  std::vector<Box> box(cells.size());
  for (std::size_t i = 0; i < cells.size(); ++i) {
    box[i] = {1e300, -1e300, 1e300, -1e300};
    for (int k = 0; k < cells[i].n; ++k) {
      const Vec2& x = m.nodes[cells[i].c[k]];
      box[i] = {std::min(box[i][0], x.x()), std::max(box[i][1], x.x()), std::min(box[i][2], x.y()),
                std::max(box[i][3], x.y())};
    }
  }
  return box;
}

// The distance from o (the midpoint of boundary edge s, from a to b) along d to the nearest other boundary
// edge; infinite when d meets none.
double distance_across(const Mesh& m, std::size_t s, const Vec2& a, const Vec2& b, const Vec2& o, const Vec2& d) {
  double T = std::numeric_limits<double>::infinity();
  for (std::size_t j = 0; j < m.edges.size(); ++j) {
    if (j == s) continue;
    const Vec2 c = m.nodes[m.edges[j].nodes[0]], e = m.nodes[m.edges[j].nodes[1]] - c;
    const double den = cross(d, e);
    if (std::abs(den) < 1e-14 * e.norm()) continue;
    const double t = cross(c - o, e) / den, u = cross(c - o, d) / den;
    if (t > 1e-9 * (b - a).norm() && u >= 0 && u <= 1) T = std::min(T, t);
  }
  return T;
}

// One ray through the thickness: its length T, the cells it crosses, and T over their mean size (layers).
struct Ray {
  double T;
  int crossed;
  double layers;
};
Ray ray_across(const Mesh& m, const std::vector<Cell>& cells, const std::vector<Box>& box, const Vec2& o,
               const Vec2& d, double T) {
  int n = 0;
  double sum_size = 0;
  const Vec2 end = o + T * d;
  const double lo_r = std::min(o.x(), end.x()), hi_r = std::max(o.x(), end.x());
  const double lo_z = std::min(o.y(), end.y()), hi_z = std::max(o.y(), end.y());
  for (std::size_t i = 0; i < cells.size(); ++i) {
    if (box[i][1] < lo_r || box[i][0] > hi_r || box[i][3] < lo_z || box[i][2] > hi_z) continue;
    const Cell& cell = cells[i];
    // Clip the ray to the (convex) corner polygon (Cyrus-Beck).
    double t0 = 0, t1 = T, longest = 0;
    for (int k = 0; k < cell.n && t0 < t1; ++k) {
      const Vec2 p = m.nodes[cell.c[k]], e = m.nodes[cell.c[(k + 1) % cell.n]] - p;
      longest = std::max(longest, e.norm());
      const Vec2 nrm(-e.y(), e.x());  // inward for a counter-clockwise polygon
      const double num = nrm.dot(o - p), den = nrm.dot(d);
      if (den == 0) {
        if (num < 0) t1 = t0 - 1;
      } else if (den > 0) {
        t0 = std::max(t0, -num / den);
      } else {
        t1 = std::min(t1, -num / den);
      }
    }
    if (t1 - t0 > 1e-6 * T) {
      ++n;
      sum_size += longest;
    }
  }
  return {T, n, n > 0 ? T / (sum_size / n) : 0.0};
}

// Rays along inward normals from sampled boundary edges (about 400 of them) that meet the boundary again.
std::vector<Ray> thickness_rays(const Mesh& m, const std::vector<Cell>& cells) {
  const std::vector<Box> box = cell_boxes(m, cells);
  const std::size_t ne = m.edges.size();
  const std::size_t stride = std::max<std::size_t>(1, ne / 400);
  std::vector<Ray> rays;
  for (std::size_t s = 0; s < ne; s += stride) {
    const Vec2 a = m.nodes[m.edges[s].nodes[0]], b = m.nodes[m.edges[s].nodes[1]];
    const Vec2 o = 0.5 * (a + b);
    const Vec2 d = Vec2(-(b - a).y(), (b - a).x()).normalized();
    const double T = distance_across(m, s, a, b, o, d);
    if (!std::isfinite(T)) continue;
    rays.push_back(ray_across(m, cells, box, o, d, T));
  }
  return rays;
}

// The thinnest wall, the fewest elements through the thickness, and the median and layers where the wall is
// within 1.5 times the thinnest, into q.
void summarise_thickness(const std::vector<Ray>& rays, QualityReport& q) {
  if (rays.empty()) return;
  q.min_thickness = std::numeric_limits<double>::infinity();
  q.through_thickness_min = std::numeric_limits<int>::max();
  for (const Ray& r : rays) {
    q.min_thickness = std::min(q.min_thickness, r.T);
    if (r.crossed < q.through_thickness_min) {
      q.through_thickness_min = r.crossed;
      q.thickness_at_min = r.T;
    }
  }
  std::vector<int> thin;
  q.layers_min = std::numeric_limits<double>::infinity();
  for (const Ray& r : rays)
    if (r.T <= 1.5 * q.min_thickness) {
      thin.push_back(r.crossed);
      q.layers_min = std::min(q.layers_min, r.layers);
    }
  std::sort(thin.begin(), thin.end());
  const std::size_t h = thin.size() / 2;
  q.through_thickness_median = thin.size() % 2 ? thin[h] : 0.5 * (thin[h - 1] + thin[h]);
}

}  // namespace

QualityReport assess_quality(const Mesh& m) {
  QualityReport q;
  q.nodes = static_cast<int>(m.nodes.size());
  q.triangles = static_cast<int>(m.triangles.size());
  q.quadrilaterals = static_cast<int>(m.quads.size());
  q.boundary_edges = static_cast<int>(m.edges.size());
  q.min_angle = 180;
  q.max_angle = 0;
  q.min_area = q.min_edge = std::numeric_limits<double>::infinity();
  q.min_jacobian_ratio = std::numeric_limits<double>::infinity();
  const std::vector<Cell> cells = element_cells(m);
  assess_elements(m, cells, q);
  // Elements through the thickness along inward normals from sampled boundary edges.
  summarise_thickness(thickness_rays(m, cells), q);

  q.area = mesh_area(m);
  q.volume = mesh_volume(m);
  q.tag_names = m.tag_names;
  for (std::size_t i = 0; i < m.tag_names.size(); ++i) q.tag_lengths.push_back(mesh_tag_length(m, static_cast<int>(i)));
  if (cells.empty()) q.min_angle = q.min_area = q.min_edge = q.min_jacobian_ratio = 0;
  return q;
}

std::string format_quality(const QualityReport& q) {
  std::ostringstream o;
  o.setf(std::ios::fixed);
  o.precision(4);
  o << "mesh quality\n";
  o << "  nodes                 " << q.nodes << "\n";
  if (q.quadrilaterals == 0)
    o << "  domain elements       " << q.triangles << " (6-node triangles)\n";
  else if (q.triangles == 0)
    o << "  domain elements       " << q.quadrilaterals << " (9-node quadrilaterals)\n";
  else
    o << "  domain elements       " << q.domain_elements() << " (" << q.triangles << " 6-node triangles, "
      << q.quadrilaterals << " 9-node quadrilaterals)\n";
  o << "  boundary elements     " << q.boundary_edges << " (3-node edges)\n";
  o << "  angle min / max       " << std::setprecision(2) << q.min_angle << " / " << q.max_angle << " deg\n";
  o << std::setprecision(3);
  o << "  aspect ratio max/mean " << q.max_aspect_ratio << " / " << q.mean_aspect_ratio
    << (q.quadrilaterals == 0 ? " (1 = equilateral)\n"
        : q.triangles == 0    ? " (1 = square)\n"
                              : " (1 = equilateral / square)\n");
  o << std::setprecision(6);
  o << "  smallest element      " << q.min_area << " mm^2\n";
  o << "  edge length min / max " << q.min_edge << " / " << q.max_edge << " mm\n";
  o << std::setprecision(4);
  o << "  jacobian ratio min    " << q.min_jacobian_ratio << " (" << q.inverted << " inverted)\n";
  const char* what = q.quadrilaterals == 0 ? "triangles" : q.triangles == 0 ? "quadrilaterals" : "elements";
  o << "  through thickness     fewest " << what << " crossed " << q.through_thickness_min << " (where "
    << q.thickness_at_min << " mm thick); thinnest wall " << q.min_thickness << " mm: median " << std::setprecision(1)
    << q.through_thickness_median << " " << what << " crossed, at least " << q.layers_min << " element sizes\n";
  o << std::setprecision(6);
  o << "  area                  " << q.area << " mm^2\n";
  o << "  volume 2 pi int r dA  " << q.volume << " mm^3\n";
  o << "  tag lengths (mm)     ";
  for (std::size_t i = 0; i < q.tag_names.size(); ++i) o << " " << q.tag_names[i] << " " << q.tag_lengths[i];
  o << "\n";
  return o.str();
}

}  // namespace diaphragm::mesh
