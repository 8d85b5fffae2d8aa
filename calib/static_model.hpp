#pragma once
// The coupled amplifier's static model as a quasi-static test rig measures it: the two diaphragms' responses
// (FE, interpolated: response_surface.hpp) joined by the chamber (amplifier.hpp), with named parameters for
// what the frictionless FE amplifier leaves out: air and compliance in the chamber, friction of the shafts in
// their bearings, the rubber's own hysteresis, an error of the initial volume, the force sensors' gains and
// offsets. The discrepancy workflow on static data (static_diagnosis.hpp) recalibrates the nominal ones and
// adds the others one at a time.
//
// A measured force on the forward stroke (x1 rising, direction +1) or the return (-1), or their average (0):
//     F_meas = (1 + g) (F + d (Ff + h |F|)) + o
// F the model's (F1 = the driver's shaft force, F2 = the force on the stop), Ff the shaft's friction (a
// band of +-Ff about the loading curve; shaft 2's only while it presses on the stop), h the rubber's hysteresis (a band proportional to the force, the
// paper's "the larger the deformation, the larger the hysteresis"), g and o the sensor's gain error and
// offset. A loop's width is then 2 (1 + g) (Ff + h |F|), and an average over both strokes holds neither.
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "calib/amplifier.hpp"
#include "calib/response_surface.hpp"
#include "dynamics/parameters.hpp"

namespace diaphragm::calib {

// The rubber's moduli all scaled by s: equilibria under pressure p are then the FE's at p / s (stresses scale
// with the moduli at a given deformation), so F(x, p) = s F_FE(x, p / s), V(x, p) = V_FE(x, p / s).
class ScaledResponse : public DiaphragmResponse {
 public:
  ScaledResponse(const DiaphragmResponse& base, double scale);
  std::optional<ResponseValue> at(double x_mm, double p_MPa) const override;
  std::pair<double, double> stroke() const override;
  std::pair<double, double> pressures() const override;

 private:
  const DiaphragmResponse& base_;
  double s_;
};

// A parameter of the static model: nominal ones (recalibrated within their uncertainty) or an added effect's
// (0 = off), with the range its search covers.
struct StaticParameter {
  std::string name, unit, effect, description;
  dynamics::Uncertainty uncertainty;  // nominal parameters; none for an effect's
  double typical = 1, lo = 0, hi = 1;  // search: scale of z and bounds (an effect's)
  bool log = false;                    // searched on a log scale (known to its order of magnitude)
  double start = 0;
};
struct StaticEffect {
  std::string id, title, explanation;
  std::vector<std::string> parameters;
  bool nominal = false;  // part of the given model (its parameters are recalibrated, never "added")
  std::string channel;   // a sensor effect's force ("F1_N"), else ""
};
const std::vector<StaticParameter>& static_parameters();
const StaticParameter* find_static_parameter(const std::string& name);
const std::vector<StaticEffect>& static_effects();
const StaticEffect* find_static_effect(const std::string& id);
std::vector<std::string> added_static_effect_ids();

// Where the model is asked: a stroke of shaft 1, the stop's setting, the replenishment angle, the stroke's
// direction (+1 forward, -1 return, 0 the average of both).
struct StaticPoint {
  double x1_mm = 0, x2_set_mm = 0, angle_deg = 0, direction = 0;
};

class StaticModel {
 public:
  // `values`: every nominal parameter (modulus_scale, V_per_deg) and any added effect's; others are 0 (off).
  // The responses must outlive the model.
  StaticModel(const DiaphragmResponse& driver, const DiaphragmResponse& driven, const dynamics::ParameterSet& values);
  double value(const std::string& name) const;  // 0 for an absent added parameter
  // The frictionless amplifier's state at the point (direction ignored), from states of its column (same stop
  // and angle) solved outwards from x1 = 0 in steps of at most 0.5 mm; cached.
  const AmplifierState& state(const StaticPoint& at) const;
  // What the rig's sensor reads (the header's law), "F1_N" or "F2_N"; nothing without a state.
  std::optional<double> force(const std::string& which, const StaticPoint& at) const;
  // The loop's width at the point: forward minus return.
  std::optional<double> hysteresis(const std::string& which, const StaticPoint& at) const;

 private:
  ScaledResponse driver_, driven_;
  Chamber chamber_;
  dynamics::ParameterSet values_;
  mutable std::map<std::vector<double>, AmplifierState> cache_;
};

}  // namespace diaphragm::calib
