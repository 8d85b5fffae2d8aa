#include "calib/moulded_state.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace diaphragm::calib {

fem::NaturalState moulded_state(const mesh::RollingDiaphragm& rd) {
  const double rb = rd.bore_diameter / 2, rp = rd.piston_diameter / 2, t = rd.wall_thickness, rf = rd.fillet_radius;
  const double zc = rd.piston_offset, zf = -rd.skirt_length, rm = 0.5 * (rp + rb);
  const double Rm = rd.moulded_mid_diameter() / 2;
  const double rho = 0.5 * (rb - rp) - 0.5 * t;  // the U's mid-surface radius
  const double shift_p = rp + 0.5 * t - Rm;       // piston wall: r_moulded = r - shift_p
  const double shift_b = rb - 0.5 * t - Rm;       // the flange is moulded this much further in
  const double half_pi = std::numbers::pi / 2;
  return [=](const Eigen::Vector2d& X) {
    const double r = X.x(), z = X.y();
    fem::Prestrain p;
    p.active = true;
    double ls = 1, r_nat = r;
    if (z < zf) {
      // The U: polar angle from its bottom, distance from the mid-surface towards the outer face.
      const Eigen::Vector2d d(r - rm, z - zf);
      const double phi = std::atan2(d.x(), -d.y()), zeta = d.norm() - rho;
      ls = (rho + zeta) / rho;
      r_nat = Rm - zeta;
      p.c = std::cos(phi), p.s = std::sin(phi);
    } else if (r < rm) {
      // Piston side: wall, then the fillet over the piston's edge (centre (rp - rf, zc - rf)), then the crown.
      const Eigen::Vector2d d(r - (rp - rf), z - (zc - rf));
      double g = 1;  // the share of the wall's shift
      if (z > zc - rf && r > rp - rf - 1e-12) {
        const double psi = std::atan2(d.y(), std::max(d.x(), 0.0));
        g = std::clamp(1 - psi / half_pi, 0.0, 1.0);
        p.c = -d.y() / std::max(d.norm(), 1e-300), p.s = d.x() / std::max(d.norm(), 1e-300);
      } else if (z > zc - rf) {
        g = 0;  // the crown
      } else {
        p.c = 0, p.s = 1;
      }
      r_nat = r - g * shift_p;
    } else {
      // Bore side: wall (turned inside out), then the fillet over the bore's edge (centre (rb + rf, -rf)),
      // then the flange (shifted).
      const Eigen::Vector2d d(r - (rb + rf), z + rf);
      double b = 0;  // the share of the flange's shift (against the wall's inversion)
      if (z > -rf && r < rb + rf) {
        const double psi = std::atan2(std::max(d.y(), 0.0), -d.x());
        b = std::clamp(psi / half_pi, 0.0, 1.0);
        p.c = -d.y() / std::max(d.norm(), 1e-300), p.s = d.x() / std::max(d.norm(), 1e-300);
      } else if (z > -rf) {
        b = 1;
      } else {
        p.c = 0, p.s = 1;
      }
      const double zeta = r - (rb - 0.5 * t);
      r_nat = (1 - b) * (Rm - zeta) + b * (r - shift_b);
    }
    p.along = ls;
    p.hoop = r_nat == r ? 1.0 : r / r_nat;  // (the crown, where the axis has r = 0)
    p.normal = 1 / (p.along * p.hoop);
    return p;
  };
}

}  // namespace diaphragm::calib
