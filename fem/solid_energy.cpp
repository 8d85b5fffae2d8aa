// The total potential energy of the axisymmetric solid, whose gradient in the free unknowns is the residual
// (axisymmetric_solid.hpp):
//   Pi(x) = sum_q w_q [W_iso(F) + p J - G(p)]                (mixed; W(F) for displacement-only elements)
//         + sum_a (w_a / eps) Phi(lambda_a - eps g_a)        (contact, Phi' = the smoothed pressure)
//         + the self-contact's penalty energy                (solid_self_contact.cpp)
//         + sum over loads of their potentials               (Load::potential: -p V for the liquid, -F x_shaft ...)
// with the multipliers held. Used for exact energy differences (the energy a snap releases); a load without a
// potential (a follower pressure on an open surface) leaves the solid without one.
#include "fem/axisymmetric_solid.hpp"
#include "fem/contact.hpp"

#include <cmath>

namespace diaphragm::fem {

std::optional<double> AxisymmetricSolid::potential_energy(const Vector& x) const {
  const std::optional<double> stored = stored_energy(x);
  if (!stored) return std::nullopt;
  const Vector u = full_state(x);
  const LoadSite site = load_site();
  double external = 0;  // the loads' work: minus their potentials
  for (const auto& load : loads_) {
    const std::optional<double> e = load->potential(site, u, load_factor(load->history()));
    if (!e) return std::nullopt;
    external -= *e;
  }
  return *stored - external;
}

std::optional<double> AxisymmetricSolid::stored_energy(const Vector& x) const {
  const Vector u = full_state(x);
  const ElementLayout layout = element_layout();
  const auto& mat = *model_.material;
  const auto& vol = mat.vol();
  double strain = 0;
  int dofs[kMaxElementDofs];
  double ue[kMaxElementDofs];
  materials::AxisymmetricResponse resp;
  const double a_pre = prestrain_factor();
  for (int e = 0; e < n_el_; ++e) {
    const int n = element_dofs(e, dofs);
    for (int i = 0; i < n; ++i) ue[i] = u[dofs[i]];
    for (int q = 0; q < nq_; ++q) {
      const QuadraturePoint& Q = qp_[static_cast<std::size_t>(e) * nq_ + q];
      const Mat3 F0 = point_F(Q, layout, ue);
      const double J = F0.determinant();
      if (!(J > 0) || !std::isfinite(J)) return std::nullopt;
      const Mat3 F = elastic_F(Q, F0, a_pre);  // W(F P0): the natural state's volume is constrained (J_e)
      if (layout.mixed) {
        mat.iso().evaluate_axisymmetric(F, resp, false);
        const double p = point_pressure(Q, layout, ue);
        strain += Q.w * (resp.W + p * (F.determinant()) - vol.G(p));
      } else {
        mat.evaluate_axisymmetric(F, resp, false);
        strain += Q.w * resp.W;
      }
    }
  }
  // Contact: (w / eps) Phi(lambda - eps g), Phi the antiderivative of the pressure law (contact.hpp).
  double contact = 0;
  const double delta = model_.contact.smoothing * eps_ * gap_tol_;
  const auto& m = mesh();
  const double d = shaft_dof_ >= 0 ? u[shaft_dof_] : 0.0;
  for (std::size_t i = 0; i < contact_nodes_.size(); ++i) {
    const ContactNode& cn = contact_nodes_[i];
    const auto& part = model_.contacts[cn.pair].part;
    Eigen::Vector2d y = m.nodes[cn.node] + Eigen::Vector2d(u[2 * cn.node], u[2 * cn.node + 1]);
    if (part.moves_with_shaft) y.y() -= d;
    const double s = lambda_[i] - eps_ * evaluate_gap(part, y).gap;
    contact += cn.weight / eps_ * smoothed_contact_potential(s, delta);
  }
  return strain + contact + self_contact_energy(u);
}

}  // namespace diaphragm::fem
