// Cross-sections from DXF (mesh/dxf.hpp): the example RD's section written as LINE and ARC entities reads back
// to the same normalised profile (every edge's ends, radius, centre and roles to 1e-9 mm); a polyline with
// bulges gives the arcs a LINE/ARC drawing of the same shape gives; a rational quadratic SPLINE of a quarter
// circle flattens onto the circle within its tolerance; malformed drawings are one-line errors naming the
// file and the line or the entity.
#include "mesh/dxf.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <sstream>

#include "common/error.hpp"
#include "mesh/rolling_diaphragm.hpp"

using namespace diaphragm;
using namespace diaphragm::mesh;

namespace {

Profile read(const std::string& text, const DxfProfileOptions& o = {}) {
  std::istringstream in(text);
  return profile_from_dxf(read_dxf(in, "t.dxf"), o, "t.dxf");
}

// The same closed chain, whatever edge it starts with.
void expect_same(const Profile& a, const Profile& b, double tol) {
  ASSERT_EQ(a.edges.size(), b.edges.size());
  std::size_t shift = 0;
  for (; shift < b.edges.size(); ++shift)
    if ((a.edges[0].start - b.edges[shift].start).norm() < tol) break;
  ASSERT_LT(shift, b.edges.size());
  for (std::size_t i = 0; i < a.edges.size(); ++i) {
    const Edge& x = a.edges[i];
    const Edge& y = b.edges[(i + shift) % b.edges.size()];
    EXPECT_LT((x.start - y.start).norm(), tol) << i;
    EXPECT_LT((x.end - y.end).norm(), tol) << i;
    EXPECT_NEAR(x.radius, y.radius, tol) << i;
    EXPECT_EQ(x.centre.has_value(), y.centre.has_value()) << i;
    if (x.centre && y.centre) EXPECT_LT((*x.centre - *y.centre).norm(), tol) << i;
    EXPECT_EQ(x.tags, y.tags) << i;
  }
}

std::string exact(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string entities(const std::string& body) { return "0\nSECTION\n2\nENTITIES\n" + body + "0\nENDSEC\n0\nEOF\n"; }

std::string error_of(const std::string& text, const DxfProfileOptions& o = {}) {
  try {
    read(text, o);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(Dxf, TheExampleRollingDiaphragmRoundTripsToTheSameProfile) {
  const Profile rd = normalized(RollingDiaphragm{}.profile());
  ASSERT_GT(rd.edges.size(), 10u);
  expect_same(normalized(read(write_dxf(rd))), rd, 1e-9);
}

// A 4 x 2 mm rectangle with its top right corner rounded (r = 0.5): as a closed LWPOLYLINE with a bulge of
// tan(90 deg / 4) on the corner, and as LINEs with an ARC.
TEST(Dxf, PolylineBulgesAreArcs) {
  const double b = std::tan(std::numbers::pi / 8);
  const std::string poly = entities(
      "0\nLWPOLYLINE\n8\nfree\n90\n5\n70\n1\n10\n1\n20\n0\n10\n5\n20\n0\n10\n5\n20\n1.5\n42\n" + exact(b) +
      "\n10\n4.5\n20\n2\n10\n1\n20\n2\n");
  const std::string lines = entities(
      "0\nLINE\n8\nfree\n10\n1\n20\n0\n11\n5\n21\n0\n0\nLINE\n8\nfree\n10\n5\n20\n0\n11\n5\n21\n1.5\n"
      "0\nARC\n8\nfree\n10\n4.5\n20\n1.5\n40\n0.5\n50\n0\n51\n90\n"
      "0\nLINE\n8\nfree\n10\n4.5\n20\n2\n11\n1\n21\n2\n0\nLINE\n8\nfree\n10\n1\n20\n2\n11\n1\n21\n0\n");
  expect_same(normalized(read(poly)), normalized(read(lines)), 1e-9);
}

// The quarter circle of radius 2 about (3, 0) from (5, 0) to (3, 2) as a rational quadratic NURBS (weights 1,
// cos 45 deg, 1): every flattened point on the circle to round-off, every chord's sagitta within 1e-3 mm.
TEST(Dxf, SplinesFlattenWithinTheirTolerance) {
  const double w = std::sqrt(0.5);
  const std::string spline = "0\nSPLINE\n8\nfree\n71\n2\n72\n6\n73\n3\n40\n0\n40\n0\n40\n0\n40\n1\n40\n1\n40\n1\n"
                             "41\n1\n41\n" + exact(w) + "\n41\n1\n10\n5\n20\n0\n10\n5\n20\n2\n10\n3\n20\n2\n";
  std::istringstream in(entities(spline));
  const DxfDrawing d = read_dxf(in, "t.dxf", 1e-3);
  ASSERT_GE(d.edges.size(), 8u);
  for (const auto& e : d.edges) {
    EXPECT_NEAR((e.edge.start - Vec2(3, 0)).norm(), 2, 1e-12);
    const double chord = (e.edge.end - e.edge.start).norm();
    EXPECT_LE(2 - std::sqrt(4 - chord * chord / 4), 1.01e-3);
  }
  EXPECT_LT((d.edges.back().edge.end - Vec2(3, 2)).norm(), 1e-9);
}

TEST(Dxf, MalformedDrawingsAreOneLineErrorsNamingWhere) {
  const std::string ok_line = "0\nLINE\n8\nfree\n10\n1\n20\n0\n11\n5\n21\n0\n";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"0\nSECTION\n2\nHEADER\n0\nENDSEC\n0\nEOF\n", "no ENTITIES"},
      {entities("x\nLINE\n"), "group code"},
      {entities("0\nLINE\n8\nfree\n10\nabc\n20\n0\n11\n5\n21\n0\n"), "finite number"},
      {entities("0\nARC\n8\nfree\n10\n0\n20\n0\n40\n0\n50\n0\n51\n90\n"), "radius"},
      {entities("0\nLINE\n8\nfree\n10\n1\n20\n0\n11\n5\n"), "group 21 missing"},
      {entities(ok_line), "not closed"},
      {entities("0\nLINE\n8\nfree\n10\n1\n20\n0\n30\n2\n11\n5\n21\n0\n"), "z = 0"},
      {entities("0\nSPLINE\n8\nfree\n71\n2\n10\n0\n20\n0\n10\n1\n20\n1\n10\n2\n20\n0\n"), "knots"},
      {entities("0\nLINE\n8\nSECTION_A\n10\n1\n20\n0\n11\n5\n21\n0\n"), "names no boundary roles"},
      {entities("0\nTEXT\n8\nfree\n"), "no LINE, ARC"},
  };
  for (const auto& [text, needle] : cases) {
    const std::string m = error_of(text);
    EXPECT_NE(m.find(needle), std::string::npos) << "'" << needle << "' not in: " << m;
    EXPECT_EQ(m.rfind("t.dxf", 0), 0u) << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
  }
  // A layer mapped by name: the same edge is then tagged.
  DxfProfileOptions o;
  o.tags_by_layer["SECTION_A"] = bit(Role::free);
  EXPECT_NE(error_of(entities("0\nLINE\n8\nSECTION_A\n10\n1\n20\n0\n11\n5\n21\n0\n"), o).find("not closed"),
            std::string::npos);
}
