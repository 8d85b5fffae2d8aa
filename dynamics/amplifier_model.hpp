#pragma once
// The amplifier's lumped model assembled from a parameter set (effects.hpp). With the paper's parameters it is
// Yang et al. 2025, Eqs. 1-15, Table 6:
//   U = R I + L dI/dt,  FU = Kf I                                     (Eqs. 3-4, no back-EMF)
//   RD:  FU - F1V - k1 x1 - cv1 x1' - Ff1(x1') = m1 x1''              (Eq. 1 with Eqs. 7, 9, 11)
//   CD:  F2V - k2 x2 - cv2 x2' - Ff2(x2') = m2 x2''                   (Eq. 2 with Eqs. 8, 10, 11)
//   F1V = kp2 F2V,  x1 = kp1 x2                                       (Eqs. 5, 12-15)
// With x1 = kp1 x2 one mechanical coordinate remains; the states are (I, x2, x2'). Each added effect whose
// parameters the set holds joins in (back-EMF, a compliant or pre-filled chamber, ...).
// Unit conversion from the parameter file (Table 6 units) to the solver's (mm, N, s), in effects.cpp:
//   m [kg] = [N s^2/m]     -> x 1e-3 N s^2/mm
//   cv, ks [N s/m]         -> x 1e-3 N s/mm
//   k [N/mm], Kf [N/A], R [Ohm], L [H], Ff [N] unchanged.
#include "dynamics/dynamic_model.hpp"
#include "dynamics/parameters.hpp"

namespace diaphragm::dynamics {

inline constexpr double kKgToNs2PerMm = 1e-3;
inline constexpr double kNsPerMToNsPerMm = 1e-3;

struct AmplifierOptions {
  bool friction = true;        // the smoothed friction terms Ff1, Ff2 (Eq. 11) and Fc; false: "friction off"
  double back_emf = 0;         // V s/m; > 0 sets Ke (the back_emf effect) whatever the set says; 0: as the set says
  bool energy_meters = false;  // integrate every term's power (dynamic_model.hpp)
};

// Validates the parameters (InputError naming the key, effects.hpp validate()) and builds the model. Term
// names: R, L, Kf, m1, m2, k1, k2, cv1, cv2, Ff1, Ff2 (with friction), and the added effects' (Ke, mf, Fc, Cf).
DynamicModel make_amplifier_model(const ParameterSet& p, const AmplifierOptions& o = {});
// The same without the range checks (names are still required): for the perturbed copies a sensitivity
// analysis evaluates a hair outside a range (observation.hpp). Not for user input.
DynamicModel build_amplifier_model(const ParameterSet& p, const AmplifierOptions& o = {});

}  // namespace diaphragm::dynamics
