#pragma once
// Mesh morphing: the mesh of one profile moved onto another profile of the same structure, with the topology
// (elements, numbering, boundary edges and their tags) unchanged. A calibration's finite differences need it:
// a fresh mesh of a slightly different geometry may have other elements, and the objective then jumps by the
// discretisation error (of the order of the finite-difference change itself) instead of varying smoothly.
//
// Boundary nodes move along the profile edge they lie on (MeshResult::edge_source): a node at parameter s of
// the old edge (by length for segments, by angle, i.e. by arc length, for arcs) goes to the same s of the new
// edge, so edge ends go to edge ends and mid-side nodes of curved edges stay on the new arc. Interior corner
// nodes follow a discrete harmonic extension of the boundary displacement (the P1 Laplacian of the base
// mesh's corner triangles, Dirichlet data on the boundary: the classical mesh-motion operator, e.g. Jasak &
// Tukovic 2006), interior mid-side nodes stay at the midpoint of their (straight) edge, quadrilateral centres
// at the transfinite combination of their edge and corner nodes.
#include "mesh/geometry.hpp"
#include "mesh/mesher.hpp"

#include <optional>
#include <string>

namespace diaphragm::mesh {

struct MorphResult {
  std::optional<Mesh> mesh;  // empty when the morph cannot be done (then `why` says why)
  std::string why;
  double min_area_ratio = 1;  // smallest ratio of a corner triangle's area after / before
};

// The base mesh moved onto `target`. The target must have as many edges as base.profile, each of the same
// kind (segment or arc): otherwise, or when an element would invert (area ratio below min_area_ratio), the
// result is empty with the reason. Deterministic.
MorphResult morph_mesh(const MeshResult& base, const Profile& target, double min_area_ratio = 0.2);

}  // namespace diaphragm::mesh
