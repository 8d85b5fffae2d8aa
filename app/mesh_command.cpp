#include "app/mesh_command.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "app/command.hpp"
#include "mesh/geometry_config.hpp"
#include "calib/case_config.hpp"
#include "common/output_folder.hpp"
#include "common/provenance.hpp"
#include "app/progress.hpp"
#include "fem/solver_config.hpp"
#include "materials/library.hpp"
#include "common/atomic_file.hpp"
#include "common/config.hpp"
#include "mesh/mesh_io.hpp"
#include "mesh/mesher.hpp"
#include "mesh/quality.hpp"

namespace diaphragm::app {

using mesh::GeometryConfig;
using mesh::describe_mesh;
using mesh::read_geometries;

namespace {

struct Row {
  const GeometryConfig* geometry;
  mesh::SizeLevel level;
  double element_size;
  mesh::QualityReport quality;
};

std::string title(const GeometryConfig& g) {
  if (g.kind == "rolling") return "rolling diaphragm";
  if (g.kind == "corrugated") return "corrugated diaphragm";
  return "profile " + g.name;
}

std::string level_list(const GeometryConfig& g) {
  std::string s;
  for (std::size_t i = 0; i < g.levels.size(); ++i) s += (i ? ", " : "") + g.levels[i].name;
  return s;
}

// The levels to mesh for one geometry.
std::vector<mesh::SizeLevel> chosen_levels(const GeometryConfig& g, const MeshArgs& args) {
  if (args.all_levels) return g.levels;
  if (args.level.empty()) return {g.levels.front()};
  for (const auto& l : g.levels)
    if (l.name == args.level) return {l};
  throw ConfigError("--level " + args.level + ": geometry '" + g.name +
                    "' has no such level (its levels: " + level_list(g) + ")");
}

std::string table(const std::vector<Row>& rows) {
  std::size_t w = 8;
  for (const Row& r : rows) w = std::max(w, r.geometry->name.size());
  std::ostringstream o;
  char b[400];
  std::snprintf(b, sizeof b, "%-*s  %-10s  %-5s  %6s  %8s  %8s  %8s  %7s  %7s  %7s  %7s  %9s  %8s\n", int(w),
                "geometry", "kind", "level", "scale", "size", "elements", "boundary", "nodes", "min ang", "max ang",
                "max AR", "through", "layers");
  o << b;
  std::snprintf(b, sizeof b, "%-*s  %-10s  %-5s  %6s  %8s  %8s  %8s  %7s  %7s  %7s  %7s  %9s  %8s\n", int(w), "", "",
                "", "", "(mm)", "(tri)", "(edges)", "", "(deg)", "(deg)", "", "(min tri)", "(min)");
  o << b;
  for (const Row& r : rows) {
    const auto& q = r.quality;
    std::snprintf(b, sizeof b, "%-*s  %-10s  %-5s  %6.3g  %8.4g  %8d  %8d  %7d  %7.2f  %7.2f  %7.3f  %9d  %8.2f\n",
                  int(w), r.geometry->name.c_str(), r.geometry->kind.c_str(), r.level.name.c_str(), r.level.scale,
                  r.element_size, q.domain_elements(), q.boundary_edges, q.nodes, q.min_angle, q.max_angle,
                  q.max_aspect_ratio, q.through_thickness_min, q.layers_min);
    o << b;
  }
  o << "through: fewest triangles a ray through the wall crosses; layers: thinnest wall / element size there "
       "(compare min_elements_through_thickness)\n";
  return o.str();
}

std::string csv(const std::vector<Row>& rows) {
  std::ostringstream o;
  o << "geometry,kind,level,scale,element_size_mm,domain_elements,boundary_elements,nodes,min_angle_deg,"
       "max_angle_deg,max_aspect_ratio,mean_aspect_ratio,min_jacobian_ratio,elements_through_thickness_min,"
       "elements_through_thickness_median,layers_through_thickness_min,min_thickness_mm,min_edge_mm,max_edge_mm,"
       "area_mm2,volume_mm3,nominal_effective_area_mm2\n";
  for (const Row& r : rows) {
    const auto& q = r.quality;
    char b[1024];
    std::snprintf(
        b, sizeof b,
        "%s,%s,%s,%.6g,%.9g,%d,%d,%d,%.6f,%.6f,%.6f,%.6f,%.6f,%d,%.6g,%.6f,%.9g,%.9g,%.9g,%.12g,%.12g,%.12g\n",
        r.geometry->name.c_str(), r.geometry->kind.c_str(), r.level.name.c_str(), r.level.scale, r.element_size,
        q.domain_elements(), q.boundary_edges, q.nodes, q.min_angle, q.max_angle, q.max_aspect_ratio,
        q.mean_aspect_ratio, q.min_jacobian_ratio, q.through_thickness_min, q.through_thickness_median, q.layers_min,
        q.min_thickness, q.min_edge, q.max_edge, q.area, q.volume, r.geometry->nominal_effective_area_mm2);
    o << b;
  }
  return o.str();
}

}  // namespace

std::vector<GeometryConfig> read_mesh_config(ConfigTable& root) {
  calib::check_case_tables(root);
  std::vector<GeometryConfig> geometries = read_geometries(root);
  // The same file may hold [material] and [solver] for `diaphragm characterise`: checked here, not used; the
  // characterisation's other tables are left to it (calib::case_tables() lists what a file may hold).
  if (root.has("material")) materials::read_material(root);
  if (root.has("solver")) fem::read_solver(root);
  for (const std::string& t : calib::case_tables())
    if (root.has(t) && t != "profile") (void)root.subtable(t);
  root.finish();
  return geometries;
}

int mesh_command(const MeshArgs& args) {
  const std::vector<Override> overrides = overrides_of(args.set);
  ConfigTable root = ConfigTable::parse_file(args.config, overrides);
  const std::vector<GeometryConfig> geometries = read_mesh_config(root);

  std::vector<std::vector<mesh::SizeLevel>> levels;
  for (const GeometryConfig& g : geometries) levels.push_back(chosen_levels(g, args));

  const Progress progress(args.quiet);
  OutputFolder out(args.out);
  std::vector<Row> rows;
  for (std::size_t k = 0; k < geometries.size(); ++k) {
    const GeometryConfig& g = geometries[k];
    for (const mesh::SizeLevel& level : levels[k]) {
      mesh::MeshOptions o = g.mesh;
      o.level_scale *= level.scale;
      mesh::MeshResult r;
      try {
        r = mesh::mesh_geometry(g, o);
      } catch (const InputError& e) {
        g.rethrow(e);
      }
      const mesh::QualityReport q = mesh::assess_quality(r.mesh);
      const std::string stem = g.name + "_" + level.name;
      mesh::PictureOptions picture;
      char t[256];
      std::snprintf(t, sizeof t, "%s, level %s: h = %.3g mm, %d elements, %d nodes", title(g).c_str(),
                    level.name.c_str(), r.element_size, q.domain_elements(), q.nodes);
      picture.title = t;
      mesh::write_mesh_outputs(out.dir(), stem, r.mesh, q, g.rigid, picture);
      progress.say("mesh " + g.name + " level " + level.name + ": " + std::to_string(q.domain_elements()) +
                   " elements, " + std::to_string(q.nodes) + " nodes: " + stem + ".vtu, .svg, .png, _quality.txt");
      rows.push_back({&g, level, r.element_size, q});
    }
  }

  const std::string summary = table(rows);
  std::fputs(summary.c_str(), stdout);

  Provenance prov = make_provenance(root);
  prov.note("mesher", "CGAL constrained Delaunay refinement, 6-node triangles (mesh/mesher.hpp)");
  if (std::any_of(geometries.begin(), geometries.end(),
                  [](const GeometryConfig& g) { return g.mesh.family == mesh::CellShape::quadrilateral; }))
    prov.note("mesher quadrilateral",
              "mapped mesh of the section's strip, 9-node quadrilaterals (mesh/mapped_mesher.hpp)");
  for (const GeometryConfig& g : geometries) prov.note("mesh " + g.name, g.kind + ": " + describe_mesh(g.mesh, g.levels));
  write_text_atomically(out.path("mesh_summary.csv"), csv(rows));
  write_text_atomically(out.path("mesh_summary.txt"), prov.text_header() + summary);
  write_text_atomically(out.path("provenance.json"), prov.to_json().dump(2) + "\n");
  out.commit();
  progress.say("wrote " + args.out + ": the meshes, mesh_summary.csv, mesh_summary.txt, provenance.json");
  return 0;
}

Command add_mesh_command(CLI::App& app) {
  auto args = std::make_shared<MeshArgs>();
  Command c;
  c.sub = app.add_subcommand("mesh",
                             "Mesh the geometries of a file ([rd], [cd], [[profile]]) and write VTU, "
                             "pictures and quality reports");
  c.sub->add_option("config", args->config, "TOML file with [rd], [cd], [[profile]] and [mesh]")
      ->required()
      ->check(CLI::ExistingFile);
  c.sub->add_option("--out", args->out, "directory for the meshes, pictures and mesh_summary.csv")->required();
  auto* level = c.sub->add_option("--level", args->level, "mesh only this size level (default: the first)");
  auto* all = c.sub->add_flag("--all-levels", args->all_levels, "mesh every size level");
  level->excludes(all);
  add_set_option(c.sub, args->set);
  add_quiet_flag(c.sub, args->quiet);
  c.run = [args] { return mesh_command(*args); };
  return c;
}

}  // namespace diaphragm::app
