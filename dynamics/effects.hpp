#pragma once
// The physical effects the lumped model can hold. An effect is a law with its declared parameters
// (parameters.hpp) that adds its terms (dynamic_model.hpp) to a model under construction. The paper's model
// (Yang et al. 2025, Eqs. 1-15, Table 6) is the set of effects marked `paper`: always present, every parameter
// required. Added effects (not in the paper: back-EMF, liquid compliance, ...) are present when their
// parameters appear in the parameter set, and each reduces to the paper's model when its strength is zero.
// Adding an effect = declaring its parameters and its build function in effects.cpp (and, if its law is new, a
// Term); the parameter file, validation, the command line and the discrepancy workflow pick it up from here.
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "dynamics/dynamic_model.hpp"
#include "dynamics/parameters.hpp"

namespace diaphragm::dynamics {

// The model under construction: the terms so far, the liquid chamber between the diaphragms (built into the
// transmission last, liquid_transmission.hpp) and what the sensors add.
struct ModelBuilder {
  std::vector<std::unique_ptr<Term>> terms;
  struct Chamber {
    double kp1 = 0, kp2 = 0;    // Eqs. 5, 15
    double compliance = 0;      // mm/N: x1 - kp1 x2 - fill = compliance * F2V; 0: incompressible (rigid)
    double fill_offset_mm = 0;  // x1 - kp1 x2 at zero pressure (a pre-filled chamber); 0: as assembled
  } chamber;
  Sensors sensors;  // what the sensors add (dynamic_model.hpp)
  bool friction = true;       // false: no static/Coulomb friction terms ("friction off")
  bool energy_meters = false;
  DynamicModel finish();  // consumes the builder
};

struct Effect {
  std::string id;           // "voice_coil", "back_emf": the name users, reports and diagnosis.json see
  std::string title;        // one line
  std::string explanation;  // one paragraph: the physics, why it may be missing, what it does to the response
  bool paper = false;       // part of the paper's model
  std::vector<std::string> parameters;  // declared in parameter_catalogue(), in file order
  // Adds the effect's terms (or chamber/sensor settings) with the values of `p` (file units; converts).
  std::function<void(const ParameterSet& p, ModelBuilder& b)> build;
  bool measurement = false;  // changes what the sensors see, not the motion (the sensor effects)
  // A sensor effect's channel ("x2_mm"; "" for the delay common to the displacement channels) and which of its
  // errors the effect's one parameter is.
  enum class SensorPart { none, delay, gain, offset };
  std::string channel{};
  SensorPart part = SensorPart::none;
};

// Every declared parameter in file order: Table 6's symbols and ks first (as params.json has always listed
// them), then the added effects' in catalogue order.
const std::vector<ParameterSpec>& parameter_catalogue();
const ParameterSpec* find_parameter(std::string_view name);  // nullptr when not declared
// Every effect, in the order their terms enter a model.
const std::vector<Effect>& effect_catalogue();
const Effect* find_effect(std::string_view id);  // nullptr when unknown
std::vector<std::string> added_effect_ids();     // the effects not in the paper

// True for a parameter of a measurement effect (it changes what the sensors see, not the motion).
bool is_measurement_parameter(std::string_view name);
// The measurement effect a parameter belongs to, or nullptr.
const Effect* measurement_effect_of(std::string_view parameter);
// The channels with sensor effects of their own: signal name, the short name in parameter names, the unit,
// whether it is a displacement (which alone can have a delay of its own: its derivative is the velocity).
struct SensorChannel {
  const char* signal;
  const char* tag;
  const char* unit;
  bool displacement;
};
const std::vector<SensorChannel>& sensor_channels();

// Table 6 with ks = 2000 N s/m (examples/table6_params.json; the paper does not give ks).
ParameterSet paper_parameters();
// The paper's parameters that the FE characterisation produces (k1, k2, kp1, kp2); the others pass through.
const std::vector<std::string>& fe_parameter_names();

// The paper's parameters by name, for code that writes the paper's equations out (the reduced transfer
// function, tests). File units. Throws InputError naming a missing one.
struct PaperValues {
  double Kf, R, L, m1, m2, Ff1, Ff2, k1, k2, kp1, kp2, cv1, cv2, ks;
};
PaperValues paper_values(const ParameterSet& p);

// The effects a set switches on: every paper effect, then each added effect with a parameter in the set.
std::vector<const Effect*> active_effects(const ParameterSet& p);
// Throws InputError(name, problem) for an undeclared name, a missing paper parameter, an added effect given in
// part, or a value outside its range: "must be > 0 (kg), got -0.1".
void validate(const ParameterSet& p);
// The same values in catalogue order.
ParameterSet canonical(const ParameterSet& p);
// `p` with the effect's parameters added at their defaults (the effect present but off) where absent.
ParameterSet with_effect(const ParameterSet& p, std::string_view id);

}  // namespace diaphragm::dynamics
