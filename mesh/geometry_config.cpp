#include "mesh/geometry_config.hpp"

#include "mesh/dxf.hpp"
#include "common/format.hpp"

#include <algorithm>
#include <climits>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

namespace diaphragm::mesh {

namespace {

namespace fs = std::filesystem;

using mesh::Vec2;


// Keys of a mesh table (MeshOptions field names plus the levels).
const std::vector<std::string> kMeshKeys{
    "size",      "min_elements_through_thickness", "thickness",   "curvature_angle", "min_angle",
    "smoothing", "smoothing_iterations",           "level_scale", "levels",          "level_names",
    "family"};

bool is_mesh_key(const std::string& key) {
  const std::string base = key.substr(0, key.find_first_of(".["));
  return std::find(kMeshKeys.begin(), kMeshKeys.end(), base) != kMeshKeys.end();
}

// Names become file names (NAME_LEVEL.vtu): letters, digits, '_', '-', '.', not starting with '.'.
bool is_stem(const std::string& s) {
  if (s.empty() || s.size() > 64 || s[0] == '.') return false;
  return std::all_of(s.begin(), s.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-' ||
           c == '.';
  });
}

int get_int32(ConfigTable& t, std::string_view key, int def, std::string_view doc) {
  return static_cast<int>(t.get_int(key, def, doc, Range::closed(INT_MIN, INT_MAX)));
}

struct MeshSettings {
  mesh::MeshOptions options;
  std::vector<mesh::SizeLevel> levels = mesh::default_levels();
  std::optional<ConfigTable> table;  // the table they were read from, when any
};

// A mesh table over inherited settings. Validation is the caller's (it knows which table to blame).
MeshSettings read_mesh_table(ConfigTable& t, const MeshSettings& inherited) {
  MeshSettings s = inherited;
  s.table = t;
  mesh::MeshOptions& o = s.options;
  o.size = t.get_number("size", o.size, "target (maximum) element edge length, mm");
  o.min_elements_through_thickness = get_int32(t, "min_elements_through_thickness", o.min_elements_through_thickness,
                                               "caps size at thickness / n (0 = no cap)");
  o.thickness = t.get_number("thickness", o.thickness, "wall thickness for that cap, mm (0 = estimated)");
  o.curvature_angle = t.get_number("curvature_angle", o.curvature_angle,
                                   "largest turn of one boundary edge along an arc, degrees (0 = 45)");
  o.min_angle = t.get_number("min_angle", o.min_angle, "smallest triangle angle, degrees");
  const std::string sm =
      t.get_string("smoothing", std::string(mesh::smoothing_name(o.smoothing)), "none or odt", {"none", "odt"});
  o.smoothing = *mesh::smoothing_from_name(sm);
  o.smoothing_iterations = get_int32(t, "smoothing_iterations", o.smoothing_iterations, "smoothing passes");
  o.level_scale = t.get_number("level_scale", o.level_scale, "multiplies every length (grid studies)");
  const std::string family = t.get_string("family", std::string(mesh::cell_shape_name(o.family)),
                                          "element family: triangle (CGAL) or quadrilateral (mapped mesh of the "
                                          "section's strip)",
                                          {"triangle", "quadrilateral"});
  mesh::cell_shape_from_name(family, o.family);

  if (t.has("levels")) {
    const std::vector<double> scales = t.get_numbers("levels", {}, "size level scale factors, coarse to fine");
    s.levels.clear();
    for (std::size_t i = 0; i < scales.size(); ++i) s.levels.push_back({std::to_string(i + 1), scales[i]});
  }
  if (t.has("level_names")) {
    const std::vector<std::string> names = t.get_strings("level_names", {}, "names of the levels (file names)");
    if (names.size() != s.levels.size())
      t.fail("level_names",
             "gives " + std::to_string(names.size()) + " names for " + std::to_string(s.levels.size()) + " levels");
    std::set<std::string> seen;
    for (std::size_t i = 0; i < names.size(); ++i) {
      if (!is_stem(names[i]))
        t.fail("level_names", "'" + names[i] + "' is not a usable name (letters, digits, '_', '-', '.')");
      if (!seen.insert(names[i]).second) t.fail("level_names", "'" + names[i] + "' appears twice");
      s.levels[i].name = names[i];
    }
  }
  t.finish();
  return s;
}

void validate_mesh(const MeshSettings& s) {
  s.options.validate();
  mesh::validate_levels(s.levels);
}

// The geometry's mesh settings: [mesh] overridden by the geometry's own mesh table.
void read_geometry_mesh(ConfigTable& geometry, const MeshSettings& global, GeometryConfig& g) {
  g.global_mesh_table = global.table;
  MeshSettings s = global;
  if (auto m = geometry.subtable("mesh")) {
    s = read_mesh_table(*m, global);
    g.mesh_table = *m;
  }
  g.mesh = s.options;
  g.levels = s.levels;
  try {
    validate_mesh(s);
  } catch (const InputError& e) {
    g.rethrow(e);
  }
}

std::string role_choices() {
  std::string s;
  for (std::size_t i = 0; i < mesh::kRoleNames.size(); ++i) s += (i ? ", " : "") + std::string(mesh::kRoleNames[i]);
  return s;
}

// One edge: {start = [r, z], end = [r, z], radius = 0.0, centre = [r, z], large_arc = false, tags = [...]}.
// `start` may be left out after the first edge (it continues from the previous end). Rigid parts have no tags.
mesh::Edge read_edge(ConfigTable& s, const std::optional<Vec2>& previous_end, bool tagged) {
  mesh::Edge e;
  const char* point_doc = "[r, z], mm";
  if (previous_end) {
    const auto p = s.optional_pair("start", point_doc);
    e.start = p ? Vec2((*p)[0], (*p)[1]) : *previous_end;
  } else {
    const auto p = s.require_pair("start", point_doc);
    e.start = Vec2(p[0], p[1]);
  }
  const auto q = s.require_pair("end", point_doc);
  e.end = Vec2(q[0], q[1]);
  e.radius = s.get_number("radius", 0.0, "arc radius, mm: > 0 counter-clockwise, < 0 clockwise, 0 straight");
  if (const auto c = s.optional_pair("centre", point_doc)) e.centre = Vec2((*c)[0], (*c)[1]);
  e.large_arc = s.get_bool("large_arc", false, "without a centre: the arc spans more than a half circle");
  if (tagged) {
    for (const std::string& name : s.get_strings("tags", {}, "boundary roles of the edge")) {
      const auto role = mesh::role_from_name(name);
      if (!role) s.fail("tags", "'" + name + "' is not a boundary role; use " + role_choices());
      e.tags |= mesh::bit(*role);
    }
  }
  s.finish();
  return e;
}

std::vector<mesh::Edge> read_edges(ConfigTable& t, bool tagged) {
  if (!t.has("segments")) t.fail("segments", "missing (the edges, an array of tables)");
  std::vector<ConfigTable> segs = t.array_of_tables("segments");
  std::vector<mesh::Edge> edges;
  for (ConfigTable& s : segs) {
    std::optional<Vec2> prev;
    if (!edges.empty()) prev = edges.back().end;
    edges.push_back(read_edge(s, prev, tagged));
  }
  return edges;
}

// [[profile]] dxf = "section.dxf" (relative to the configuration), layer, units, spline_tolerance,
// [profile.tags_by_layer] LAYER = ["wetted", ...], [profile.tags_by_colour] "1" = [...] (mesh/dxf.hpp).
mesh::Profile read_dxf_profile(ConfigTable& t) {
  const std::string rel = t.require_string("dxf", "an ASCII DXF of the cross-section, relative to this file");
  const fs::path file = fs::path(t.file()).parent_path() / rel;
  std::ifstream in(file, std::ios::binary);
  if (!in) t.fail("dxf", "cannot read " + file.string());
  const double tol = t.get_number("spline_tolerance", 1e-3, "chord error of a flattened SPLINE (mm)", Range::positive());
  const mesh::DxfDrawing d = mesh::read_dxf(in, file.string(), tol);
  mesh::DxfProfileOptions o;
  o.layer = t.get_string("layer", "", "read only this layer (default: every entity)");
  if (!o.layer.empty()) {
    std::set<std::string> layers;
    for (const auto& e : d.edges) layers.insert(e.layer);
    if (!layers.count(o.layer)) {
      std::string list;
      for (const auto& l : layers) list += (list.empty() ? "" : ", ") + l;
      t.fail("layer", "'" + o.layer + "' holds no LINE, ARC, LWPOLYLINE or SPLINE in " + file.string() +
                          " (its layers: " + list + ")");
    }
  }
  const std::string drawn = d.insunits == 1 ? "inch" : d.insunits == 5 ? "cm" : d.insunits == 6 ? "m" : "mm";
  const std::string units = t.get_string("units", drawn, "the drawing's length unit (default: its $INSUNITS, else mm)",
                                         {"mm", "cm", "m", "inch"});
  o.scale = units == "inch" ? 25.4 : units == "cm" ? 10 : units == "m" ? 1000 : 1;
  auto roles = [&](ConfigTable& m, const std::string& key) {
    mesh::RoleSet set = 0;
    for (const std::string& name : m.get_strings(key, {}, "boundary roles")) {
      const auto role = mesh::role_from_name(name);
      if (!role) m.fail(key, "'" + name + "' is not a boundary role; use " + role_choices());
      set |= mesh::bit(*role);
    }
    return set;
  };
  if (auto m = t.subtable("tags_by_layer")) {
    for (const std::string& k : m->keys()) o.tags_by_layer[k] = roles(*m, k);
    m->finish();
  }
  if (auto m = t.subtable("tags_by_colour")) {
    for (const std::string& k : m->keys()) {
      char* end = nullptr;
      const long c = std::strtol(k.c_str(), &end, 10);
      if (k.empty() || *end != '\0' || c < 0 || c > 256) m->fail(k, "a colour is an ACI number 0..256");
      o.tags_by_colour[static_cast<int>(c)] = roles(*m, k);
    }
    m->finish();
  }
  return mesh::profile_from_dxf(d, o, file.string());
}

std::optional<mesh::RigidRole> rigid_role_from_name(const std::string& name) {
  for (auto r :
       {mesh::RigidRole::piston, mesh::RigidRole::bore, mesh::RigidRole::flange, mesh::RigidRole::centre_plate})
    if (mesh::rigid_role_name(r) == name) return r;
  return std::nullopt;
}

mesh::RigidPart read_rigid(ConfigTable& t, const std::set<std::string>& taken) {
  mesh::RigidPart part;
  part.name = t.require_string("name", "name of the rigid part (unique in the geometry)");
  if (part.name.empty()) t.fail("name", "must not be empty");
  if (taken.count(part.name)) t.fail("name", "'" + part.name + "' is already used by another rigid part");
  const std::string role =
      t.require_string("role", "piston, bore, flange or centre_plate", {"piston", "bore", "flange", "centre_plate"});
  part.role = *rigid_role_from_name(role);
  const bool follows = part.role == mesh::RigidRole::piston || part.role == mesh::RigidRole::centre_plate;
  part.moves_with_shaft = t.get_bool("moves_with_shaft", follows, "follows the shaft's axial displacement");
  part.surface = read_edges(t, false);
  try {
    part.validate();
  } catch (const InputError& e) {
    t.rethrow(e);
  }
  t.finish();
  return part;
}

void add_area_fields(GeometryConfig& g) {
  g.described.push_back({"area", num(mesh::area(g.profile)), "mm^2", "cross-section area"});
  g.described.push_back({"volume", num(mesh::volume_of_revolution(g.profile)), "mm^3", "volume of revolution"});
  g.described.push_back({"nominal_effective_area", num(g.nominal_effective_area_mm2), "mm^2",
                         g.kind == "custom" ? "as given (0 = unknown)" : "the builder's formula"});
}

GeometryConfig read_rd(ConfigTable& t, const MeshSettings& global) {
  GeometryConfig g;
  g.name = "rd";
  g.kind = "rolling";
  g.geometry_table = t;
  mesh::RollingDiaphragm rd;
  rd.bore_diameter = t.get_number("bore_diameter", rd.bore_diameter, "bore the outer wall rolls on, mm");
  rd.piston_diameter = t.get_number("piston_diameter", rd.piston_diameter, "piston (shaft head), mm");
  rd.wall_thickness = t.get_number("wall_thickness", rd.wall_thickness, "crown, walls and convolution, mm");
  rd.skirt_length = t.get_number("skirt_length", rd.skirt_length, "depth of the U bend centre below z = 0, mm");
  rd.piston_offset = t.get_number("piston_offset", rd.piston_offset, "z of the piston face at zero stroke, mm");
  rd.flange_diameter = t.get_number("flange_diameter", rd.flange_diameter, "outer diameter of the flange, mm");
  rd.flange_thickness = t.get_number("flange_thickness", rd.flange_thickness, "axial thickness of the flange, mm");
  rd.fillet_radius = t.get_number("fillet_radius", rd.fillet_radius, "piston, bore and sleeve edge radius, mm");
  rd.skirt_bonded = t.get_bool("skirt_bonded", rd.skirt_bonded, "inner wall bonded to the piston side");
  rd.moulded = t.get_string("natural_state", "mounted", "the stress-free shape: as mounted, or moulded as a top hat",
                            {"mounted", "moulded"}) == "moulded";
  rd.moulded_diameter = t.get_number("moulded_diameter", 0.0,
                                     "mid-surface diameter of the moulded skirt, mm (0: mean of bore and piston)");
  try {
    rd.validate();
    g.profile = mesh::normalized(rd.profile());
    g.rigid = rd.rigid_parts();
  } catch (const InputError& e) {
    t.rethrow(e);
  }
  read_geometry_mesh(t, global, g);
  t.finish();
  g.nominal_effective_area_mm2 = rd.effective_area();
  g.described = rd.describe();
  add_area_fields(g);
  g.rolling = rd;
  return g;
}

GeometryConfig read_cd(ConfigTable& t, const MeshSettings& global) {
  GeometryConfig g;
  g.name = "cd";
  g.kind = "corrugated";
  g.geometry_table = t;
  mesh::CorrugatedDiaphragm cd;
  cd.clamp_diameter = t.get_number("clamp_diameter", cd.clamp_diameter, "inner diameter of the clamp rings, mm");
  cd.centre_plate_diameter = t.get_number("centre_plate_diameter", cd.centre_plate_diameter, "rigid centre plate, mm");
  cd.thickness = t.get_number("thickness", cd.thickness, "membrane thickness normal to the mid-surface, mm");
  cd.corrugations = get_int32(t, "corrugations", cd.corrugations, "number of waves (0 = flat)");
  cd.corrugation_depth =
      t.get_number("corrugation_depth", cd.corrugation_depth, "peak-to-valley of the mid-surface, mm");
  const std::string shape = t.get_string("shape", std::string(mesh::shape_name(cd.shape)), "corrugation shape",
                                         {"sinusoidal", "circular_arc", "trapezoidal"});
  cd.shape = *mesh::shape_from_name(shape);
  cd.inner_flat = t.get_number("inner_flat", cd.inner_flat, "flat annulus between plate and first wave, mm");
  cd.outer_flat = t.get_number("outer_flat", cd.outer_flat, "flat annulus between last wave and clamp, mm");
  cd.clamp_width = t.get_number("clamp_width", cd.clamp_width, "radial width of the clamped rim, mm");
  cd.fillet_radius = t.get_number("fillet_radius", cd.fillet_radius, "plate and clamp ring edge radius, mm");
  cd.flank_angle = t.get_number("flank_angle", cd.flank_angle, "trapezoidal: flank inclination, degrees");
  cd.corrugation_fillet =
      t.get_number("corrugation_fillet", cd.corrugation_fillet, "trapezoidal: mid-surface kink radius, mm");
  cd.pieces_per_wave = get_int32(t, "pieces_per_wave", cd.pieces_per_wave, "sinusoidal: arcs per wave and face");
  cd.plate_thickness = t.get_number("plate_thickness", cd.plate_thickness, "axial extent of plate and rings, mm");
  try {
    cd.validate();
    g.profile = mesh::normalized(cd.profile());
    g.rigid = cd.rigid_parts();
  } catch (const InputError& e) {
    t.rethrow(e);
  }
  read_geometry_mesh(t, global, g);
  t.finish();
  g.nominal_effective_area_mm2 = cd.effective_area();
  g.described = cd.describe();
  add_area_fields(g);
  g.corrugated = cd;
  return g;
}

GeometryConfig read_custom(ConfigTable& t, const MeshSettings& global, const std::set<std::string>& taken) {
  GeometryConfig g;
  g.kind = "custom";
  g.geometry_table = t;
  g.name = t.require_string("name", "name of the geometry (file names NAME_LEVEL.vtu, ...)");
  if (!is_stem(g.name)) t.fail("name", "'" + g.name + "' is not a usable name (letters, digits, '_', '-', '.')");
  if (taken.count(g.name)) t.fail("name", "'" + g.name + "' is already the name of another geometry");
  mesh::Profile p;
  if (t.has("dxf")) {
    if (t.has("segments")) t.fail("segments", "give segments or dxf, not both");
    p = read_dxf_profile(t);
  } else {
    p.edges = read_edges(t, true);
  }
  try {
    g.profile = mesh::normalized(p);
  } catch (const InputError& e) {
    t.rethrow(e);
  }
  std::set<std::string> rigid_names;
  for (ConfigTable& r : t.array_of_tables("rigid")) {
    g.rigid.push_back(read_rigid(r, rigid_names));
    rigid_names.insert(g.rigid.back().name);
  }
  g.nominal_effective_area_mm2 =
      t.get_number("effective_area", 0.0, "nominal effective area, mm^2 (0 = unknown)", Range::non_negative());
  read_geometry_mesh(t, global, g);
  t.finish();
  g.described = {{"segments", std::to_string(p.edges.size()), "", "edges of the cross-section"},
                 {"rigid_parts", std::to_string(g.rigid.size()), "", "rigid parts drawn and available for contact"},
                 {"thickness", num(mesh::estimate_thickness(g.profile)), "mm", "smallest wall thickness (estimated)"}};
  add_area_fields(g);
  return g;
}

}  // namespace

void GeometryConfig::rethrow(const InputError& e) const {
  if (is_mesh_key(e.key())) {
    const std::string base = e.key().substr(0, e.key().find_first_of(".["));
    if (mesh_table && mesh_table->has(base)) mesh_table->rethrow(e);
    if (global_mesh_table && global_mesh_table->has(base)) global_mesh_table->rethrow(e);
    if (mesh_table) mesh_table->rethrow(e);
    if (global_mesh_table) global_mesh_table->rethrow(e);
    const std::string file = geometry_table ? geometry_table->file() : std::string("(configuration)");
    throw ConfigError(file + ": key 'mesh." + e.key() + "': " + e.problem());
  }
  if (geometry_table) geometry_table->rethrow(e);
  throw ConfigError("key '" + name + "." + e.key() + "': " + e.problem());
}

std::vector<GeometryConfig> read_geometries(ConfigTable& root) {
  MeshSettings global;
  if (auto t = root.subtable("mesh")) {
    global = read_mesh_table(*t, global);
    try {
      validate_mesh(global);
    } catch (const InputError& e) {
      t->rethrow(e);
    }
  }

  std::vector<GeometryConfig> out;
  std::set<std::string> names;
  auto add = [&](GeometryConfig g) {
    names.insert(g.name);
    out.push_back(std::move(g));
  };
  if (auto t = root.subtable("rd")) add(read_rd(*t, global));
  if (auto t = root.subtable("cd")) add(read_cd(*t, global));
  std::vector<ConfigTable> profiles = root.array_of_tables("profile");
  if (root.has("profile") && profiles.empty()) root.fail("profile", "give at least one [[profile]] table");
  for (ConfigTable& t : profiles) add(read_custom(t, global, names));
  if (out.empty()) throw ConfigError(root.file() + ": no geometry: give a [rd], [cd] or [[profile]] table");
  return out;
}

mesh::MeshResult mesh_geometry(const GeometryConfig& g, const mesh::MeshOptions& options) {
  try {
    return mesh::mesh_section(g.profile, options);
  } catch (const InputError& e) {
    if (e.key() != "family") throw;
    const std::string what = g.kind == "custom" ? "profile '" + g.name + "'" : "'" + g.name + "'";
    throw InputError(e.key(), what + ": " + e.problem());
  }
}

std::string describe_mesh(const mesh::MeshOptions& o, const std::vector<mesh::SizeLevel>& levels) {
  std::string s;
  for (const mesh::FieldInfo& f : o.describe()) s += (s.empty() ? "" : " ") + f.name + "=" + f.value + f.unit;
  s += " levels=";
  for (std::size_t i = 0; i < levels.size(); ++i) s += (i ? "," : "") + levels[i].name + ":" + num(levels[i].scale);
  return s;
}

}  // namespace diaphragm::mesh
