// The liquid's pressure (fem/loads.hpp): a follower pressure on the wetted surface and, at each end of the
// wetted chain bonded to the shaft, the pressure on the shaft's rigid face inside it,
//   f = p d(s pi r^2 z)/du at the closing node
// (the z part acts on the shaft; the r part on a prescribed dof, a reaction only). Together they are the
// gradient of p V(u), V the volume the wetted surface bounds (wetted_volume.hpp), so the potential is -p V.
#include "fem/kinematics.hpp"
#include "fem/loads.hpp"
#include "fem/wetted_volume.hpp"

#include <numbers>

namespace diaphragm::fem {

void LiquidLoad::add(const LoadSite& site, double factor, LoadAssembly& out) const {
  const double p = factor * pressure_;
  add_follower_pressure(site, site.mesh.tag_index(tag_), p, out);
  if (!site.wetted) return;
  const Vector& u = out.state();
  for (const auto& c : site.wetted->closures()) {
    const double r = site.mesh.nodes[c.node].x() + u[2 * c.node], z = site.mesh.nodes[c.node].y() + u[2 * c.node + 1];
    const double fz = p * c.sign * std::numbers::pi * r * r, fr = p * c.sign * kTwoPi * r * z;
    const int dofs[2] = {2 * c.node + 1, 2 * c.node};
    const double re[2] = {-fz, -fr};
    out.add(dofs, 2, re, nullptr);
    out.add_force_level(fz * fz);
  }
}

std::optional<double> LiquidLoad::potential(const LoadSite& site, const Vector& u, double factor) const {
  if (!site.wetted) return std::nullopt;
  return -factor * pressure_ * site.wetted->volume(u);
}

}  // namespace diaphragm::fem
