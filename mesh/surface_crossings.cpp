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

SurfaceCrossings surface_crossings(const Mesh& mesh, const std::vector<Eigen::Vector2d>& positions, double min_depth) {
  if (positions.size() != mesh.nodes.size())
    throw std::invalid_argument("surface_crossings: one position per mesh node expected");
  std::vector<std::pair<int, int>> ends;  // node pairs of the chords
  ends.reserve(2 * mesh.edges.size());
  for (const auto& e : mesh.edges) {
    ends.emplace_back(e.nodes[0], e.nodes[2]);
    ends.emplace_back(e.nodes[2], e.nodes[1]);
  }
  std::vector<Segment> segs;
  std::vector<Box> boxes;
  segs.reserve(ends.size());
  boxes.reserve(ends.size());
  for (std::size_t i = 0; i < ends.size(); ++i) {
    const Eigen::Vector2d& p = positions[ends[i].first];
    const Eigen::Vector2d& q = positions[ends[i].second];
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
    const Eigen::Vector2d q0 = positions[ends[j].first], q1 = positions[ends[j].second];
    const Eigen::Vector2d d = q1 - q0;
    const double L = d.norm();
    if (!(L > 0)) return 0.0;
    const Eigen::Vector2d n(d.y() / L, -d.x() / L);
    double depth = 0;
    for (int end : {ends[i].first, ends[i].second}) depth = std::max(depth, -(positions[end] - q0).dot(n));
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
    if (std::pair{i, j} < first) first = {i, j};
  };
  // Closed boxes: chords that only touch at a point count too (a fold's flanks meeting).
  CGAL::box_self_intersection_d<CGAL::Sequential_tag>(boxes.begin(), boxes.end(), report, std::ptrdiff_t(10),
                                                      CGAL::Box_intersection_d::CLOSED);
  if (out.count > 0) {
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
