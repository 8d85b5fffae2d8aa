#pragma once
// Mapped (structured) meshes of 9-node quadrilaterals for sections that are strips: a wall running from one
// straight end to another, its two sides made of as many lines and circular arcs (the rolling and the
// corrugated diaphragm: crown, walls, bends and flange; the membrane, its waves and its rim), of constant or
// smoothly varying thickness. The mesh is the strip's mid-surface path times through-thickness layers.
//
// The strip: two straight profile edges are its ends (caps); the chains between them are its sides. Each side
// is split into curves (runs of collinear segments or of arcs on one circle), which pair up in order with the
// other side's; within a pair the sides correspond by arc-length fraction s (for concentric arcs and parallel
// lines the transverse lines are then the normals of the mid-surface) and every node is placed on the
// straight transverse line between the two sides' points at its s: on the true curves at the sides (mid-side
// nodes included), linearly through the thickness. Every profile vertex of either side starts a column, so
// every boundary element lies on one profile edge and carries its tags. Of the candidate pairs of ends whose
// sides have as many curves, the one with the shortest ends is the strip (the ends of a thin wall are its
// thickness). Sharp corners come out mitred (the transverse line from the inner to the outer corner).
//
// Sizing follows the triangles' (mesher.hpp) so that the same level gives elements of the same size: h =
// level_scale * min(size, thickness / min_elements_through_thickness); ceil(T / h) layers through the
// thickest transverse line T; along the strip each piece gets ceil(L / h) elements on the longer side, arcs
// also enough that one element turns at most curvature_angle (radius times level_scale) and 45 degrees.
// min_angle and smoothing do not apply. Deterministic, nodes numbered corners first along the strip.
#include "mesh/geometry.hpp"
#include "mesh/mesh.hpp"
#include "mesh/mesher.hpp"

#include <cstddef>
#include <optional>

namespace diaphragm::mesh {

// Where a profile's strip is: its two ends (indices into the normalized profile's edges) and how many curves
// each side has.
struct StripLayout {
  std::size_t start_cap = 0, end_cap = 0;
  int curves = 0;
};
// The strip of a normalized profile, or nothing when it has none.
std::optional<StripLayout> find_strip(const Profile& normalized_profile);

// Mesh a strip section (options.family is not consulted). The mesh has the six roles as tags in Role order,
// counter-clockwise quadrilaterals and boundary edges ordered along the profile from its first edge, as
// generate_mesh's. Throws InputError keyed "family" when the section is not a strip or its map folds an
// element, "size" when it would give millions of elements, and as generate_mesh for invalid options.
MeshResult mapped_mesh(const Profile& profile, const MeshOptions& options);

}  // namespace diaphragm::mesh
