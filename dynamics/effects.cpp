#include "dynamics/effects.hpp"

#include <algorithm>
#include <cmath>

#include "common/error.hpp"
#include "common/format.hpp"
#include "dynamics/liquid_transmission.hpp"
#include "dynamics/shaft_forces.hpp"
#include "dynamics/static_friction.hpp"
#include "dynamics/voice_coil.hpp"

namespace diaphragm::dynamics {

namespace {

// Table 6 units to the solver's (dynamic_model.hpp): kg = N s^2/m -> 1e-3 N s^2/mm; N s/m -> 1e-3 N s/mm.
constexpr double kKg = 1e-3, kNsPerM = 1e-3;
constexpr int kRd = 0, kCd = 1;  // shaft 1 (RD, VCM side), shaft 2 (CD, load side)

using Kind = Uncertainty::Kind;
Range above(double lo, double hi) { return {lo, hi, true, false}; }  // (lo, hi]
Range from(double lo, double hi) { return {lo, hi, false, false}; }  // [lo, hi]

ParameterSpec spec(const char* name, const char* unit, double def, Range range, const char* description,
                   Uncertainty uncertainty, const char* effect) {
  ParameterSpec s;
  s.name = name;
  s.unit = unit;
  s.default_value = def;
  s.range = range;
  s.description = description;
  s.uncertainty = std::move(uncertainty);
  s.effect = effect;
  return s;
}

Uncertainty known(Kind kind, double value, const char* reason) {
  Uncertainty u;
  u.kind = kind;
  u.value = value;
  u.reason = reason;
  return u;
}

std::vector<ParameterSpec> sensor_specs();

const std::vector<ParameterSpec>& specs() {
  // Uncertainties: the workflow's defaults (datasheet, weighed, FE, hand-tuned friction; ks is a numerical
  // smoothing the paper does not give). Ranges: what is physical for a desk-top amplifier, generously.
  static const std::vector<ParameterSpec> s = [] {
  std::vector<ParameterSpec> s = {
      spec("Kf", "N/A", 24.55, above(0, 1e3), "VCM force constant B L_U, FU = Kf I (Eq. 3)",
           known(Kind::relative, 0.10, "datasheet"), "voice_coil"),
      spec("R", "Ohm", 6.8, above(0, 1e3), "coil resistance, u = R I (Eq. 4)", known(Kind::relative, 0.05, "measured"),
           "voice_coil"),
      // Lower bounds where the model turns numerically absurd: below 1 uH (L/R under 1 us at the paper's R) or a
      // 0.1 g moving mass the integrator fails at t = 0; no voice coil or shaft is that small.
      spec("L", "H", 2.5e-3, from(1e-6, 1), "coil inductance, u = L dI/dt (Eq. 4)",
           known(Kind::relative, 0.20, "measured"), "voice_coil"),
      spec("m1", "kg", 0.17189, from(1e-4, 100), "moving mass at the RD end: shaft 1, coil, sensors (Eq. 1)",
           known(Kind::relative, 0.05, "weighed"), "moving_masses"),
      spec("m2", "kg", 0.13383, from(1e-4, 100), "moving mass at the CD end: shaft 2, load (Eq. 2)",
           known(Kind::relative, 0.05, "weighed"), "moving_masses"),
      spec("Ff1", "N", 2.5, from(0, 1e3), "maximum static friction Ff1' of shaft 1 (Eq. 11)",
           known(Kind::factor, 3, "identified without diaphragms"), "static_friction"),
      spec("Ff2", "N", 0.2, from(0, 1e3), "maximum static friction Ff2' of shaft 2 (Eq. 11)",
           known(Kind::factor, 3, "identified without diaphragms"), "static_friction"),
      spec("k1", "N/mm", 2.182, from(0, 1e4), "RD elastic slope, F1k = k1 x1 (Eq. 7)",
           known(Kind::relative, 0.30, "FE"), "diaphragm_springs"),
      spec("k2", "N/mm", 1.13, from(0, 1e4), "CD elastic slope, F2k = k2 x2 (Eq. 8)", known(Kind::relative, 0.30, "FE"),
           "diaphragm_springs"),
      spec("kp1", "-", 4.2829, above(0, 1e3), "displacement ratio x1 / x2 = kv2 / kv1 (Eq. 15)",
           known(Kind::relative, 0.10, "FE"), "liquid"),
      spec("kp2", "-", 0.25, above(0, 1e3), "force ratio F1V / F2V = A1 / A2 (Eq. 5)",
           known(Kind::relative, 0.10, "FE"), "liquid"),
      spec("cv1", "N s/m", 55, from(0, 1e6), "viscous friction of shaft 1, Fc1 = cv1 x1' (Eq. 9)",
           known(Kind::factor, 3, "hand-tuned"), "viscous_friction"),
      spec("cv2", "N s/m", 27, from(0, 1e6), "viscous friction of shaft 2, Fc2 = cv2 x2' (Eq. 10)",
           known(Kind::factor, 3, "hand-tuned"), "viscous_friction"),
      spec("ks", "N s/m", 2000, above(0, 1e8),
           "slope of the smoothed static friction near v = 0 (Eq. 11; not in Table 6)",
           known(Kind::factor, 10, "not given in the paper"), "static_friction"),
      // Added effects: 0 is "off".
      spec("Ke", "V s/m", 0, from(0, 1e3), "back-EMF constant, u = Ke x1' (an ideal motor has Ke = Kf)", {},
           "back_emf"),
      spec("Cf", "mm/N", 0, from(0, 10), "liquid compliance, x1 - kp1 x2 - x0 = Cf F2V (trapped air, compressibility)",
           {}, "fluid_compliance"),
      spec("mf", "kg", 0, from(0, 100), "the liquid's moving mass, referred to shaft 1", {}, "fluid_inertia"),
      spec("Fc", "N", 0, from(0, 1e3), "Coulomb friction on shaft 1 beyond Ff1: its level becomes Ff1 + Fc (Eq. 11)",
           {}, "coulomb_friction"),
      spec("x0", "mm", 0, from(-20, 20), "chamber pre-fill as RD stroke: x1 = kp1 x2 + x0 at zero pressure", {},
           "initial_volume"),
      spec("Td", "s", 0, from(0, 1), "delay of the displacement sensors: x1, x2 observed at t - Td", {},
           "sensor_delay"),
  };
  for (auto& x : sensor_specs()) s.push_back(std::move(x));
  return s;
  }();
  return s;
}

// Each channel's own sensor: a delay (displacements), a gain error and an offset. Names: Td_x2, g_x2, o_x2.
std::vector<ParameterSpec> sensor_specs() {
  std::vector<ParameterSpec> s;
  for (const SensorChannel& c : sensor_channels()) {
    const std::string tag = c.tag, sig = c.signal;
    auto add = [&](const std::string& name, const char* unit, Range r, const std::string& what,
                   const std::string& effect) {
      ParameterSpec p = spec("", unit, 0, r, "", {}, "");
      p.name = name;
      p.description = what;
      p.effect = effect;
      s.push_back(std::move(p));
    };
    if (c.displacement)
      add("Td_" + tag, "s", from(0, 1), "delay of the " + sig + " sensor alone: observed at t - Td - Td_" + tag,
          "sensor_delay_" + tag);
    add("g_" + tag, "-", from(-0.9, 10), "gain error of the " + sig + " sensor: it reads (1 + g_" + tag + ") times the signal",
        "sensor_gain_" + tag);
    add("o_" + tag, c.unit, from(-1e3, 1e3), "offset of the " + sig + " sensor: it reads the signal plus o_" + tag,
        "sensor_offset_" + tag);
  }
  return s;
}

double v(const ParameterSet& p, const char* name) { return p.get(name); }

std::vector<Effect> sensor_effects();

// The paper's voice-coil motor: resistance, inductance and force constant.
Effect voice_coil_effect() {
  return {"voice_coil",
          "voice-coil motor: U = R I + L dI/dt, FU = Kf I (Eqs. 3-4)",
          "The coil's resistance and inductance set the current a voltage drives; the force constant turns current "
          "into force on shaft 1.",
          true,
          {"Kf", "R", "L"},
          [](const ParameterSet& p, ModelBuilder& b) {
            b.terms.push_back(std::make_unique<CoilResistance>(v(p, "R")));
            b.terms.push_back(std::make_unique<CoilInductance>(v(p, "L")));
            b.terms.push_back(std::make_unique<CoilForce>(v(p, "Kf"), kRd));
          }};
}

// The moving coil's back-EMF in the voltage loop (added).
Effect back_emf_effect() {
  return {
      "back_emf",
      "back-EMF of the moving coil: u = Ke x1' in the voltage loop (not in the paper)",
      "A coil moving in the magnet's field induces a voltage Ke x1' against the drive (Ke in V s/m equals Kf in "
      "N/A for an ideal motor). The paper's model leaves it out, so its current is U/R whatever the motion. With "
      "it the current falls as the shaft speeds up: an electrical damping Kf Ke / R that grows with frequency, "
      "seen first in the current's amplitude and phase and then in the displacement's.",
      false,
      {"Ke"},
      [](const ParameterSet& p, ModelBuilder& b) { b.terms.push_back(std::make_unique<BackEmf>(v(p, "Ke"), kRd)); }};
}

// The paper's moving masses of the two shafts.
Effect moving_masses_effect() {
  return {"moving_masses",
          "moving masses of the two shafts (Eqs. 1-2)",
          "Shaft, coil, sensors and load.",
          true,
          {"m1", "m2"},
          [](const ParameterSet& p, ModelBuilder& b) {
            b.terms.push_back(std::make_unique<ShaftMass>("m1", kRd, v(p, "m1") * kKg));
            b.terms.push_back(std::make_unique<ShaftMass>("m2", kCd, v(p, "m2") * kKg));
          }};
}

// The paper's diaphragm elastic forces.
Effect diaphragm_springs_effect() {
  return {"diaphragm_springs",
          "diaphragm elastic forces F1k = k1 x1, F2k = k2 x2 (Eqs. 7-8)",
          "The slopes of the FE force-stroke curves.",
          true,
          {"k1", "k2"},
          [](const ParameterSet& p, ModelBuilder& b) {
            b.terms.push_back(std::make_unique<Spring>("k1", "F1k", kRd, v(p, "k1")));
            b.terms.push_back(std::make_unique<Spring>("k2", "F2k", kCd, v(p, "k2")));
          }};
}

// The paper's viscous friction of the shafts.
Effect viscous_friction_effect() {
  return {"viscous_friction",
          "viscous friction of the shafts Fc = cv x' (Eqs. 9-10)",
          "Bearing and seal damping.",
          true,
          {"cv1", "cv2"},
          [](const ParameterSet& p, ModelBuilder& b) {
            b.terms.push_back(std::make_unique<ViscousFriction>("cv1", "Fc1", kRd, v(p, "cv1") * kNsPerM));
            b.terms.push_back(std::make_unique<ViscousFriction>("cv2", "Fc2", kCd, v(p, "cv2") * kNsPerM));
          }};
}

// The paper's smoothed static friction of the shafts.
Effect static_friction_effect() {
  return {"static_friction",
          "smoothed static friction of the shafts (Eq. 11)",
          "Friction saturating at Ff' once the shaft slides; a stiff viscous law ks below Ff'/ks.",
          true,
          {"Ff1", "Ff2", "ks"},
          [](const ParameterSet& p, ModelBuilder& b) {
            if (!b.friction) return;
            const double ks = v(p, "ks") * kNsPerM;
            b.terms.push_back(std::make_unique<StaticFriction>("Ff1", kRd, v(p, "Ff1"), ks));
            b.terms.push_back(std::make_unique<StaticFriction>("Ff2", kCd, v(p, "Ff2"), ks));
          }};
}

// The paper's incompressible liquid coupling the shafts.
Effect liquid_effect() {
  return {"liquid",
          "incompressible liquid: x1 = kp1 x2, F1V = kp2 F2V (Eqs. 5, 12-15)",
          "The chamber couples the shafts through the diaphragms' volume and area ratios.",
          true,
          {"kp1", "kp2"},
          [](const ParameterSet& p, ModelBuilder& b) {
            b.chamber.kp1 = v(p, "kp1");
            b.chamber.kp2 = v(p, "kp2");
          }};
}

// The chamber's compliance: the liquid a spring between the shafts (added).
Effect fluid_compliance_effect() {
  return {"fluid_compliance",
          "liquid compliance: the chamber gives, x1 - kp1 x2 = Cf F2V (not in the paper)",
          "Trapped air or the liquid's and the sleeve's compressibility let the chamber volume change with pressure, "
          "so x1 = kp1 x2 no longer holds: the liquid is a spring 1/Cf (N/mm, on the RD travel) between the shafts. "
          "The RD shaft then has a mode of its own against that spring; below it the output lags and the gain "
          "drops a little, near it the gain rises. The effect grows with frequency and shows in x1 against x2.",
          false,
          {"Cf"},
          [](const ParameterSet& p, ModelBuilder& b) { b.chamber.compliance = v(p, "Cf"); }};
}

// The liquid's moving mass, referred to shaft 1 (added).
Effect fluid_inertia_effect() {
  return {"fluid_inertia",
          "the liquid's moving mass mf, referred to shaft 1 (not in the paper)",
          "The liquid flowing between the small and the large diaphragm has kinetic energy; referred to the RD "
          "shaft it is a mass mf added to m1. Its signature, a phase lag and gain loss growing with frequency, is "
          "that of a heavier shaft, and scaling all force parameters (Kf, k, cv, Ff, ks) down together does the same: "
          "only the weighed masses' and the datasheet's uncertainties tell these apart.",
          false,
          {"mf"},
          [](const ParameterSet& p, ModelBuilder& b) {
            b.terms.push_back(std::make_unique<ShaftMass>("mf", kRd, v(p, "mf") * kKg));
          }};
}

// Extra Coulomb friction on shaft 1 (added).
Effect coulomb_friction_effect() {
  return {"coulomb_friction",
          "extra Coulomb friction Fc on shaft 1 (friction missing or misjudged)",
          "Friction larger than the identified Ff1' (a tighter seal, a diaphragm rubbing, friction measured without "
          "diaphragms): shaft 1's friction level Ff1 + Fc instead of Ff1 (Eq. 11, the same smoothing ks). It "
          "shows at velocity reversals, where the shaft sticks, and matters most at low frequency and small "
          "amplitude: a flattened displacement near the turning points and a lag that shrinks with frequency.",
          false,
          {"Fc"},
          [](const ParameterSet& p, ModelBuilder& b) {
            // The same law at a higher level: shaft 1's friction term becomes Ff1 + Fc (a second term of its own
            // would double the sticking slope and add a kink the rig does not have).
            for (auto& t : b.terms)
              if (t->name() == "Ff1")
                t = std::make_unique<StaticFriction>("Ff1", kRd, v(p, "Ff1") + v(p, "Fc"), v(p, "ks") * kNsPerM);
          }};
}

// The chamber's pre-fill offset (added).
Effect initial_volume_effect() {
  return {"initial_volume",
          "chamber pre-fill offset: x1 = kp1 x2 + x0 at zero pressure (not in the paper)",
          "The replenishment shaft (or a filling error) puts more or less liquid into the chamber than the diaphragms "
          "hold at their neutral positions: expressed as RD stroke, x0 mm. At rest both diaphragms are then "
          "preloaded and displaced, so the displacements carry an offset at every frequency while gain and phase "
          "do not change (the diaphragm laws are linear in the model).",
          false,
          {"x0"},
          [](const ParameterSet& p, ModelBuilder& b) { b.chamber.fill_offset_mm = v(p, "x0"); }};
}

// The displacement sensors' common delay (added).
Effect sensor_delay_effect() {
  return {"sensor_delay",
          "measurement delay Td of the displacement sensors (not in the paper)",
          "The displacement channels (x1, x2) lag the true motion by Td: conditioning filters, a slow sampling "
          "chain or a misaligned time base. The response itself is unchanged; the measured phase lags by 360 f Td "
          "degrees, a lag growing in proportion to frequency, while the gain and the current are unaffected.",
          false,
          {"Td"},
          [](const ParameterSet& p, ModelBuilder& b) { b.sensors.displacement_delay_s = v(p, "Td"); },
          true,
          "",
          Effect::SensorPart::delay};
}

const std::vector<Effect>& effects() {
  static const std::vector<Effect> e = [] {
  std::vector<Effect> e = {
      voice_coil_effect(),
      back_emf_effect(),
      moving_masses_effect(),
      diaphragm_springs_effect(),
      viscous_friction_effect(),
      static_friction_effect(),
      liquid_effect(),
      fluid_compliance_effect(),
      fluid_inertia_effect(),
      coulomb_friction_effect(),
      initial_volume_effect(),
      sensor_delay_effect(),
  };
  for (auto& x : sensor_effects()) e.push_back(std::move(x));
  return e;
  }();
  return e;
}

// One effect per error of each channel's own sensor (a conditioning chain, a calibration factor, a zero).
std::vector<Effect> sensor_effects() {
  std::vector<Effect> out;
  for (const SensorChannel& c : sensor_channels()) {
    const std::string tag = c.tag, sig = c.signal;
    auto add = [&](const std::string& id, const std::string& param, Effect::SensorPart part, const std::string& title,
                   const std::string& explanation) {
      Effect e;
      e.id = id;
      e.title = title;
      e.explanation = explanation;
      e.parameters = {param};
      e.measurement = true;
      e.channel = sig;
      e.part = part;
      e.build = [sig, param, part](const ParameterSet& p, ModelBuilder& b) {
        SensorError& s = b.sensors.channel[sig];
        const double x = p.get(param);
        if (part == Effect::SensorPart::delay) s.delay_s = x;
        if (part == Effect::SensorPart::gain) s.gain = x;
        if (part == Effect::SensorPart::offset) s.offset = x;
      };
      out.push_back(std::move(e));
    };
    if (c.displacement)
      add("sensor_delay_" + tag, "Td_" + tag, Effect::SensorPart::delay,
          "delay of the " + sig + " sensor alone (not in the paper)",
          "The " + sig + " channel alone lags the true motion by Td_" + tag +
              " (its own conditioning electronics or filter); the other channels do not. Its phase lags by 360 f Td "
              "degrees, growing in proportion to frequency, against the other channels, while no gain changes.");
    add("sensor_gain_" + tag, "g_" + tag, Effect::SensorPart::gain,
        "gain error of the " + sig + " sensor (not in the paper)",
        "The " + sig + " sensor's calibration factor is off: it reads (1 + g_" + tag +
            ") times the signal, at every frequency and without phase. A model parameter that scales only this "
            "channel (a ratio or a stiffness) can look the same; the priors decide between them.");
    add("sensor_offset_" + tag, "o_" + tag, Effect::SensorPart::offset,
        "offset of the " + sig + " sensor (not in the paper)",
        "The " + sig + " sensor's zero is off by o_" + tag +
            ": a constant added to that channel alone; a pre-filled chamber shifts the displacements too, but "
            "both shafts' and the forces together.");
  }
  return out;
}

}  // namespace

DynamicModel ModelBuilder::finish() {
  std::unique_ptr<Transmission> t;
  if (chamber.compliance > 0) {
    t = std::make_unique<SeparateShafts>();
    terms.push_back(
        std::make_unique<CompliantLiquid>(chamber.kp1, chamber.kp2, chamber.compliance, chamber.fill_offset_mm));
  } else {
    t = std::make_unique<RigidLiquid>(chamber.kp1, chamber.kp2, chamber.fill_offset_mm);
  }
  return DynamicModel(std::move(t), std::move(terms), energy_meters, std::move(sensors));
}

const std::vector<ParameterSpec>& parameter_catalogue() { return specs(); }

const ParameterSpec* find_parameter(std::string_view name) {
  for (const auto& s : specs())
    if (s.name == name) return &s;
  return nullptr;
}

const std::vector<Effect>& effect_catalogue() { return effects(); }

const Effect* find_effect(std::string_view id) {
  for (const auto& e : effects())
    if (e.id == id) return &e;
  return nullptr;
}

std::vector<std::string> added_effect_ids() {
  std::vector<std::string> ids;
  for (const auto& e : effects())
    if (!e.paper) ids.push_back(e.id);
  return ids;
}

ParameterSet paper_parameters() {
  ParameterSet p;
  for (const auto& s : specs())
    if (find_effect(s.effect)->paper) p.set(s.name, s.default_value);
  return p;
}

bool is_measurement_parameter(std::string_view name) { return measurement_effect_of(name) != nullptr; }

const Effect* measurement_effect_of(std::string_view parameter) {
  const ParameterSpec* s = find_parameter(parameter);
  const Effect* e = s ? find_effect(s->effect) : nullptr;
  return e && e->measurement ? e : nullptr;
}

const std::vector<SensorChannel>& sensor_channels() {
  static const std::vector<SensorChannel> c = {{"I_A", "I", "A", false},
                                               {"x1_mm", "x1", "mm", true},
                                               {"x2_mm", "x2", "mm", true},
                                               {"F1_N", "F1", "N", false},
                                               {"F2_N", "F2", "N", false}};
  return c;
}

const std::vector<std::string>& fe_parameter_names() {
  static const std::vector<std::string> n = {"k1", "k2", "kp1", "kp2"};
  return n;
}

PaperValues paper_values(const ParameterSet& p) {
  return {p.get("Kf"), p.get("R"),  p.get("L"),   p.get("m1"),  p.get("m2"),  p.get("Ff1"), p.get("Ff2"),
          p.get("k1"), p.get("k2"), p.get("kp1"), p.get("kp2"), p.get("cv1"), p.get("cv2"), p.get("ks")};
}

std::vector<const Effect*> active_effects(const ParameterSet& p) {
  std::vector<const Effect*> a;
  for (const auto& e : effects()) {
    bool on = e.paper;
    for (const auto& n : e.parameters) on = on || p.has(n);
    if (on) a.push_back(&e);
  }
  return a;
}

void validate(const ParameterSet& p) {
  std::string added;
  for (const auto& s : specs())
    if (!find_effect(s.effect)->paper) added += (added.empty() ? "" : ", ") + s.name;
  for (const auto& [name, value] : p.entries())
    if (!find_parameter(name))
      throw InputError(name, "unknown key (expected the Table 6 symbols and ks, or an added effect's: " + added + ")");
  for (const Effect* e : active_effects(p))
    for (const auto& n : e->parameters)
      if (!p.has(n))
        throw InputError(
            n, "missing (" + find_parameter(n)->unit + ")" + (e->paper ? "" : ": effect '" + e->id + "' needs it"));
  for (const auto& [name, x] : p.entries()) {
    const ParameterSpec& s = *find_parameter(name);
    const std::string unit = " (" + s.unit + ")";
    if (!std::isfinite(x)) throw InputError(name, "must be a finite number" + unit);
    const Range& r = s.range;
    if (r.lo_open ? !(x > r.lo) : !(x >= r.lo))
      throw InputError(
          name, std::string("must be ") + (r.lo_open ? "> " : ">= ") + num(r.lo, 12) + unit + ", got " + num(x, 12));
    if (r.hi_open ? !(x < r.hi) : !(x <= r.hi))
      throw InputError(
          name, std::string("must be ") + (r.hi_open ? "< " : "<= ") + num(r.hi, 12) + unit + ", got " + num(x, 12));
  }
}

ParameterSet canonical(const ParameterSet& p) {
  ParameterSet c;
  for (const auto& s : specs())
    if (p.has(s.name)) c.set(s.name, p.get(s.name));
  for (const auto& [name, x] : p.entries())
    if (!find_parameter(name)) c.set(name, x);  // undeclared names last (validate() rejects them)
  return c;
}

ParameterSet with_effect(const ParameterSet& p, std::string_view id) {
  const Effect* e = find_effect(id);
  if (!e) throw InputError(std::string(id), "unknown effect");
  ParameterSet q = p;
  for (const auto& n : e->parameters)
    if (!q.has(n)) q.set(n, find_parameter(n)->default_value);
  return canonical(q);
}

}  // namespace diaphragm::dynamics
