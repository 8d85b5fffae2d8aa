#include "materials/rubber.hpp"

#include "common/error.hpp"
#include "materials/checks.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace diaphragm::materials {

using detail::num;

namespace {
void check_kr(double kr) {
  if (!(kr >= 0) || !std::isfinite(kr)) throw InputError("kr", "C01/C10 must be finite and >= 0, got " + num(kr));
}
}  // namespace

double Strength::allowable() const {
  if (!known()) throw std::logic_error("allowable stress requested but the tensile strength is not known");
  return tensile_strength / safety_factor;
}

void Strength::validate() const {
  if (!(tensile_strength >= 0) || !std::isfinite(tensile_strength))
    throw InputError("tensile_strength", "must be finite and > 0 MPa (0: not known), got " + num(tensile_strength));
  if (!(safety_factor >= 1) || !std::isfinite(safety_factor))
    throw InputError("safety_factor", "must be finite and >= 1, got " + num(safety_factor));
}

double RubberSpec::K() const {
  if (volumetric == "incompressible") return std::numeric_limits<double>::infinity();
  return bulk_ratio * mu();
}

void RubberSpec::validate() const {
  // The laws' constructors hold their own checks; constructing them here keeps one copy of each.
  (void)MooneyRivlin(C10, C01);
  if (!(bulk_ratio > 0) || !std::isfinite(bulk_ratio))
    throw InputError("bulk_ratio", "K / mu must be finite and > 0, got " + num(bulk_ratio));
  // Beyond ~1e8 the penalty K/2 (J-1)^2 swamps the deviatoric stiffness in double precision (the pressure
  // block's diagonal 1/K underflows against mu): the exact limit is the incompressible law.
  if (bulk_ratio > 1e8)
    throw InputError("bulk_ratio", "K / mu must be at most 1e8, got " + num(bulk_ratio) +
                                       "; for an incompressible rubber use volumetric = \"incompressible\"");
  (void)make_volumetric(volumetric, K());  // unknown name -> key "volumetric"
  if (!(density >= 0) || !std::isfinite(density))
    throw InputError("density", "must be finite and >= 0 g/cm^3, got " + num(density));
  if (shore_A) shore_to_youngs(*shore_A);
  if (kr) check_kr(*kr);
  strength.validate();
}

std::shared_ptr<Hyperelastic> RubberSpec::make() const {
  validate();
  auto iso = std::make_shared<MooneyRivlin>(C10, C01);
  std::shared_ptr<const VolumetricLaw> vol = make_volumetric(volumetric, K());
  return std::make_shared<Hyperelastic>(std::move(iso), std::move(vol));
}

double shore_to_youngs(double s) {
  if (!(s > 0 && s < 100)) throw InputError("shore_A", "Shore A hardness must be in (0, 100), got " + num(s));
  return (15.75 + 2.15 * s) / (100 - s);  // Yang et al. 2025, Eq. 20
}

RubberSpec rubber_from_shore(std::string name, double shore_A, double kr) {
  const double E = shore_to_youngs(shore_A);
  check_kr(kr);
  RubberSpec r;
  r.name = std::move(name);
  const double G = E / 3;      // Eq. 18, nu = 1/2
  r.C10 = G / (2 * (1 + kr));  // G = 2 (C10 + C01), C01 = kr C10 (Eq. 19)
  r.C01 = kr * r.C10;
  r.shore_A = shore_A;
  r.kr = kr;
  return r;
}

}  // namespace diaphragm::materials
