// Mesh morphing (mesh/morph.hpp): the topology kept, nodes moved onto the changed profile.
#include "mesh/morph.hpp"

#include "tests/mesh/helpers.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace diaphragm::mesh;
using namespace diaphragm::mesh::test;

namespace {

MeshResult base_mesh(const Profile& p) {
  MeshOptions o;
  o.size = 0.3;
  o.min_elements_through_thickness = 0;
  return generate_mesh(p, o);
}

}  // namespace

TEST(Morph, OntoTheSameProfileMovesNothing) {
  const MeshResult m = base_mesh(ring(2, 8, 0, 1));
  const MorphResult r = morph_mesh(m, normalized(ring(2, 8, 0, 1)));
  ASSERT_TRUE(r.mesh) << r.why;
  ASSERT_EQ(r.mesh->nodes.size(), m.mesh.nodes.size());
  for (std::size_t i = 0; i < m.mesh.nodes.size(); ++i) EXPECT_LT((r.mesh->nodes[i] - m.mesh.nodes[i]).norm(), 1e-12);
}

TEST(Morph, AThickerRingKeepsTheTopologyAndTheBoundaryOnTheNewProfile) {
  // Thickness 1 -> 1.3: every node scales in z exactly (the harmonic extension of a linear displacement is
  // that displacement: P1 reproduces linear fields), so the morph is the affine map to round-off.
  const MeshResult m = base_mesh(ring(2, 8, 0, 1));
  const MorphResult r = morph_mesh(m, normalized(ring(2, 8, 0, 1.3)));
  ASSERT_TRUE(r.mesh) << r.why;
  EXPECT_EQ(r.mesh->triangles, m.mesh.triangles);
  EXPECT_EQ(r.mesh->edges.size(), m.mesh.edges.size());
  for (std::size_t i = 0; i < m.mesh.nodes.size(); ++i) {
    EXPECT_NEAR(r.mesh->nodes[i].x(), m.mesh.nodes[i].x(), 1e-12);
    EXPECT_NEAR(r.mesh->nodes[i].y(), 1.3 * m.mesh.nodes[i].y(), 1e-12);
  }
  EXPECT_NEAR(r.min_area_ratio, 1.3, 1e-9);
}

TEST(Morph, ADifferentStructureOrAnInvertedElementIsRefused) {
  const MeshResult m = base_mesh(ring(2, 8, 0, 1));
  Profile five = ring(2, 8, 0, 1);
  five.edges[0] = seg({2, 0}, {5, 0}, bit(Role::shaft));
  five.edges.insert(five.edges.begin() + 1, seg({5, 0}, {8, 0}, bit(Role::shaft)));
  EXPECT_FALSE(morph_mesh(m, normalized(five)).mesh);
  // Squashed to a twentieth: below the default area ratio limit.
  const MorphResult r = morph_mesh(m, normalized(ring(2, 8, 0, 0.05)));
  EXPECT_FALSE(r.mesh);
  EXPECT_NE(r.why.find("shrink"), std::string::npos) << r.why;
}
