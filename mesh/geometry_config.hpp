#pragma once
// Geometry from a configuration file: the rolling diaphragm [rd], the corrugated diaphragm [cd] and custom
// cross-sections [[profile]], each with its mesh options ([mesh], overridden per geometry by [rd.mesh],
// [cd.mesh] or a profile's own `mesh` table). Shared by `diaphragm mesh` and `diaphragm characterise`: it
// reads and validates, it meshes nothing. The keys are listed in README.md ("Geometry") and, with their
// defaults, in examples/rd.toml, cd.toml and custom_profile.toml.
#include <optional>
#include <string>
#include <vector>

#include "common/config.hpp"
#include "common/error.hpp"
#include "mesh/corrugated_diaphragm.hpp"
#include "mesh/geometry.hpp"
#include "mesh/mesher.hpp"
#include "mesh/rigid.hpp"
#include "mesh/rolling_diaphragm.hpp"

namespace diaphragm::mesh {

struct GeometryConfig {
  std::string name;                     // "rd", "cd" or the profile's `name`: unique in the file, usable as a file stem
  std::string kind;                     // "rolling", "corrugated" or "custom"
  mesh::Profile profile;                // validated and normalized (counter-clockwise), mm
  std::vector<mesh::RigidPart> rigid;   // validated; the builders' parts for rd / cd
  mesh::MeshOptions mesh;               // validated
  std::vector<mesh::SizeLevel> levels;  // validated (scales > 0, strictly decreasing), names usable in file names
  // mm^2: the builder's formula for rd (pi/4 ((D + d)/2)^2) and cd (pi/12 (D^2 + D d + d^2)); for a custom
  // profile its `effective_area` key, 0 when not given (unknown).
  double nominal_effective_area_mm2 = 0;
  std::vector<mesh::FieldInfo> described;  // resolved geometry parameters, for reports and provenance
  // The builder's parameters, for the kind that has them.
  std::optional<mesh::RollingDiaphragm> rolling;
  std::optional<mesh::CorrugatedDiaphragm> corrugated;

  // Rethrow an InputError raised later from this geometry's parameters (e.g. generate_mesh's "size" when the
  // size would give millions of elements) as a ConfigError naming the file, the line and the full key: mesh
  // option keys ("size", "levels[2]") go to the mesh table that set them ([rd.mesh], else [mesh]), the rest
  // to the geometry's own table.
  [[noreturn]] void rethrow(const InputError& e) const;

  // Where the values came from (for rethrow); absent tables are empty.
  std::optional<ConfigTable> geometry_table, mesh_table, global_mesh_table;
};

// Reads [rd], [cd], every [[profile]] (in that order) and [mesh] from root, checking every key (unknown keys in
// these tables are errors) and validating each geometry, its rigid parts, mesh options and levels. Errors are
// ConfigError "FILE:LINE: key 'rd.wall_thickness': problem" (physics checks rethrown through
// ConfigTable::rethrow, so keys are full paths such as 'profile[0].segments[3].radius'). Throws ConfigError
// when the file defines no geometry. Does not call root.finish(): the caller owns the other tables.
std::vector<GeometryConfig> read_geometries(ConfigTable& root);

// Mesh a geometry's section with options (its own, or scaled to a level) in the options' family
// (mesh_section). A section the quadrilateral family cannot map is an InputError keyed "family" whose problem
// names the geometry; rethrow() places it in the file.
mesh::MeshResult mesh_geometry(const GeometryConfig& geometry, const mesh::MeshOptions& options);

// One line of mesh options and levels for provenance: "size=0.2mm min_elements_through_thickness=3 ...
// levels=1:1,2:0.7".
std::string describe_mesh(const mesh::MeshOptions& options, const std::vector<mesh::SizeLevel>& levels);

}  // namespace diaphragm::mesh
