#pragma once
// The gap between a point and a rigid analytic surface, with the derivatives a consistent contact tangent
// needs (Wriggers 2006, Computational Contact Mechanics, Sec. 4.1: normal gap g = (x - x_closest) . n;
// dg/dx = n; d2g/dx2 = dn/dx, which for an arc of the surface is +-(t t^T)/rho and zero for a segment).
#include "mesh/rigid.hpp"

#include <Eigen/Core>

namespace diaphragm::fem {

struct GapEvaluation {
  double gap = 0;                                 // mm, > 0 separated, < 0 penetrating
  Eigen::Vector2d normal = Eigen::Vector2d::Zero();  // unit outward normal of the rigid body
  Eigen::Matrix2d dn_dx = Eigen::Matrix2d::Zero();   // derivative of the normal w.r.t. the point
};

// Gap of point y (mm) to the part's surface.
GapEvaluation evaluate_gap(const mesh::RigidPart& part, const Eigen::Vector2d& y);

// The contact pressure of the augmented gap s = lambda - eps g (MPa), <s> made C1 by a quadratic on the
// penetrating side: s^2 / (4 delta) for 0 < s < 2 delta, then s - delta; ds = d/ds. Nothing acts at a zero
// or open gap, so a mounted state stays force-free; Newton converges through contact switching instead of
// cycling on the kink; the augmentation absorbs the offset delta.
double smoothed_contact_pressure(double s, double delta, double& ds);
// Its antiderivative Phi (Phi' = the pressure): s^3 / (12 delta), then (s - delta)^2 / 2 + delta^2 / 6.
double smoothed_contact_potential(double s, double delta);

}  // namespace diaphragm::fem
