#pragma once
// The built-in loads of the axisymmetric solid (fem/load.hpp): each a Load, in a file of its own.
//   follower_pressure.cpp  a pressure on the current surface (with its load stiffness)
//   dead_loads.cpp         dead tractions per reference area and ring forces on nodes
//   liquid_load.cpp        the liquid's pressure on its wetted surface and on the shaft's face (p dV)
//   shaft_force.cpp        the actuator's force on a force-controlled shaft
// Model::loads takes the first two (follower_pressure(), dead_traction(), ring_force()); the solid adds the
// liquid's and the actuator's from Model::liquid and Model::shaft, whose volume and displacement it measures.
#include "fem/load.hpp"

#include <Eigen/Core>
#include <memory>
#include <string>

namespace diaphragm::fem {

// Follower pressure (MPa at t = 1) on the edges tagged `tag`, acting on the current surface, positive
// pushing into the body. On an open surface it has no potential, and its tangent is unsymmetric.
std::shared_ptr<const Load> follower_pressure(std::string tag, double pressure);
// A dead traction (MPa per reference area at t = 1, fixed direction (r, z)) on the edges tagged `tag`.
std::shared_ptr<const Load> dead_traction(std::string tag, Eigen::Vector2d traction);
// A ring force (N at t = 1, total around the circumference) on one node, in component 0 (r) or 1 (z).
std::shared_ptr<const Load> ring_force(int node, int component, double force);

// The follower pressure p on the edges with tag index `tag` of site.mesh at out.state(): f_ext and its load
// stiffness (shared by the follower pressure and the liquid's).
void add_follower_pressure(const LoadSite& site, int tag, double p, LoadAssembly& out);

// The liquid's pressure (MPa at t = 1) on the wetted surface, site.wetted, and on the shaft's rigid face
// inside it: the load whose virtual work is p dV (model.hpp, LiquidPressure). Its potential is -p V(u).
class LiquidLoad final : public Load {
 public:
  LiquidLoad(std::string tag, double pressure) : tag_(std::move(tag)), pressure_(pressure) {}
  std::string name() const override { return "liquid pressure on '" + tag_ + "'"; }
  LoadHistory history() const override { return LoadHistory::liquid; }
  void add(const LoadSite& site, double factor, LoadAssembly& out) const override;
  std::optional<double> potential(const LoadSite& site, const Vector& u, double factor) const override;

 private:
  std::string tag_;
  double pressure_;
};

// The actuator's axial force (N at t = 1) on a force-controlled shaft (model.hpp, RigidShaft). Its potential
// is -F x_shaft.
class ShaftForce final : public Load {
 public:
  explicit ShaftForce(double force) : force_(force) {}
  std::string name() const override { return "force on the shaft"; }
  LoadHistory history() const override { return LoadHistory::shaft; }
  void check(const LoadSite& site) const override;
  void add(const LoadSite& site, double factor, LoadAssembly& out) const override;
  std::optional<double> potential(const LoadSite& site, const Vector& u, double factor) const override;

 private:
  double force_;
};

}  // namespace diaphragm::fem
