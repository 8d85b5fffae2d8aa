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

struct SurfaceCrossings {
  int count = 0;                          // pairs of boundary segments that cross (or touch)
  std::optional<Eigen::Vector2d> first;   // (r, z), mm: where the pair of lowest segment indices crosses
};

// Every boundary edge (a, b, m) of the mesh is taken as its two chords a-m and m-b at `positions` (one per
// mesh node: the deformed (r, z)); pairs that share a node are not compared. Exact predicates (CGAL), so
// the count does not depend on round-off, and the same input gives the same answer.
SurfaceCrossings surface_crossings(const Mesh& mesh, const std::vector<Eigen::Vector2d>& positions);

}  // namespace diaphragm::mesh
