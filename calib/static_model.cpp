#include "calib/static_model.hpp"

#include <cmath>

#include "common/error.hpp"

namespace diaphragm::calib {

ScaledResponse::ScaledResponse(const DiaphragmResponse& base, double scale) : base_(base), s_(scale) {
  if (!(scale > 0) || !std::isfinite(scale)) throw InputError("modulus_scale", "must be > 0");
}

std::optional<ResponseValue> ScaledResponse::at(double x_mm, double p_MPa) const {
  auto v = base_.at(x_mm, p_MPa / s_);
  if (!v) return v;
  // d/dp [s F(x, p / s)] = F_p, d/dp V(x, p / s) = V_p / s; the energy scales with the moduli.
  v->F *= s_, v->F_x *= s_, v->W *= s_, v->V_p /= s_;
  return v;
}

std::pair<double, double> ScaledResponse::stroke() const { return base_.stroke(); }

std::pair<double, double> ScaledResponse::pressures() const {
  const auto [lo, hi] = base_.pressures();
  return {lo * s_, hi * s_};
}

namespace {

using Kind = dynamics::Uncertainty::Kind;

dynamics::Uncertainty known(Kind k, double v, const char* reason) {
  dynamics::Uncertainty u;
  u.kind = k;
  u.value = v;
  u.reason = reason;
  return u;
}

StaticParameter added(const char* name, const char* unit, const char* effect, const char* description, double typical,
                      double lo, double hi, bool log, double start) {
  return {name, unit, effect, description, {}, typical, lo, hi, log, start};
}

}  // namespace

const std::vector<StaticParameter>& static_parameters() {
  // Search ranges: what a desk-top rig can have. Air up to 20 cm^3 (a chamber half full of it) from 1 mm^3;
  // a compliance from 10 mm^3/MPa (a stiff steel housing) to 1e5; friction up to 10 N on the motor's shaft
  // and 20 N on the output's; a hysteresis band up to half the force; +-500 mm^3 of initial volume (about
  // 2300 degrees of the replenishment shaft); sensor gains +-30 %, offsets +-10 N.
  static const std::vector<StaticParameter> p = {
      {"modulus_scale", "-", "rubber_moduli",
       "the rubber's moduli over the FE's (Shore hardness -> C10, C01 is an estimate)",
       known(Kind::relative, 0.30, "Shore hardness correlation"), 1, 0, 0, false, 0},
      {"V_per_deg", "mm^3/deg", "replenishment", "liquid the replenishment shaft pushes in per degree",
       known(Kind::factor, 2, "thread pitch and diameter assumed"), 1, 0, 0, true, 0},
      added("C_extra", "mm^3/MPa", "chamber_compliance", "compliance of the chamber beside the diaphragms", 1000, 10,
            1e5, true, 1000),
      added("V_air", "mm^3", "trapped_air", "air in the liquid, its volume at atmospheric pressure", 100, 1, 2e4, true,
            300),
      added("Ff1", "N", "friction_rd", "friction of shaft 1 (RD) in its bearing: a band of +-Ff1 on F1", 1, 0, 10,
            false, 0.5),
      added("Ff2", "N", "friction_cd", "friction of shaft 2 (CD) in its bearing: a band of +-Ff2 on F2", 1, 0, 20,
            false, 0.5),
      added("h", "-", "rubber_hysteresis", "the rubber's hysteresis: a band of +-h |F| on each force", 0.01, 0, 0.5,
            false, 0.02),
      added("dV0", "mm^3", "initial_volume_offset", "liquid in the chamber beyond what the replenishment angle says",
            10, -500, 500, false, 0),
      added("g_F1", "-", "sensor_gain_F1", "gain error of the F1 force sensor: it reads (1 + g_F1) F1", 0.01, -0.3, 0.3,
            false, 0),
      added("g_F2", "-", "sensor_gain_F2", "gain error of the F2 force sensor: it reads (1 + g_F2) F2", 0.01, -0.3, 0.3,
            false, 0),
      added("o_F1", "N", "sensor_offset_F1", "offset of the F1 force sensor", 0.1, -10, 10, false, 0),
      added("o_F2", "N", "sensor_offset_F2", "offset of the F2 force sensor", 0.1, -10, 10, false, 0),
  };
  return p;
}

const StaticParameter* find_static_parameter(const std::string& name) {
  for (const auto& p : static_parameters())
    if (p.name == name) return &p;
  return nullptr;
}

const std::vector<StaticEffect>& static_effects() {
  static const std::vector<StaticEffect> e = {
      {"rubber_moduli", "the rubber's moduli", "The FE's material comes from the Shore hardness.", {"modulus_scale"},
       true, ""},
      {"replenishment", "the replenishment shaft's volume per degree", "Its thread and diameter are assumed.",
       {"V_per_deg"}, true, ""},
      {"chamber_compliance", "a compliance of the chamber (housing, seals, the liquid's compressibility)",
       "The chamber gives a volume C_extra p besides the diaphragms: the sleeve and its seals stretch, the liquid "
       "compresses (V/K). The forces then rise more slowly with the stroke pushed in: every slope against x1 "
       "and x2 falls by the same factor, and the FAR with them where the CD is held.",
       {"C_extra"}, false, ""},
      {"trapped_air", "air trapped in the liquid (isothermal, Boyle)",
       "Bubbles left after filling: compressed from atmospheric pressure they give V_air p / (p_atm + p), a "
       "compliance that is largest at low pressure and stiffens as the pressure rises. The force-stroke curves "
       "then start soft and bend upwards, unlike a constant compliance.",
       {"V_air"}, false, ""},
      {"friction_rd", "friction of shaft 1 (RD) in its linear bearing",
       "A band of +-Ff1 about the loading curve of F1: the forward stroke reads Ff1 more, the return Ff1 less, "
       "a loop of constant width 2 Ff1 that averaging both strokes removes.",
       {"Ff1"}, false, ""},
      {"friction_cd", "friction of shaft 2 (CD) in its linear bearing",
       "A band of +-Ff2 about the loading curve of F2, a loop of constant width 2 Ff2.", {"Ff2"}, false, ""},
      {"rubber_hysteresis", "the rubber's hysteresis",
       "A band of +-h |F| on each force: the loop widens with the force the diaphragm carries (\"the larger the "
       "deformation of the diaphragm, the larger the hysteresis\"), unlike friction's constant band.",
       {"h"}, false, ""},
      {"initial_volume_offset", "more or less liquid in the chamber than the replenishment angle says",
       "The chamber filled with dV0 mm^3 beyond the nominal: every force is offset at every stroke, in the "
       "ratio of the diaphragms' effective areas.",
       {"dV0"}, false, ""},
      {"sensor_gain_F1", "gain error of the F1 force sensor", "F1 reads (1 + g_F1) times the force.", {"g_F1"}, false,
       "F1_N"},
      {"sensor_gain_F2", "gain error of the F2 force sensor", "F2 reads (1 + g_F2) times the force.", {"g_F2"}, false,
       "F2_N"},
      {"sensor_offset_F1", "offset of the F1 force sensor", "F1 reads o_F1 more than the force.", {"o_F1"}, false,
       "F1_N"},
      {"sensor_offset_F2", "offset of the F2 force sensor", "F2 reads o_F2 more than the force.", {"o_F2"}, false,
       "F2_N"},
  };
  return e;
}

const StaticEffect* find_static_effect(const std::string& id) {
  for (const auto& e : static_effects())
    if (e.id == id) return &e;
  return nullptr;
}

std::vector<std::string> added_static_effect_ids() {
  std::vector<std::string> ids;
  for (const auto& e : static_effects())
    if (!e.nominal) ids.push_back(e.id);
  return ids;
}

StaticModel::StaticModel(const DiaphragmResponse& driver, const DiaphragmResponse& driven,
                         const dynamics::ParameterSet& values)
    : driver_(driver, values.get("modulus_scale")), driven_(driven, values.get("modulus_scale")), values_(values) {
  for (const auto& [name, v] : values.entries()) {
    const StaticParameter* p = find_static_parameter(name);
    if (!p) throw InputError(name, "not a parameter of the static model");
    if (!std::isfinite(v)) throw InputError(name, "must be finite");
  }
  if (!(value("V_per_deg") > 0)) throw InputError("V_per_deg", "must be > 0");
  if (value("C_extra") < 0 || value("V_air") < 0 || value("Ff1") < 0 || value("Ff2") < 0 || value("h") < 0)
    throw InputError("static model", "compliance, air, friction and hysteresis must be >= 0");
  chamber_.extra_compliance_mm3_per_MPa = value("C_extra");
  chamber_.air_volume_mm3 = value("V_air");
}

double StaticModel::value(const std::string& name) const { return values_.has(name) ? values_.get(name) : 0.0; }

const AmplifierState& StaticModel::state(const StaticPoint& at) const {
  const std::vector<double> key = {at.x2_set_mm, at.angle_deg, at.x1_mm};
  if (auto it = cache_.find(key); it != cache_.end()) return it->second;
  OperatingPoint op;
  op.x2_stop_mm = at.x2_set_mm;
  op.dV0_mm3 = at.angle_deg * value("V_per_deg") + value("dV0");
  op.x1_mm = at.x1_mm;
  // A state at the same stroke and angle with the nearest other stop setting is as good a start as a column
  // (the state varies smoothly with the setting; solve_static decides on or off the stop itself).
  const AmplifierState* near = nullptr;
  double best = 0.25;  // mm: no further
  for (const auto& [k, s] : cache_)
    if (s.ok && k[1] == at.angle_deg && k[2] == at.x1_mm && std::abs(k[0] - at.x2_set_mm) < best)
      best = std::abs(k[0] - at.x2_set_mm), near = &s;
  if (near) {
    AmplifierState s = solve_static(driver_, driven_, chamber_, op, near);
    if (s.ok) return cache_.emplace(key, std::move(s)).first->second;
  }
  // The column's stations: 0, +-0.5, +-1, ... towards x1, then x1 (the path a quasi-static stroke follows).
  constexpr double kStep = 0.5;
  const double dir = at.x1_mm >= 0 ? 1 : -1;
  std::vector<double> stations = {0.0};
  for (double x = kStep; x < std::abs(at.x1_mm) - 1e-9; x += kStep) stations.push_back(dir * x);
  if (at.x1_mm != 0) stations.push_back(at.x1_mm);
  const AmplifierState* prev = nullptr;
  for (double x : stations) {
    const std::vector<double> k = {at.x2_set_mm, at.angle_deg, x};
    auto it = cache_.find(k);
    if (it == cache_.end()) {
      op.x1_mm = x;
      AmplifierState s = solve_static(driver_, driven_, chamber_, op, prev && prev->ok ? prev : nullptr);
      it = cache_.emplace(k, std::move(s)).first;
    }
    prev = &it->second;
  }
  return *prev;
}

std::optional<double> StaticModel::force(const std::string& which, const StaticPoint& at) const {
  const AmplifierState& s = state(at);
  if (!s.ok) return std::nullopt;
  const bool one = which == "F1_N";
  const double F = one ? s.F1_N : s.F2_N;
  // Shaft 2's band only while it presses on the stop: off it, the stop's force sensor reads nothing of it.
  const double Ff = one ? value("Ff1") : (s.on_stop ? value("Ff2") : 0.0);
  const double band = at.direction * (Ff + value("h") * std::abs(F));
  return (1 + value(one ? "g_F1" : "g_F2")) * (F + band) + value(one ? "o_F1" : "o_F2");
}

std::optional<double> StaticModel::hysteresis(const std::string& which, const StaticPoint& at) const {
  StaticPoint fw = at, bw = at;
  fw.direction = 1, bw.direction = -1;
  const auto a = force(which, fw), b = force(which, bw);
  if (!a || !b) return std::nullopt;
  return *a - *b;
}

}  // namespace diaphragm::calib
