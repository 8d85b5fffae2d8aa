// Contact of the axisymmetric solid with rigid parts: node weights, the smoothed augmented-Lagrangian
// pressure law, its residual and tangent, the multiplier (Uzawa) update and the contact state report.
#include "fem/axisymmetric_solid.hpp"

#include "fem/contact.hpp"
#include "fem/quadrature.hpp"
#include "fem/shape.hpp"

#include <algorithm>
#include <map>
#include <numbers>

namespace diaphragm::fem {

void AxisymmetricSolid::build_contact() {
  const auto& m = mesh();
  contact_nodes_.clear();
  double len = 0;
  int nedges = 0;
  const auto line = line_rule_gauss3();
  for (std::size_t k = 0; k < model_.contacts.size(); ++k) {
    const int tag = m.tag_index(model_.contacts[k].tag);
    std::map<int, double> weight;  // node -> reference area 2 pi R ds (consistent, positive for P2 edges)
    for (const auto& e : m.edges) {
      if (!m.edge_has(e, tag)) continue;
      const Eigen::Vector2d Xa = m.nodes[e.nodes[0]], Xb = m.nodes[e.nodes[1]], Xm = m.nodes[e.nodes[2]];
      len += (Xb - Xa).norm();
      ++nedges;
      for (const auto& lp : line) {
        const EdgeShape sh = edge_shape(lp.s);
        const Eigen::Vector2d X = sh.N[0] * Xa + sh.N[1] * Xb + sh.N[2] * Xm;
        const Eigen::Vector2d T = sh.dN[0] * Xa + sh.dN[1] * Xb + sh.dN[2] * Xm;
        // Weights of corner and mid nodes for an edge of the axis (R = 0 at a corner) stay positive.
        const double w = lp.weight * kTwoPi * std::max(X.x(), 0.0) * T.norm();
        for (int a = 0; a < 3; ++a) weight[e.nodes[a]] += w * sh.N[a];
      }
    }
    for (const auto& [node, w] : weight) contact_nodes_.push_back({static_cast<int>(k), node, std::max(w, 0.0)});
  }
  lambda_.assign(contact_nodes_.size(), 0.0);
  lambda_committed_ = lambda_;
  if (nedges > 0) {
    const double h = len / nedges;
    eps_ = model_.contact.penalty_factor * 3.0 * model_.material->shear_modulus() / h;
    gap_tol_ = model_.contact.gap_tolerance > 0 ? model_.contact.gap_tolerance : 0.01 * h;
  }
}

double AxisymmetricSolid::contact_pressure(double s, double& ds) const {
  // At the augmentation's fixed point the penetration is delta / eps = smoothing * gap_tol.
  return smoothed_contact_pressure(s, model_.contact.smoothing * eps_ * gap_tol_, ds);
}

void AxisymmetricSolid::add_contact(const Vector& u, Vector& r_full, SparseMatrix* K, const Vector* dgdt,
                                    Vector* kd) const {
  if (contact_nodes_.empty()) return;
  const auto& m = mesh();
  const double d = shaft_dof_ >= 0 ? u[shaft_dof_] : 0.0;
  const bool tangent = K || kd;
  for (std::size_t i = 0; i < contact_nodes_.size(); ++i) {
    const ContactNode& cn = contact_nodes_[i];
    const auto& part = model_.contacts[cn.pair].part;
    const bool moving = part.moves_with_shaft;
    // The part moves rigidly with the shaft: evaluate the gap at y = x - d e_z on the part as defined.
    const Eigen::Vector2d x = m.nodes[cn.node] + Eigen::Vector2d(u[2 * cn.node], u[2 * cn.node + 1]);
    const Eigen::Vector2d y = moving ? Eigen::Vector2d(x.x(), x.y() - d) : x;
    const GapEvaluation g = evaluate_gap(part, y);
    double dtn = 0;
    const double tn = contact_pressure(lambda_[i] - eps_ * g.gap, dtn);
    if (tn <= 0) continue;
    // Energy w / (2 eps) <lambda - eps g>^2: force on the node  +w tn n  (so the residual gets -w tn n), and
    // on the rigid part the opposite (its axial part acts on the shaft).
    const int dofs[3] = {2 * cn.node, 2 * cn.node + 1, moving ? shaft_dof_ : -1};
    double re[3] = {-cn.weight * tn * g.normal.x(), -cn.weight * tn * g.normal.y(), 0.0};
    if (moving) re[2] = cn.weight * tn * g.normal.y();
    double ke[9] = {0};
    if (tangent) {
      // d(-w tn n)/dy = w (eps n n^T - tn dn/dy); dy/dx = I, dy/dd = -e_z.
      const Eigen::Matrix2d M = cn.weight * (dtn * eps_ * g.normal * g.normal.transpose() - tn * g.dn_dx);
      for (int a = 0; a < 2; ++a)
        for (int b = 0; b < 2; ++b) ke[a * 3 + b] = M(a, b);
      if (moving) {
        for (int a = 0; a < 2; ++a) {
          ke[a * 3 + 2] = -M(a, 1);  // d r_a / d d
          ke[2 * 3 + a] = -M(1, a);  // d r_shaft / d x_a  (r_shaft = -(r_node)_z)
        }
        ke[8] = M(1, 1);
      }
    }
    scatter(dofs, 3, re, tangent ? ke : nullptr, r_full, K, dgdt, kd);
  }
}

bool AxisymmetricSolid::augment(const Vector& x) {
  const Vector u = full_state(x);
  bool again = false;
  if (self_) {
    // Uzawa on the self-contact, its multiplier a linear field on each slave edge: the pointwise update
    // <lambda - eps g> projected onto it (lumped); an edge without pairs lets go.
    const auto pos = positions(u);
    const auto pairs = self_pairs(pos, false);
    double worst = 0;
    for (const auto& p : pairs) worst = std::max(worst, -p.gap);
    // A multiplier left on a point that has opened (the surfaces parting: unloading) pushes across the gap
    // up to lambda / eps: a point pushed apart across more than the tolerance asks for an update too.
    bool opened = false;
    for (const auto& p : pairs) opened = opened || (p.gap > self_gap_tol_ && self_multiplier(p) > self_eps_ * p.gap);
    // A linear multiplier per edge cannot follow the pressure into a crease's tip, where the penetration
    // stays above the tolerance however often it is updated: the updates stop once they no longer lower the
    // deepest penetration by a tenth (what is left is reported, and the crossing gate bounds it).
    const bool progressing = self_last_worst_ < 0 || worst < 0.9 * self_last_worst_;
    self_last_worst_ = worst;
    if ((worst > self_gap_tol_ && progressing) || opened) {
      const double delta = model_.contact.smoothing * self_eps_ * self_gap_tol_;
      std::vector<double> num(self_lambda_.size(), 0.0), den(self_lambda_.size(), 0.0);
      double ds;
      for (const auto& p : pairs) {
        const double tn = smoothed_contact_pressure(self_multiplier(p) - self_eps_ * p.gap, delta, ds);
        const double l[2] = {0.5 * (1 - p.s), 0.5 * (1 + p.s)};
        for (int a = 0; a < 2; ++a) num[2 * p.part + a] += p.weight * l[a] * tn, den[2 * p.part + a] += p.weight * l[a];
      }
      for (std::size_t i = 0; i < self_lambda_.size(); ++i) self_lambda_[i] = den[i] > 0 ? num[i] / den[i] : 0.0;
      again = true;
    }
  }
  if (contact_nodes_.empty()) return again;
  const auto& m = mesh();
  const double d = shaft_dof_ >= 0 ? u[shaft_dof_] : 0.0;
  std::vector<double> gaps(contact_nodes_.size());
  double worst = 0;
  for (std::size_t i = 0; i < contact_nodes_.size(); ++i) {
    const ContactNode& cn = contact_nodes_[i];
    const auto& part = model_.contacts[cn.pair].part;
    Eigen::Vector2d y = m.nodes[cn.node] + Eigen::Vector2d(u[2 * cn.node], u[2 * cn.node + 1]);
    if (part.moves_with_shaft) y.y() -= d;
    gaps[i] = evaluate_gap(part, y).gap;
    worst = std::max(worst, -gaps[i]);
    // An opened node keeping its multiplier pushes across the gap up to lambda / eps.
    if (gaps[i] > gap_tol_ && lambda_[i] > eps_ * gaps[i]) worst = std::max(worst, gaps[i]);
  }
  if (worst <= gap_tol_) return again;
  // Uzawa update of the multipliers (Simo & Laursen 1992): lambda <- <lambda - eps g>.
  double ds;
  for (std::size_t i = 0; i < contact_nodes_.size(); ++i)
    lambda_[i] = contact_pressure(lambda_[i] - eps_ * gaps[i], ds);
  return true;
}

AxisymmetricSolid::ContactState AxisymmetricSolid::contact_state(const Vector& x) const {
  ContactState st;
  st.part_force_z.assign(model_.contacts.size(), 0.0);
  st.part_length.assign(model_.contacts.size(), 0.0);
  if (contact_nodes_.empty()) return st;
  const Vector u = full_state(x);
  const auto& m = mesh();
  const double d = shaft_dof_ >= 0 ? u[shaft_dof_] : 0.0;
  std::vector<std::map<int, bool>> active(model_.contacts.size());
  for (std::size_t i = 0; i < contact_nodes_.size(); ++i) {
    const ContactNode& cn = contact_nodes_[i];
    const auto& part = model_.contacts[cn.pair].part;
    Eigen::Vector2d y = m.nodes[cn.node] + Eigen::Vector2d(u[2 * cn.node], u[2 * cn.node + 1]);
    if (part.moves_with_shaft) y.y() -= d;
    const GapEvaluation g = evaluate_gap(part, y);
    double dtn = 0;
    const double tn = contact_pressure(lambda_[i] - eps_ * g.gap, dtn);
    if (tn <= 0) continue;
    ++st.active_nodes;
    st.max_penetration = std::max(st.max_penetration, -g.gap);
    st.force_r += cn.weight * tn * g.normal.x();
    st.force_z += cn.weight * tn * g.normal.y();
    st.part_force_z[cn.pair] += cn.weight * tn * g.normal.y();
    active[cn.pair][cn.node] = true;
  }
  for (std::size_t k = 0; k < model_.contacts.size(); ++k) {
    const int tag = m.tag_index(model_.contacts[k].tag);
    for (const auto& e : m.edges)
      if (m.edge_has(e, tag) && active[k].count(e.nodes[0]) && active[k].count(e.nodes[1]))
        st.part_length[k] += (m.nodes[e.nodes[1]] - m.nodes[e.nodes[0]]).norm();
  }
  return st;
}

}  // namespace diaphragm::fem
