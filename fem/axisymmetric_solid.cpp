#include "fem/axisymmetric_solid.hpp"

// Setup of the axisymmetric solid (dofs, quadrature data, sparsity pattern), the assembly loop over
// elements and the operator interface. The point kernel is in point_kernel.cpp, the loads' place in the
// assembly in solid_loads.cpp (the loads themselves: loads.hpp), contact in solid_contact.cpp, stress recovery
// in stress_recovery.cpp.
#include "fem/axisymmetric_solid.hpp"

#include "common/error.hpp"
#include "common/parallel_for.hpp"
#include "fem/loads.hpp"
#include "fem/quadrature.hpp"
#include "fem/shape.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace diaphragm::fem {

AxisymmetricSolid::AxisymmetricSolid(Model model) : model_(std::move(model)) {
  model_.validate();
  cell_ = mesh().shape();
  n_el_ = static_cast<int>(mesh().element_count());
  set_threads(0);
  build_dofs();
  loads_ = model_.loads;
  if (model_.liquid) loads_.push_back(std::make_shared<LiquidLoad>(model_.liquid->tag, model_.liquid->pressure));
  if (model_.shaft && model_.shaft->force_control) loads_.push_back(std::make_shared<ShaftForce>(model_.shaft->value));
  for (const auto& load : loads_) load->check(load_site());
  build_geometry();
  build_contact();
  build_self_contact();
  build_pattern();
  if (model_.liquid) {
    wetted_ = std::make_unique<WettedVolume>(mesh(), model_.liquid->tag, shaft_nodes_, [this](int node) {
      return eq_[2 * node] < 0 && eq_[2 * node + 1] < 0 && prescribed_[2 * node] == 0 && prescribed_[2 * node + 1] == 0;
    });
    V0_ = wetted_->volume(Vector::Zero(static_cast<Eigen::Index>(eq_.size())));
  }
}

std::vector<int> AxisymmetricSolid::tag_nodes(const std::string& tag) const {
  const auto& m = mesh();
  const int t = m.tag_index(tag);
  std::vector<int> nodes;
  for (const auto& e : m.edges)
    if (m.edge_has(e, t)) {
      nodes.push_back(e.nodes[0]);
      nodes.push_back(e.nodes[1]);
      if (model_.element != ElementType::DisplacementP1) nodes.push_back(e.nodes[2]);
    }
  std::sort(nodes.begin(), nodes.end());
  nodes.erase(std::unique(nodes.begin(), nodes.end()), nodes.end());
  return nodes;
}

void AxisymmetricSolid::build_dofs() {
  const auto& m = mesh();
  n_nodes_ = static_cast<int>(m.nodes.size());
  const bool mixed = model_.element == ElementType::TaylorHoodP2P1;
  const std::vector<bool> vertex = m.vertex_flags();
  pdof_of_node_.assign(n_nodes_, -1);
  n_pdofs_ = 0;
  if (mixed)
    for (int a = 0; a < n_nodes_; ++a)
      if (vertex[a]) pdof_of_node_[a] = n_pdofs_++;
  const bool has_shaft = model_.shaft.has_value();
  const int ndof = 2 * n_nodes_ + n_pdofs_ + (has_shaft ? 1 : 0);
  shaft_dof_ = has_shaft ? 2 * n_nodes_ + n_pdofs_ : -1;
  std::vector<bool> fixed(ndof, false);
  prescribed_ = Vector::Zero(ndof);
  // Nodes on the axis: u_r = 0 (the hoop stretch r/R stays finite only if r vanishes with R).
  double rmax = 0;
  for (const auto& X : m.nodes) rmax = std::max(rmax, std::abs(X.x()));
  for (int a = 0; a < n_nodes_; ++a)
    if (std::abs(m.nodes[a].x()) <= 1e-12 * rmax) fixed[2 * a] = true;
  // Unused nodes (mid-side and centre nodes of the linear element) are held at zero.
  std::vector<bool> used(n_nodes_, false);
  const int nn = element_layout().nn;
  for (int e = 0; e < n_el_; ++e)
    for (int k = 0; k < nn; ++k) used[element_nodes(e)[k]] = true;
  for (int a = 0; a < n_nodes_; ++a)
    if (!used[a]) fixed[2 * a] = fixed[2 * a + 1] = true;
  for (const auto& d : model_.displacements)
    for (int a : tag_nodes(d.tag)) {
      fixed[2 * a + d.component] = true;
      if (!(std::abs(m.nodes[a].x()) <= 1e-12 * rmax && d.component == kR)) prescribed_[2 * a + d.component] = d.value;
    }
  // The rigid shaft: u_r = 0 on its nodes (bonded), and one axial displacement shared by them all.
  std::vector<int> alias(ndof, -1);
  shaft_nodes_.clear();
  if (has_shaft) {
    if (!model_.shaft->tag.empty()) shaft_nodes_ = tag_nodes(model_.shaft->tag);
    const bool fc = model_.shaft->force_control;
    for (int a : shaft_nodes_) {
      fixed[2 * a] = true;
      prescribed_[2 * a] = 0;
      if (fc) {
        fixed[2 * a + 1] = false;
        alias[2 * a + 1] = shaft_dof_;
      } else {
        fixed[2 * a + 1] = true;
        prescribed_[2 * a + 1] = model_.shaft->value;
      }
    }
    fixed[shaft_dof_] = !fc;
    prescribed_[shaft_dof_] = fc ? 0.0 : model_.shaft->value;
  }
  is_shaft_dof_.assign(ndof, false);
  if (has_shaft) {
    is_shaft_dof_[shaft_dof_] = true;
    for (int a : shaft_nodes_) is_shaft_dof_[2 * a + 1] = true;
  }
  eq_.assign(ndof, -1);
  n_eq_ = 0;
  for (int d = 0; d < ndof; ++d)
    if (!fixed[d] && alias[d] < 0) eq_[d] = static_cast<int>(n_eq_++);
  for (int d = 0; d < ndof; ++d)
    if (!fixed[d] && alias[d] >= 0) eq_[d] = eq_[alias[d]];
  is_pressure_eq_.assign(n_eq_, false);
  for (int d = 2 * n_nodes_; d < 2 * n_nodes_ + n_pdofs_; ++d)
    if (eq_[d] >= 0) is_pressure_eq_[eq_[d]] = true;
}

int AxisymmetricSolid::link_dofs(const std::string& tag, int component) {
  if (mesh().tag_index(tag) < 0) throw InputError("tag", "the mesh has no edge tagged '" + tag + "'");
  const std::vector<int> nodes = tag_nodes(tag);
  // The linked dofs collapse onto the first one's equation; renumber the rest to stay contiguous.
  int master = -1;
  for (int a : nodes)
    if (eq_[2 * a + component] >= 0) {
      if (master < 0)
        master = eq_[2 * a + component];
      else
        eq_[2 * a + component] = -2 - master;  // mark as alias
    }
  if (master < 0) throw InputError("tag", "every dof on '" + tag + "' is already prescribed");
  std::vector<int> remap(n_eq_, -1);
  Eigen::Index n = 0;
  for (std::size_t d = 0; d < eq_.size(); ++d)
    if (eq_[d] >= 0 && remap[eq_[d]] < 0) remap[eq_[d]] = static_cast<int>(n++);
  for (auto& e : eq_) {
    if (e >= 0)
      e = remap[e];
    else if (e <= -2)
      e = remap[-2 - e];
  }
  n_eq_ = n;
  is_pressure_eq_.assign(n_eq_, false);
  for (std::size_t d = 2 * n_nodes_; d < 2 * static_cast<std::size_t>(n_nodes_) + n_pdofs_; ++d)
    if (eq_[d] >= 0) is_pressure_eq_[eq_[d]] = true;
  build_pattern();
  return remap[master];
}

void AxisymmetricSolid::scatter(const int* dofs, int n, const double* re, const double* ke, Vector& r_full,
                                SparseMatrix* K, const Vector* dgdt, Vector* kd) const {
  for (int i = 0; i < n; ++i) {
    if (dofs[i] < 0) continue;
    r_full[dofs[i]] += re[i];
    const int ei = eq_[dofs[i]];
    if (ei < 0 || !ke) continue;
    for (int j = 0; j < n; ++j) {
      if (dofs[j] < 0) continue;
      const int ej = eq_[dofs[j]];
      if (ej >= 0 && K) K->coeffRef(ei, ej) += ke[i * n + j];
      if (ej < 0 && kd) (*kd)[ei] += ke[i * n + j] * (*dgdt)[dofs[j]];
    }
  }
}

double AxisymmetricSolid::shaft_displacement(const Vector& x) const {
  if (shaft_dof_ < 0) throw std::logic_error("shaft_displacement: the model has no shaft");
  return eq_[shaft_dof_] >= 0 ? x[eq_[shaft_dof_]] : shaft_factor() * prescribed_[shaft_dof_];
}

double AxisymmetricSolid::shaft_force(const Vector& x) const {
  if (shaft_dof_ < 0) throw std::logic_error("shaft_force: the model has no shaft");
  const Vector rf = dof_residual(x);
  // Internal minus external forces over the shaft's dofs, less the actuator's own force (force control):
  // what the shaft must push with to hold the diaphragm there.
  double f = rf[shaft_dof_];
  for (int a : shaft_nodes_) f += rf[2 * a + 1];
  if (model_.shaft->force_control) f += shaft_factor() * model_.shaft->value;
  return f;
}

double AxisymmetricSolid::liquid_volume_change(const Vector& x) const {
  if (!wetted_) throw std::logic_error("liquid_volume_change: the model has no liquid");
  return wetted_->volume(full_state(x)) - V0_;
}

void AxisymmetricSolid::build_geometry() {
  const auto& m = mesh();
  const bool linear = model_.element == ElementType::DisplacementP1;
  // The reference points of the element's rule: the triangle rules on the unit triangle, Gauss on [-1, 1]^2.
  std::vector<SquarePoint> rule;
  if (cell_ == mesh::CellShape::quadrilateral) {
    rule = linear ? square_rule_gauss2() : square_rule_gauss3();
  } else {
    for (const auto& q : linear ? triangle_rule_degree2() : triangle_rule_degree5())
      rule.push_back({q.xi, q.eta, q.weight});
  }
  nq_ = static_cast<int>(rule.size());
  qp_.resize(static_cast<std::size_t>(n_el_) * nq_);
  double hsum = 0;
  for (int e = 0; e < n_el_; ++e) {
    const int* nodes = element_nodes(e);
    hsum += (m.nodes[nodes[1]] - m.nodes[nodes[0]]).norm();
    for (int q = 0; q < nq_; ++q) {
      QuadraturePoint& Q = qp_[static_cast<std::size_t>(e) * nq_ + q];
      const ElementShape sh = element_shape(cell_, linear, rule[q].xi, rule[q].eta);
      const int nn = sh.n;
      // Isoparametric map: curved mid-side nodes bend the element onto the true boundary.
      Eigen::Matrix2d Jac = Eigen::Matrix2d::Zero();
      double R = 0, Z = 0;
      for (int a = 0; a < nn; ++a) {
        const Eigen::Vector2d& X = m.nodes[nodes[a]];
        Z += X.y() * sh.N[a];
        Jac(0, 0) += X.x() * sh.dxi[a];
        Jac(0, 1) += X.x() * sh.deta[a];
        Jac(1, 0) += X.y() * sh.dxi[a];
        Jac(1, 1) += X.y() * sh.deta[a];
        R += X.x() * sh.N[a];
      }
      const double det = Jac.determinant();
      if (!(det > 0))
        throw InputError("mesh", "element " + std::to_string(e) +
                                     " is inverted or degenerate (det J = " + std::to_string(det) + ")");
      const Eigen::Matrix2d Jinv = Jac.inverse();
      for (int a = 0; a < nn; ++a) {
        Q.N[a] = sh.N[a];
        // [dN/dR, dN/dZ] = [dN/dxi, dN/deta] * Jinv
        Q.dNdR[a] = sh.dxi[a] * Jinv(0, 0) + sh.deta[a] * Jinv(1, 0);
        Q.dNdZ[a] = sh.dxi[a] * Jinv(0, 1) + sh.deta[a] * Jinv(1, 1);
      }
      for (int k = 0; k < sh.np; ++k) Q.M[k] = sh.M[k];
      Q.R = R;
      Q.w = kTwoPi * R * det * rule[q].weight;
      if (model_.natural_state) Q.pre = model_.natural_state(Eigen::Vector2d(R, Z));
    }
  }
  h_ = hsum / static_cast<double>(n_el_);
  mu_ = model_.material->shear_modulus();
}

int AxisymmetricSolid::element_dofs(int e, int* dofs) const {
  const int* nodes = element_nodes(e);
  const ElementLayout L = element_layout();
  int n = 0;
  for (int a = 0; a < L.nn; ++a) {
    dofs[n++] = 2 * nodes[a];
    dofs[n++] = 2 * nodes[a] + 1;
  }
  if (L.mixed)
    for (int k = 0; k < L.np; ++k) dofs[n++] = 2 * n_nodes_ + pdof_of_node_[nodes[k]];
  return n;
}

std::string AxisymmetricSolid::element_name() const {
  const std::string tri = to_string(model_.element);
  if (cell_ != mesh::CellShape::quadrilateral) return tri;
  std::string q = tri;
  for (char& c : q)
    if (c == 'p') c = 'q';
  return q;  // q2q1, q2, q1
}

void AxisymmetricSolid::build_pattern() {
  std::vector<Eigen::Triplet<double>> trip;
  int dofs[kMaxElementDofs];
  for (int e = 0; e < n_el_; ++e) {
    const int n = element_dofs(e, dofs);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        if (eq_[dofs[i]] >= 0 && eq_[dofs[j]] >= 0) trip.emplace_back(eq_[dofs[i]], eq_[dofs[j]], 0.0);
  }
  // Contact couples a node's two dofs with the shaft's when the rigid part moves with it.
  for (const auto& cn : contact_nodes_) {
    const int d[3] = {2 * cn.node, 2 * cn.node + 1, model_.contacts[cn.pair].part.moves_with_shaft ? shaft_dof_ : -1};
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        if (d[i] >= 0 && d[j] >= 0 && eq_[d[i]] >= 0 && eq_[d[j]] >= 0) trip.emplace_back(eq_[d[i]], eq_[d[j]], 0.0);
  }
  // Diagonal always present (keeps the pattern valid for equations no element touches).
  for (Eigen::Index i = 0; i < n_eq_; ++i) trip.emplace_back(i, i, 0.0);
  pattern_.resize(n_eq_, n_eq_);
  pattern_.setFromTriplets(trip.begin(), trip.end());
  pattern_.makeCompressed();
  auto position = [&](int row, int col) {
    const int* begin = pattern_.innerIndexPtr() + pattern_.outerIndexPtr()[col];
    const int* end = pattern_.innerIndexPtr() + pattern_.outerIndexPtr()[col + 1];
    return static_cast<int>(std::lower_bound(begin, end, row) - pattern_.innerIndexPtr());
  };
  elem_pos_.assign(n_el_, {});
  for (int e = 0; e < n_el_; ++e) {
    const int n = element_dofs(e, dofs);
    auto& pos = elem_pos_[e];
    pos.assign(n * n, -1);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        if (eq_[dofs[i]] >= 0 && eq_[dofs[j]] >= 0) pos[i * n + j] = position(eq_[dofs[i]], eq_[dofs[j]]);
  }
  build_gathers();
}

void AxisymmetricSolid::build_gathers() {
  // Where each entry of r (per dof) and K (per stored value) finds its element contributions in the
  // element buffer of assemble(), in element order (a counting sort keeps that order).
  const int n = element_layout().size(), stride = n * n + n;
  const int n_el = n_el_;
  auto build = [](Gather& g, std::size_t rows, const std::vector<std::pair<int, int>>& pairs) {
    g.start.assign(rows + 1, 0);
    for (const auto& [row, idx] : pairs) ++g.start[row + 1];
    for (std::size_t i = 0; i < rows; ++i) g.start[i + 1] += g.start[i];
    g.index.resize(pairs.size());
    std::vector<int> next(g.start.begin(), g.start.end() - 1);
    for (const auto& [row, idx] : pairs) g.index[next[row]++] = idx;
  };
  std::vector<std::pair<int, int>> r_pairs, k_pairs;
  int dofs[kMaxElementDofs];
  for (int e = 0; e < n_el; ++e) {
    element_dofs(e, dofs);
    const int off = e * stride;
    const auto& pos = elem_pos_[e];
    for (int i = 0; i < n; ++i) {
      r_pairs.emplace_back(dofs[i], off + n * n + i);
      for (int j = 0; j < n; ++j)
        if (pos[i * n + j] >= 0) k_pairs.emplace_back(pos[i * n + j], off + i * n + j);
    }
  }
  build(dof_gather_, eq_.size(), r_pairs);
  build(matrix_gather_, static_cast<std::size_t>(pattern_.nonZeros()), k_pairs);
}

void AxisymmetricSolid::set_threads(int n) {
  if (n < 0) throw InputError("threads", "must be >= 0 (0: one per core)");
  const int threads = resolve_threads(n);
  if (!team_ || team_->size() != threads) team_ = std::make_shared<ThreadTeam>(threads);
}

Vector AxisymmetricSolid::full_state(const Vector& x) const {
  Vector u(static_cast<Eigen::Index>(eq_.size()));
  for (std::size_t d = 0; d < eq_.size(); ++d)
    u[d] = eq_[d] >= 0 ? x[eq_[d]] : factor_of(static_cast<int>(d)) * prescribed_[d];
  return u;
}

Eigen::Vector2d AxisymmetricSolid::displacement(const Vector& x, int node) const {
  auto val = [&](int d) { return eq_[d] >= 0 ? x[eq_[d]] : factor_of(d) * prescribed_[d]; };
  return {val(2 * node), val(2 * node + 1)};
}

std::vector<Eigen::Vector2d> AxisymmetricSolid::deformed_nodes(const Vector& x) const {
  return positions(full_state(x));
}

// Residual and tangent at x (long: the assembly's two passes over the thread team are kept together so that
// the order of every sum, and so the bits of the result, can be read in one place).
std::optional<double> AxisymmetricSolid::assemble(const Vector& x, Vector& r_full, SparseMatrix* K, const Vector* dgdt,
                                                  Vector* kd) const {
  const Vector u = full_state(x);
  r_full.resize(static_cast<Eigen::Index>(eq_.size()));
  // Self-contact pairs at u, and the pattern they need (the elements' own, or it joined by their couplings).
  std::vector<Eigen::Vector2d> pos;
  std::vector<SelfContactGeometry::Pair> pairs;
  std::shared_ptr<const SelfPattern> joined;
  if (self_) {
    pos = positions(u);
    // A surface passing through itself is no state of the body (like an inverted element): Newton's line
    // search and the relaxation's backtracking step back from it, so no iterate tunnels one face through
    // another between two evaluations, which the pairs alone would not see (FEBio's check_intersections;
    // the intersection-free line search of Li et al. 2020).
    if (passes_through_itself(pos)) return std::nullopt;
    pairs = self_pairs(pos, K != nullptr);
    if (K) joined = self_pattern(pairs);
  }
  const SparseMatrix& pattern = joined ? joined->pattern : pattern_;
  if (K && (K->nonZeros() != pattern.nonZeros() || K->rows() != pattern.rows() ||
            !std::equal(pattern.innerIndexPtr(), pattern.innerIndexPtr() + pattern.nonZeros(), K->innerIndexPtr()) ||
            !std::equal(pattern.outerIndexPtr(), pattern.outerIndexPtr() + pattern.outerSize() + 1, K->outerIndexPtr())))
    *K = pattern;
  if (kd) kd->setZero(n_eq_);
  const ElementLayout layout = element_layout();
  const auto& mat = *model_.material;
  const bool tangent = K || kd;
  const int n = layout.size(), stride = n * n + n;
  const int n_el = n_el_;
  // The element buffer is scratch of the calling thread: concurrent evaluations do not share it, and a
  // thread's later assemblies reuse its memory.
  thread_local std::vector<double> scratch;
  scratch.resize(static_cast<std::size_t>(n_el) * stride);
  double* const buf = scratch.data();  // (the team's threads use the caller's, not their own)
  // With a joined pattern the elements gather into values of their own pattern, which are then placed.
  thread_local std::vector<double> base_values;
  if (joined) base_values.resize(static_cast<std::size_t>(pattern_.nonZeros()));
  double* val = K ? (joined ? base_values.data() : K->valuePtr()) : nullptr;
  // Two passes, each split over the team: (1) every element's vector and matrix into its slot of the
  // buffer; (2) every entry of r and K gathers its contributions from the buffer in element order. Each sum
  // is formed in the same order whatever the number of threads (bitwise identical results).
  std::vector<char> ok(team_->size(), 1);
  const double a_pre = prestrain_factor();
  team_->run([&](int t) {
    const auto [begin, end] = ThreadTeam::share(n_el, t, team_->size());
    int dofs[kMaxElementDofs];
    double ue[kMaxElementDofs];
    ElementVector re;
    ElementMatrix ke;
    for (int e = begin; e < end; ++e) {
      element_dofs(e, dofs);
      for (int i = 0; i < n; ++i) ue[i] = u[dofs[i]];
      re.setZero();
      if (tangent) ke.setZero();
      if (!add_element_response(mat, layout, &qp_[static_cast<std::size_t>(e) * nq_], nq_, ue, re,
                                tangent ? &ke : nullptr, a_pre)) {
        ok[t] = 0;
        return;
      }
      double* slot = buf + static_cast<std::size_t>(e) * stride;
      if (tangent)
        for (int i = 0; i < n; ++i)
          for (int j = 0; j < n; ++j) slot[i * n + j] = ke(i, j);
      for (int i = 0; i < n; ++i) slot[n * n + i] = re[i];
    }
  });
  const bool admissible = std::all_of(ok.begin(), ok.end(), [](char c) { return c != 0; });
  if (admissible)
    team_->run([&](int t) {
      const auto [d0, d1] = ThreadTeam::share(static_cast<int>(r_full.size()), t, team_->size());
      for (int d = d0; d < d1; ++d) {
        double sum = 0;
        for (int k = dof_gather_.start[d]; k < dof_gather_.start[d + 1]; ++k) sum += buf[dof_gather_.index[k]];
        r_full[d] = sum;
      }
      if (!val) return;
      const auto [v0, v1] = ThreadTeam::share(static_cast<int>(pattern_.nonZeros()), t, team_->size());
      for (int v = v0; v < v1; ++v) {
        double sum = 0;
        for (int k = matrix_gather_.start[v]; k < matrix_gather_.start[v + 1]; ++k) sum += buf[matrix_gather_.index[k]];
        val[v] = sum;
      }
    });
  if (!admissible) return std::nullopt;
  if (joined) {
    double* kv = K->valuePtr();
    std::fill(kv, kv + K->nonZeros(), 0.0);
    for (std::size_t v = 0; v < joined->base_to_full.size(); ++v) kv[joined->base_to_full[v]] = base_values[v];
  }
  if (kd) {
    // K_{eq, prescribed} dgdt, only for the load-step predictor: serial, in element order.
    int dofs[kMaxElementDofs];
    for (int e = 0; e < n_el; ++e) {
      element_dofs(e, dofs);
      const double* slot = buf + static_cast<std::size_t>(e) * stride;
      for (int i = 0; i < n; ++i)
        if (eq_[dofs[i]] >= 0)
          for (int j = 0; j < n; ++j)
            if (eq_[dofs[j]] < 0) (*kd)[eq_[dofs[i]]] += slot[i * n + j] * (*dgdt)[dofs[j]];
    }
  }
  double ext2 = 0;
  add_loads(u, false, r_full, K, dgdt, kd, ext2);
  add_contact(u, r_full, K, dgdt, kd);
  if (self_) add_self_contact(pos, pairs, r_full, K, dgdt, kd);
  // Typical force level: external loads and support reactions.
  double reac2 = 0;
  for (std::size_t d = 0; d < 2 * static_cast<std::size_t>(n_nodes_); ++d)
    if (eq_[d] < 0) reac2 += r_full[d] * r_full[d];
  if (shaft_dof_ >= 0) reac2 += r_full[shaft_dof_] * r_full[shaft_dof_];
  return std::sqrt(ext2 + reac2);
}

void AxisymmetricSolid::gather(const Vector& r_full, Vector& r) const {
  r.setZero(n_eq_);
  for (std::size_t d = 0; d < eq_.size(); ++d)
    if (eq_[d] >= 0) r[eq_[d]] += r_full[d];
}

bool AxisymmetricSolid::residual(const Vector& x, Vector& r) const {
  Vector rf;
  if (!assemble(x, rf, nullptr, nullptr, nullptr)) return false;
  gather(rf, r);
  return true;
}

bool AxisymmetricSolid::linearize(const Vector& x, Vector& r, SparseMatrix& J) const {
  double scale;
  return linearize_scaled(x, r, J, scale);
}

bool AxisymmetricSolid::linearize_scaled(const Vector& x, Vector& r, SparseMatrix& J, double& scale) const {
  Vector rf;
  const auto s = assemble(x, rf, &J, nullptr, nullptr);
  if (!s) return false;
  gather(rf, r);
  scale = *s;
  return true;
}

bool AxisymmetricSolid::parameter_derivative(const Vector& x, Vector& drdt) const {
  // R(x; t) = f_int(u) - t f_ext(u), with u = u(x, t) through the prescribed dofs (u_d = t g), so
  //   dR/dt = K_{eq,d} g - f_ext(u)   (K including the load stiffness).
  // Loads and prescribed values held fixed (set_liquid_scale / set_shaft_scale) do not move with t.
  Vector rf, kd;
  Vector dgdt = prescribed_;
  if (shaft_scale_ >= 0)
    for (std::size_t d = 0; d < eq_.size(); ++d)
      if (is_shaft_dof_[d]) dgdt[d] = 0;
  if (!assemble(x, rf, nullptr, &dgdt, &kd)) return false;
  Vector loads = Vector::Zero(static_cast<Eigen::Index>(eq_.size()));
  double ext2 = 0;
  // -f_ext per unit t
  add_loads(full_state(x), true, loads, nullptr, nullptr, nullptr, ext2);
  Vector g;
  gather(loads, g);
  drdt = kd + g;
  return true;
}

double AxisymmetricSolid::residual_norm(const Vector& r) const {
  // Pressure equations are volumes (mm^3); mu / h turns them into forces (N) comparable with the rest.
  double s = 0;
  const double w = mu_ / h_;
  for (Eigen::Index i = 0; i < r.size(); ++i) s += is_pressure_eq_[i] ? std::pow(w * r[i], 2) : r[i] * r[i];
  return std::sqrt(s);
}

double AxisymmetricSolid::increment_norm(const Vector& dx) const {
  // Pressure increments (MPa) times h / mu become lengths (mm).
  double s = 0;
  const double w = h_ / mu_;
  for (Eigen::Index i = 0; i < dx.size(); ++i) s += is_pressure_eq_[i] ? std::pow(w * dx[i], 2) : dx[i] * dx[i];
  return std::sqrt(s);
}

double AxisymmetricSolid::residual_scale(const Vector& x) const {
  Vector rf;
  return assemble(x, rf, nullptr, nullptr, nullptr).value_or(0.0);
}

Vector AxisymmetricSolid::dof_residual(const Vector& x) const {
  Vector rf;
  if (!assemble(x, rf, nullptr, nullptr, nullptr)) throw std::runtime_error("dof_residual: inadmissible state");
  return rf;
}

double AxisymmetricSolid::reaction(const Vector& x, const std::string& tag, int component) const {
  const Vector rf = dof_residual(x);
  double f = 0;
  for (int a : tag_nodes(tag)) f += rf[2 * a + component];
  return f;
}

}  // namespace diaphragm::fem
