// The only translation unit that includes CGAL (it compiles slowly).
#include "mesh/mesher.hpp"

#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Delaunay_mesh_face_base_2.h>
#include <CGAL/Delaunay_mesh_size_criteria_2.h>
#include <CGAL/Delaunay_mesh_vertex_base_2.h>
#include <CGAL/Delaunay_mesher_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <unordered_map>

#include "common/error.hpp"
#include "common/format.hpp"
#include "mesh/mapped_mesher.hpp"

namespace diaphragm::mesh {

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
struct VertexInfo {
  int id = -1;  // index into the boundary points we inserted; -1 for vertices the mesher added
};
using Vbb = CGAL::Triangulation_vertex_base_with_info_2<VertexInfo, K>;
using Vb = CGAL::Delaunay_mesh_vertex_base_2<K, Vbb>;
using Fb = CGAL::Delaunay_mesh_face_base_2<K>;
using Tds = CGAL::Triangulation_data_structure_2<Vb, Fb>;
using CDT = CGAL::Constrained_Delaunay_triangulation_2<K, Tds>;
using Criteria = CGAL::Delaunay_mesh_size_criteria_2<CDT>;
using Point = CDT::Point;
using VH = CDT::Vertex_handle;

constexpr double kPi = std::numbers::pi;


struct BoundaryPoint {
  Vec2 p;
  int edge;  // profile edge the point starts (chord from this point to the next lies on it)
};

// Boundary points of every profile edge, start included, end excluded (it starts the next edge).
std::vector<BoundaryPoint> discretize(const Profile& prof, double h, double curvature_angle_rad, double level_scale,
                                      double thickness) {
  std::vector<BoundaryPoint> pts;
  for (std::size_t i = 0; i < prof.edges.size(); ++i) {
    const Edge& e = prof.edges[i];
    const double L = length(e);
    double spacing = h;
    int n_min = 1;
    if (e.is_arc()) {
      const ArcGeometry g = arc_geometry(e);
      if (curvature_angle_rad > 0) spacing = std::min(spacing, level_scale * g.radius * curvature_angle_rad);
      // At most 45 degrees per chord, and a sagitta below a quarter of the wall so chords of the two faces of
      // a thin curved wall cannot cross.
      double dphi = kPi / 4;
      if (thickness > 0 && thickness / 4 < g.radius) dphi = std::min(dphi, 2 * std::acos(1 - thickness / 4 / g.radius));
      n_min = static_cast<int>(std::ceil(std::abs(g.sweep) / dphi - 1e-9));
    }
    const int n = std::max({1, n_min, static_cast<int>(std::ceil(L / spacing - 1e-9))});
    for (int k = 0; k < n; ++k) pts.push_back({point_at(e, static_cast<double>(k) / n), static_cast<int>(i)});
  }
  return pts;
}

// Point of a profile edge nearest p: radial projection on arcs, p itself on segments (mesher points on a
// chord of a segment already lie on it).
Vec2 onto_edge(const Edge& e, const Vec2& p) {
  if (!e.is_arc()) return p;
  const ArcGeometry g = arc_geometry(e);
  const Vec2 d = p - g.centre;
  return g.centre + g.radius * d / d.norm();
}

// Point of an arc halfway between two of its points a and b (less than a half circle apart).
Vec2 arc_midpoint(const Edge& e, const Vec2& a, const Vec2& b) {
  const ArcGeometry g = arc_geometry(e);
  const Vec2 s = (a - g.centre) + (b - g.centre);
  return g.centre + g.radius * s / s.norm();
}

// A point of the closed boundary chain; id >= 0 for the points we inserted (index into the boundary points),
// -1 for points the mesher added on a chord.
struct ChainPoint {
  Point p;
  int id;
  VH vertex{};
};

void mark_domain(CDT& cdt) {
  const std::vector<Point> no_seeds;
  CGAL::Delaunay_mesher_2<CDT, Criteria>::mark_facets(cdt, no_seeds.begin(), no_seeds.end());
}

// (Re)build the triangulation from a boundary chain (constraints between consecutive points) and interior
// points, inserted one at a time in the order given so the result depends on nothing but the input.
void build(CDT& cdt, std::vector<ChainPoint>& chain, const std::vector<Point>& interior) {
  cdt.clear();
  CDT::Face_handle hint;
  for (ChainPoint& c : chain) {
    c.vertex = cdt.insert(c.p, hint);
    c.vertex->info().id = c.id;
    hint = c.vertex->face();
  }
  if (cdt.number_of_vertices() != chain.size())
    throw std::runtime_error("generate_mesh: boundary points coincide; reduce size");
  try {
    for (std::size_t i = 0; i < chain.size(); ++i)
      cdt.insert_constraint(chain[i].vertex, chain[(i + 1) % chain.size()].vertex);
  } catch (const CGAL::Failure_exception& e) {
    throw std::runtime_error(std::string("generate_mesh: boundary chords cross (reduce size): ") + e.what());
  }
  for (const Point& p : interior) hint = cdt.insert(p, hint)->face();
}

// The domain's boundary vertices counter-clockwise (domain on the left), from the first inserted point.
std::vector<ChainPoint> boundary_chain(const CDT& cdt) {
  std::unordered_map<const void*, VH> next;
  VH start;
  for (auto f = cdt.finite_faces_begin(); f != cdt.finite_faces_end(); ++f) {
    if (!f->is_in_domain()) continue;
    for (int k = 0; k < 3; ++k) {
      const auto nbr = f->neighbor(k);
      if (!cdt.is_infinite(nbr) && nbr->is_in_domain()) continue;
      const VH a = f->vertex(f->ccw(k));
      next[&*a] = f->vertex(f->cw(k));
      if (a->info().id == 0) start = a;
    }
  }
  if (start == VH()) throw std::runtime_error("generate_mesh: empty mesh");
  std::vector<ChainPoint> chain;
  VH v = start;
  do {
    chain.push_back({v->point(), v->info().id, v});
    const auto it = next.find(&*v);
    if (it == next.end() || chain.size() > next.size())
      throw std::runtime_error("generate_mesh: the boundary is not one closed chain");
    v = it->second;
  } while (v != start);
  if (chain.size() != next.size()) throw std::runtime_error("generate_mesh: the domain has more than one boundary");
  return chain;
}

// Smallest sine of an angle in the triangles (x, p1, p2) around a vertex at x; <= 0 if one is folded.
double star_min_sine(const Vec2& x, const std::vector<std::pair<Vec2, Vec2>>& link) {
  double lo = 1.0;
  for (const auto& [p1, p2] : link) {
    const Vec2 a = p1 - x, b = p2 - x, c = p2 - p1;
    const double twice_area = a.x() * b.y() - a.y() * b.x();
    if (!(twice_area > 0)) return -1.0;
    const double la = a.norm(), lb = b.norm(), lc = c.norm();
    // sin of the angle opposite the shortest side is the smallest.
    const double l1 = std::max({la, lb, lc}), l3 = std::min({la, lb, lc}), l2 = la + lb + lc - l1 - l3;
    lo = std::min(lo, twice_area / (l1 * l2));
  }
  return lo;
}

// New positions of the interior vertices after one ODT pass, sorted lexicographically. Each is the
// area-weighted mean of the circumcentres of the vertex's triangles (Chen & Xu 2004, eq. 2.8), summed in a
// canonical order so the result does not depend on the triangulation's internal order. A move that would
// make the vertex's worst angle worse is halved, twice, then dropped (so smoothing never lowers the minimum
// angle locally; the rebuild's Delaunay flips can only help).
std::vector<Point> odt_positions(const CDT& cdt) {
  std::vector<Point> out;
  for (auto v = cdt.finite_vertices_begin(); v != cdt.finite_vertices_end(); ++v) {
    if (cdt.are_there_incident_constraints(v)) continue;
    struct Term {
      double cx, cy, a;
      bool operator<(const Term& o) const { return cx != o.cx ? cx < o.cx : cy < o.cy; }
    };
    std::vector<Term> terms;
    std::vector<std::pair<Vec2, Vec2>> link;  // the other two corners of each triangle, counter-clockwise
    bool interior = true;
    auto fc = cdt.incident_faces(v), done = fc;
    do {
      if (cdt.is_infinite(fc) || !fc->is_in_domain()) interior = false;
      const int i = fc->index(v);
      const Point& p1 = fc->vertex(fc->ccw(i))->point();
      const Point& p2 = fc->vertex(fc->cw(i))->point();
      link.push_back({Vec2(p1.x(), p1.y()), Vec2(p2.x(), p2.y())});
      std::array<Vec2, 3> c{Vec2(v->point().x(), v->point().y()), link.back().first, link.back().second};
      std::sort(c.begin(), c.end(),
                [](const Vec2& a, const Vec2& b) { return a.x() != b.x() ? a.x() < b.x() : a.y() < b.y(); });
      const Vec2 b = c[1] - c[0], d = c[2] - c[0];
      const double cr = b.x() * d.y() - b.y() * d.x();
      const double b2 = b.squaredNorm(), d2 = d.squaredNorm();
      const Vec2 cc = c[0] + Vec2(d.y() * b2 - b.y() * d2, b.x() * d2 - d.x() * b2) / (2 * cr);
      terms.push_back({cc.x(), cc.y(), 0.5 * std::abs(cr)});
    } while (++fc != done);
    const Vec2 old(v->point().x(), v->point().y());
    Vec2 target = old;
    if (interior) {
      std::sort(terms.begin(), terms.end());
      double sa = 0, sx = 0, sy = 0;
      for (const Term& t : terms) {
        sa += t.a;
        sx += t.a * t.cx;
        sy += t.a * t.cy;
      }
      const Vec2 odt(sx / sa, sy / sa);
      const double before = star_min_sine(old, link);
      for (double f : {1.0, 0.5, 0.25}) {
        const Vec2 x = old + f * (odt - old);
        if (star_min_sine(x, link) >= before) {
          target = x;
          break;
        }
      }
    }
    out.emplace_back(target.x(), target.y());
  }
  std::sort(out.begin(), out.end(),
            [](const Point& a, const Point& b) { return a.x() != b.x() ? a.x() < b.x() : a.y() < b.y(); });
  return out;
}

// The constrained Delaunay triangulation of the boundary points refined to the size and angle bounds (and
// smoothed when asked); its boundary chain.
std::vector<ChainPoint> triangulate(CDT& cdt, const std::vector<BoundaryPoint>& bpts, const MeshOptions& opt,
                                    double h) {
  std::vector<ChainPoint> chain;
  for (int i = 0; i < static_cast<int>(bpts.size()); ++i) chain.push_back({Point(bpts[i].p.x(), bpts[i].p.y()), i});

  build(cdt, chain, {});
  const double s = std::sin(opt.min_angle * kPi / 180);
  CGAL::refine_Delaunay_mesh_2(cdt, Criteria(s * s, h));
  if (opt.smoothing == Smoothing::odt)
    for (int it = 0; it < opt.smoothing_iterations; ++it) {
      chain = boundary_chain(cdt);
      build(cdt, chain, odt_positions(cdt));
      mark_domain(cdt);
    }
  return boundary_chain(cdt);
}

// The domain's triangles and their vertices in a provisional numbering: the boundary chain first, then the
// rest as met.
struct Extracted {
  std::vector<CDT::Face_handle> faces;
  std::unordered_map<const void*, int> vid;
  std::vector<VH> verts;
  std::vector<Vec2> pos;
};
Extracted extract(CDT& cdt, const std::vector<ChainPoint>& chain) {
  Extracted x;
  for (auto f = cdt.finite_faces_begin(); f != cdt.finite_faces_end(); ++f)
    if (f->is_in_domain()) x.faces.push_back(f);
  auto number = [&](const VH& v) {
    if (x.vid.emplace(&*v, static_cast<int>(x.verts.size())).second) x.verts.push_back(v);
    return x.vid.at(&*v);
  };
  std::vector<VH> chain_vh;
  for (const ChainPoint& c : chain) chain_vh.push_back(c.vertex);
  for (const VH& v : chain_vh) number(v);
  for (const auto& f : x.faces)
    for (int k = 0; k < 3; ++k) number(f->vertex(k));
  const int nv = static_cast<int>(x.verts.size());
  x.pos.resize(nv);
  for (int i = 0; i < nv; ++i) x.pos[i] = Vec2(x.verts[i]->point().x(), x.verts[i]->point().y());
  return x;
}

// A boundary edge: its two corners and the profile edge it lies on.
struct BEdge {
  int a, b, src;
};

// Boundary edges along the chain; every chain point lies on the chord that starts at the last original
// boundary point before it, so on that chord's profile edge. Mesher points on arcs move onto the arc (in pos).
std::vector<BEdge> boundary_edges(const std::vector<ChainPoint>& chain, const std::vector<BoundaryPoint>& bpts,
                                  const Profile& prof, std::vector<Vec2>& pos) {
  std::vector<BEdge> bedges;
  const int nc = static_cast<int>(chain.size());
  int last = -1;
  for (int i = 0; i < nc; ++i) {
    if (chain[i].id >= 0) {
      if (chain[i].id != last + 1)
        throw std::runtime_error("generate_mesh: the boundary lost a point (chords cross?); reduce size");
      last = chain[i].id;
    } else {
      pos[i] = onto_edge(prof.edges[bpts[last].edge], pos[i]);
    }
    bedges.push_back({i, (i + 1) % nc, bpts[last].edge});
  }
  if (last + 1 != static_cast<int>(bpts.size()))
    throw std::runtime_error("generate_mesh: the boundary lost a point (chords cross?); reduce size");
  return bedges;
}

// Canonical numbering: each provisional vertex's place among the corners sorted by (r, z).
std::vector<int> canonical_ids(const std::vector<Vec2>& pos) {
  const int nv = static_cast<int>(pos.size());
  std::vector<int> order(nv);
  for (int i = 0; i < nv; ++i) order[i] = i;
  std::sort(order.begin(), order.end(),
            [&](int a, int b) { return pos[a].x() != pos[b].x() ? pos[a].x() < pos[b].x() : pos[a].y() < pos[b].y(); });
  std::vector<int> new_id(nv);
  for (int i = 0; i < nv; ++i) new_id[order[i]] = i;
  return new_id;
}

// The triangles' corners in the canonical numbering, each starting at its lowest, sorted.
std::vector<std::array<int, 3>> corner_triangles(const Extracted& x, const std::vector<int>& new_id) {
  std::vector<std::array<int, 3>> tris;
  tris.reserve(x.faces.size());
  for (const auto& f : x.faces) {
    std::array<int, 3> t{new_id[x.vid.at(&*f->vertex(0))], new_id[x.vid.at(&*f->vertex(1))],
                         new_id[x.vid.at(&*f->vertex(2))]};
    std::rotate(t.begin(), std::min_element(t.begin(), t.end()), t.end());  // keeps the orientation
    tris.push_back(t);
  }
  std::sort(tris.begin(), tris.end());
  return tris;
}

// The 6-node triangles into m, a mid-side node per edge as first met (on the arc for a boundary edge on
// one); the mid-side node of each (min, max) corner pair.
std::map<std::pair<int, int>, int> add_triangles(Mesh& m, const Profile& prof, const std::vector<BEdge>& bedges,
                                                 const std::vector<std::array<int, 3>>& tris) {
  std::map<std::pair<int, int>, int> boundary_src;  // (min, max) corner pair -> profile edge
  for (const BEdge& be : bedges) boundary_src[{std::min(be.a, be.b), std::max(be.a, be.b)}] = be.src;
  std::map<std::pair<int, int>, int> mid_node;
  auto mid = [&](int a, int b) {
    const std::pair<int, int> key{std::min(a, b), std::max(a, b)};
    auto it = mid_node.find(key);
    if (it != mid_node.end()) return it->second;
    Vec2 p = 0.5 * (m.nodes[a] + m.nodes[b]);
    auto bs = boundary_src.find(key);
    if (bs != boundary_src.end() && prof.edges[bs->second].is_arc())
      p = arc_midpoint(prof.edges[bs->second], m.nodes[a], m.nodes[b]);
    const int id = static_cast<int>(m.nodes.size());
    m.nodes.push_back(p);
    mid_node.emplace(key, id);
    return id;
  };
  m.triangles.reserve(tris.size());
  for (const auto& t : tris)
    m.triangles.push_back({t[0], t[1], t[2], mid(t[0], t[1]), mid(t[1], t[2]), mid(t[2], t[0])});
  return mid_node;
}

}  // namespace

void MeshOptions::validate() const {
  if (!std::isfinite(size) || !(size > 0)) throw InputError("size", "must be > 0 mm, got " + num(size));
  if (min_elements_through_thickness < 0 || min_elements_through_thickness > 50)
    throw InputError("min_elements_through_thickness",
                     "must be in [0, 50], got " + std::to_string(min_elements_through_thickness));
  if (!std::isfinite(thickness) || thickness < 0)
    throw InputError("thickness", "must be >= 0 mm (0 = estimate), got " + num(thickness));
  if (!std::isfinite(curvature_angle) || curvature_angle < 0 || curvature_angle >= 90)
    throw InputError("curvature_angle", "must be in [0, 90) degrees, got " + num(curvature_angle));
  if (!std::isfinite(min_angle) || !(min_angle > 0) || min_angle > 30)
    throw InputError("min_angle",
                     "must be in (0, 30] degrees (CGAL's refinement may not end beyond), got " + num(min_angle));
  // Checked whether or not smoothing is on: a negative count is never meant.
  if (smoothing_iterations < 0 || smoothing_iterations > 1000)
    throw InputError("smoothing_iterations", "must be in [0, 1000], got " + std::to_string(smoothing_iterations));
  if (smoothing != Smoothing::none && smoothing_iterations < 1)
    throw InputError("smoothing_iterations",
                     "must be >= 1 when smoothing, got " + std::to_string(smoothing_iterations));
  if (!std::isfinite(level_scale) || !(level_scale > 0))
    throw InputError("level_scale", "must be > 0, got " + num(level_scale));
}

double element_size(const MeshOptions& opt, double thickness) {
  double h = opt.size;
  if (opt.min_elements_through_thickness > 0 && thickness > 0)
    h = std::min(h, thickness / opt.min_elements_through_thickness);
  return h * opt.level_scale;
}

MeshResult generate_mesh(const Profile& profile_in, const MeshOptions& opt) {
  opt.validate();
  MeshResult res;
  res.profile = normalized(profile_in);
  const Profile& prof = res.profile;

  res.thickness = opt.thickness > 0 ? opt.thickness : estimate_thickness(prof);
  const double h = element_size(opt, res.thickness);
  res.element_size = h;
  // Guard against a typo in size: about 2.3 / h^2 triangles per mm^2 at the size bound.
  const double estimate = 2.3 * area(prof) / (h * h);
  if (estimate > 5e6)
    throw InputError("size", "an element size of " + num(h) + " mm would give about " + num(estimate) +
                                 " triangles; increase size or level_scale");

  const std::vector<BoundaryPoint> bpts =
      discretize(prof, h, opt.curvature_angle * kPi / 180, opt.level_scale, res.thickness);
  CDT cdt;
  const std::vector<ChainPoint> chain = triangulate(cdt, bpts, opt, h);

  Extracted x = extract(cdt, chain);
  std::vector<BEdge> bedges = boundary_edges(chain, bpts, prof, x.pos);
  const int nv = static_cast<int>(x.verts.size());
  const std::vector<int> new_id = canonical_ids(x.pos);

  Mesh& m = res.mesh;
  for (std::string_view name : kRoleNames) m.add_tag(name);
  m.nodes.resize(nv);
  for (int i = 0; i < nv; ++i) m.nodes[new_id[i]] = x.pos[i];
  const std::vector<std::array<int, 3>> tris = corner_triangles(x, new_id);
  for (BEdge& be : bedges) {
    be.a = new_id[be.a];
    be.b = new_id[be.b];
  }
  const std::map<std::pair<int, int>, int> mid_node = add_triangles(m, prof, bedges, tris);
  res.vertex_count = nv;

  for (const BEdge& be : bedges) {
    const auto it = mid_node.find({std::min(be.a, be.b), std::max(be.a, be.b)});
    if (it == mid_node.end()) throw std::runtime_error("generate_mesh: a boundary edge belongs to no triangle");
    m.edges.push_back({{be.a, be.b, it->second}, prof.edges[be.src].tags});
    res.edge_source.push_back(be.src);
  }

  for (std::size_t i = 0; i < m.triangles.size(); ++i)
    if (!(jacobian_ratio(m, m.triangles[i]) > 0))
      throw std::runtime_error("generate_mesh: element " + std::to_string(i) +
                               " is inverted after placing nodes on the "
                               "curved boundary; reduce size or curvature_angle");
  return res;
}

MeshResult mesh_section(const Profile& profile, const MeshOptions& options) {
  return options.family == CellShape::quadrilateral ? mapped_mesh(profile, options) : generate_mesh(profile, options);
}

std::vector<FieldInfo> MeshOptions::describe() const {
  return {
      {"size", num(size), "mm", "target (maximum) element edge length"},
      {"min_elements_through_thickness", std::to_string(min_elements_through_thickness), "",
       "caps size at thickness / n (0 = no cap)"},
      {"thickness", num(thickness), "mm", "wall thickness for that cap (0 = estimated from the section)"},
      {"curvature_angle", num(curvature_angle), "deg", "largest turn of one boundary edge along an arc (0 = 45)"},
      {"min_angle", num(min_angle), "deg", "smallest triangle angle"},
      {"smoothing", std::string(smoothing_name(smoothing)), "", "none or odt"},
      {"smoothing_iterations", std::to_string(smoothing_iterations), "", "smoothing passes"},
      {"level_scale", num(level_scale), "", "multiplies every length (grid studies)"},
      {"family", std::string(cell_shape_name(family)), "", "triangle (CGAL) or quadrilateral (mapped strip)"},
  };
}

std::string_view smoothing_name(Smoothing s) { return s == Smoothing::odt ? "odt" : "none"; }

std::optional<Smoothing> smoothing_from_name(std::string_view name) {
  if (name == "none") return Smoothing::none;
  if (name == "odt") return Smoothing::odt;
  return std::nullopt;
}

std::vector<SizeLevel> default_levels() { return {{"1", 1.0}, {"2", 0.7}, {"3", 0.5}, {"4", 0.3}}; }

void validate_levels(const std::vector<SizeLevel>& levels) {
  if (levels.empty()) throw InputError("levels", "give at least one size level");
  if (levels.size() > 20) throw InputError("levels", "at most 20 size levels, got " + std::to_string(levels.size()));
  for (std::size_t i = 0; i < levels.size(); ++i) {
    const std::string key = "levels[" + std::to_string(i) + "]";
    if (!std::isfinite(levels[i].scale) || !(levels[i].scale > 0))
      throw InputError(key, "scale must be > 0, got " + num(levels[i].scale));
    if (i > 0 && !(levels[i].scale < levels[i - 1].scale))
      throw InputError(key, "scales must strictly decrease (finer levels later): " + num(levels[i].scale) +
                                " follows " + num(levels[i - 1].scale));
  }
}

std::vector<LevelSummary> mesh_levels(const Profile& profile, const MeshOptions& options,
                                      const std::vector<SizeLevel>& levels) {
  validate_levels(levels);
  std::vector<LevelSummary> out;
  for (const SizeLevel& lv : levels) {
    MeshOptions o = options;
    o.level_scale = options.level_scale * lv.scale;
    const MeshResult r = mesh_section(profile, o);
    LevelSummary s;
    s.level = lv;
    s.element_size = r.element_size;
    s.domain_elements = static_cast<int>(r.mesh.element_count());
    s.boundary_elements = static_cast<int>(r.mesh.edges.size());
    s.nodes = static_cast<int>(r.mesh.nodes.size());
    s.quality = assess_quality(r.mesh);
    out.push_back(std::move(s));
  }
  return out;
}

std::string format_levels(const std::vector<LevelSummary>& levels) {
  std::ostringstream o;
  o << "level  scale  size(mm)  domain elements  boundary elements  nodes  min angle  max aspect\n";
  for (const LevelSummary& s : levels) {
    char line[200];
    std::snprintf(line, sizeof line, "%-5s  %5.3g  %8.4g  %15d  %17d  %5d  %9.2f  %10.3f\n", s.level.name.c_str(),
                  s.level.scale, s.element_size, s.domain_elements, s.boundary_elements, s.nodes, s.quality.min_angle,
                  s.quality.max_aspect_ratio);
    o << line;
  }
  return o.str();
}

}  // namespace diaphragm::mesh
