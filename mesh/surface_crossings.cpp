// Segment pairs found by CGAL's box intersection (Zomorodian & Edelsbrunner 2002: all pairs of overlapping
// bounding boxes in O(n log^2 n + k)), then tested with the exact orientation predicates of
// Exact_predicates_inexact_constructions_kernel.
#include "mesh/surface_crossings.hpp"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/box_intersection_d.h>
#include <CGAL/intersections.h>

#include <algorithm>
#include <stdexcept>
#include <utility>

namespace diaphragm::mesh {

namespace {
using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_2;
using Segment = Kernel::Segment_2;
using Box = CGAL::Box_intersection_d::Box_with_info_d<double, 2, std::size_t>;
}  // namespace

SurfaceCrossings surface_crossings(const Mesh& mesh, const std::vector<Eigen::Vector2d>& positions, double min_depth,
                                   const std::vector<char>* only) {
  if (positions.size() != mesh.nodes.size())
    throw std::invalid_argument("surface_crossings: one position per mesh node expected");
  // The sample points of the edges' quadratic curves x(s) = N_a x_a + N_b x_b + N_m x_m at s = -1 + 2 i / k:
  // an edge's ends are its nodes (shared with the neighbouring edge), the rest its own.
  const int k = kChordsPerEdge;
  const int n_nodes = static_cast<int>(positions.size());
  std::vector<Eigen::Vector2d> sample;
  std::vector<std::pair<int, int>> ends;  // the chords, as sample ids (a node's id is its index)
  std::vector<int> edge_of;               // the chords' mesh edges
  auto id_of = [&](const Eigen::Vector2d& p) {
    sample.push_back(p);
    return n_nodes + static_cast<int>(sample.size()) - 1;
  };
  for (std::size_t e = 0; e < mesh.edges.size(); ++e) {
    if (only && !(*only)[e]) continue;
    const auto& n = mesh.edges[e].nodes;
    const Eigen::Vector2d &xa = positions[n[0]], &xb = positions[n[1]], &xm = positions[n[2]];
    int prev = n[0];
    for (int i = 1; i <= k; ++i) {
      const double s = -1.0 + 2.0 * i / k;
      const int id = i == k ? n[1]
                            : id_of(0.5 * s * (s - 1) * xa + 0.5 * s * (s + 1) * xb + (1 - s * s) * xm);
      ends.emplace_back(prev, id);
      edge_of.push_back(static_cast<int>(e));
      prev = id;
    }
  }
  auto at = [&](int id) -> const Eigen::Vector2d& { return id < n_nodes ? positions[id] : sample[id - n_nodes]; };
  std::vector<Segment> segs;
  std::vector<Box> boxes;
  segs.reserve(ends.size());
  boxes.reserve(ends.size());
  for (std::size_t i = 0; i < ends.size(); ++i) {
    const Eigen::Vector2d& p = at(ends[i].first);
    const Eigen::Vector2d& q = at(ends[i].second);
    segs.emplace_back(Point(p.x(), p.y()), Point(q.x(), q.y()));
    double lo[2] = {std::min(p.x(), q.x()), std::min(p.y(), q.y())};
    double hi[2] = {std::max(p.x(), q.x()), std::max(p.y(), q.y())};
    boxes.emplace_back(lo, hi, i);
  }
  SurfaceCrossings out;
  std::pair<std::size_t, std::size_t> first{ends.size(), ends.size()};
  auto shares = [&](std::size_t i, std::size_t j) {
    const auto [a, b] = ends[i];
    const auto [c, d] = ends[j];
    return a == c || a == d || b == c || b == d;
  };
  // How far the ends of chord i lie behind chord j's line (chords keep their edge's orientation: the body on
  // their left, the outward normal (dz, -dr)).
  auto behind = [&](std::size_t i, std::size_t j) {
    const Eigen::Vector2d q0 = at(ends[j].first), q1 = at(ends[j].second);
    const Eigen::Vector2d d = q1 - q0;
    const double L = d.norm();
    if (!(L > 0)) return 0.0;
    const Eigen::Vector2d n(d.y() / L, -d.x() / L);
    double depth = 0;
    for (int end : {ends[i].first, ends[i].second}) depth = std::max(depth, -(at(end) - q0).dot(n));
    return depth;
  };
  auto report = [&](const Box& x, const Box& y) {
    const std::size_t i = std::min(x.info(), y.info()), j = std::max(x.info(), y.info());
    if (shares(i, j) || !CGAL::do_intersect(segs[i], segs[j])) return;
    // The lesser of the two: chords that only touch (one's end on the other, a T or a corner on a face) have an
    // end at depth 0 on one side however far the other reaches.
    const double depth = std::min(behind(i, j), behind(j, i));
    out.max_depth = std::max(out.max_depth, depth);
    if (min_depth > 0 && depth <= min_depth) {
      ++out.shallow;
      return;
    }
    ++out.count;
    out.edge_pairs.emplace_back(std::min(edge_of[i], edge_of[j]), std::max(edge_of[i], edge_of[j]));
    if (std::pair{i, j} < first) first = {i, j};
  };
  // Closed boxes: chords that only touch at a point count too (a fold's flanks meeting).
  CGAL::box_self_intersection_d<CGAL::Sequential_tag>(boxes.begin(), boxes.end(), report, std::ptrdiff_t(10),
                                                      CGAL::Box_intersection_d::CLOSED);
  std::sort(out.edge_pairs.begin(), out.edge_pairs.end());
  out.edge_pairs.erase(std::unique(out.edge_pairs.begin(), out.edge_pairs.end()), out.edge_pairs.end());
  if (out.count > 0) {
    out.first_edges = {edge_of[first.first], edge_of[first.second]};
    const auto hit = CGAL::intersection(segs[first.first], segs[first.second]);
    if (hit) {
      if (const Point* p = boost::get<Point>(&*hit))
        out.first = Eigen::Vector2d(CGAL::to_double(p->x()), CGAL::to_double(p->y()));
      else if (const Segment* s = boost::get<Segment>(&*hit))
        out.first = Eigen::Vector2d(CGAL::to_double(s->source().x()), CGAL::to_double(s->source().y()));
    }
  }
  return out;
}

}  // namespace diaphragm::mesh
