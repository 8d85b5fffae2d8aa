#include "mesh/rolling_diaphragm.hpp"
#include "mesh/param_checks.hpp"

#include <cmath>
#include <numbers>
#include <sstream>

#include "common/error.hpp"

namespace diaphragm::mesh {

namespace {

using diaphragm::num;
using detail::require_coordinate;
using detail::require_non_negative;

// Lengths: the messages say mm.
void require_positive(double v, const char* key) { detail::require_positive(v, key, "mm"); }

// Appends to a chain; pieces of (near) zero length left over by fillets that use up a whole side are dropped.
struct Chain {
  std::vector<Edge> edges;
  void line(const Vec2& a, const Vec2& b, RoleSet tags) {
    if ((b - a).norm() > 1e-12) edges.push_back({a, b, 0.0, std::nullopt, false, tags});
  }
  // Arc from a to b about c; ccw gives the direction.
  void arc(const Vec2& a, const Vec2& b, const Vec2& c, bool ccw, RoleSet tags) {
    if ((b - a).norm() <= 1e-12) return;
    const double R = (a - c).norm();
    edges.push_back({a, b, ccw ? R : -R, c, false, tags});
  }
};

}  // namespace

void RollingDiaphragm::validate() const {
  detail::require_diameter(bore_diameter, "bore_diameter");
  detail::require_diameter(piston_diameter, "piston_diameter");
  detail::require_dimension(wall_thickness, "wall_thickness");
  require_positive(skirt_length, "skirt_length");
  require_positive(flange_thickness, "flange_thickness");
  require_positive(flange_diameter, "flange_diameter");
  require_coordinate(piston_offset, "piston_offset");
  require_non_negative(fillet_radius, "fillet_radius");
  const double rb = bore_diameter / 2, rp = piston_diameter / 2, t = wall_thickness, rf = fillet_radius;
  if (!(rp < rb))
    throw InputError("piston_diameter", "must be smaller than bore_diameter (" + num(bore_diameter) + " mm), got " +
                                            num(piston_diameter) + " mm");
  // Two walls and the inner bend of the U must fit in the radial gap.
  if (!(t < (rb - rp) / 2))
    throw InputError("wall_thickness", num(t) +
                                           " mm leaves no inner radius for the convolution: the gap between piston "
                                           "and bore is " +
                                           num(rb - rp) + " mm, so the wall must be < " + num((rb - rp) / 2) + " mm");
  if (!(rf < rp))
    throw InputError("fillet_radius", "must be smaller than the piston radius (" + num(rp) + " mm), got " + num(rf));
  if (!(piston_offset - rf > -skirt_length))
    throw InputError("skirt_length", num(skirt_length) +
                                         " mm leaves no straight inner wall below the piston face at z = " +
                                         num(piston_offset) + " mm with fillet " + num(rf) + " mm");
  const double rho_c = rf > 0 ? rf + std::min(t, flange_thickness) : 0.0;  // convex fillet inside the flange corner
  if (!(skirt_length > std::max(rf, rho_c - flange_thickness)))
    throw InputError("skirt_length",
                     num(skirt_length) + " mm is too short for the bore-edge fillets (" + num(rf) + " mm)");
  if (!(flange_diameter / 2 > rb + rf))
    throw InputError("flange_diameter", "must exceed bore_diameter + 2 fillet_radius (" + num(bore_diameter + 2 * rf) +
                                            " mm), got " + num(flange_diameter) + " mm");
  if (moulded_diameter != 0) {
    require_positive(moulded_diameter, "moulded_diameter");
    if (!(moulded_diameter >= piston_diameter + t && moulded_diameter <= bore_diameter - t))
      throw InputError("moulded_diameter", "must lie between the walls' mid-surfaces, " + num(piston_diameter + t) +
                                               " to " + num(bore_diameter - t) + " mm, got " + num(moulded_diameter));
  }
  // The crown (up to z = piston_offset + t) must not run into the sleeve's bore edge, which is at r = rb.
  // Nothing else to check: crown and walls stay inside r < rb by construction.
}

Profile RollingDiaphragm::profile() const {
  validate();
  const double rb = bore_diameter / 2, rp = piston_diameter / 2, t = wall_thickness, rf = fillet_radius;
  const double zc = piston_offset, zf = -skirt_length, tf = flange_thickness, rfl = flange_diameter / 2;
  const double rm = 0.5 * (rp + rb);
  const double rho_c = rf > 0 ? rf + std::min(t, tf) : 0.0;
  const RoleSet shaft = bit(Role::shaft), contact = bit(Role::contact), wetted = bit(Role::wetted),
                clamp = bit(Role::clamp), free = bit(Role::free), axis = bit(Role::axis);
  const RoleSet piston_side = skirt_bonded ? shaft : contact;

  Chain c;
  // Counter-clockwise from the axis along the piston face, down the piston side, round the U, up the bore.
  const Vec2 A(0, zc), B(rp - rf, zc), C(rp, zc - rf), D(rp, zf), E(rb, zf), F(rb, -rf), G(rb + rf, 0);
  c.line(A, B, shaft);
  c.arc(B, C, Vec2(rp - rf, zc - rf), false, piston_side);
  c.line(C, D, piston_side);
  c.arc(D, E, Vec2(rm, zf), true, contact);
  c.line(E, F, contact);
  c.arc(F, G, Vec2(rb + rf, -rf), false, contact);
  // The flange: seat, rim, under the sleeve.
  const Vec2 H(rfl, 0), I(rfl, tf), J(rb + rf, tf);
  c.line(G, H, clamp);
  c.line(H, I, free);
  c.line(I, J, clamp);
  // Back down the liquid side: convex flange corner, outer wall, inner bend of the U, inner wall, crown top.
  const Vec2 J2(rb - t + rho_c, tf), K(rb - t, tf - rho_c), L(rb - t, zf), M(rp + t, zf), N(rp + t, zc - rf),
      O(rp - rf, zc + t), P(0, zc + t);
  c.line(J, J2, wetted | contact);  // may touch the sleeve's rounded edge
  c.arc(J2, K, Vec2(rb - t + rho_c, tf - rho_c), true, wetted | contact);
  c.line(K, L, wetted);
  c.arc(L, M, Vec2(rm, zf), false, wetted);
  c.line(M, N, wetted);
  if (rf > 0) {
    c.arc(N, O, Vec2(rp - rf, zc - rf), true, wetted);
  } else {
    c.line(N, Vec2(rp + t, zc + t), wetted);
    c.line(Vec2(rp + t, zc + t), O, wetted);
  }
  c.line(O, P, wetted);
  c.line(P, A, axis);
  Profile p{std::move(c.edges)};
  return normalized(p);
}

std::vector<RigidPart> RollingDiaphragm::rigid_parts() const {
  validate();
  const double rb = bore_diameter / 2, rp = piston_diameter / 2, rf = fillet_radius;
  const double zc = piston_offset, zf = -skirt_length, tf = flange_thickness, rfl = flange_diameter / 2;
  const double Ro = 0.5 * (rb - rp);
  // The surfaces reach 2 mm beyond the diaphragm (the piston side moves with the crown, the fold by half
  // the stroke, so this covers strokes down to about -4 mm).
  const double margin = 2.0, z_low = zf - Ro - margin;
  const RoleSet none = 0;
  std::vector<RigidPart> parts;
  {
    // Body to the right: along the face outwards, round the edge, down the side.
    Chain c;
    c.line(Vec2(0, zc), Vec2(rp - rf, zc), none);
    c.arc(Vec2(rp - rf, zc), Vec2(rp, zc - rf), Vec2(rp - rf, zc - rf), false, none);
    c.line(Vec2(rp, zc - rf), Vec2(rp, z_low), none);
    parts.push_back({"piston", RigidRole::piston, true, std::move(c.edges)});
  }
  {
    Chain c;
    c.line(Vec2(rb, z_low), Vec2(rb, -rf), none);
    c.arc(Vec2(rb, -rf), Vec2(rb + rf, 0), Vec2(rb + rf, -rf), false, none);
    c.line(Vec2(rb + rf, 0), Vec2(rfl + margin, 0), none);
    parts.push_back({"bore", RigidRole::bore, false, std::move(c.edges)});
  }
  {
    Chain c;
    c.line(Vec2(rfl + margin, tf), Vec2(rb + rf, tf), none);
    c.arc(Vec2(rb + rf, tf), Vec2(rb, tf + rf), Vec2(rb + rf, tf + rf), false, none);
    c.line(Vec2(rb, tf + rf), Vec2(rb, tf + rf + margin), none);
    parts.push_back({"sleeve", RigidRole::flange, false, std::move(c.edges)});
  }
  return parts;
}

double RollingDiaphragm::effective_area() const {
  const double dm = 0.5 * (bore_diameter + piston_diameter);
  return std::numbers::pi / 4 * dm * dm;
}

std::vector<FieldInfo> RollingDiaphragm::describe() const {
  return {
      {"bore_diameter", num(bore_diameter), "mm", "bore the outer wall rolls on"},
      {"piston_diameter", num(piston_diameter), "mm", "piston (shaft head) the crown and inner wall lie on"},
      {"wall_thickness", num(wall_thickness), "mm", "crown, wall and convolution thickness"},
      {"skirt_length", num(skirt_length), "mm", "depth of the U bend centre below the clamp face z = 0"},
      {"piston_offset", num(piston_offset), "mm", "z of the piston face at zero stroke"},
      {"flange_diameter", num(flange_diameter), "mm", "outer diameter of the clamped flange"},
      {"flange_thickness", num(flange_thickness), "mm", "axial thickness of the flange"},
      {"fillet_radius", num(fillet_radius), "mm", "piston head, bore and sleeve edge radius (0 = sharp)"},
      {"skirt_bonded", skirt_bonded ? "true" : "false", "", "inner wall bonded to the piston side"},
      {"natural_state", moulded ? "moulded" : "mounted", "", "the stress-free shape"},
      {"moulded_diameter", moulded ? num(moulded_mid_diameter()) : "-", moulded ? "mm" : "",
       "mid-surface diameter of the moulded skirt"},
  };
}

}  // namespace diaphragm::mesh
