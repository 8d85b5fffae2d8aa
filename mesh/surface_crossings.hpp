#pragma once
// Where the deformed boundary of a cross-section passes through itself. The solver has no self-contact: a
// crease whose flanks meet keeps folding, and its surface then crosses itself, a state no rubber can be
// in. The check makes that visible (a station's surface_crossings, the stress check's
// self_penetration_from_x_mm) instead of leaving it to a look at the shapes.
#include "mesh/mesh.hpp"

#include <Eigen/Core>

#include <optional>
#include <vector>

namespace diaphragm::mesh {

inline constexpr int kChordsPerEdge = 8;

struct SurfaceCrossings {
  int count = 0;                          // pairs of boundary segments that cross (or touch) deeper than min_depth
  std::optional<Eigen::Vector2d> first;   // (r, z), mm: where the pair of lowest segment indices crosses
  std::pair<int, int> first_edges{-1, -1};  // the mesh edges of that pair
  std::vector<std::pair<int, int>> edge_pairs;  // the mesh edges of every crossing counted (lower index first)
  double max_depth = 0;                   // mm, of every crossing pair (the shallow ones included)
  int shallow = 0;                        // crossing pairs no deeper than min_depth (a contact's tolerated overlap)
};

// Every boundary edge (a, b, m) of the mesh is taken as kChordsPerEdge chords of its quadratic curve through
// a, m, b at `positions` (one per mesh node: the deformed (r, z)); chords that share an end are not compared.
// Eight chords keep the curve within 1/64 of an edge's sagitta, so that curves that touch (a contact at a
// tight fold) are not seen crossing where only their chords would (two chords per edge, the first version,
// crossed by a quarter of the sagitta). Exact predicates (CGAL), so
// the count does not depend on round-off, and the same input gives the same answer.
// The depth of a crossing pair is how far the chords' ends reach behind each other: for each chord the
// largest distance of an end on the body's side of the other chord's line, and of the two the lesser (chords
// that only touch, one's end on the other, reach nowhere behind it on one side). A contact solved by a
// penalty overlaps its surfaces by a tolerance (shallow crossings at the ends of the contact zone); a surface
// that passed through another reaches a good part of a chord behind it. Pairs no deeper than min_depth are counted as shallow, not as crossings;
// min_depth = 0 counts every pair that crosses or touches.
// only: per mesh edge, whether its chords take part (null: every edge's).
SurfaceCrossings surface_crossings(const Mesh& mesh, const std::vector<Eigen::Vector2d>& positions,
                                   double min_depth = 0, const std::vector<char>* only = nullptr);

}  // namespace diaphragm::mesh
