#pragma once
// Cross-sections of axisymmetric parts in the (r, z) half-plane: a closed chain of straight segments and
// circular arcs, each edge tagged with its boundary role(s). Units: mm. No CGAL, no input format here: the
// application builds a Profile from TOML, the diaphragm builders from their parameter structs.
#include "common/format.hpp"

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace diaphragm::mesh {

using Vec2 = Eigen::Vector2d;  // (r, z), mm

// A point as "(r, z)" in messages (common/format.hpp).
using diaphragm::point;
inline std::string point(const Vec2& p) { return diaphragm::point(p.x(), p.y()); }

// Boundary roles. The numeric value is the bit index in a RoleSet and also the tag index the mesher gives the
// role in Mesh::tag_names (all six are always present, in this order, so indices are stable across meshes).
enum class Role : int {
  axis = 0,     // lies on the symmetry axis r = 0
  clamp = 1,    // held by the sleeve/flange
  shaft = 2,    // bonded to the rigid shaft (piston head, centre plate)
  wetted = 3,   // in contact with the liquid
  contact = 4,  // may touch a rigid part
  free = 5,     // traction free
};
inline constexpr int kRoleCount = 6;
inline constexpr std::array<std::string_view, kRoleCount> kRoleNames{"axis",   "clamp",   "shaft",
                                                                     "wetted", "contact", "free"};
using RoleSet = std::uint32_t;  // bit i set <=> Role(i)
constexpr RoleSet bit(Role r) { return RoleSet{1} << static_cast<int>(r); }
constexpr bool has(RoleSet s, Role r) { return (s & bit(r)) != 0; }
std::string_view role_name(Role r);
std::optional<Role> role_from_name(std::string_view name);  // nullopt for an unknown name
std::string role_names(RoleSet s);                          // e.g. "wetted+contact"; "" for none

// One edge of a profile: a straight segment when radius == 0, otherwise a circular arc from start to end.
struct Edge {
  Vec2 start{0.0, 0.0};
  Vec2 end{0.0, 0.0};
  // Arc radius, mm: > 0 the arc runs counter-clockwise about its centre, < 0 clockwise, 0 = straight.
  double radius = 0.0;
  // Arc centre (optional). When given, both ends must lie |radius| from it, and it selects the minor or the
  // major arc. When absent the arc spans at most a half circle unless large_arc is set.
  std::optional<Vec2> centre;
  bool large_arc = false;
  RoleSet tags = 0;

  bool is_arc() const { return radius != 0.0; }
};

// Resolved geometry of an arc: centre, radius > 0, start angle and signed sweep (radians, > 0 counter-clockwise).
struct ArcGeometry {
  Vec2 centre{0.0, 0.0};
  double radius = 0.0;
  double start_angle = 0.0;
  double sweep = 0.0;
};

// A closed chain: edges[i].end == edges[i + 1].start and the last edge ends where the first starts.
struct Profile {
  std::vector<Edge> edges;

  // Throws diaphragm::InputError keyed "segments[i].<field>" (start, end, radius, centre, tags) or "segments"
  // for: fewer than two edges, non-finite or r < 0 points (arcs bulging into r < 0 included), zero-length edges,
  // radii shorter than half the chord or centres not equidistant from the ends, missing tags, gaps between
  // consecutive edges (open chain), cusps, crossing or touching edges, zero enclosed area.
  void validate() const;
  // Length scale for geometric tolerances: 1e-9 times the bounding-box diagonal (at least 1e-12 mm).
  double tolerance() const;
};

// Checks one edge's own geometry, keyed "segments[i].<field>": non-zero length, a finite radius, a centre
// only on arcs and then |radius| from both ends, otherwise |radius| at least half the chord. Shared by
// Profile::validate and RigidPart::validate.
void validate_edge_shape(const Edge& e, std::size_t i, double tol);

// A validated copy: counter-clockwise (domain to the left of every edge), every arc with its centre filled
// in, and the axis role added to straight edges lying on r = 0. Throws like Profile::validate.
Profile normalized(const Profile& p);

// Geometry of one edge; arc_geometry() requires a valid arc (see Profile::validate).
ArcGeometry arc_geometry(const Edge& e);
double length(const Edge& e);
Vec2 point_at(const Edge& e, double s);    // s in [0, 1]: by length for segments, by angle for arcs
Vec2 tangent_at(const Edge& e, double s);  // unit tangent from start to end
double curvature(const Edge& e);           // signed: 1/radius (> 0 turning left), 0 for segments
Edge reversed(const Edge& e);              // same curve traversed end -> start, same tags
// The parallel curve at signed distance d to the left (arcs keep their centre); throws std::invalid_argument
// when an arc would collapse (radius <= 0).
Edge offset(const Edge& e, double d);
// Parameter s of the point of e nearest to p (clamped to [0, 1]; arcs by angle).
double project(const Edge& e, const Vec2& p);

// Exact integrals over the region enclosed by a counter-clockwise profile (Green's theorem, arcs in closed
// form): area (mm^2) and volume of revolution 2 pi int r dA (mm^3). Clockwise profiles give negative values.
double area(const Profile& p);
double volume_of_revolution(const Profile& p);
// Total length of the edges carrying role r, mm.
double tag_length(const Profile& p, Role r);

// Polygon approximation: points of e from start to end inclusive, every chord within chord_tolerance (mm)
// of the arc; one chord for segments.
std::vector<Vec2> polygonize(const Edge& e, double chord_tolerance);
// Closed polygon of the whole profile (first point not repeated).
std::vector<Vec2> polygonize(const Profile& p, double chord_tolerance);

// Smallest wall thickness of a counter-clockwise profile, mm: the shortest distance from a boundary point
// along the inward normal to the boundary beyond, sampled along every edge (edges adjacent to the sampled one
// are ignored so corners do not count). 0 when no ray finds an opposite wall.
double estimate_thickness(const Profile& p);

// A documented parameter for echoing a resolved configuration.
struct FieldInfo {
  std::string name;
  std::string value;
  std::string unit;
  std::string description;
};

}  // namespace diaphragm::mesh
