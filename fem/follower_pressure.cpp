// A follower pressure on the current surface (fem/loads.hpp). With the edge traversed with the body on its
// left, the outward normal times the length element is (t_z, -t_r) ds (t = dx/ds), so
//   f_ext,a = -int p N_a 2 pi r (t_z, -t_r) ds,
// and its derivative in the edge's displacements is the load stiffness (Bonet & Wood 2008, Sec. 8.6).
#include "common/error.hpp"
#include "fem/kinematics.hpp"
#include "fem/loads.hpp"
#include "fem/quadrature.hpp"
#include "fem/shape.hpp"

namespace diaphragm::fem {

void add_follower_pressure(const LoadSite& site, int tag, double p, LoadAssembly& out) {
  const auto& m = site.mesh;
  const Vector& u = out.state();
  const bool linear = site.linear_edges;
  const auto line = line_rule_gauss3();
  for (const auto& edge : m.edges) {
    if (!m.edge_has(edge, tag)) continue;
    const int ne = linear ? 2 : 3;
    int ed[6];
    Eigen::Vector2d xc[3];
    for (int a = 0; a < ne; ++a) {
      const int node = edge.nodes[a];
      ed[2 * a] = 2 * node;
      ed[2 * a + 1] = 2 * node + 1;
      xc[a] = m.nodes[node] + Eigen::Vector2d(u[2 * node], u[2 * node + 1]);
    }
    Eigen::Matrix<double, 6, 1> fe = Eigen::Matrix<double, 6, 1>::Zero();
    Eigen::Matrix<double, 6, 6> kp = Eigen::Matrix<double, 6, 6>::Zero();
    for (const auto& lp : line) {
      const EdgeShape sh = edge_shape(linear, lp.s);
      const auto& N = sh.N;
      const auto& dN = sh.dN;
      Eigen::Vector2d xq = Eigen::Vector2d::Zero(), tq = Eigen::Vector2d::Zero();
      for (int a = 0; a < ne; ++a) xq += N[a] * xc[a], tq += dN[a] * xc[a];
      const double r = xq.x(), w = kTwoPi * p * lp.weight;
      for (int a = 0; a < ne; ++a) {
        fe[2 * a] += w * N[a] * r * tq.y();
        fe[2 * a + 1] += w * N[a] * r * (-tq.x());
        for (int b = 0; b < ne; ++b) {
          kp(2 * a, 2 * b) += w * N[a] * N[b] * tq.y();
          kp(2 * a, 2 * b + 1) += w * N[a] * r * dN[b];
          kp(2 * a + 1, 2 * b) += w * (-N[a] * N[b] * tq.x() - N[a] * r * dN[b]);
        }
      }
    }
    out.add_force_level(fe.head(2 * ne).squaredNorm());
    // add() takes a row-major n x n block (n = 4 for linear edges, 6 for quadratic).
    const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> kr = kp.topLeftCorner(2 * ne, 2 * ne);
    out.add(ed, 2 * ne, fe.data(), out.wants_tangent() ? kr.data() : nullptr);
  }
}

namespace {

class FollowerPressure final : public Load {
 public:
  FollowerPressure(std::string tag, double pressure) : tag_(std::move(tag)), pressure_(pressure) {}
  std::string name() const override { return "follower pressure on '" + tag_ + "'"; }
  bool symmetric() const override { return false; }
  void check(const LoadSite& site) const override {
    if (site.mesh.tag_index(tag_) < 0) throw InputError("pressure.tag", "the mesh has no edge tagged '" + tag_ + "'");
  }
  void add(const LoadSite& site, double factor, LoadAssembly& out) const override {
    add_follower_pressure(site, site.mesh.tag_index(tag_), factor * pressure_, out);
  }
  // On an open surface the pressure's work depends on the path: no potential.
  std::optional<double> potential(const LoadSite&, const Vector&, double) const override { return std::nullopt; }

 private:
  std::string tag_;
  double pressure_;
};

}  // namespace

std::shared_ptr<const Load> follower_pressure(std::string tag, double pressure) {
  return std::make_shared<FollowerPressure>(std::move(tag), pressure);
}

}  // namespace diaphragm::fem
