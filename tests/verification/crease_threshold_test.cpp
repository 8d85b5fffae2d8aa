// The creasing threshold, the way Hong, Zhao & Suo (Appl. Phys. Lett. 95, 111901, 2009)
// found it: a block compressed along its free surface, with a crease of depth L prescribed at a symmetry
// plane; past their strain 0.35 the crease has less energy than the smooth surface, so the force that holds
// it at depth L changes sign there.
#include "fem/solve.hpp"
#include "materials/rubber.hpp"
#include "mesh/mesher.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <optional>
#include <string>

using namespace diaphragm;
using namespace diaphragm::fem;

namespace {

mesh::Edge seg(mesh::Vec2 a, mesh::Vec2 b, mesh::Role r) { return {a, b, 0.0, std::nullopt, false, mesh::bit(r)}; }

// Half a block, 2 mm wide and 2 mm high, its right side r = rc the crease's symmetry plane (held radially),
// far from the axis (R0 = 100 mm: the hoop stretch stays within 0.8 % of 1, plane strain to that accuracy),
// on a frictionless substrate (z = 0) and compressed along its free top surface by moving the inner face
// r = R0 outwards by eps W. The top surface's point on the symmetry plane (a 0.01 mm edge bonded to a rigid
// shaft) is held L = 0.2 mm below where the smooth state has it: the surface folds onto the symmetry plane
// (frictionless contact with a rigid wall there: the mirror half's flank) into a crease of depth L.
constexpr double kR0 = 100, kW = 2, kH = 2, kL = 0.2, kSize = 0.05, kDelta = 0.01;

// The force holding the crease (N, on the shaft, > 0 pulling the point back up: the crease would go deeper),
// or nothing where a solve did not converge.
std::optional<double> crease_force(double eps, std::string& why) {
  using mesh::Role;
  const double rc = kR0 + kW;
  mesh::Profile p;
  p.edges = {
      seg({kR0, 0}, {rc, 0}, Role::clamp),          seg({rc, 0}, {rc, kH}, Role::wetted),
      seg({rc, kH}, {rc - kDelta, kH}, Role::shaft), seg({rc - kDelta, kH}, {kR0, kH}, Role::contact),
      seg({kR0, kH}, {kR0, 0}, Role::free),
  };
  mesh::MeshOptions mo;
  mo.size = kSize;
  mo.min_elements_through_thickness = 0;
  Model m;
  m.mesh = std::make_shared<mesh::Mesh>(mesh::mesh_section(p, mo).mesh);
  m.material = materials::rubber_from_shore("HNBR70", 70, 0.25).make();
  m.displacements = {{"clamp", kZ, 0.0}, {"wetted", kR, 0.0}, {"free", kR, eps * kW}};
  mesh::RigidPart wall;
  wall.name = "mirror";
  wall.surface = {seg({rc, -1}, {rc, 2 * kH + 2}, Role::free)};  // upwards: the wall lies at r > rc
  m.contacts = {{"contact", wall}};
  m.contact.self.enabled = false;  // the flank meets its mirror image, the wall
  auto ls = make_linear_solver("ldlt");
  LoadSteppingOptions st;
  st.initial_step = st.max_step = 0.05;
  // 1. The smooth state (no shaft, the whole top free): the top point's height u0 on the symmetry plane.
  Vector x;
  {
    AxisymmetricSolid smooth(m);
    x = Vector::Zero(smooth.size());
    const auto s = step_load(smooth, *ls, x, NewtonOptions{}, st);
    if (!s.completed) {
      why = "smooth state: " + s.failure;
      return std::nullopt;
    }
    smooth.set_parameter(1.0);
    const auto pos = smooth.deformed_nodes(x);
    for (std::size_t a = 0; a < pos.size(); ++a)
      if ((smooth.mesh().nodes[a] - Eigen::Vector2d(rc, kH)).norm() < 1e-12) m.shaft = RigidShaft{"shaft", false, pos[a].y() - kH - kL};
  }
  // 2. The crease: the point driven to u0 - L with the compression (path-independent: the law is
  // hyperelastic, the contact frictionless). At L = 0 the force would be 0, so its sign at L is that of the
  // energy's secant slope, the crease's energy against the smooth surface's.
  AxisymmetricSolid solid(m);
  x = Vector::Zero(solid.size());
  const auto s = step_load(solid, *ls, x, NewtonOptions{}, st);
  if (!s.completed) {
    why = "crease: " + s.failure;
    return std::nullopt;
  }
  solid.set_parameter(1.0);
  return solid.shaft_force(x);
}

// The first strain of `candidates` whose solves converge, with its force.
std::optional<std::pair<double, double>> first_converging(std::initializer_list<double> candidates) {
  for (double e : candidates) {
    std::string why;
    const auto f = crease_force(e, why);
    if (f) {
      std::printf("  eps %.2f: force holding a crease of depth %.1f mm: %+.3f N\n", e, kL, *f);
      return std::make_pair(e, *f);
    }
    std::printf("  eps %.2f: no result (%s)\n", e, why.substr(0, 120).c_str());
  }
  return std::nullopt;
}

}  // namespace

// Tolerance 10 % of 0.35 (the acceptance's): the crease is 10 % of the block's height deep (HZS's threshold is
// the limit of a small crease in a half-space; a finite one in a finite block shifts it by a few %), the tip
// is resolved by four elements, and the zero is interpolated linearly over 0.1 in strain, where the force is
// nearly linear (measured: -47.0, -24.3 and +29.2 N at 0.30, 0.33 and 0.39: 0.357). Below and above, the
// first of three neighbouring strains whose solves converge is used (the contact at the fold's tip makes the
// odd path fail to converge).
TEST(CreaseThreshold, APrescribedCreaseLowersTheEnergyPastHongZhaoSuosStrain) {
  const auto below = first_converging({0.30, 0.31, 0.29});
  const auto above = first_converging({0.40, 0.39, 0.41});
  ASSERT_TRUE(below && above);
  EXPECT_LT(below->second, 0) << "at eps = " << below->first << " the crease must be pushed in";
  EXPECT_GT(above->second, 0) << "at eps = " << above->first << " the crease must be held back";
  const double onset = below->first + (above->first - below->first) * below->second / (below->second - above->second);
  std::printf("  the crease lowers the energy from eps = %.3f (Hong, Zhao & Suo 2009: 0.35)\n", onset);
  EXPECT_NEAR(onset, 0.35, 0.035);
}
