#pragma once
// Self-contact of a section's own boundary: the geometry of a symmetric (two-pass) Gauss-point-to-segment
// formulation on the quadratic boundary edges. Every participating edge is slave at its Gauss points and
// master for the other edges' points; each pass carries half the weight, so the pair of passes is unbiased
// (COMSOL's source = destination, Abaqus's balanced master-slave) and an interface's forces are the same
// from either side. The gap of a slave point x_s to a master edge x_m(xi) is the normal distance at its
// closest-point projection,
//     g = (x_s - x_m(xi*)) . n(xi*),   (x_s - x_m(xi*)) . x_m'(xi*) = 0,
// n the master's outward normal (Wriggers 2006, Computational Contact Mechanics, Sec. 4.3 and 9.2); its
// first and second derivatives with respect to the six nodes' positions include the variation of the
// projection point xi* and of the normal of the curved edge (kinematics()).
//
// Which points may pair (the pitfalls of self-contact: a segment's own neighbours at a fold's tip, the other
// face of the same wall): the master's normal opposes the slave's (n_s . n_m < -opposing); the penetration
// is shallower than depth_factor times the local wall thickness (the other face of the same wall is a whole
// thickness "deep"); and within near_factor wall thicknesses of arc length along the boundary the boundary
// must turn concavely by more than 90 degrees between the two points (the flanks of a crease or of a closing
// fold face each other across the outside; the two sides of a convex bend face each other through the
// material and never pair). A slave point pairs with the closest admissible master. Knows no diaphragm.
// Units: mm.
#include "fem/linear_solver.hpp"
#include "mesh/mesh.hpp"

#include <Eigen/Core>

#include <array>
#include <vector>

namespace diaphragm::fem {

struct SelfContactSettings {
  bool enabled = true;
  double near_factor = 2.0;   // arc lengths within near_factor x the wall thickness need a concave turn to pair
  double depth_factor = 0.4;  // deepest penetration taken as contact, x the local wall thickness
  // Pairs need n_slave . n_master < -opposing: facing at more than about 91 degrees, so that a convex corner
  // pressed into a face pairs with it (its edge's normal at the corner, 90 degrees off the face's at first
  // touch, turns past it), while two faces meeting at a right angle (the corners of blocks meshed in contact)
  // do not.
  double opposing = 0.02;
  int chatter_limit = 5;      // master changes of one point within a load step before its master is frozen
  void validate() const;      // throws InputError naming the key
};

class SelfContactGeometry {
 public:
  // An integration point of a slave edge: parameter s on participating edge `edge` (an index into the mesh's
  // edges) at the current state.
  struct Pair {
    int edge = -1;           // slave edge
    int part = -1;           // its index among the participating edges
    double s = 0;            // on the slave edge, in (-1, 1)
    double weight = 0;       // half the reference area 2 pi R dS it represents (two passes), mm^2
    double length = 0;       // reference length it represents, mm
    double thickness = 0;    // local wall thickness (reference), mm
    int master = -1;         // master edge (index into the mesh's edges)
    double xi = 0;           // projection on the master, in [-1, 1] (a hair beyond at its ends)
    double gap = 0;          // mm, < 0 penetrating
  };
  // The gap of a pair and its derivatives with respect to the positions of the slave edge's nodes (a, b, m:
  // local dofs 0-5, r and z each) and the master edge's (6-11).
  struct Kinematics {
    std::array<int, 6> nodes{};
    double gap = 0;
    Eigen::Vector2d point = Eigen::Vector2d::Zero();   // the slave point's position
    Eigen::Vector2d normal = Eigen::Vector2d::Zero();  // the master's outward normal at the projection
    Eigen::Matrix<double, 12, 1> dg = Eigen::Matrix<double, 12, 1>::Zero();
    Eigen::Matrix<double, 12, 12> d2g = Eigen::Matrix<double, 12, 12>::Zero();
  };

  // edges: indices of the mesh's boundary edges that take part; linear: edges interpolate between their ends
  // only (the P1 element, whose mid-side nodes are unused).
  SelfContactGeometry(const mesh::Mesh& mesh, std::vector<int> edges, bool linear, const SelfContactSettings& s);

  const std::vector<int>& edges() const { return edges_; }
  bool linear() const { return linear_; }
  double mean_edge_length() const { return mean_length_; }
  // Local wall thickness of participating edge k (index into edges()): the distance to the opposite face in
  // the reference state, the least of its Gauss points', mm.
  double thickness(int k) const { return thickness_[k]; }

  // Where each participating edge is cut into pieces (parameters from -1 to 1): at the projections of the
  // ends of the masters that face it. Segment to segment: each piece gets Gauss points (below), so the pass
  // that takes a body as master integrates its shape functions exactly on a flat interface (the patch test)
  // though its edges do not match the slave's. An edge's first and last pieces take Gauss-Radau points, an uncut
  // edge Gauss-Lobatto's, the rest Gauss's (quadrature.hpp): an edge's ends, the section's corners among them,
  // are integration points (a convex corner pressed into a face is held by its own point, not left between
  // two Gauss points to penetrate), the cuts between pieces, which move with the state, never are.
  using Segmentation = std::vector<std::vector<double>>;
  Segmentation segmentation(const std::vector<Eigen::Vector2d>& x, double search_gap) const;
  // The integration points of the pieces `cuts` at the deformed node positions x (one per mesh node) that
  // pair with a master at a gap of at most search_gap: the active ones and those close enough to become
  // active soon. The solid holds the pieces of the state a load step starts from through the step, so the
  // points do not move with the iterates and the residual and tangent are the energy's exact derivatives.
  // restrict_to: per participating edge,
  // the masters it may pair with (a frozen edge's, empty: any), or null.
  //
  // allow: the (slave edge, master edge) pairs that were approached from outside, or null for any. A pair
  // acts only once it was seen at a gap no deeper than `approach` (Wriggers 2006, Sec. 4.1: contact is
  // established from an open gap), and from then on while it is found: a pair deeper than `approach` that is
  // not in `allow` is passed over. The caller adds the pairs found to it. The other face of a wall starts a
  // whole thickness "deep" and never pairs, however thin the wall is stretched (a membrane inflated to a
  // quarter of its thickness), and neither do the two sides of a convex fold. With every evaluated state
  // free of crossings (the solid's barrier), a penetration can only grow from a shallower one, so a pair seen
  // at any evaluated state counts. A master may slide on by two edges along its boundary.
  using PairSet = std::vector<std::pair<int, int>>;  // sorted
  std::vector<Pair> find(const std::vector<Eigen::Vector2d>& x, double search_gap, const Segmentation& cuts,
                         const PairSet* allow, double approach,
                         const std::vector<std::vector<int>>* restrict_to = nullptr) const;
  // Whether (slave, master), or slave with a master within two edges of it along its boundary, is in set.
  bool allowed(const PairSet& set, int slave, int master) const;
  // The same slave point and master at other positions: xi and gap anew; false when the projection leaves
  // the master.
  bool reproject(Pair& p, const std::vector<Eigen::Vector2d>& x) const;
  // second: also the second derivative.
  Kinematics kinematics(const Pair& p, const std::vector<Eigen::Vector2d>& x, bool second) const;

 private:
  struct EdgeInfo {
    int loop = -1;
    double arc_start = 0, length = 0;  // reference arc length along the loop at the edge's start, its length
    int part = -1;                     // index into edges_, or -1 when the edge does not take part
    int position = 0;                  // in its loop
  };
  // The angle the tangent has turned through along each loop, current state.
  struct Turning {
    std::vector<double> at_start;  // per mesh edge
    std::vector<double> total;     // per loop
  };
  Turning turning(const std::vector<Eigen::Vector2d>& x) const;
  // Per participating edge, the mesh edges whose boxes (grown by the reach) overlap its own; sorted.
  std::vector<std::vector<int>> candidates(const std::vector<Eigen::Vector2d>& x, double search_gap) const;
  double turning_at(const Turning& T, const std::vector<Eigen::Vector2d>& x, int edge, double s) const;
  // Closest point of y on edge e; false when it lies beyond the edge's ends (by more than `beyond`).
  bool project(const std::vector<Eigen::Vector2d>& x, int e, const Eigen::Vector2d& y, double& xi,
               double beyond = 1e-6) const;
  // Whether slave point (edge, s) may pair with (master, xi) (facing normals, not deeper than the wall); its gap
  // and distance.
  bool admissible(const std::vector<Eigen::Vector2d>& x, int edge, double s, double thickness, int master,
                  double xi, double& gap, double& distance) const;
  // Whether the shorter boundary arc between them, if within near_factor wall thicknesses, turns concavely by
  // more than 90 degrees.
  bool across_concave_turn(const std::vector<Eigen::Vector2d>& x, const Turning& T, int edge, double s,
                           double thickness, int master, double xi) const;

  const mesh::Mesh* mesh_;
  std::vector<int> edges_;
  bool linear_;
  SelfContactSettings settings_;
  std::vector<double> thickness_;        // per participating edge
  std::vector<EdgeInfo> info_;           // per mesh edge
  std::vector<std::vector<int>> loops_;  // mesh edges in boundary order
  std::vector<double> loop_length_;
  double mean_length_ = 0;
};

// The interface's state: what the report says of the self-contact at a station.
struct SelfContactState {
  int active_points = 0;
  double length_mm = 0;            // reference length of the interface in contact (each face counted once)
  double max_penetration_mm = 0;   // >= 0
  double max_penetration_rel = 0;  // the same over the local wall thickness
  Eigen::Vector2d where = Eigen::Vector2d::Zero();  // deformed (r, z) of the deepest point
  int frozen_points = 0;           // points whose master was frozen for chattering in the last step
  // Every active slave point: deformed position, contact pressure (MPa, per reference area) and gap (mm).
  struct ActivePoint {
    Eigen::Vector2d at = Eigen::Vector2d::Zero();
    double pressure = 0, gap = 0;
  };
  std::vector<ActivePoint> points;
};

}  // namespace diaphragm::fem
