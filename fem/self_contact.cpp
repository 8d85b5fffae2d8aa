#include "fem/self_contact.hpp"

#include "common/error.hpp"
#include "fem/kinematics.hpp"
#include "fem/quadrature.hpp"
#include "fem/shape.hpp"
#include "mesh/box_pairs.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>

namespace diaphragm::fem {

namespace {
using V2 = Eigen::Vector2d;

double cross(const V2& a, const V2& b) { return a.x() * b.y() - a.y() * b.x(); }
double signed_angle(const V2& a, const V2& b) { return std::atan2(cross(a, b), a.dot(b)); }
// Outward normal of a boundary edge traversed with the body on its left.
V2 outward(const V2& t) { return V2(t.y(), -t.x()).normalized(); }

struct EdgeCurve {
  V2 x[3];  // a, b, m
  bool linear;
  V2 at(double s) const {
    const EdgeShape sh = edge_shape(linear, s);
    return sh.N[0] * x[0] + sh.N[1] * x[1] + sh.N[2] * x[2];
  }
  V2 tangent(double s) const {
    const EdgeShape sh = edge_shape(linear, s);
    return sh.dN[0] * x[0] + sh.dN[1] * x[1] + sh.dN[2] * x[2];
  }
  // d2x/ds2 (N'' = 1, 1, -2 on the quadratic edge).
  V2 second() const { return linear ? V2::Zero() : V2(x[0] + x[1] - 2 * x[2]); }
};

EdgeCurve curve(const mesh::Mesh& m, const std::vector<V2>& x, int e, bool linear) {
  const auto& n = m.edges[e].nodes;
  return {{x[n[0]], x[n[1]], x[n[2]]}, linear};
}
}  // namespace

void SelfContactSettings::validate() const {
  if (!(near_factor >= 0)) throw InputError("contact.self_near_factor", "must be >= 0");
  if (!(depth_factor > 0 && depth_factor < 1)) throw InputError("contact.self_depth_factor", "must be in (0, 1)");
  if (!(opposing >= -1 && opposing < 1)) throw InputError("contact.self_opposing", "must be in [-1, 1)");
  if (chatter_limit < 1) throw InputError("contact.self_chatter_limit", "must be >= 1");
}

SelfContactGeometry::SelfContactGeometry(const mesh::Mesh& mesh, std::vector<int> edges, bool linear,
                                         const SelfContactSettings& s)
    : mesh_(&mesh), edges_(std::move(edges)), linear_(linear), settings_(s) {
  settings_.validate();
  const auto& m = mesh;
  const int ne = static_cast<int>(m.edges.size());
  info_.assign(ne, {});
  // Boundary loops: each edge ends where the next begins.
  std::map<int, int> starting;  // node -> edge starting there
  for (int e = 0; e < ne; ++e) starting[m.edges[e].nodes[0]] = e;
  const auto line = line_rule_gauss3();
  auto edge_length = [&](int e) {
    const auto& n = m.edges[e].nodes;
    const EdgeCurve c{{m.nodes[n[0]], m.nodes[n[1]], m.nodes[n[2]]}, linear_};
    double L = 0;
    for (const auto& lp : line) L += lp.weight * c.tangent(lp.s).norm();
    return L;
  };
  for (int e0 = 0; e0 < ne; ++e0) {
    if (info_[e0].loop >= 0) continue;
    const int loop = static_cast<int>(loops_.size());
    loops_.emplace_back();
    double arc = 0;
    for (int e = e0; e >= 0 && info_[e].loop < 0;) {
      info_[e].loop = loop;
      info_[e].position = static_cast<int>(loops_.back().size());
      info_[e].arc_start = arc;
      info_[e].length = edge_length(e);
      arc += info_[e].length;
      loops_.back().push_back(e);
      auto it = starting.find(m.edges[e].nodes[1]);
      e = it == starting.end() ? -1 : it->second;
    }
    loop_length_.push_back(arc);
  }
  double len = 0;
  for (std::size_t k = 0; k < edges_.size(); ++k) {
    info_[edges_[k]].part = static_cast<int>(k);
    len += info_[edges_[k]].length;
  }
  mean_length_ = edges_.empty() ? 0 : len / static_cast<double>(edges_.size());
  // The local wall thickness: the depth below the nearest opposite face in the reference state (any boundary
  // edge: the other face may be bonded or clamped), the least over the edge's Gauss points, searched within a
  // cap (beyond it the wall counts as that thick).
  double longest = 0;
  for (int e = 0; e < ne; ++e) longest = std::max(longest, info_[e].length);
  const double cap = 8 * longest;
  thickness_.assign(edges_.size(), cap);
  std::vector<mesh::Box2> boxes;
  for (int e = 0; e < ne; ++e) {
    const auto& n = m.edges[e].nodes;
    mesh::Box2 b{{1e300, 1e300}, {-1e300, -1e300}};
    for (int a = 0; a < 3; ++a)
      for (int c = 0; c < 2; ++c) {
        b.lo[c] = std::min(b.lo[c], m.nodes[n[a]][c] - cap);
        b.hi[c] = std::max(b.hi[c], m.nodes[n[a]][c] + cap);
      }
    boxes.push_back(b);
  }
  const std::vector<V2>& X = m.nodes;
  for (const auto& [i, j] : mesh::overlapping_boxes(boxes))
    for (const auto& [slave, master] : {std::pair{i, j}, std::pair{j, i}}) {
      const int k = info_[slave].part;
      if (k < 0) continue;
      const EdgeCurve cs = curve(m, X, slave, linear_), cm = curve(m, X, master, linear_);
      for (const auto& lp : line) {
        const V2 y = cs.at(lp.s);
        double xi;
        if (!project(X, master, y, xi)) continue;
        const V2 nm = outward(cm.tangent(xi)), ns = outward(cs.tangent(lp.s));
        if (!(ns.dot(nm) < -settings_.opposing)) continue;
        // Faces that touch in the reference state (bodies meshed in contact) are no wall's two faces.
        const double g = (y - cm.at(xi)).dot(nm);
        if (g < -0.01 * info_[slave].length) thickness_[k] = std::min(thickness_[k], -g);
      }
    }
}

bool SelfContactGeometry::project(const std::vector<V2>& x, int e, const V2& y, double& xi, double beyond) const {
  const EdgeCurve c = curve(*mesh_, x, e, linear_);
  if (linear_) {
    const V2 d = c.x[1] - c.x[0];
    const double L2 = d.squaredNorm();
    if (!(L2 > 0)) return false;
    xi = 2 * (y - c.x[0]).dot(d) / L2 - 1;
  } else {
    // Closest point on the quadratic curve: the best of a few samples, then Newton on (y - x(s)) . x'(s) = 0.
    double best = std::numeric_limits<double>::infinity();
    xi = 0;
    for (double s : {-1.0, -0.5, 0.0, 0.5, 1.0}) {
      const double d = (y - c.at(s)).squaredNorm();
      if (d < best) best = d, xi = s;
    }
    const V2 x2 = c.second();
    bool done = false;
    for (int it = 0; it < 30 && !done; ++it) {
      const V2 rho = y - c.at(xi), t = c.tangent(xi);
      const double f = rho.dot(t), df = -t.squaredNorm() + rho.dot(x2);
      if (!(df < 0)) return false;  // not a minimum of the distance: no closest point in reach
      const double step = -f / df;
      xi = std::clamp(xi + step, -1.5, 1.5);
      done = std::abs(step) < 1e-10;  // quadratic convergence: the next step would be round-off
    }
    if (!done) return false;
  }
  return std::abs(xi) <= 1 + beyond;
}

SelfContactGeometry::Turning SelfContactGeometry::turning(const std::vector<V2>& x) const {
  Turning T;
  T.at_start.assign(mesh_->edges.size(), 0.0);
  T.total.assign(loops_.size(), 0.0);
  for (std::size_t l = 0; l < loops_.size(); ++l) {
    const auto& loop = loops_[l];
    double theta = 0;
    for (std::size_t k = 0; k < loop.size(); ++k) {
      const EdgeCurve c = curve(*mesh_, x, loop[k], linear_);
      T.at_start[loop[k]] = theta;
      const V2 t0 = c.tangent(-1), t1 = c.tangent(1);
      theta += signed_angle(t0, t1);
      const EdgeCurve next = curve(*mesh_, x, loop[(k + 1) % loop.size()], linear_);
      theta += signed_angle(t1, next.tangent(-1));
    }
    T.total[l] = theta;
  }
  return T;
}

double SelfContactGeometry::turning_at(const Turning& T, const std::vector<V2>& x, int edge, double s) const {
  const EdgeCurve c = curve(*mesh_, x, edge, linear_);
  // The tangent of a quadratic edge is linear in s: its direction turns monotonically, by less than pi.
  return T.at_start[edge] + signed_angle(c.tangent(-1), c.tangent(s));
}

bool SelfContactGeometry::admissible(const std::vector<V2>& x, int edge, double s, double thickness, int master,
                                     double xi, double& gap, double& distance) const {
  const EdgeCurve cs = curve(*mesh_, x, edge, linear_), cm = curve(*mesh_, x, master, linear_);
  const V2 xs = cs.at(s), xm = cm.at(xi);
  const V2 ns = outward(cs.tangent(s)), nm = outward(cm.tangent(xi));
  if (!(ns.dot(nm) < -settings_.opposing)) return false;
  gap = (xs - xm).dot(nm);
  distance = (xs - xm).norm();
  return gap > -settings_.depth_factor * thickness;
}

bool SelfContactGeometry::across_concave_turn(const std::vector<V2>& x, const Turning& T, int edge, double s,
                                              double thickness, int master, double xi) const {
  const EdgeInfo &is = info_[edge], &im = info_[master];
  if (is.loop != im.loop || settings_.near_factor <= 0) return true;
  const double L = loop_length_[is.loop];
  const double Ss = is.arc_start + 0.5 * (s + 1) * is.length, Sm = im.arc_start + 0.5 * (xi + 1) * im.length;
  const double fwd = Sm >= Ss ? Sm - Ss : Sm - Ss + L, back = L - fwd;
  if (std::min(fwd, back) >= settings_.near_factor * thickness) return true;
  // The turn of the boundary traversed with the body on its left, over the shorter arc between them.
  double turn = turning_at(T, x, master, xi) - turning_at(T, x, edge, s);
  if (Sm < Ss) turn += T.total[is.loop];
  if (back < fwd) turn = T.total[is.loop] - turn;
  return turn <= -0.5 * std::numbers::pi;
}

std::vector<std::vector<int>> SelfContactGeometry::candidates(const std::vector<V2>& x, double search_gap) const {
  // Broad phase: boxes round each edge's Bezier control polygon (which holds the quadratic curve), grown by
  // the reach of a pair: the search gap outside, the deepest accepted penetration inside.
  const auto& m = *mesh_;
  std::vector<mesh::Box2> boxes;
  boxes.reserve(edges_.size());
  for (std::size_t k = 0; k < edges_.size(); ++k) {
    const EdgeCurve c = curve(m, x, edges_[k], linear_);
    const V2 ctrl[3] = {c.x[0], c.x[1], linear_ ? c.x[0] : V2(2 * c.x[2] - 0.5 * (c.x[0] + c.x[1]))};
    const double reach = std::max(search_gap, settings_.depth_factor * thickness_[k]);
    mesh::Box2 b{{1e300, 1e300}, {-1e300, -1e300}};
    for (const V2& q : ctrl)
      for (int d = 0; d < 2; ++d) b.lo[d] = std::min(b.lo[d], q[d] - reach), b.hi[d] = std::max(b.hi[d], q[d] + reach);
    boxes.push_back(b);
  }
  std::vector<std::vector<int>> cand(edges_.size());
  for (const auto& [i, j] : mesh::overlapping_boxes(boxes)) {
    cand[i].push_back(edges_[j]);
    cand[j].push_back(edges_[i]);
  }
  for (auto& c : cand) std::sort(c.begin(), c.end());
  return cand;
}

SelfContactGeometry::Segmentation SelfContactGeometry::segmentation(const std::vector<V2>& x,
                                                                   double search_gap) const {
  const auto& m = *mesh_;
  const auto cand = candidates(x, search_gap);
  Segmentation cuts(edges_.size());
  for (std::size_t k = 0; k < edges_.size(); ++k) {
    auto& c = cuts[k];
    c = {-1.0, 1.0};
    const int e = edges_[k];
    const EdgeCurve cs = curve(m, x, e, linear_);
    for (int me : cand[k]) {
      // Only masters that face the edge can pair with it.
      const EdgeCurve cm = curve(m, x, me, linear_);
      if (!(outward(cs.tangent(0)).dot(outward(cm.tangent(0))) < 0)) continue;
      for (int a = 0; a < 2; ++a) {
        double s;
        if (project(x, e, x[m.edges[me].nodes[a]], s, 0.0) && std::abs(s) < 1 - 1e-6) c.push_back(s);
      }
    }
    std::sort(c.begin(), c.end());
    c.erase(std::unique(c.begin(), c.end(), [](double a, double b) { return b - a < 1e-6; }), c.end());
    c.back() = 1.0;
  }
  return cuts;
}

bool SelfContactGeometry::allowed(const PairSet& set, int slave, int master) const {
  // The master itself or one within two edges of it along its boundary (the contact slid on).
  const EdgeInfo& im = info_[master];
  const auto& loop = loops_[im.loop];
  const int n = static_cast<int>(loop.size());
  for (int d = -2; d <= 2; ++d) {
    const int e = loop[((im.position + d) % n + n) % n];
    if (std::binary_search(set.begin(), set.end(), std::pair{slave, e})) return true;
  }
  return false;
}

// (long: the candidates' filter, the per-point search of the closest admissible master and the loop over the
// pieces share the state's normals and turning; split, each part would take all of them.)
std::vector<SelfContactGeometry::Pair> SelfContactGeometry::find(const std::vector<V2>& x, double search_gap,
                                                                 const Segmentation& cuts, const PairSet* allow,
                                                                 double approach,
                                                                 const std::vector<std::vector<int>>* restrict_to) const {
  std::vector<Pair> out;
  if (edges_.empty()) return out;
  const auto& m = *mesh_;
  auto cand = candidates(x, search_gap);
  if (restrict_to)
    for (std::size_t k = 0; k < edges_.size(); ++k)
      if (!(*restrict_to)[k].empty()) cand[k] = (*restrict_to)[k];
  // Masters that cannot face the edge anywhere: the normals at the ends and middle of each (a quadratic
  // edge's tangent turns monotonically, through at most the mesher's curvature limit) all too far from
  // opposing. Dropped before any projection (most candidates are the same face's neighbours).
  std::vector<std::array<V2, 3>> normals(m.edges.size());
  std::vector<char> have(m.edges.size(), 0);
  auto normals_of = [&](int e) -> const std::array<V2, 3>& {
    if (!have[e]) {
      const EdgeCurve c = curve(m, x, e, linear_);
      normals[e] = {outward(c.tangent(-1)), outward(c.tangent(0)), outward(c.tangent(1))};
      have[e] = 1;
    }
    return normals[e];
  };
  for (std::size_t k = 0; k < edges_.size(); ++k) {
    auto& c = cand[k];
    const auto& ns = normals_of(edges_[k]);
    c.erase(std::remove_if(c.begin(), c.end(),
                           [&](int me) {
                             const auto& nm = normals_of(me);
                             double least = 1;
                             for (const V2& a : ns)
                               for (const V2& b : nm) least = std::min(least, a.dot(b));
                             return least >= -settings_.opposing + 0.4;
                           }),
            c.end());
  }
  bool any = false;
  for (const auto& c : cand) any = any || !c.empty();
  if (!any) return out;
  const Turning T = turning(x);
  const auto lobatto = line_rule_lobatto4(), gauss = line_rule_gauss3(), radau_l = line_rule_radau3(false),
             radau_r = line_rule_radau3(true);
  for (std::size_t k = 0; k < edges_.size(); ++k) {
    if (cand[k].empty()) continue;
    const int e = edges_[k];
    const auto& n = m.edges[e].nodes;
    const EdgeCurve cs = curve(m, x, e, linear_), cref{{m.nodes[n[0]], m.nodes[n[1]], m.nodes[n[2]]}, linear_};
    const std::vector<double>& c = cuts[k];
    // The closest admissible master of the point at s (-1 if none); prefer: tried first, taken when admissible
    // (a piece's master for its end points, which sit on a master vertex where two masters tie).
    auto best_master = [&](double s, int prefer, double& xi_out, double& gap_out) {
      const V2 xs = cs.at(s);
      // An edge's end point lies on its neighbour: no pair with an edge that has the point's own node.
      const int own = s <= -1 ? n[0] : s >= 1 ? n[1] : -1;
      int best = -1;
      double best_d = std::numeric_limits<double>::infinity();
      auto consider = [&](int me) {
        double xi, gap, dist;
        if (own >= 0 && (m.edges[me].nodes[0] == own || m.edges[me].nodes[1] == own)) return false;
        if (me == e || !project(x, me, xs, xi) || !admissible(x, e, s, thickness_[k], me, xi, gap, dist)) return false;
        // A pair not yet approached must be approached now: at a gap no deeper than `approach` and across a
        // concave turn if near along the boundary. Once approached it is not asked again: a tolerated
        // overlap may close a small loop of the boundary, which turns it by a whole turn.
        if (allow && !allowed(*allow, e, me) &&
            (gap < -approach || !across_concave_turn(x, T, e, s, thickness_[k], me, xi)))
          return false;
        if (dist < best_d) best_d = dist, best = me, xi_out = xi, gap_out = gap;
        return true;
      };
      if (prefer >= 0 && consider(prefer)) return best;
      for (int me : cand[k]) consider(me);
      return best;
    };
    for (std::size_t piece = 0; piece + 1 < c.size(); ++piece) {
      const double s0 = c[piece], s1 = c[piece + 1], half = 0.5 * (s1 - s0);
      // The piece's master: its middle's. The pieces end where masters' vertices project, so the whole piece
      // lies on it (the held cuts: nearly), and its end points do not flip between the two masters that meet
      // there from one evaluation to the next.
      double xi_mid = 0, gap_mid = 0;
      const int piece_master = best_master(0.5 * (s0 + s1), -1, xi_mid, gap_mid);
      // Points on the edge's own ends (its corners), none on a cut: they move with the state, and the
      // integrand kinks there.
      const bool first = piece == 0, last = piece + 2 == c.size();
      const auto& line = first && last ? lobatto : first ? radau_l : last ? radau_r : gauss;
      for (const auto& lp : line) {
        const double s = s0 + half * (lp.s + 1);
        Pair best;
        best.master = best_master(s, piece_master, best.xi, best.gap);
        if (best.master < 0 || best.gap > search_gap) continue;
        const V2 X = cref.at(s);
        best.edge = e;
        best.part = static_cast<int>(k);
        best.s = s;
        best.length = lp.weight * half * cref.tangent(s).norm();
        best.weight = 0.5 * kTwoPi * std::max(X.x(), 0.0) * best.length;
        best.thickness = thickness_[k];
        out.push_back(best);
      }
    }
  }
  return out;
}

bool SelfContactGeometry::reproject(Pair& p, const std::vector<V2>& x) const {
  const V2 xs = curve(*mesh_, x, p.edge, linear_).at(p.s);
  if (!project(x, p.master, xs, p.xi)) return false;
  const EdgeCurve cm = curve(*mesh_, x, p.master, linear_);
  p.gap = (xs - cm.at(p.xi)).dot(outward(cm.tangent(p.xi)));
  return true;
}

SelfContactGeometry::Kinematics SelfContactGeometry::kinematics(const Pair& pr, const std::vector<V2>& x,
                                                                bool second) const {
  // Derivatives (Wriggers 2006, Sec. 9.2, for a curved master). With t = x_m', m = t.t, kappa = x_m''.n,
  // A = m - g kappa and, as vectors over the 12 local dofs, G_n (the slave's shape functions times n, the
  // master's times -n), G_t (the same with t) and D (the master's shape-function derivatives times n):
  //   dg = G_n,    d xi = Xi = (G_t + g D) / A,
  //   d2g = -(A/m) (D Xi^T + Xi D^T) - (A kappa / m) Xi Xi^T + (g/m) D D^T.
  const auto& m = *mesh_;
  Kinematics k;
  const auto& sn = m.edges[pr.edge].nodes;
  const auto& mn = m.edges[pr.master].nodes;
  for (int a = 0; a < 3; ++a) k.nodes[a] = sn[a], k.nodes[3 + a] = mn[a];
  const EdgeCurve cs = curve(m, x, pr.edge, linear_), cm = curve(m, x, pr.master, linear_);
  const EdgeShape Ms = edge_shape(linear_, pr.s), Nm = edge_shape(linear_, pr.xi);
  const V2 xs = cs.at(pr.s), xm = cm.at(pr.xi), t = cm.tangent(pr.xi);
  const double mm = t.squaredNorm();
  const V2 n = outward(t);
  k.point = xs;
  k.normal = n;
  k.gap = (xs - xm).dot(n);
  Eigen::Matrix<double, 12, 1> Gt = Eigen::Matrix<double, 12, 1>::Zero(), D = Gt;
  for (int a = 0; a < 3; ++a)
    for (int c = 0; c < 2; ++c) {
      k.dg[2 * a + c] = Ms.N[a] * n[c];
      k.dg[6 + 2 * a + c] = -Nm.N[a] * n[c];
      Gt[2 * a + c] = Ms.N[a] * t[c];
      Gt[6 + 2 * a + c] = -Nm.N[a] * t[c];
      D[6 + 2 * a + c] = Nm.dN[a] * n[c];
    }
  if (!second) return k;
  const double g = k.gap, kappa = cm.second().dot(n), A = mm - g * kappa;
  const Eigen::Matrix<double, 12, 1> Xi = (Gt + g * D) / A;
  k.d2g = -(A / mm) * (D * Xi.transpose() + Xi * D.transpose()) - (A * kappa / mm) * Xi * Xi.transpose() +
          (g / mm) * D * D.transpose();
  return k;
}

}  // namespace diaphragm::fem
