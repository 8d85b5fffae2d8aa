#pragma once
// Unstructured quadratic-triangle meshes of a Profile with CGAL's 2D Delaunay mesher (constrained Delaunay
// triangulation, Ruppert/Shewchuk refinement with size and angle criteria). CGAL stays inside mesher.cpp.
//
// Sizing: the target edge length is h = level_scale * min(size, thickness / min_elements_through_thickness);
// every profile edge is first divided into pieces no longer than h (arcs also into pieces turning at most
// curvature_angle, which refines where curvature is high) and these pieces are the constraints; the mesher
// then bounds every triangle's longest edge by h and its smallest angle by min_angle, grading away from fine
// boundary pieces. Boundary points the mesher adds on arcs are moved radially onto the true arc.
//
// Deterministic: fixed insertion order, no random numbers, no time limits; nodes and triangles are numbered
// canonically (see generate_mesh), so the same profile and options give the same mesh node for node.
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "mesh/geometry.hpp"
#include "mesh/mesh.hpp"
#include "mesh/quality.hpp"

namespace diaphragm::mesh {

enum class Smoothing {
  none,
  // Optimal Delaunay triangulation smoothing (Chen & Xu 2004): each interior vertex moves to the area-weighted
  // mean of the circumcentres of its triangles, then the triangulation is rebuilt; boundary points stay. Our
  // own rather than CGAL's lloyd_optimize_mesh_2, whose results differ in the last bits between calls in one
  // process (it orders its work by pointer value), which would break determinism.
  odt,
};

struct MeshOptions {
  double size = 0.2;                       // mm, target (maximum) element edge length, > 0
  int min_elements_through_thickness = 3;  // caps size at thickness / n; 0 = no cap
  double thickness = 0.0;                  // mm, wall thickness for that cap; 0 = estimate_thickness(profile)
  double curvature_angle = 15.0;           // degrees an edge may turn along an arc, in [0, 90); 0 = no limit
                                           // beyond the 45 degrees always applied
  double min_angle = 20.7;                 // degrees, smallest triangle angle; CGAL guarantees termination up
                                           // to about 20.7 and usually succeeds up to 30
  Smoothing smoothing = Smoothing::none;
  int smoothing_iterations = 5;  // smoothing passes, >= 1 when smoothing
  double level_scale = 1.0;      // multiplies every length above (grid studies), > 0
  // The element family: 6-node triangles (this mesher) or 9-node quadrilaterals of a mapped mesh of the
  // section's strip (mapped_mesher.hpp; min_angle and smoothing do not apply there).
  CellShape family = CellShape::triangle;

  // Throws InputError keyed by the field name ("size", "min_angle", ...).
  void validate() const;
  std::vector<FieldInfo> describe() const;
};
std::string_view smoothing_name(Smoothing s);  // "none", "odt"
std::optional<Smoothing> smoothing_from_name(std::string_view name);

struct MeshResult {
  Mesh mesh;
  // Nodes 0 .. vertex_count - 1 are the triangle corners (sorted by r, then z); mid-side nodes follow.
  int vertex_count = 0;
  Profile profile;               // the normalized profile that was meshed
  std::vector<int> edge_source;  // per mesh.edges[i]: index of the profile edge it lies on
  double element_size = 0.0;     // the size bound h used, mm
  double thickness = 0.0;        // thickness used for the cap, mm (0 when unknown)
};

// The element size bound both families use: size, capped by thickness / min_elements_through_thickness,
// times level_scale (mm). thickness is the wall thickness in use (options.thickness or the estimate).
double element_size(const MeshOptions& options, double thickness);

// Mesh a profile. The mesh has the six roles as tags in Role order (kRoleNames), 6-node counter-clockwise
// triangles with straight interior edges, mid-side nodes of boundary edges on the true arcs, and boundary
// edges ordered along the profile starting at its first edge, each with the domain on its left and the tags
// of the profile edge it lies on. Throws InputError for an invalid profile or options, std::runtime_error if
// meshing produces an inverted element.
MeshResult generate_mesh(const Profile& profile, const MeshOptions& options);

// Mesh a profile with the options' family: generate_mesh for triangles, mapped_mesh (mapped_mesher.hpp) for
// quadrilaterals. Throws as they do.
MeshResult mesh_section(const Profile& profile, const MeshOptions& options);

// Named size levels for grid studies: each scales MeshOptions::level_scale.
struct SizeLevel {
  std::string name;
  double scale = 1.0;
};
std::vector<SizeLevel> default_levels();  // "1": 1.0, "2": 0.7, "3": 0.5, "4": 0.3
// Throws InputError keyed "levels[i]" unless every scale is > 0 and the scales strictly decrease.
void validate_levels(const std::vector<SizeLevel>& levels);

struct LevelSummary {
  SizeLevel level;
  double element_size = 0.0;  // mm
  int domain_elements = 0;    // triangles or quadrilaterals
  int boundary_elements = 0;  // boundary edges
  int nodes = 0;
  QualityReport quality;
};
// Mesh at every level (options.level_scale multiplied by each level's scale).
std::vector<LevelSummary> mesh_levels(const Profile& profile, const MeshOptions& options,
                                      const std::vector<SizeLevel>& levels);
std::string format_levels(const std::vector<LevelSummary>& levels);

}  // namespace diaphragm::mesh
