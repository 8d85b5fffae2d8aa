// Self-contact of the axisymmetric solid's boundary (self_contact.hpp): which edges take part, the pairs at a
// state with the chatter control, the penalty / augmented-Lagrangian contributions with their consistent
// tangent, the energy, the multiplier update, the pattern the pairs need, and the gate that keeps a surface
// passing through itself from being a result.
#include "fem/axisymmetric_solid.hpp"

#include "common/format.hpp"
#include "fem/contact.hpp"
#include "mesh/surface_crossings.hpp"

#include <algorithm>
#include <cmath>
#include <set>

namespace diaphragm::fem {

void AxisymmetricSolid::build_self_contact() {
  const auto& m = mesh();
  double all = 0;
  for (const auto& e : m.edges) all += (m.nodes[e.nodes[1]] - m.nodes[e.nodes[0]]).norm();
  penetration_tol_ = m.edges.empty() ? 0 : 0.05 * all / static_cast<double>(m.edges.size());
  // Edges held by a prescribed displacement or bonded to the shaft move with their support, and edges on the
  // axis are no surface: every other boundary edge is a free surface (self-contact acts on those).
  std::vector<int> held;
  for (const auto& d : model_.displacements) held.push_back(m.tag_index(d.tag));
  if (model_.shaft && !model_.shaft->tag.empty()) held.push_back(m.tag_index(model_.shaft->tag));
  double rmax = 0;
  for (const auto& X : m.nodes) rmax = std::max(rmax, std::abs(X.x()));
  std::vector<int> edges;
  surface_edges_.assign(m.edges.size(), 0);
  for (std::size_t k = 0; k < m.edges.size(); ++k) {
    const auto& e = m.edges[k];
    bool skip = std::abs(m.nodes[e.nodes[0]].x()) <= 1e-12 * rmax && std::abs(m.nodes[e.nodes[1]].x()) <= 1e-12 * rmax;
    for (int tag : held) skip = skip || m.edge_has(e, tag);
    if (!skip) edges.push_back(static_cast<int>(k)), surface_edges_[k] = 1;
  }
  if (!model_.contact.self.enabled || edges.empty()) return;
  self_edges_ = surface_edges_;
  self_ = std::make_unique<SelfContactGeometry>(m, std::move(edges), model_.element == ElementType::DisplacementP1,
                                                model_.contact.self);
  const double h = self_->mean_edge_length();
  self_eps_ = model_.contact.penalty_factor * 3.0 * model_.material->shear_modulus() / h;
  self_gap_tol_ = model_.contact.gap_tolerance > 0 ? model_.contact.gap_tolerance : 0.01 * h;
  self_search_ = 0.5 * h;
  const std::size_t n = self_->edges().size();
  self_lambda_.assign(2 * n, 0.0);
  self_lambda_committed_ = self_lambda_;
  last_masters_.assign(n, {});
  flips_.assign(n, 0);
  frozen_.assign(n, {});
}

double AxisymmetricSolid::self_multiplier(const SelfContactGeometry::Pair& p) const {
  return 0.5 * ((1 - p.s) * self_lambda_[2 * p.part] + (1 + p.s) * self_lambda_[2 * p.part + 1]);
}

std::vector<Eigen::Vector2d> AxisymmetricSolid::positions(const Vector& u) const {
  const auto& m = mesh();
  std::vector<Eigen::Vector2d> p(m.nodes.size());
  for (std::size_t a = 0; a < m.nodes.size(); ++a) p[a] = m.nodes[a] + Eigen::Vector2d(u[2 * a], u[2 * a + 1]);
  if (model_.element != ElementType::DisplacementP1) return p;
  // The linear elements leave their mid-side (and centre) nodes unused, held at zero: place them on the straight
  // edges (the centre of the quadrilateral) their corners span, where the element has them.
  auto mid = [&](int a, int b) { return 0.5 * (p[a] + p[b]); };
  for (const auto& t : m.triangles) p[t[3]] = mid(t[0], t[1]), p[t[4]] = mid(t[1], t[2]), p[t[5]] = mid(t[2], t[0]);
  for (const auto& q : m.quads) {
    p[q[4]] = mid(q[0], q[1]), p[q[5]] = mid(q[1], q[2]), p[q[6]] = mid(q[2], q[3]), p[q[7]] = mid(q[3], q[0]);
    p[q[8]] = 0.25 * (p[q[0]] + p[q[1]] + p[q[2]] + p[q[3]]);
  }
  return p;
}

bool AxisymmetricSolid::passes_through_itself(const std::vector<Eigen::Vector2d>& x) const {
  // Among the edges the contact acts on: a crossing that involves a held edge (clamped, bonded), which no
  // contact force can undo, is left to the gate (state_defect), so that a solve fails there instead of being
  // pinned against a barrier nothing pushes back from. So is a crossing of two edges the contact already
  // pairs (approached): that is the penalty's overlap, which the multiplier updates reduce to the contact's
  // tolerance once Newton has converged (a pressure of a few MPa overlaps by more than the barrier allows).
  const auto sc = mesh::surface_crossings(mesh(), x, penetration_tol_, &self_edges_);
  if (sc.count == 0) return false;
  std::lock_guard<std::mutex> lock(self_mutex_);
  for (const auto& [a, b] : sc.edge_pairs)
    if (!self_->allowed(allowed_, a, b) && !self_->allowed(allowed_, b, a)) {
      return true;
    }
  return false;
}

std::vector<SelfContactGeometry::Pair> AxisymmetricSolid::self_pairs(const std::vector<Eigen::Vector2d>& x,
                                                                     bool linearizing) const {
  // Pairs within reach of a multiplier's pull are active though their gap is open (lambda - eps g > 0).
  double reach = self_search_;
  for (double l : self_lambda_) reach = std::max(reach, 2 * l / self_eps_);
  std::lock_guard<std::mutex> lock(self_mutex_);
  // The pieces of the state a load step starts from (the first evaluation after the last accepted step: the
  // predictor's, at that state), held through the step.
  // The pieces of the state the load step started from (begin_step; before the first step, the first state
  // evaluated), held through the step: the points do not move with the iterates, so the residual and tangent
  // are the exact derivatives of the energy they integrate (pieces cut anew at every state change the
  // quadrature of the smoothed law with the state: the tangent then misses by 1e-3, and Newton converges
  // linearly).
  if (cuts_.empty()) cuts_ = self_->segmentation(x, reach);
  const auto& cuts = cuts_;
  auto pairs = self_->find(x, reach, cuts, &allowed_, penetration_tol_, &frozen_);
  // The pairs approached grow with every state linearised, a Newton iterate (begin_step prunes them to those
  // found): not with the line search's trials, so that the residual a search compares is one function.
  if (linearizing) {
    SelfContactGeometry::PairSet found;
    for (const auto& p : pairs) found.emplace_back(p.edge, p.master);
    std::sort(found.begin(), found.end());
    found.erase(std::unique(found.begin(), found.end()), found.end());
    SelfContactGeometry::PairSet joined;
    std::set_union(allowed_.begin(), allowed_.end(), found.begin(), found.end(), std::back_inserter(joined));
    allowed_ = std::move(joined);
  }
  if (linearizing) {
    // Chattering (an edge whose masters keep changing between Newton iterations, the ping-pong of
    // node-to-segment contact; MOOSE's RANFS freezes a node after 5 flips): after chatter_limit changes in one
    // load step the edge keeps its masters for the rest of the step.
    std::vector<std::vector<int>> now(last_masters_.size());
    for (const auto& p : pairs) now[p.part].push_back(p.master);
    for (std::size_t k = 0; k < now.size(); ++k) {
      auto& m = now[k];
      std::sort(m.begin(), m.end());
      m.erase(std::unique(m.begin(), m.end()), m.end());
      if (m != last_masters_[k] && !m.empty() && !last_masters_[k].empty() && frozen_[k].empty() &&
          ++flips_[k] >= model_.contact.self.chatter_limit) {
        frozen_[k] = m;
        ++frozen_now_;
      }
      last_masters_[k] = std::move(m);
    }
  }
  return pairs;
}

void AxisymmetricSolid::add_self_contact(const std::vector<Eigen::Vector2d>& x,
                                         const std::vector<SelfContactGeometry::Pair>& pairs, Vector& r_full,
                                         SparseMatrix* K, const Vector* dgdt, Vector* kd) const {
  const bool tangent = K || kd;
  const double delta = model_.contact.smoothing * self_eps_ * self_gap_tol_;
  for (const auto& pr : pairs) {
    const double w = pr.weight;
    double dtn = 0;
    const double tn = smoothed_contact_pressure(self_multiplier(pr) - self_eps_ * pr.gap, delta, dtn);
    if (tn <= 0) continue;
    const SelfContactGeometry::Kinematics k = self_->kinematics(pr, x, tangent);
    // Energy (w / eps) Phi(lambda - eps g): residual -w tn dg, tangent w (eps dtn dg dg^T - tn d2g).
    int dofs[12];
    for (int a = 0; a < 6; ++a) dofs[2 * a] = 2 * k.nodes[a], dofs[2 * a + 1] = 2 * k.nodes[a] + 1;
    Eigen::Matrix<double, 12, 1> re = -w * tn * k.dg;
    Eigen::Matrix<double, 12, 12, Eigen::RowMajor> ke;
    if (tangent) ke = w * (self_eps_ * dtn * k.dg * k.dg.transpose() - tn * k.d2g);
    scatter(dofs, 12, re.data(), tangent ? ke.data() : nullptr, r_full, K, dgdt, kd);
  }
}

double AxisymmetricSolid::self_contact_energy(const Vector& u) const {
  if (!self_) return 0;
  const auto x = positions(u);
  const double delta = model_.contact.smoothing * self_eps_ * self_gap_tol_;
  double e = 0;
  for (const auto& pr : self_pairs(x, false))
    e += pr.weight / self_eps_ * smoothed_contact_potential(self_multiplier(pr) - self_eps_ * pr.gap, delta);
  return e;
}

std::shared_ptr<const AxisymmetricSolid::SelfPattern> AxisymmetricSolid::self_pattern(
    const std::vector<SelfContactGeometry::Pair>& pairs) const {
  std::vector<std::pair<int, int>> need;
  for (const auto& p : pairs) need.emplace_back(p.edge, p.master);
  std::sort(need.begin(), need.end());
  need.erase(std::unique(need.begin(), need.end()), need.end());
  std::lock_guard<std::mutex> lock(self_mutex_);
  const auto& have = self_pattern_ ? self_pattern_->edge_pairs : std::vector<std::pair<int, int>>{};
  // Within a load step the pattern only grows (a pair that opens keeps its zeros); the first tangent of the
  // next step takes exactly the pairs it needs.
  std::vector<std::pair<int, int>> want;
  if (self_pattern_reset_) {
    want = need;
  } else {
    if (std::includes(have.begin(), have.end(), need.begin(), need.end())) return self_pattern_;
    std::set_union(have.begin(), have.end(), need.begin(), need.end(), std::back_inserter(want));
  }
  self_pattern_reset_ = false;
  if (want == have) return self_pattern_;
  ++pattern_changes_;
  if (want.empty()) {
    self_pattern_.reset();
    return nullptr;
  }
  auto sp = std::make_shared<SelfPattern>();
  sp->edge_pairs = want;
  std::vector<Eigen::Triplet<double>> trip;
  trip.reserve(static_cast<std::size_t>(pattern_.nonZeros()) + 144 * want.size());
  for (int c = 0; c < pattern_.outerSize(); ++c)
    for (SparseMatrix::InnerIterator it(pattern_, c); it; ++it) trip.emplace_back(it.row(), it.col(), 0.0);
  const auto& m = mesh();
  for (const auto& [se, me] : want) {
    int eqs[12], n = 0;
    for (int e : {se, me})
      for (int a = 0; a < 3; ++a)
        for (int c = 0; c < 2; ++c) {
          const int q = eq_[2 * m.edges[e].nodes[a] + c];
          if (q >= 0) eqs[n++] = q;
        }
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) trip.emplace_back(eqs[i], eqs[j], 0.0);
  }
  sp->pattern.resize(n_eq_, n_eq_);
  sp->pattern.setFromTriplets(trip.begin(), trip.end());
  sp->pattern.makeCompressed();
  // Where each stored value of the elements' pattern sits in the joined one (both columns sorted).
  sp->base_to_full.resize(static_cast<std::size_t>(pattern_.nonZeros()));
  for (int c = 0; c < pattern_.outerSize(); ++c) {
    int f = sp->pattern.outerIndexPtr()[c];
    for (int b = pattern_.outerIndexPtr()[c]; b < pattern_.outerIndexPtr()[c + 1]; ++b) {
      while (sp->pattern.innerIndexPtr()[f] < pattern_.innerIndexPtr()[b]) ++f;
      sp->base_to_full[b] = f;
    }
  }
  self_pattern_ = sp;
  return sp;
}

int AxisymmetricSolid::pattern_changes() const {
  std::lock_guard<std::mutex> lock(self_mutex_);
  return pattern_changes_;
}

void AxisymmetricSolid::begin_step(const Vector& x) {
  if (!self_) return;
  self_last_worst_ = -1;
  // The step's pieces, and the approached pairs pruned to those found at the state it starts from (the set
  // stays small; a pair not found there acts nowhere near it).
  const auto pos = positions(full_state(x));
  double reach = self_search_;
  for (double l : self_lambda_) reach = std::max(reach, 2 * l / self_eps_);
  auto cuts = self_->segmentation(pos, reach);
  std::lock_guard<std::mutex> lock(self_mutex_);
  cuts_ = std::move(cuts);
  SelfContactGeometry::PairSet found;
  for (const auto& p : self_->find(pos, reach, cuts_, &allowed_, penetration_tol_, nullptr))
    found.emplace_back(p.edge, p.master);
  std::sort(found.begin(), found.end());
  found.erase(std::unique(found.begin(), found.end()), found.end());
  allowed_ = std::move(found);
  allowed_at_start_ = allowed_;
}

void AxisymmetricSolid::accept_step() {
  lambda_committed_ = lambda_;
  self_lambda_committed_ = self_lambda_;
  std::lock_guard<std::mutex> lock(self_mutex_);
  frozen_last_step_ = frozen_now_;
  frozen_now_ = 0;
  std::fill(flips_.begin(), flips_.end(), 0);
  for (auto& f : frozen_) f.clear();
  self_pattern_reset_ = true;
}

void AxisymmetricSolid::reject_step() {
  lambda_ = lambda_committed_;
  self_lambda_ = self_lambda_committed_;
  std::lock_guard<std::mutex> lock(self_mutex_);
  allowed_ = allowed_at_start_;
  frozen_now_ = 0;
  std::fill(flips_.begin(), flips_.end(), 0);
  for (auto& f : frozen_) f.clear();
}

SelfContactState AxisymmetricSolid::self_contact_state(const Vector& x) const {
  SelfContactState st;
  if (!self_) return st;
  const auto pos = positions(full_state(x));
  const double delta = model_.contact.smoothing * self_eps_ * self_gap_tol_;
  for (const auto& pr : self_pairs(pos, false)) {
    double ds;
    const double tn = smoothed_contact_pressure(self_multiplier(pr) - self_eps_ * pr.gap, delta, ds);
    if (tn <= 0) continue;
    ++st.active_points;
    st.length_mm += 0.5 * pr.length;  // each face of the interface is slave once
    const Eigen::Vector2d at = self_->kinematics(pr, pos, false).point;
    st.points.push_back({at, tn, pr.gap});
    const double pen = std::max(0.0, -pr.gap);
    if (pen > st.max_penetration_mm) {
      st.max_penetration_mm = pen;
      st.max_penetration_rel = pen / pr.thickness;
      st.where = at;
    }
  }
  std::lock_guard<std::mutex> lock(self_mutex_);
  st.frozen_points = frozen_last_step_;
  return st;
}

Vector AxisymmetricSolid::self_contact_force(const Vector& x) const {
  Vector f = Vector::Zero(static_cast<Eigen::Index>(eq_.size()));
  if (!self_) return f;
  const auto pos = positions(full_state(x));
  add_self_contact(pos, self_pairs(pos, false), f, nullptr, nullptr, nullptr);
  return -f;  // the residual holds -f_contact
}

std::string AxisymmetricSolid::state_defect(const Vector& x) const {
  const mesh::SurfaceCrossings sc = mesh::surface_crossings(mesh(), deformed_nodes(x), penetration_tol_);
  if (sc.count == 0) return {};
  std::string where = sc.first ? " from (r, z) = (" + num(sc.first->x(), 4) + ", " + num(sc.first->y(), 4) + ") mm" : "";
  return "the surface passes through itself" + where + " (" + std::to_string(sc.count) +
         " crossing chord pairs, " + num(sc.max_depth, 3) + " mm deep against a tolerance of " +
         num(penetration_tol_, 3) + " mm)" +
         (self_ ? "" : "; self-contact is off ([contact] self = false)");
}

}  // namespace diaphragm::fem
