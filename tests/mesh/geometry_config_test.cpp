// Reading geometry from TOML (mesh/geometry_config.hpp): every form read into the mesh structs, and every
// input error the requirements list as one line naming file, line and the full key.
#include "mesh/geometry_config.hpp"

#include <gtest/gtest.h>

#include <string>

using namespace diaphragm;
using namespace diaphragm::mesh;

namespace {

std::vector<GeometryConfig> read(const std::string& text) {
  ConfigTable root = ConfigTable::parse_string(text, "g.toml");
  auto g = read_geometries(root);
  root.finish();
  return g;
}

// Expects reading `text` to fail with exactly "g.toml:LINE: key 'KEY': <problem>" on one line, and the
// problem to contain `fragment`.
void expect_error(const std::string& text, int line, const std::string& key, const std::string& fragment) {
  SCOPED_TRACE(key);
  try {
    read(text);
  } catch (const ConfigError& e) {
    const std::string msg = e.what();
    const std::string head = "g.toml:" + std::to_string(line) + ": key '" + key + "': ";
    EXPECT_EQ(msg.substr(0, head.size()), head) << msg;
    EXPECT_NE(msg.find(fragment), std::string::npos) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << "one line: " << msg;
    return;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected a ConfigError, got: " << e.what();
    return;
  }
  ADD_FAILURE() << "expected a ConfigError for " << key << ", nothing thrown";
}

// A 4 x 1 mm ring section r in [2, 6] (lines 1-8 as numbered), with segment lines replaced by `with`.
std::string ring(const std::vector<std::pair<int, std::string>>& with = {}) {
  std::vector<std::string> seg{
      "{ start = [2, 0], end = [6, 0], tags = [\"shaft\"] },", "{ end = [6, 1], tags = [\"clamp\"] },",
      "{ end = [2, 1], tags = [\"wetted\", \"contact\"] },", "{ end = [2, 0], tags = [\"free\"] },"};
  for (const auto& [i, text] : with) seg[i] = text;
  return "[[profile]]\n"      // 1
         "name = \"ring\"\n"  // 2
         "segments = [\n"     // 3
         "  " +
         seg[0] + "\n" +         // 4
         "  " + seg[1] + "\n" +  // 5
         "  " + seg[2] + "\n" +  // 6
         "  " + seg[3] + "\n" +  // 7
         "]\n";                  // 8
}

std::string source(const char* name) { return std::string(DIAPHRAGM_SOURCE_DIR) + "/examples/" + name; }

}  // namespace

// --- forms ------------------------------------------------------------------------------------------------------

TEST(GeometryConfig, RollingDiaphragmFields) {
  const auto g = read("[rd]\nwall_thickness = 0.7\nskirt_bonded = true\nfillet_radius = 0\n");
  ASSERT_EQ(g.size(), 1u);
  EXPECT_EQ(g[0].name, "rd");
  EXPECT_EQ(g[0].kind, "rolling");
  ASSERT_TRUE(g[0].rolling);
  EXPECT_EQ(g[0].rolling->wall_thickness, 0.7);
  EXPECT_TRUE(g[0].rolling->skirt_bonded);
  EXPECT_EQ(g[0].rolling->bore_diameter, mesh::RollingDiaphragm{}.bore_diameter);  // default kept
  const mesh::Profile p = mesh::normalized(g[0].rolling->profile());
  ASSERT_EQ(g[0].profile.edges.size(), p.edges.size());
  EXPECT_EQ(mesh::area(g[0].profile), mesh::area(p));
  ASSERT_EQ(g[0].rigid.size(), 3u);
  EXPECT_EQ(g[0].rigid[0].name, "piston");
  EXPECT_EQ(g[0].nominal_effective_area_mm2, g[0].rolling->effective_area());
  EXPECT_FALSE(g[0].described.empty());
  // No [mesh]: the defaults.
  EXPECT_EQ(g[0].mesh.size, mesh::MeshOptions{}.size);
  ASSERT_EQ(g[0].levels.size(), mesh::default_levels().size());
}

TEST(GeometryConfig, CorrugatedDiaphragmFields) {
  const auto g = read("[cd]\nshape = \"trapezoidal\"\ncorrugations = 1\ncorrugation_depth = 0.6\n");
  ASSERT_EQ(g.size(), 1u);
  EXPECT_EQ(g[0].name, "cd");
  EXPECT_EQ(g[0].kind, "corrugated");
  ASSERT_TRUE(g[0].corrugated);
  EXPECT_EQ(g[0].corrugated->shape, mesh::CorrugationShape::trapezoidal);
  EXPECT_EQ(g[0].corrugated->corrugations, 1);
  EXPECT_EQ(g[0].corrugated->corrugation_depth, 0.6);
  EXPECT_EQ(mesh::area(g[0].profile), mesh::area(g[0].corrugated->profile()));
  EXPECT_EQ(g[0].rigid.size(), 3u);
  EXPECT_NEAR(g[0].nominal_effective_area_mm2, 573, 1);
}

TEST(GeometryConfig, CustomProfileInlineAndTableFormsAgree) {
  const auto a = read(ring({{1, "{ end = [6, 1], radius = 0.5, tags = [\"clamp\"] },"}}));
  const auto b = read(
      "[[profile]]\nname = \"ring\"\n"
      "[[profile.segments]]\nstart = [2, 0]\nend = [6, 0]\ntags = [\"shaft\"]\n"
      "[[profile.segments]]\nstart = [6.0, 0.0]\nend = [6, 1]\nradius = 0.5\ncentre = [6, 0.5]\n"
      "large_arc = false\ntags = [\"clamp\"]\n"
      "[[profile.segments]]\nend = [2, 1]\ntags = [\"contact\", \"wetted\"]\n"
      "[[profile.segments]]\nend = [2, 0]\ntags = [\"free\"]\n");
  ASSERT_EQ(a.size(), 1u);
  ASSERT_EQ(b.size(), 1u);
  EXPECT_EQ(a[0].name, "ring");
  EXPECT_EQ(a[0].kind, "custom");
  EXPECT_EQ(a[0].nominal_effective_area_mm2, 0.0);
  const auto& ea = a[0].profile.edges;
  const auto& eb = b[0].profile.edges;
  ASSERT_EQ(ea.size(), 4u);
  ASSERT_EQ(eb.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(ea[i].start, eb[i].start) << i;
    EXPECT_EQ(ea[i].end, eb[i].end) << i;
    EXPECT_EQ(ea[i].radius, eb[i].radius) << i;
    EXPECT_EQ(ea[i].tags, eb[i].tags) << i;
  }
  EXPECT_EQ(ea[2].tags, mesh::bit(mesh::Role::wetted) | mesh::bit(mesh::Role::contact));
  ASSERT_TRUE(ea[1].centre);  // normalized() fills in the centre
  EXPECT_NEAR((*ea[1].centre - mesh::Vec2(6, 0.5)).norm(), 0, 1e-12);
  // The half-round bulge of radius 0.5 on the 4 x 1 rectangle.
  EXPECT_NEAR(mesh::area(a[0].profile), 4 + 3.14159265358979 / 8, 1e-12);
}

TEST(GeometryConfig, ClockwiseProfileIsNormalizedAndAxisTagged) {
  // A disc r in [0, 3] given clockwise, its axis edge tagged free: normalized() reverses it and adds `axis`.
  const auto g = read(
      "[[profile]]\nname = \"disc\"\nsegments = [\n"
      "  { start = [0, 0], end = [0, 1], tags = [\"free\"] },\n"
      "  { end = [3, 1], tags = [\"wetted\"] },\n"
      "  { end = [3, 0], tags = [\"clamp\"] },\n"
      "  { end = [0, 0], tags = [\"shaft\"] },\n]\n");
  EXPECT_GT(mesh::area(g[0].profile), 0);
  EXPECT_NEAR(mesh::tag_length(g[0].profile, mesh::Role::axis), 1.0, 1e-14);
}

TEST(GeometryConfig, RigidPartsOfACustomProfile) {
  const auto g = read(ring() +
                      "[[profile.rigid]]\nname = \"hub\"\nrole = \"centre_plate\"\n"
                      "segments = [{ start = [2, 2], end = [2, -1] }, { end = [0, -1] }]\n"
                      "[[profile.rigid]]\nname = \"ring\"\nrole = \"flange\"\n"
                      "segments = [{ start = [8, 0], end = [6, 0], radius = 0 }]\n");
  ASSERT_EQ(g[0].rigid.size(), 2u);
  EXPECT_EQ(g[0].rigid[0].name, "hub");
  EXPECT_EQ(g[0].rigid[0].role, mesh::RigidRole::centre_plate);
  EXPECT_TRUE(g[0].rigid[0].moves_with_shaft);  // default for a centre plate
  ASSERT_EQ(g[0].rigid[0].surface.size(), 2u);
  EXPECT_EQ(g[0].rigid[0].surface[1].start, mesh::Vec2(2, -1));
  EXPECT_FALSE(g[0].rigid[1].moves_with_shaft);
}

TEST(GeometryConfig, MeshTablesAndOverrides) {
  const auto g = read(
      "[mesh]\nsize = 0.3\nmin_angle = 25\nlevels = [1.0, 0.5]\nlevel_names = [\"coarse\", \"fine\"]\n"
      "[rd]\n[rd.mesh]\nsize = 0.25\nsmoothing = \"odt\"\n"
      "[cd]\n[cd.mesh]\nlevels = [2.0, 1.0, 0.5]\n" +
      ring() + "[profile.mesh]\nthickness = 1.0\nmin_elements_through_thickness = 0\n");
  ASSERT_EQ(g.size(), 3u);
  EXPECT_EQ(g[0].name, "rd");
  EXPECT_EQ(g[1].name, "cd");
  EXPECT_EQ(g[2].name, "ring");
  EXPECT_EQ(g[0].mesh.size, 0.25);     // [rd.mesh]
  EXPECT_EQ(g[0].mesh.min_angle, 25);  // inherited from [mesh]
  EXPECT_EQ(g[0].mesh.smoothing, mesh::Smoothing::odt);
  ASSERT_EQ(g[0].levels.size(), 2u);
  EXPECT_EQ(g[0].levels[1].name, "fine");
  EXPECT_EQ(g[0].levels[1].scale, 0.5);
  EXPECT_EQ(g[1].mesh.size, 0.3);
  ASSERT_EQ(g[1].levels.size(), 3u);  // own levels, named 1..n
  EXPECT_EQ(g[1].levels[0].name, "1");
  EXPECT_EQ(g[1].levels[2].name, "3");
  EXPECT_EQ(g[2].mesh.thickness, 1.0);
  EXPECT_EQ(g[2].mesh.min_elements_through_thickness, 0);
  EXPECT_EQ(g[2].levels[0].name, "coarse");
  EXPECT_NE(describe_mesh(g[0].mesh, g[0].levels).find("levels=coarse:1,fine:0.5"), std::string::npos);
}

TEST(GeometryConfig, ShippedExamplesRead) {
  for (const char* f : {"rd.toml", "cd.toml", "custom_profile.toml"}) {
    ConfigTable root = ConfigTable::parse_file(source(f));
    std::vector<GeometryConfig> g;
    ASSERT_NO_THROW(g = read_geometries(root)) << f;
    EXPECT_NO_THROW(root.finish()) << f;
    EXPECT_EQ(g.size(), 1u) << f;
  }
}

// --- errors the requirements list ------------------------------------------------------------------------------------

TEST(GeometryConfigErrors, SelfIntersectingProfile) {
  // A bow tie: the third edge crosses the first.
  expect_error(ring({{0, "{ start = [2, 0], end = [6, 1], tags = [\"shaft\"] },"},
                     {1, "{ end = [6, 0], tags = [\"clamp\"] },"}}),
               6, "profile[0].segments[2]", "crosses or touches segments[0]");
}

TEST(GeometryConfigErrors, OpenProfile) {
  expect_error(ring({{3, "{ end = [2, 0.5], tags = [\"free\"] },"}}), 7, "profile[0].segments[3].end", "open profile");
  expect_error("[[profile]]\nname = \"x\"\nsegments = [{ start = [2, 0], end = [6, 0], tags = [\"free\"] }]\n", 3,
               "profile[0].segments", "at least two edges");
}

TEST(GeometryConfigErrors, NegativeRadius) {
  expect_error(ring({{0, "{ start = [-1, 0], end = [6, 0], tags = [\"shaft\"] },"}}), 4, "profile[0].segments[0].start",
               "r < 0");
  // An arc bulging across the axis.
  expect_error(
      "[[profile]]\nname = \"x\"\nsegments = [\n{ start = [0, 1], end = [0, 0], tags = [\"free\"] },\n"
      "{ end = [0, 1], radius = -0.5, tags = [\"free\"] },\n]\n",
      5, "profile[0].segments[1].radius", "r >= 0");
}

TEST(GeometryConfigErrors, ZeroOrNegativeThickness) {
  expect_error("[rd]\nwall_thickness = 0\n", 2, "rd.wall_thickness", "must be > 0");
  expect_error("[rd]\nbore_diameter = 16\nwall_thickness = -0.6\n", 3, "rd.wall_thickness", "must be > 0");
  expect_error("[cd]\nthickness = -0.5\n", 2, "cd.thickness", "must be > 0");
  expect_error("[rd]\nflange_thickness = 0\n", 2, "rd.flange_thickness", "must be > 0");
}

TEST(GeometryConfigErrors, CorrugationsThatDoNotFit) {
  expect_error("[cd]\ncorrugations = 4\ncorrugation_depth = 1.5\n", 3, "cd.corrugation_depth", "do not fit");
  // The key was not given: the table's line.
  expect_error("[cd]\ncorrugations = 12\nshape = \"circular_arc\"\n", 1, "cd.corrugation_depth", "do not fit");
  expect_error("[cd]\ninner_flat = 3\nouter_flat = 3\n", 2, "cd.inner_flat", "no room for corrugations");
}

TEST(GeometryConfigErrors, ArcsWithInconsistentRadii) {
  expect_error(ring({{1, "{ end = [6, 1], radius = 0.5, centre = [6.2, 0.5], tags = [\"clamp\"] },"}}), 5,
               "profile[0].segments[1].radius", "inconsistent arc");
  expect_error(ring({{1, "{ end = [6, 1], radius = 0.2, tags = [\"clamp\"] },"}}), 5, "profile[0].segments[1].radius",
               "less than half the chord");
}

TEST(GeometryConfigErrors, EdgeWithoutTag) {
  expect_error(ring({{2, "{ end = [2, 1] },"}}), 6, "profile[0].segments[2].tags", "no tag");
  expect_error(ring({{2, "{ end = [2, 1], tags = [] },"}}), 6, "profile[0].segments[2].tags", "no tag");
}

TEST(GeometryConfigErrors, UnknownTagName) {
  expect_error(ring({{2, "{ end = [2, 1], tags = [\"wetted\", \"wett\"] },"}}), 6, "profile[0].segments[2].tags",
               "'wett' is not a boundary role");
}

TEST(GeometryConfigErrors, UnknownKeys) {
  expect_error("[rd]\nwall_thicknes = 0.6\n", 2, "rd.wall_thicknes", "unknown key");
  expect_error("[cd]\n\nshape = \"sinusoidal\"\ncorrugation = 2\n", 4, "cd.corrugation", "unknown key");
  expect_error(ring({{1, "{ end = [6, 1], radus = 0.5, tags = [\"clamp\"] },"}}), 5, "profile[0].segments[1].radus",
               "unknown key");
  expect_error(ring() + "colour = \"red\"\n", 9, "profile[0].colour", "unknown key");
  expect_error("[mesh]\nsise = 0.1\n[rd]\n", 2, "mesh.sise", "unknown key");
  expect_error("[rd]\n[rd.mesh]\nsize = 0.1\nlevel = [1]\n", 4, "rd.mesh.level", "unknown key");
  expect_error(ring() +
                   "[[profile.rigid]]\nname = \"hub\"\nrole = \"piston\"\nmoves = true\n"
                   "segments = [{ start = [2, 2], end = [2, -1] }]\n",
               12, "profile[0].rigid[0].moves", "unknown key");
  // Rigid parts carry no tags.
  expect_error(ring() +
                   "[[profile.rigid]]\nname = \"hub\"\nrole = \"piston\"\n"
                   "segments = [{ start = [2, 2], end = [2, -1], tags = [\"free\"] }]\n",
               12, "profile[0].rigid[0].segments[0].tags", "unknown key");
}

TEST(GeometryConfigErrors, WrongTypesAndMissingKeys) {
  expect_error(ring({{1, "{ end = [6], tags = [\"clamp\"] },"}}), 5, "profile[0].segments[1].end",
               "array of two numbers");
  expect_error(ring({{0, "{ end = [6, 0], tags = [\"shaft\"] },"}}), 4, "profile[0].segments[0].start", "missing");
  expect_error("[[profile]]\nname = \"x\"\n", 1, "profile[0].segments", "missing");
  expect_error("[cd]\nshape = \"wavy\"\n", 2, "cd.shape", "is not one of");
  expect_error("[rd]\n[rd.mesh]\nsmoothing = \"lloyd\"\n", 3, "rd.mesh.smoothing", "is not one of");
  expect_error("[cd]\ncorrugations = 1.5\n", 2, "cd.corrugations", "must be an integer");
  expect_error("profile = 3\n", 1, "profile", "array of tables");
}

TEST(GeometryConfigErrors, MeshOptionsAndLevels) {
  expect_error("[mesh]\nsize = -0.2\n[rd]\n", 2, "mesh.size", "must be > 0");
  expect_error("[mesh]\nlevels = [1.0, 0.5, 0.7]\n[rd]\n", 2, "mesh.levels[2]", "strictly decrease");
  expect_error("[rd]\n[rd.mesh]\nmin_angle = 40\n", 3, "rd.mesh.min_angle", "(0, 30]");
  // Merged settings: the error goes to the table that set the key.
  expect_error("[mesh]\nsmoothing = \"odt\"\n[rd]\n[rd.mesh]\nsmoothing_iterations = 0\n", 5,
               "rd.mesh.smoothing_iterations", ">= 1");
  expect_error("[mesh]\nlevel_names = [\"a\", \"b\"]\n[rd]\n", 2, "mesh.level_names", "2 names for 4 levels");
  expect_error("[mesh]\nlevels = [1, 0.5]\nlevel_names = [\"a\", \"a\"]\n[rd]\n", 3, "mesh.level_names",
               "appears twice");
  expect_error("[mesh]\nlevels = [1]\nlevel_names = [\"a/b\"]\n[rd]\n", 3, "mesh.level_names", "not a usable name");
}

TEST(GeometryConfigErrors, NamesAndRigidParts) {
  std::string named_rd = ring();
  named_rd.replace(named_rd.find("\"ring\""), 6, "\"rd\"");
  expect_error("[rd]\n" + named_rd, 3, "profile[0].name", "already the name of another geometry");
  expect_error(ring() + ring(), 10, "profile[1].name", "already the name of another geometry");
  const std::string hub = "[[profile.rigid]]\nname = \"hub\"\nrole = \"centre_plate\"\n";
  expect_error(ring() + hub + "segments = [{ start = [2, 2], end = [2, -1] }, { start = [2, -2], end = [0, -2] }]\n",
               12, "profile[0].rigid[0].segments[1].start", "does not meet");
  expect_error(ring() + hub + "segments = [{ start = [2, 2], end = [2, -1] }]\n" + hub +
                   "segments = [{ start = [2, 2], end = [2, -1] }]\n",
               14, "profile[0].rigid[1].name", "already used");
  expect_error(ring() + "[[profile.rigid]]\nname = \"hub\"\nrole = \"plate\"\n", 11, "profile[0].rigid[0].role",
               "is not one of");
}

TEST(GeometryConfigErrors, NoGeometry) {
  try {
    read("[mesh]\nsize = 0.1\n");
    ADD_FAILURE() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()), "g.toml: no geometry: give a [rd], [cd] or [[profile]] table");
  }
}

TEST(GeometryConfigErrors, MeshingErrorsAreRethrownWithTheirKey) {
  // A size giving millions of elements is found only when meshing; GeometryConfig::rethrow names the key.
  ConfigTable root = ConfigTable::parse_string(
      "[mesh]\nmin_elements_through_thickness = 0\n[rd]\n[rd.mesh]\n"
      "size = 0.0005\n",
      "g.toml");
  const auto g = read_geometries(root);
  try {
    mesh::generate_mesh(g[0].profile, g[0].mesh);
    ADD_FAILURE() << "expected an InputError";
  } catch (const InputError& e) {
    try {
      g[0].rethrow(e);
    } catch (const ConfigError& c) {
      EXPECT_EQ(std::string(c.what()).substr(0, 28), "g.toml:5: key 'rd.mesh.size'") << c.what();
    }
  }
  // Keys of the geometry go to its table.
  try {
    g[0].rethrow(InputError("wall_thickness", "too thin for this load"));
  } catch (const ConfigError& c) {
    EXPECT_EQ(std::string(c.what()), "g.toml:3: key 'rd.wall_thickness': too thin for this load");
  }
}
