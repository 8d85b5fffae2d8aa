#pragma once
// What the sensors of a test rig see of the model: the coil current, the shaft displacements and the liquid's
// forces, each through its sensor (dynamic_model.hpp's Sensors: (1 + gain) y(t - delay) + offset), sampled at
// given times from rest; optionally with their derivatives with respect to named parameters, by forward
// sensitivities (ode_integrator.hpp) rather than by finite differences of whole runs. The model is built from the parameter set for each call (cheap), so a
// calibration may call this from several threads at once.
#include <string>
#include <vector>

#include "dynamics/amplifier_model.hpp"
#include "dynamics/excitation.hpp"
#include "dynamics/ode_integrator.hpp"
#include "dynamics/parameters.hpp"

namespace diaphragm::dynamics {

// I_A: coil current; x1_mm, x2_mm: shaft displacements;
// F1_N, F2_N: the liquid's forces on the diaphragms, F1V and F2V (Eq. 5).
enum class Channel { current, x1, x2, F1, F2 };
const char* channel_name(Channel c);  // "I_A", "x1_mm", "x2_mm", "F1_N", "F2_N"
bool is_displacement(Channel c);

struct ObservationRequest {
  std::vector<Channel> channels;
  std::vector<double> times;  // s, non-decreasing, from t0 on
  double t0 = 0;              // the drive starts here, the system at rest (DynamicModel::rest_state())
  // Derivatives with respect to z_k, theta_k = theta_k(p) + scale_k z_k at z = 0 (scale in the parameter's file
  // units; choose it so that one unit of z is a sizeable change: the derivatives then have the channels' units
  // and share the states' tolerances).
  std::vector<std::string> wrt;
  std::vector<double> scale;
  // Include the sensitivities in the integrator's error test: derivatives to the integration tolerance, at
  // the price of more steps. Off, they follow the states' steps (errors ~1e-3 relative in the forces, less in
  // the displacements): enough for Gauss-Newton steps.
  bool error_control = false;
};

struct Observation {
  std::vector<std::vector<double>> value;           // [channel][time]
  std::vector<std::vector<std::vector<double>>> d;  // [parameter][channel][time], empty without wrt
  IntegratorStats stats;
};

// Throws InputError for an unknown parameter or a bad request, std::runtime_error when the integration fails.
Observation observe(const ParameterSet& p, const AmplifierOptions& options, const Excitation& input,
                    const IntegratorOptions& integrator, const ObservationRequest& request);

}  // namespace diaphragm::dynamics
