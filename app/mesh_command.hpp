#pragma once
// diaphragm mesh CONFIG.toml --out DIR [--level NAME | --all-levels] [--quiet]: mesh every geometry of the file
// ([rd], [cd], [[profile]]) at one or all of its size levels and write, per geometry and level, NAME_LEVEL.vtu
// (triangles and tagged boundary edges), NAME_LEVEL.svg / .png (tags coloured, rigid parts drawn) and
// NAME_LEVEL_quality.txt, plus mesh_summary.csv and mesh_summary.txt over all of them.
#include "common/config.hpp"
#include "mesh/geometry_config.hpp"

#include <string>
#include <vector>

namespace diaphragm::app {

struct MeshArgs {
  std::string config;
  std::string out;
  std::string level;        // empty: the first level of each geometry (unless all_levels)
  bool all_levels = false;  // every level
  std::vector<std::string> set;  // --set KEY=VALUE overrides, in order
  bool quiet = false;
};

// Returns the exit code (0); throws ConfigError / InputError for bad input (exit 2), std::runtime_error when
// meshing or writing fails (exit 1).
int mesh_command(const MeshArgs& args);

// Reads a mesh file as the command does: its geometries, and the [material] and [solver] it may hold.
std::vector<mesh::GeometryConfig> read_mesh_config(ConfigTable& root);

}  // namespace diaphragm::app
