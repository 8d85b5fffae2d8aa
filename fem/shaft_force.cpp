// The actuator's force on a force-controlled shaft (fem/loads.hpp): F on the shaft's axial displacement, a
// dead load with the potential -F x_shaft.
#include "common/error.hpp"
#include "fem/loads.hpp"

#include <cmath>

namespace diaphragm::fem {

void ShaftForce::check(const LoadSite& site) const {
  if (site.shaft_dof < 0) throw InputError("shaft", "a force on the shaft needs a shaft");
}

void ShaftForce::add(const LoadSite& site, double factor, LoadAssembly& out) const {
  const double re = -factor * force_;
  out.add(&site.shaft_dof, 1, &re, nullptr);
  out.add_force_level(std::pow(factor * force_, 2));
}

std::optional<double> ShaftForce::potential(const LoadSite& site, const Vector& u, double factor) const {
  return -factor * force_ * u[site.shaft_dof];
}

}  // namespace diaphragm::fem
