// Mapped quadrilateral meshes of strip sections (mesh/mapped_mesher.hpp): the strip found in the diaphragms'
// sections, boundary edges on their profile edges with the profile's tags (as the triangles have them),
// integrals, quality, sizes like the triangles' at the same level, determinism, and a clear error for a
// section that is not a strip.
#include "mesh/mapped_mesher.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <numbers>

#include "helpers.hpp"
#include "mesh/corrugated_diaphragm.hpp"
#include "mesh/geometry_config.hpp"
#include "mesh/quality.hpp"
#include "mesh/rolling_diaphragm.hpp"

namespace diaphragm::mesh {
namespace {

using namespace test;

double rel(double a, double b) { return std::abs(a - b) / std::abs(b); }

// Distance from p to the edge's curve (the circle of an arc, the segment of a line).
double off_edge(const Edge& e, const Vec2& p) {
  if (e.is_arc()) {
    const ArcGeometry g = arc_geometry(e);
    return std::abs((p - g.centre).norm() - g.radius);
  }
  const Vec2 d = e.end - e.start;
  const double t = std::clamp((p - e.start).dot(d) / d.squaredNorm(), 0.0, 1.0);
  return (e.start + t * d - p).norm();
}

// Every boundary node on the profile edge its element came from, with that edge's tags; the boundary a
// closed counter-clockwise chain; the integrals and tag lengths of the profile.
void expect_on_profile(const MeshResult& r, const std::string& name, double tol_integrals) {
  const Mesh& m = r.mesh;
  ASSERT_EQ(r.edge_source.size(), m.edges.size()) << name;
  EXPECT_TRUE(m.triangles.empty()) << name;
  EXPECT_EQ(r.edge_source.front(), 0) << name << ": edges start on the profile's first edge";
  for (std::size_t i = 0; i < m.edges.size(); ++i) {
    const BoundaryEdge& e = m.edges[i];
    const Edge& src = r.profile.edges[r.edge_source[i]];
    EXPECT_EQ(e.tags, src.tags) << name << " edge " << i;
    for (int k = 0; k < 3; ++k) EXPECT_LT(off_edge(src, m.nodes[e.nodes[k]]), 1e-9) << name << " edge " << i;
    EXPECT_EQ(e.nodes[1], m.edges[(i + 1) % m.edges.size()].nodes[0]) << name << ": closed chain at " << i;
  }
  const QualityReport q = assess_quality(m);
  EXPECT_EQ(q.inverted, 0) << name;
  EXPECT_LT(rel(q.area, area(r.profile)), tol_integrals) << name;
  EXPECT_LT(rel(q.volume, volume_of_revolution(r.profile)), tol_integrals) << name;
  for (int i = 0; i < kRoleCount; ++i) {
    const double L = tag_length(r.profile, static_cast<Role>(i));
    if (L == 0) {
      EXPECT_EQ(q.tag_lengths[i], 0.0) << name << " " << kRoleNames[i];
    } else {
      EXPECT_LT(rel(q.tag_lengths[i], L), tol_integrals) << name << " " << kRoleNames[i];
    }
  }
}

}  // namespace

TEST(MappedMesher, RectangleIsItsOwnGrid) {
  // A 6 x 1 mm ring: the short sides are the ends; h = 0.25 gives 4 layers and 24 columns, exact integrals.
  MeshOptions o;
  o.size = 0.25;
  o.min_elements_through_thickness = 0;
  const MeshResult r = mapped_mesh(ring(2, 8, 0, 1), o);
  EXPECT_EQ(r.mesh.quads.size(), 24u * 4u);
  EXPECT_EQ(r.mesh.nodes.size(), 49u * 9u);
  EXPECT_EQ(r.vertex_count, 25 * 5);
  expect_on_profile(r, "ring", 1e-12);
  const QualityReport q = assess_quality(r.mesh);
  EXPECT_NEAR(q.min_jacobian_ratio, 1.0, 1e-12);
  EXPECT_NEAR(q.max_aspect_ratio, 1.0, 1e-12);
  EXPECT_NEAR(q.min_angle, 90.0, 1e-9);
  EXPECT_EQ(q.through_thickness_min, 4);
}

TEST(MappedMesher, DiaphragmStripsKeepTheTrianglesTagsAndSizes) {
  const MeshOptions o;  // the defaults: size 0.2, 3 through the thickness
  const RollingDiaphragm rd;
  const CorrugatedDiaphragm cd;
  for (const auto& [name, p] : {std::pair<std::string, Profile>{"rd", rd.profile()}, {"cd", cd.profile()}}) {
    const Profile n = normalized(p);
    const auto strip = find_strip(n);
    ASSERT_TRUE(strip) << name;
    // The ends are the axis and the free rim, so clamp, shaft, contact and wetted lie along the sides.
    EXPECT_EQ(role_names(n.edges[strip->start_cap].tags) + "," + role_names(n.edges[strip->end_cap].tags), "free,axis")
        << name;
    const MeshResult r = mapped_mesh(p, o);
    expect_on_profile(r, name, 1e-6);
    const MeshResult t = generate_mesh(p, o);
    const QualityReport q = assess_quality(r.mesh), qt = assess_quality(t.mesh);
    std::cout << name << ": " << q.quadrilaterals << " quadrilaterals, " << qt.triangles
              << " triangles at h = " << r.element_size << " mm\n"
              << format_quality(q);
    EXPECT_EQ(r.element_size, t.element_size) << name;
    EXPECT_LE(q.max_edge, r.element_size * (1 + 1e-9)) << name;
    EXPECT_GE(q.through_thickness_min, o.min_elements_through_thickness) << name;
    EXPECT_GT(q.min_jacobian_ratio, 0.5) << name;
    // Elements of the same size bound: a quadrilateral covers two triangles of its edge length, and CGAL's
    // refinement leaves the triangles' edges at ~0.7 of the bound on average (the quadrilaterals' run the
    // full h along the strip), so 2 / 0.7^2 ~ 4 triangles per quadrilateral (4.4 RD, 3.0 CD measured).
    const double ratio = static_cast<double>(qt.triangles) / q.quadrilaterals;
    EXPECT_GT(ratio, 1.5) << name;
    EXPECT_LT(ratio, 6.0) << name;
  }
}

TEST(MappedMesher, DiaphragmVariantsMapCleanly) {
  // The triangles' variants (mesher_test.cpp): sharp corners (mitred), thick walls with a thicker flange, a
  // thin flange, and every corrugation shape up and down.
  std::vector<std::pair<std::string, Profile>> cases;
  RollingDiaphragm rd;
  rd.fillet_radius = 0;
  cases.push_back({"rd sharp", rd.profile()});
  rd = {};
  rd.wall_thickness = 0.8;
  rd.flange_thickness = 1.2;
  rd.piston_offset = 2;
  rd.fillet_radius = 0.5;
  cases.push_back({"rd thick", rd.profile()});
  rd = {};
  rd.wall_thickness = 0.5;
  rd.flange_thickness = 0.4;
  rd.skirt_bonded = true;
  cases.push_back({"rd thin flange", rd.profile()});
  for (auto shape : {CorrugationShape::sinusoidal, CorrugationShape::circular_arc, CorrugationShape::trapezoidal})
    for (int n : {0, 1, 3})
      for (double depth : {0.3, -0.3}) {
        CorrugatedDiaphragm cd;
        cd.shape = shape;
        cd.corrugations = n;
        cd.corrugation_depth = depth;
        cd.corrugation_fillet = 0.28;
        cases.push_back(
            {std::string(shape_name(shape)) + " " + std::to_string(n) + " " + std::to_string(depth), cd.profile()});
      }
  for (const auto& [name, p] : cases) {
    SCOPED_TRACE(name);
    const MeshResult r = mapped_mesh(p, MeshOptions{});
    expect_on_profile(r, name, 1e-5);
    const QualityReport q = assess_quality(r.mesh);
    EXPECT_GE(q.through_thickness_min, 3) << name;
    // The trapezoids' kinks have face radii 0.03 and 0.53 mm (mid-surface 0.28, thickness 0.5): the innermost
    // layer's element there spans radii 0.03 to 0.2, so det J varies by about their ratio (0.15) within it.
    // That is the bend's geometry, not a fold.
    EXPECT_GT(q.min_jacobian_ratio, 0.1) << name;
  }
}

TEST(MappedMesher, LevelsScaleTheSizeAndTheLayers) {
  const Profile p = RollingDiaphragm{}.profile();
  MeshOptions o;
  std::size_t previous = 0;
  for (double s : {1.0, 0.7, 0.5, 0.3}) {
    o.level_scale = s;
    const MeshResult r = mapped_mesh(p, o);
    EXPECT_NEAR(r.element_size, 0.2 * s, 1e-12);
    EXPECT_EQ(assess_quality(r.mesh).through_thickness_min, static_cast<int>(std::ceil(3 / s - 1e-9))) << s;
    EXPECT_GT(r.mesh.quads.size(), previous);
    previous = r.mesh.quads.size();
  }
}

TEST(MappedMesher, Deterministic) {
  const Profile p = CorrugatedDiaphragm{}.profile();
  const MeshResult a = mapped_mesh(p, MeshOptions{}), b = mapped_mesh(p, MeshOptions{});
  EXPECT_EQ(a.mesh.quads, b.mesh.quads);
  ASSERT_EQ(a.mesh.nodes.size(), b.mesh.nodes.size());
  for (std::size_t i = 0; i < a.mesh.nodes.size(); ++i) EXPECT_EQ(a.mesh.nodes[i], b.mesh.nodes[i]);
}

TEST(MappedMesher, SectionsThatAreNoStripAreRefused) {
  // An L-shaped block (its sides have two and three pieces whatever the ends) and an O-ring (no straight end).
  const Profile l{{seg({0, 0}, {3, 0}, bit(Role::shaft)), seg({3, 0}, {4, 1.5}, bit(Role::contact)),
                   seg({4, 1.5}, {4, 2}, bit(Role::clamp)), seg({4, 2}, {1, 2}, bit(Role::wetted)),
                   seg({1, 2}, {1, 0.6}, bit(Role::wetted)), seg({1, 0.6}, {0, 0.6}, bit(Role::free)),
                   seg({0, 0.6}, {0, 0}, bit(Role::axis))}};
  for (const Profile& p : {l, torus(5, 0, 1)}) {
    EXPECT_FALSE(find_strip(normalized(p)));
    const std::string problem = expect_input_error([&] { mapped_mesh(p, MeshOptions{}); }, "family");
    EXPECT_NE(problem.find("not a strip"), std::string::npos) << problem;
  }
  // From a configuration: one line naming the file, the key and the profile.
  const std::string text =
      "[mesh]\nfamily = \"quadrilateral\"\n"
      "[[profile]]\nname = \"oring\"\nsegments = [\n"
      "  { start = [6, 0], end = [4, 0], radius = 1, tags = [\"wetted\"] },\n"
      "  { end = [6, 0], radius = 1, tags = [\"contact\"] },\n]\n";
  ConfigTable root = ConfigTable::parse_string(text, "g.toml");
  const auto geos = read_geometries(root);
  try {
    try {
      mesh_geometry(geos.at(0), geos.at(0).mesh);
      FAIL() << "an O-ring was mapped";
    } catch (const InputError& e) {
      geos.at(0).rethrow(e);
    }
  } catch (const ConfigError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.rfind("g.toml:2: key 'mesh.family': profile 'oring': the section is not a strip", 0), 0u) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  }
}

TEST(MappedMesher, FamilyIsAMeshOption) {
  ConfigTable root = ConfigTable::parse_string("[rd]\n[rd.mesh]\nfamily = \"quadrilateral\"\n[cd]\n", "g.toml");
  const auto geos = read_geometries(root);
  root.finish();
  ASSERT_EQ(geos.size(), 2u);
  EXPECT_EQ(geos[0].mesh.family, CellShape::quadrilateral);
  EXPECT_EQ(geos[1].mesh.family, CellShape::triangle);
  EXPECT_FALSE(mesh_geometry(geos[0], geos[0].mesh).mesh.quads.empty());
  EXPECT_FALSE(mesh_geometry(geos[1], geos[1].mesh).mesh.triangles.empty());
  ConfigTable bad = ConfigTable::parse_string("[rd]\n[mesh]\nfamily = \"hexahedron\"\n", "g.toml");
  EXPECT_THROW(read_geometries(bad), ConfigError);
}

}  // namespace diaphragm::mesh
