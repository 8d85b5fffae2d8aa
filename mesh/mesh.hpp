#pragma once
// The finite-element mesh of an axisymmetric cross-section, shared by the mesher and the solver.
// Coordinates are reference (undeformed) positions (R, Z) in mm; R >= 0 is the radial coordinate and the
// symmetry axis is R = 0.
#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace diaphragm::mesh {

// The shape of a mesh's domain elements (its family).
enum class CellShape {
  triangle,       // 6-node quadratic triangles
  quadrilateral,  // 9-node biquadratic quadrilaterals
};
inline std::string_view cell_shape_name(CellShape s) {
  return s == CellShape::quadrilateral ? "quadrilateral" : "triangle";
}
// "triangle" or "quadrilateral"; false for another name.
inline bool cell_shape_from_name(std::string_view name, CellShape& out) {
  if (name == "triangle") return out = CellShape::triangle, true;
  if (name == "quadrilateral") return out = CellShape::quadrilateral, true;
  return false;
}

// A boundary edge of a quadratic element: end nodes a, b and the mid-side node m, oriented so that the
// domain lies to the left when going from a to b (counter-clockwise around the domain). `tags` is a bit set
// over Mesh::tag_names, so an edge may carry several roles (e.g. wetted and contact).
struct BoundaryEdge {
  std::array<int, 3> nodes{};  // a, b, m
  std::uint32_t tags = 0;
};

struct Mesh {
  std::vector<Eigen::Vector2d> nodes;  // (R, Z) in mm
  // 6-node triangles: corners 0, 1, 2 counter-clockwise, mid-side nodes 3 (0-1), 4 (1-2), 5 (2-0).
  // Mid-side nodes of boundary edges lie on the true (possibly curved) boundary.
  std::vector<std::array<int, 6>> triangles;
  // 9-node quadrilaterals (Lagrange, biquadratic): corners 0-3 counter-clockwise, mid-side nodes 4 (0-1),
  // 5 (1-2), 6 (2-3), 7 (3-0), centre 8 (VTK_BIQUADRATIC_QUAD's order). A mesh may hold both kinds; the solver
  // takes one kind per mesh.
  std::vector<std::array<int, 9>> quads;
  std::vector<BoundaryEdge> edges;
  std::vector<std::string> tag_names;  // at most 32

  // Index of a tag, or -1 when the mesh has no such tag.
  int tag_index(std::string_view name) const {
    for (std::size_t i = 0; i < tag_names.size(); ++i)
      if (tag_names[i] == name) return static_cast<int>(i);
    return -1;
  }
  // Index of a tag, adding it when new.
  int add_tag(std::string_view name) {
    int i = tag_index(name);
    if (i >= 0) return i;
    tag_names.emplace_back(name);
    return static_cast<int>(tag_names.size()) - 1;
  }
  bool edge_has(const BoundaryEdge& e, int tag) const { return tag >= 0 && (e.tags >> tag) & 1u; }
  // Domain elements of both kinds.
  std::size_t element_count() const { return triangles.size() + quads.size(); }
  // The family of a mesh of one kind (triangles when it has none).
  CellShape shape() const {
    return triangles.empty() && !quads.empty() ? CellShape::quadrilateral : CellShape::triangle;
  }
  // True for nodes that are a corner of some element (these carry the linear pressure field).
  std::vector<bool> vertex_flags() const {
    std::vector<bool> v(nodes.size(), false);
    for (const auto& t : triangles)
      for (int k = 0; k < 3; ++k) v[t[k]] = true;
    for (const auto& q : quads)
      for (int k = 0; k < 4; ++k) v[q[k]] = true;
    return v;
  }
};

}  // namespace diaphragm::mesh
