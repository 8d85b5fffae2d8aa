#pragma once
// A characterisation case from a configuration: the geometries ([rd], [cd], [[profile]], meshed by
// mesh_case with [mesh] and their own mesh tables), [material], [solver], [contact], one
// [characterise.<name>] table per diaphragm, the amplifier pair ([amplifier], [coefficients],
// [dynamic_model]) and the published values to compare with ([reference]). Every key is declared where it
// is read, with default, range and description; an unknown key or table is an error naming it. Errors are
// ConfigError "FILE:LINE: key 'a.b': problem", or "--set a.b=v: key 'a.b': problem" for a value an override
// set.
//
// This is the named-parameter mechanism: a study or an optimiser varies a dotted key by handing
// build_case the base file and a list of overrides, exactly as `--set` does on the command line.
#include "calib/case.hpp"
#include "common/config.hpp"
#include "mesh/geometry_config.hpp"

#include <string>
#include <string_view>
#include <vector>

namespace diaphragm::calib {

// The top-level tables a characterisation file may hold (a file for `diaphragm mesh` may hold them too).
const std::vector<std::string>& case_tables();
// ConfigError naming the first top-level key of root that is not one of case_tables(): called before
// anything else is read, so that a misspelt geometry ([rdd]) is named rather than reported as "no geometry".
void check_case_tables(const ConfigTable& root);

// Reads every table of root into a case and calls root.finish(). The case is described, not meshed: each
// diaphragm's setup has no mesh until mesh_case (or mesh_diaphragm) makes it. The provenance (input,
// overrides, resolved configuration, case hash, solver and material notes) is filled.
Case read_case(ConfigTable& root);

// Parse the file, apply the overrides in order, read the case: the one call a command, a study or an
// optimiser makes to turn (base configuration, named values) into a described case.
Case build_case(const std::string& config_path, const std::vector<Override>& overrides = {});
Case build_case_from_text(std::string_view text, const std::string& source_name,
                          const std::vector<Override>& overrides = {});

// Meshes a described diaphragm's section with its mesh options (mesh::mesh_geometry; fills setup.mesh and
// meshing.profile, meshing.edge_source) and checks that the mesh can be clamped and driven. A mesh the
// options or the section do not allow is a ConfigError naming the key in the file, as read_case's are.
void mesh_diaphragm(DiaphragmCase& d);
// Meshes every diaphragm that has no mesh yet (one given a mesh otherwise, e.g. morphed, keeps it) and notes
// each mesh in the provenance ("mesh rd": its element and node counts and options): the step between
// reading a case and characterising it.
void mesh_case(Case& c);

// The hash a [reference.NAME] design_hash names: of the geometry's described dimensions and the material's
// constants ("fnv1a64:<16 hex>"). The report prints each diaphragm's, so a reference can be bound to it.
std::string design_hash(const mesh::GeometryConfig& g, const materials::RubberSpec& material);

}  // namespace diaphragm::calib
