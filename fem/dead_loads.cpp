// Dead loads (fem/loads.hpp): fixed in magnitude and direction whatever the deformation, so conservative, with
// the potential -f_ext . u and no load stiffness.
//   traction per reference area:  f_ext,a = int t N_a 2 pi R dS
//   ring force on a node:         f_ext = F (the total around the circumference)
#include "common/error.hpp"
#include "fem/kinematics.hpp"
#include "fem/loads.hpp"
#include "fem/quadrature.hpp"
#include "fem/shape.hpp"

#include <cmath>

namespace diaphragm::fem {

namespace {

class DeadTraction final : public Load {
 public:
  DeadTraction(std::string tag, Eigen::Vector2d traction) : tag_(std::move(tag)), traction_(traction) {}
  std::string name() const override { return "dead traction on '" + tag_ + "'"; }
  void check(const LoadSite& site) const override {
    if (site.mesh.tag_index(tag_) < 0) throw InputError("traction.tag", "the mesh has no edge tagged '" + tag_ + "'");
  }
  void add(const LoadSite& site, double factor, LoadAssembly& out) const override {
    for_each_share(site, factor, [&](int dof, double f) {
      const double re = -f;
      out.add(&dof, 1, &re, nullptr);
      out.add_force_level(std::pow(f, 2));
    });
  }
  std::optional<double> potential(const LoadSite& site, const Vector& u, double factor) const override {
    double e = 0;
    for_each_share(site, factor, [&](int dof, double f) { e -= f * u[dof]; });
    return e;
  }

 private:
  // f(dof, the force's share on it) at every quadrature point of every tagged edge.
  template <class F>
  void for_each_share(const LoadSite& site, double factor, F&& f) const {
    const auto& m = site.mesh;
    const int tag = m.tag_index(tag_);
    const int ne = site.linear_edges ? 2 : 3;
    for (const auto& edge : m.edges) {
      if (!m.edge_has(edge, tag)) continue;
      for (const auto& lp : line_rule_gauss3()) {
        const EdgeShape sh = edge_shape(site.linear_edges, lp.s);
        Eigen::Vector2d X = Eigen::Vector2d::Zero(), T = Eigen::Vector2d::Zero();
        for (int a = 0; a < ne; ++a) X += sh.N[a] * m.nodes[edge.nodes[a]], T += sh.dN[a] * m.nodes[edge.nodes[a]];
        const double w = kTwoPi * X.x() * T.norm() * lp.weight * factor;
        for (int a = 0; a < ne; ++a)
          for (int c = 0; c < 2; ++c) f(2 * edge.nodes[a] + c, w * sh.N[a] * traction_[c]);
      }
    }
  }
  std::string tag_;
  Eigen::Vector2d traction_;
};

class RingForce final : public Load {
 public:
  RingForce(int node, int component, double force) : node_(node), component_(component), force_(force) {}
  std::string name() const override { return "ring force on node " + std::to_string(node_); }
  void check(const LoadSite& site) const override {
    if (node_ < 0 || node_ >= static_cast<int>(site.mesh.nodes.size())) throw InputError("force.node", "no such node");
    if (component_ != 0 && component_ != 1) throw InputError("force.component", "must be r or z");
  }
  void add(const LoadSite&, double factor, LoadAssembly& out) const override {
    const int dof = 2 * node_ + component_;
    const double re = -factor * force_;
    out.add(&dof, 1, &re, nullptr);
    out.add_force_level(std::pow(factor * force_, 2));
  }
  std::optional<double> potential(const LoadSite&, const Vector& u, double factor) const override {
    return -factor * force_ * u[2 * node_ + component_];
  }

 private:
  int node_, component_;
  double force_;
};

}  // namespace

std::shared_ptr<const Load> dead_traction(std::string tag, Eigen::Vector2d traction) {
  return std::make_shared<DeadTraction>(std::move(tag), traction);
}

std::shared_ptr<const Load> ring_force(int node, int component, double force) {
  return std::make_shared<RingForce>(node, component, force);
}

}  // namespace diaphragm::fem
