#pragma once
// Mesh quality and integral checks for meshes of axisymmetric sections (6-node triangles, 9-node
// quadrilaterals or both).
#include <array>
#include <string>
#include <vector>

#include "mesh/mesh.hpp"

namespace diaphragm::mesh {

struct QualityReport {
  int nodes = 0;
  int triangles = 0;       // domain elements: triangles
  int quadrilaterals = 0;  //   and quadrilaterals
  int boundary_edges = 0;  // boundary elements
  int domain_elements() const { return triangles + quadrilaterals; }
  // Of the straight-sided corner polygons:
  double min_angle = 0.0, max_angle = 0.0;  // degrees
  // Triangles: longest edge / (2 sqrt(3) inradius), 1 = equilateral; quadrilaterals: the longer over the
  // shorter of the lines joining opposite edge midpoints, 1 = square.
  double max_aspect_ratio = 0.0, mean_aspect_ratio = 0.0;
  double min_area = 0.0;                                   // smallest element, mm^2
  double min_edge = 0.0, max_edge = 0.0;                   // mm
  // Of the quadratic map: min over elements of (min det J / max det J) at the corners, mid-sides and centroid;
  // <= 0 means an inverted (or degenerate) element, counted in `inverted`.
  double min_jacobian_ratio = 0.0;
  int inverted = 0;
  // Elements through the thickness, along the inward normal from the middle of (up to 400) boundary edges to
  // the opposite boundary; the ray's length is the local thickness T.
  //   through_thickness_min     fewest elements a ray crosses (all rays)
  //   thickness_at_min          T of that ray, mm
  //   min_thickness             smallest T, mm
  //   through_thickness_median  median elements crossed over the thin-wall rays (T <= 1.5 min_thickness)
  //   layers_min                min over the thin-wall rays of T / mean longest edge of the crossed
  //                             elements: comparable with MeshOptions::min_elements_through_thickness
  int through_thickness_min = 0;
  double thickness_at_min = 0.0, min_thickness = 0.0;
  double through_thickness_median = 0.0;
  double layers_min = 0.0;
  // Integrals with the quadratic geometry: area (mm^2), volume of revolution 2 pi int r dA (mm^3).
  double area = 0.0, volume = 0.0;
  std::vector<double> tag_lengths;  // mm, per Mesh::tag_names
  std::vector<std::string> tag_names;
};

// Needs a mesh whose boundary edges close around the domain (as generate_mesh makes).
QualityReport assess_quality(const Mesh& mesh);
std::string format_quality(const QualityReport& q);

// min det J / max det J of the quadratic map of one triangle, sampled at corners, mid-sides and centroid
// (1 for a straight-sided triangle with mid-side nodes at the midpoints; <= 0 when inverted).
double jacobian_ratio(const Mesh& mesh, const std::array<int, 6>& triangle);
// The same for a 9-node quadrilateral, sampled at its nine nodes (1 for a parallelogram with its nodes at
// the affine positions).
double jacobian_ratio(const Mesh& mesh, const std::array<int, 9>& quadrilateral);

// Integrals over the quadratic (isoparametric) geometry, exact for it: Gauss rules of degree 5 on triangles,
// 3 x 3 Gauss-Legendre on quadrilaterals (degree 5 per coordinate).
double mesh_area(const Mesh& mesh);
double mesh_volume(const Mesh& mesh);  // 2 pi int r dA
// Total length of the boundary edges carrying tag index `tag` (curved edges by 8-point Gauss-Legendre).
double mesh_tag_length(const Mesh& mesh, int tag);

}  // namespace diaphragm::mesh
