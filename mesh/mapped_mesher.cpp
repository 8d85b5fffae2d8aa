#include "mesh/mapped_mesher.hpp"

#include "common/error.hpp"
#include "common/format.hpp"
#include "mesh/quality.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace diaphragm::mesh {

namespace {

constexpr double kPi = std::numbers::pi;

double cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

// One side of one piece of the strip: profile edges that are geometrically one line or one arc, oriented
// along the strip, parametrised by arc-length fraction s in [0, 1].
struct Curve {
  std::vector<int> source;   // profile edge index of each piece
  std::vector<Edge> pieces;  // oriented along the strip
  std::vector<double> ends;  // s at the start of each piece, then 1
  double length = 0;

  int piece_at(double s) const {
    int p = 0;
    while (p + 1 < static_cast<int>(pieces.size()) && s >= ends[p + 1]) ++p;
    return p;
  }
  Vec2 at(double s) const {
    if (s <= 0) return pieces.front().start;
    if (s >= 1) return pieces.back().end;
    const int p = piece_at(s);
    const double f = std::clamp((s - ends[p]) / (ends[p + 1] - ends[p]), 0.0, 1.0);
    return point_at(pieces[p], f);
  }
};

// Consecutive pieces a, b (oriented alike) lie on one line or one circle.
bool continues(const Edge& a, const Edge& b, double tol) {
  if (a.is_arc() != b.is_arc()) return false;
  if (!a.is_arc()) {
    const Vec2 da = a.end - a.start, db = b.end - b.start;
    return std::abs(cross(da, db)) <= 1e-9 * da.norm() * db.norm() && da.dot(db) > 0;
  }
  const ArcGeometry ga = arc_geometry(a), gb = arc_geometry(b);
  return (a.radius > 0) == (b.radius > 0) && std::abs(ga.radius - gb.radius) <= tol &&
         (ga.centre - gb.centre).norm() <= tol;
}

// The profile edges from first to last (cyclic, inclusive) as curves along the strip; reversed: the chain
// traversed backwards (the strip's other side).
std::vector<Curve> side_curves(const Profile& p, std::size_t first, std::size_t count, bool reverse, double tol) {
  const std::size_t n = p.edges.size();
  std::vector<std::pair<int, Edge>> chain;
  for (std::size_t k = 0; k < count; ++k) {
    const std::size_t i = (first + k) % n;
    chain.push_back({static_cast<int>(i), p.edges[i]});
  }
  if (reverse) {
    std::reverse(chain.begin(), chain.end());
    for (auto& [i, e] : chain) e = reversed(e);
  }
  std::vector<Curve> out;
  for (const auto& [i, e] : chain) {
    if (out.empty() || !continues(out.back().pieces.back(), e, tol)) out.emplace_back();
    out.back().source.push_back(i);
    out.back().pieces.push_back(e);
  }
  for (Curve& c : out) {
    double L = 0;
    std::vector<double> acc{0.0};
    for (const Edge& e : c.pieces) acc.push_back(L += length(e));
    c.length = L;
    for (double& a : acc) a /= L;
    acc.back() = 1.0;
    c.ends = acc;
  }
  return out;
}

struct Strip {
  StripLayout layout;
  std::vector<Curve> lower, upper;  // lower: from the start cap to the end cap in profile order (domain on
                                    // its left); upper: the other side, traversed the same way
};

std::optional<Strip> strip_of(const Profile& p) {
  const std::size_t n = p.edges.size();
  const double tol = 1e2 * p.tolerance();
  std::optional<Strip> best;
  double best_caps = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) {
    if (p.edges[i].is_arc()) continue;
    for (std::size_t j = i + 2; j < n; ++j) {
      if (p.edges[j].is_arc() || (j + 1) % n == i) continue;
      const double caps = length(p.edges[i]) + length(p.edges[j]);
      if (!(caps < best_caps)) continue;
      std::vector<Curve> lower = side_curves(p, i + 1, j - i - 1, false, tol);
      std::vector<Curve> upper = side_curves(p, j + 1, n - (j - i) - 1, true, tol);
      if (lower.size() != upper.size()) continue;
      // The pieces pair up in order: a line with a line, an arc with an arc turning the same way. Ends chosen
      // wrongly (two short flank lines of a shallow corrugation, say) pair a line with an arc somewhere.
      bool paired = true;
      for (std::size_t k = 0; k < lower.size() && paired; ++k) {
        const Edge &a = lower[k].pieces.front(), &b = upper[k].pieces.front();
        paired = a.is_arc() == b.is_arc() && (!a.is_arc() || (a.radius > 0) == (b.radius > 0));
      }
      if (!paired) continue;
      best_caps = caps;
      best = Strip{{i, j, static_cast<int>(lower.size())}, std::move(lower), std::move(upper)};
    }
  }
  return best;
}

// Elements one side of a stretch [s0, s1] of a curve needs: no longer than h, and on arcs turning at most
// curvature_angle (at the scaled radius) and 45 degrees.
int side_elements(const Curve& c, double s0, double s1, double h, double curvature_rad, double level_scale) {
  const double len = (s1 - s0) * c.length;
  const Edge& e = c.pieces[c.piece_at(0.5 * (s0 + s1))];
  double spacing = h;
  int n = 1;
  if (e.is_arc()) {
    const ArcGeometry g = arc_geometry(e);
    if (curvature_rad > 0) spacing = std::min(spacing, level_scale * g.radius * curvature_rad);
    n = std::max(n, static_cast<int>(std::ceil(len / g.radius / (kPi / 4) - 1e-9)));
  }
  return std::max(n, static_cast<int>(std::ceil(len / spacing - 1e-9)));
}

// Columns along the strip: per pair of curves, the union of both sides' vertices cut it into stretches of
// n elements each; a column every half element (mid-side and centre nodes), and each element's middle.
struct Column {
  int pair;
  double s;
};
struct ElementColumn {
  int pair;
  double s_mid;
};
struct Columns {
  std::vector<Column> cols;
  std::vector<ElementColumn> ecols;
};
Columns columns_along(const Strip& strip, double h, double curvature_rad, double level_scale) {
  std::vector<Column> cols;
  std::vector<ElementColumn> ecols;
  const int K = strip.layout.curves;
  for (int k = 0; k < K; ++k) {
    const Curve& L = strip.lower[k];
    const Curve& U = strip.upper[k];
    std::vector<double> cuts(L.ends);
    cuts.insert(cuts.end(), U.ends.begin(), U.ends.end());
    std::sort(cuts.begin(), cuts.end());
    std::vector<double> s{cuts.front()};
    for (double c : cuts)
      if (c - s.back() > 1e-9) s.push_back(c);
    s.back() = 1.0;
    if (k == 0) cols.push_back({0, 0.0});
    for (std::size_t a = 0; a + 1 < s.size(); ++a) {
      const int n = std::max(side_elements(L, s[a], s[a + 1], h, curvature_rad, level_scale),
                             side_elements(U, s[a], s[a + 1], h, curvature_rad, level_scale));
      for (int q = 1; q <= 2 * n; ++q)
        cols.push_back({k, q == 2 * n ? s[a + 1] : s[a] + (s[a + 1] - s[a]) * q / (2 * n)});
      for (int q = 0; q < n; ++q) ecols.push_back({k, s[a] + (s[a + 1] - s[a]) * (q + 0.5) / n});
    }
  }
  return {std::move(cols), std::move(ecols)};
}

// The node numbers of the C columns by rows = 2 nt + 1 grid (nt elements through the thickness).
struct Grid {
  int C = 0, nt = 0, rows = 0;
  std::vector<int> id;
  int& node(int c, int J) { return id[static_cast<std::size_t>(c) * rows + J]; }
  int node(int c, int J) const { return id[static_cast<std::size_t>(c) * rows + J]; }
};

// The nodes into m, the columns spanning the strip with elements no longer than h through its widest:
// corners first (even column, even row), then mid-side and centre nodes, each column by column.
Grid add_nodes(Mesh& m, const Strip& strip, const std::vector<Column>& cols, double h) {
  Grid g;
  const int C = g.C = static_cast<int>(cols.size());
  std::vector<Vec2> lo(C), hi(C);
  double widest = 0;
  for (int c = 0; c < C; ++c) {
    lo[c] = strip.lower[cols[c].pair].at(cols[c].s);
    hi[c] = strip.upper[cols[c].pair].at(cols[c].s);
    widest = std::max(widest, (hi[c] - lo[c]).norm());
  }
  g.nt = std::max(1, static_cast<int>(std::ceil(widest / h - 1e-9)));
  const int rows = g.rows = 2 * g.nt + 1;

  g.id.assign(static_cast<std::size_t>(C) * rows, -1);
  for (int pass = 0; pass < 2; ++pass)
    for (int c = 0; c < C; ++c)
      for (int J = 0; J < rows; ++J) {
        const bool corner = c % 2 == 0 && J % 2 == 0;
        if (corner != (pass == 0)) continue;
        g.node(c, J) = static_cast<int>(m.nodes.size());
        const double v = static_cast<double>(J) / (rows - 1);
        m.nodes.push_back(J == 0 ? lo[c] : J == rows - 1 ? hi[c] : Vec2(lo[c] + v * (hi[c] - lo[c])));
      }
  return g;
}

// Boundary edges around the strip into res's mesh: lower side, end cap, upper side backwards, start cap; then
// from the first edge on profile edge 0, as the profile runs.
void add_boundary_edges(MeshResult& res, const Strip& strip, const Grid& g, const std::vector<ElementColumn>& ecols) {
  const Profile& prof = res.profile;
  const int C = g.C, nt = g.nt, rows = g.rows;
  const int ne = (C - 1) / 2;
  auto node = [&](int c, int J) { return g.node(c, J); };
  std::vector<BoundaryEdge> edges;
  std::vector<int> source;
  auto add = [&](int a, int b, int mid, int src) {
    edges.push_back({{a, b, mid}, prof.edges[src].tags});
    source.push_back(src);
  };
  auto src_of = [&](const std::vector<Curve>& side, int e) {
    const Curve& c = side[ecols[e].pair];
    return c.source[c.piece_at(ecols[e].s_mid)];
  };
  for (int e = 0; e < ne; ++e) add(node(2 * e, 0), node(2 * e + 2, 0), node(2 * e + 1, 0), src_of(strip.lower, e));
  for (int l = 0; l < nt; ++l)
    add(node(C - 1, 2 * l), node(C - 1, 2 * l + 2), node(C - 1, 2 * l + 1), static_cast<int>(strip.layout.end_cap));
  for (int e = ne - 1; e >= 0; --e)
    add(node(2 * e + 2, rows - 1), node(2 * e, rows - 1), node(2 * e + 1, rows - 1), src_of(strip.upper, e));
  for (int l = nt - 1; l >= 0; --l)
    add(node(0, 2 * l + 2), node(0, 2 * l), node(0, 2 * l + 1), static_cast<int>(strip.layout.start_cap));
  std::size_t first = 0;
  for (std::size_t i = 0; i < edges.size(); ++i)
    if (source[i] == 0 && source[(i + edges.size() - 1) % edges.size()] != 0) {
      first = i;
      break;
    }
  Mesh& m = res.mesh;
  for (std::size_t i = 0; i < edges.size(); ++i) {
    m.edges.push_back(edges[(first + i) % edges.size()]);
    res.edge_source.push_back(source[(first + i) % edges.size()]);
  }
}

}  // namespace

std::optional<StripLayout> find_strip(const Profile& normalized_profile) {
  const auto s = strip_of(normalized_profile);
  if (!s) return std::nullopt;
  return s->layout;
}

MeshResult mapped_mesh(const Profile& profile_in, const MeshOptions& opt) {
  opt.validate();
  MeshResult res;
  res.profile = normalized(profile_in);
  const Profile& prof = res.profile;
  const std::optional<Strip> strip = strip_of(prof);
  if (!strip)
    throw InputError("family",
                     "the section is not a strip, which the quadrilateral family needs: two straight ends joined by "
                     "two sides of as many lines and arcs (a wall of constant or smoothly varying thickness); use "
                     "family = \"triangle\" for this section");
  res.thickness = opt.thickness > 0 ? opt.thickness : estimate_thickness(prof);
  const double h = element_size(opt, res.thickness);
  res.element_size = h;
  const double estimate = area(prof) / (h * h);
  if (estimate > 5e6)
    throw InputError("size", "an element size of " + num(h) + " mm would give about " + num(estimate) +
                                 " quadrilaterals; increase size or level_scale");
  const double curvature_rad = opt.curvature_angle * kPi / 180;
  const Columns columns = columns_along(*strip, h, curvature_rad, opt.level_scale);

  Mesh& m = res.mesh;
  for (std::string_view name : kRoleNames) m.add_tag(name);
  const Grid g = add_nodes(m, *strip, columns.cols, h);
  const int C = g.C, nt = g.nt;
  res.vertex_count = ((C + 1) / 2) * (nt + 1);
  const int ne = (C - 1) / 2;
  auto node = [&](int c, int J) { return g.node(c, J); };
  for (int e = 0; e < ne; ++e)
    for (int l = 0; l < nt; ++l) {
      const int c = 2 * e, J = 2 * l;
      m.quads.push_back({node(c, J), node(c + 2, J), node(c + 2, J + 2), node(c, J + 2), node(c + 1, J),
                         node(c + 2, J + 1), node(c + 1, J + 2), node(c, J + 1), node(c + 1, J + 1)});
    }
  add_boundary_edges(res, *strip, g, columns.ecols);

  for (std::size_t i = 0; i < m.quads.size(); ++i)
    if (!(jacobian_ratio(m, m.quads[i]) > 0)) {
      const Vec2& x = m.nodes[m.quads[i][8]];
      throw InputError("family", "the mapped mesh folds an element near (r, z) = " + point(x.x(), x.y()) +
                                     " mm: the strip's sides are too far from parallel there for a mapped mesh; use "
                                     "family = \"triangle\" for this section");
    }
  return res;
}

}  // namespace diaphragm::mesh
