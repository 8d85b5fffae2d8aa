#include "mesh/morph.hpp"

#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>

#include <array>
#include <cmath>
#include <limits>
#include <vector>

namespace diaphragm::mesh {

namespace {

double signed_area(const Vec2& a, const Vec2& b, const Vec2& c) {
  return 0.5 * ((b - a).x() * (c - a).y() - (c - a).x() * (b - a).y());
}

// The corner triangles of every element: triangles themselves, quadrilaterals split along 0-2 and 1-3 (both
// splits, so that a quadrilateral that folds over either diagonal is found).
std::vector<std::array<int, 3>> corner_triangles(const Mesh& m) {
  std::vector<std::array<int, 3>> t;
  t.reserve(m.triangles.size() + 4 * m.quads.size());
  for (const auto& e : m.triangles) t.push_back({e[0], e[1], e[2]});
  for (const auto& q : m.quads) {
    t.push_back({q[0], q[1], q[2]});
    t.push_back({q[0], q[2], q[3]});
    t.push_back({q[0], q[1], q[3]});
    t.push_back({q[1], q[2], q[3]});
  }
  return t;
}

// Why the base mesh cannot be morphed onto target (edges differ in number, kind or tags; no edge sources);
// "" when it can.
std::string cannot_morph(const MeshResult& base, const Profile& target) {
  const Profile& from = base.profile;
  if (from.edges.size() != target.edges.size())
    return "the profile has " + std::to_string(target.edges.size()) + " edges, the base mesh's " +
           std::to_string(from.edges.size());
  for (std::size_t k = 0; k < from.edges.size(); ++k)
    if (from.edges[k].is_arc() != target.edges[k].is_arc() || from.edges[k].tags != target.edges[k].tags)
      return "profile edge " + std::to_string(k) + " changed kind or tags";
  if (base.edge_source.size() != base.mesh.edges.size())
    return "the base mesh does not say which profile edge each boundary edge lies on";
  return "";
}

// Boundary nodes into x: same parameter on the same profile edge; which nodes are on the boundary.
std::vector<bool> move_boundary(const MeshResult& base, const Profile& target, std::vector<Vec2>& x) {
  const Profile& from = base.profile;
  const Mesh& m = base.mesh;
  std::vector<bool> on_boundary(m.nodes.size(), false);
  for (std::size_t e = 0; e < m.edges.size(); ++e) {
    const Edge& a = from.edges[static_cast<std::size_t>(base.edge_source[e])];
    const Edge& b = target.edges[static_cast<std::size_t>(base.edge_source[e])];
    for (int node : m.edges[e].nodes) {
      if (on_boundary[static_cast<std::size_t>(node)]) continue;
      const Vec2& p = m.nodes[static_cast<std::size_t>(node)];
      // Edge ends exactly (a corner node is shared by two profile edges: both give the new vertex).
      const double tol = 1e-9 * std::max(1.0, length(a));
      Vec2 q;
      if ((p - a.start).norm() < tol)
        q = b.start;
      else if ((p - a.end).norm() < tol)
        q = b.end;
      else
        q = point_at(b, project(a, p));
      x[static_cast<std::size_t>(node)] = q;
      on_boundary[static_cast<std::size_t>(node)] = true;
    }
  }
  return on_boundary;
}

// Interior corner nodes into x: discrete harmonic extension of the boundary displacement (P1 Laplacian on
// the corner triangles); false when the Laplacian cannot be factorised.
bool extend_harmonically(const Mesh& m, const std::vector<std::array<int, 3>>& tris,
                         const std::vector<bool>& on_boundary, std::vector<Vec2>& x) {
  const std::size_t n = m.nodes.size();
  const std::vector<bool> vertex = m.vertex_flags();
  std::vector<int> index(n, -1);
  int unknowns = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (vertex[i] && !on_boundary[i]) index[i] = unknowns++;
  if (unknowns == 0) return true;
  std::vector<Eigen::Triplet<double>> trip;
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(unknowns, 2);
  for (const auto& t : tris) {
    const Vec2 &p0 = m.nodes[t[0]], &p1 = m.nodes[t[1]], &p2 = m.nodes[t[2]];
    const double A = std::abs(signed_area(p0, p1, p2));
    if (A <= 0) continue;
    // P1 gradients: grad N_i = (b_i, c_i) / (2A).
    const std::array<double, 3> b{p1.y() - p2.y(), p2.y() - p0.y(), p0.y() - p1.y()};
    const std::array<double, 3> c{p2.x() - p1.x(), p0.x() - p2.x(), p1.x() - p0.x()};
    for (int i = 0; i < 3; ++i) {
      const int I = index[static_cast<std::size_t>(t[i])];
      if (I < 0) continue;
      for (int j = 0; j < 3; ++j) {
        const double k = (b[i] * b[j] + c[i] * c[j]) / (4 * A);
        const int J = index[static_cast<std::size_t>(t[j])];
        if (J >= 0) {
          trip.emplace_back(I, J, k);
        } else {
          const Vec2 d = x[static_cast<std::size_t>(t[j])] - m.nodes[static_cast<std::size_t>(t[j])];
          rhs(I, 0) -= k * d.x();
          rhs(I, 1) -= k * d.y();
        }
      }
    }
  }
  Eigen::SparseMatrix<double> K(unknowns, unknowns);
  K.setFromTriplets(trip.begin(), trip.end());
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(K);
  if (ldlt.info() != Eigen::Success) return false;
  const Eigen::MatrixXd d = ldlt.solve(rhs);
  for (std::size_t i = 0; i < n; ++i)
    if (index[i] >= 0) x[i] = m.nodes[i] + Vec2(d(index[i], 0), d(index[i], 1));
  return true;
}

// Interior mid-side nodes into x on their straight edges; quadrilateral centres transfinite.
void place_mid_nodes(const Mesh& m, const std::vector<bool>& on_boundary, std::vector<Vec2>& x) {
  auto mid = [&](int node, int a, int b) {
    if (!on_boundary[static_cast<std::size_t>(node)]) x[static_cast<std::size_t>(node)] = 0.5 * (x[a] + x[b]);
  };
  for (const auto& t : m.triangles) mid(t[3], t[0], t[1]), mid(t[4], t[1], t[2]), mid(t[5], t[2], t[0]);
  for (const auto& q : m.quads) {
    mid(q[4], q[0], q[1]), mid(q[5], q[1], q[2]), mid(q[6], q[2], q[3]), mid(q[7], q[3], q[0]);
    if (!on_boundary[static_cast<std::size_t>(q[8])])
      x[static_cast<std::size_t>(q[8])] =
          0.5 * (x[q[4]] + x[q[5]] + x[q[6]] + x[q[7]]) - 0.25 * (x[q[0]] + x[q[1]] + x[q[2]] + x[q[3]]);
  }
}

// The smallest ratio of a corner triangle's area at x to its area in m (infinite when none has an area).
double smallest_area_ratio(const Mesh& m, const std::vector<std::array<int, 3>>& tris, const std::vector<Vec2>& x) {
  double ratio = std::numeric_limits<double>::infinity();
  for (const auto& t : tris) {
    const double a0 = signed_area(m.nodes[t[0]], m.nodes[t[1]], m.nodes[t[2]]);
    const double a1 = signed_area(x[t[0]], x[t[1]], x[t[2]]);
    if (a0 == 0) continue;
    ratio = std::min(ratio, a1 / a0);
  }
  return ratio;
}

}  // namespace

MorphResult morph_mesh(const MeshResult& base, const Profile& target, double min_area_ratio) {
  MorphResult res;
  res.why = cannot_morph(base, target);
  if (!res.why.empty()) return res;
  const Mesh& m = base.mesh;
  std::vector<Vec2> x = m.nodes;
  const std::vector<bool> on_boundary = move_boundary(base, target, x);
  const auto tris = corner_triangles(m);
  if (!extend_harmonically(m, tris, on_boundary, x)) {
    res.why = "the mesh-motion Laplacian cannot be factorised";
    return res;
  }
  place_mid_nodes(m, on_boundary, x);
  // No element may invert or collapse.
  const double ratio = smallest_area_ratio(m, tris, x);
  if (std::isfinite(ratio)) res.min_area_ratio = ratio;
  if (res.min_area_ratio < min_area_ratio) {
    res.why = "an element would shrink to " + std::to_string(res.min_area_ratio) + " of its area (limit " +
              std::to_string(min_area_ratio) + ")";
    return res;
  }
  Mesh out = m;
  out.nodes = std::move(x);
  res.mesh = std::move(out);
  return res;
}

}  // namespace diaphragm::mesh
