#include "dynamics/voice_coil.hpp"
#include "common/format.hpp"

#include <cstdio>

namespace diaphragm::dynamics {

namespace {
}  // namespace

std::string CoilResistance::describe() const { return format("R = %.6g Ohm: coil resistance, u = R I (Eq. 4)", R_); }
std::string CoilInductance::describe() const { return format("L = %.6g H: coil inductance, u = L dI/dt (Eq. 4)", L_); }
std::string CoilForce::describe() const {
  return format("Kf = %.6g N/A: coil force FU = Kf I on shaft %d (Eq. 3)", Kf_, shaft_ + 1);
}
std::string BackEmf::describe() const {
  return format("Ke = %.6g V s/m: back-EMF u = Ke x' of shaft %d (not in the paper)", Ke_, shaft_ + 1);
}

}  // namespace diaphragm::dynamics
