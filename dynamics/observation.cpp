#include "dynamics/observation.hpp"

#include <algorithm>
#include <cmath>
#include <memory>

#include "common/error.hpp"
#include "dynamics/effects.hpp"
#include "dynamics/liquid_transmission.hpp"

namespace diaphragm::dynamics {

namespace {

// Difference step in z: theta moves by 1e-6 of its scale. Central differences then err by ~h^2 (truncation) and
// ~eps / h (rounding), 1e-10 of the result; one-sided ones by ~h, 1e-6.
constexpr double kStep = 1e-6;

double channel_value(const DynamicModel& m, Channel c, double t, double U, const double* y) {
  switch (c) {
    case Channel::current:
      return y[0];
    case Channel::x1:
      return m.position(y, 0);
    case Channel::x2:
      return m.position(y, 1);
    case Channel::F1:
      return liquid_force_F1V(m.evaluate(t, U, y));
    case Channel::F2:
      return liquid_force_F2V(m.evaluate(t, U, y));
  }
  return 0;
}

// One parameter's derivative machinery: the perturbed models (or none for a measurement parameter).
struct Perturbation {
  std::string name;
  bool measurement = false;
  const Effect* sensor = nullptr;  // the measurement effect (its channel and part)
  double scale = 1;
  std::unique_ptr<DynamicModel> plus, minus;  // minus null: one-sided (the nominal model)
  double h_plus = 0, h_minus = 0;             // in z
};

}  // namespace

const char* channel_name(Channel c) {
  switch (c) {
    case Channel::current:
      return "I_A";
    case Channel::x1:
      return "x1_mm";
    case Channel::x2:
      return "x2_mm";
    case Channel::F1:
      return "F1_N";
    case Channel::F2:
      return "F2_N";
  }
  return "";
}

bool is_displacement(Channel c) { return c == Channel::x1 || c == Channel::x2; }

namespace {

// The request's checks: one scale per parameter, the times non-decreasing from t0 on.
void check_request(const ObservationRequest& r) {
  if (r.wrt.size() != r.scale.size()) throw InputError("wrt", "needs one scale per parameter");
  for (std::size_t i = 1; i < r.times.size(); ++i)
    if (r.times[i] < r.times[i - 1]) throw InputError("times", "must not decrease");
  if (!r.times.empty() && r.times.front() < r.t0) throw InputError("times", "must start at t0 or later");
}

// The derivative machinery of the request's k-th parameter: a measurement parameter's effect, or a model
// parameter's models at theta + h scale and (central differences) theta - h scale.
Perturbation perturbation(const ParameterSet& p, const AmplifierOptions& options, const ObservationRequest& r,
                          std::size_t k, const DynamicModel& model) {
  const int n = model.size();
  const ParameterSpec* spec = find_parameter(r.wrt[k]);
  if (!spec || !p.has(r.wrt[k])) throw InputError(r.wrt[k], "not a parameter of this model");
  if (!(r.scale[k] > 0) || !std::isfinite(r.scale[k])) throw InputError(r.wrt[k], "scale must be > 0");
  Perturbation q;
  q.name = r.wrt[k];
  q.scale = r.scale[k];
  q.sensor = measurement_effect_of(q.name);
  q.measurement = q.sensor != nullptr;
  if (!q.measurement) {
    const double theta = p.get(q.name), h = kStep * q.scale;
    ParameterSet up = p, down = p;
    up.set(q.name, theta + h);
    q.plus = std::make_unique<DynamicModel>(build_amplifier_model(up, options));
    q.h_plus = kStep;
    // Central differences when the derivatives are to be accurate (error control), else one-sided: one
    // right-hand side per parameter instead of two, errors ~h (1e-6 relative), plenty for Gauss-Newton.
    if (r.error_control && spec->range.contains(theta - h)) {
      down.set(q.name, theta - h);
      q.minus = std::make_unique<DynamicModel>(build_amplifier_model(down, options));
      q.h_minus = kStep;
    }
    if (q.plus->size() != n || (q.minus && q.minus->size() != n))
      throw InputError(q.name, "a change of it changes the model's states; cannot differentiate here");
  }
  return q;
}

// A model parameter's sensitivity equations: its perturbed models and the states' initial derivatives (the
// rest states' difference; `rest` is the nominal model's).
SensitivitySystem::Parameter sensitivity_of(const Perturbation& q, const DynamicModel& model,
                                            const std::vector<double>& rest) {
  const int n = model.size();
  SensitivitySystem::Parameter sp;
  sp.plus = q.plus.get();
  sp.minus = q.minus ? q.minus.get() : &model;
  sp.h_plus = q.h_plus;
  sp.h_minus = q.h_minus;
  const std::vector<double> rp = q.plus->rest_state(), rm = q.minus ? q.minus->rest_state() : rest;
  sp.initial.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) sp.initial[i] = (rp[i] - rm[i]) / (q.h_plus + q.h_minus);
  return sp;
}

// A time at which the states are needed: a requested time minus the channel's delay.
struct Need {
  double t;
  std::size_t time, channel;
};

// Every time at which the states are needed, in time order (ties in request order).
std::vector<Need> needed_times(const ObservationRequest& r, const std::vector<SensorError>& sensor) {
  std::vector<Need> needs;
  for (std::size_t c = 0; c < r.channels.size(); ++c)
    for (std::size_t j = 0; j < r.times.size(); ++j) needs.push_back({r.times[j] - sensor[c].delay_s, j, c});
  std::stable_sort(needs.begin(), needs.end(), [](const Need& a, const Need& b) { return a.t < b.t; });
  return needs;
}

// A measurement parameter's derivative of what channel `ch` reads, at states `y` whose true value is `truth`
// (`driven`: the drive has started).
double measurement_derivative(const Perturbation& q, Channel ch, const SensorError& se, double truth,
                              const DynamicModel& model, const double* y, bool driven) {
  double d = 0;
  // Observed (1 + g) y(t - D) + o: d/dD = -(1 + g) y'(t - D) (0 before the drive starts), d/dg = y,
  // d/do = 1, each for the channels the parameter belongs to.
  const Effect& e = *q.sensor;
  const bool mine = e.channel.empty() ? is_displacement(ch) : e.channel == channel_name(ch);
  if (mine && e.part == Effect::SensorPart::delay && driven)
    d = -(1 + se.gain) * model.velocity(y, ch == Channel::x1 ? 0 : 1) * q.scale;
  else if (mine && e.part == Effect::SensorPart::gain)
    d = truth * q.scale;
  else if (mine && e.part == Effect::SensorPart::offset)
    d = q.scale;
  return d;
}

// A model parameter's derivative of what channel `ch` reads: the difference of the perturbed models at the
// states moved along the sensitivities `s` (yp, ym: room for those states).
double model_derivative(const Perturbation& q, Channel ch, const SensorError& se, double t, double U,
                        const double* y, const std::vector<double>& s, const DynamicModel& model,
                        std::vector<double>& yp, std::vector<double>& ym) {
  const int n = model.size();
  for (int i = 0; i < n; ++i) {
    yp[i] = y[i] + q.h_plus * s[i];
    ym[i] = y[i] - q.h_minus * s[i];
  }
  const DynamicModel& mm = q.minus ? *q.minus : model;
  return (1 + se.gain) * (channel_value(*q.plus, ch, t, U, yp.data()) - channel_value(mm, ch, t, U, ym.data())) /
         (q.h_plus + q.h_minus);
}

}  // namespace

Observation observe(const ParameterSet& p, const AmplifierOptions& options, const Excitation& input,
                    const IntegratorOptions& integrator, const ObservationRequest& r) {
  check_request(r);
  const DynamicModel model = make_amplifier_model(p, options);
  const int n = model.size();
  std::vector<SensorError> sensor;  // per requested channel
  for (Channel c : r.channels) sensor.push_back(model.sensors().of(channel_name(c), is_displacement(c)));

  // Perturbed models theta_k +- h scale_k; one-sided where theta_k - h scale_k leaves the declared range.
  std::vector<Perturbation> pert;
  SensitivitySystem sys;
  sys.error_control = r.error_control;
  std::vector<int> ode_index(r.wrt.size(), -1);
  const std::vector<double> rest = model.rest_state();
  for (std::size_t k = 0; k < r.wrt.size(); ++k) {
    Perturbation q = perturbation(p, options, r, k, model);
    if (!q.measurement) {
      ode_index[k] = static_cast<int>(sys.parameters.size());
      sys.parameters.push_back(sensitivity_of(q, model, rest));
    }
    pert.push_back(std::move(q));
  }

  const std::vector<Need> needs = needed_times(r, sensor);
  Observation o;
  o.value.assign(r.channels.size(), std::vector<double>(r.times.size(), 0.0));
  o.d.assign(r.wrt.size(), std::vector<std::vector<double>>(r.channels.size(), std::vector<double>(r.times.size())));
  OdeIntegrator ode(model, input, integrator, r.t0, rest, sys.parameters.empty() ? nullptr : &sys);
  std::vector<double> yp(static_cast<std::size_t>(n)), ym(static_cast<std::size_t>(n));
  for (const Need& need : needs) {
    const double t = std::max(need.t, r.t0);  // before the drive: at rest
    if (t > ode.t()) ode.advance(t);
    const double U = need.t < r.t0 ? 0.0 : input.voltage(t);
    const Channel ch = r.channels[need.channel];
    const SensorError& se = sensor[need.channel];
    const double* y = ode.state().data();
    const double truth = channel_value(model, ch, t, U, y);
    o.value[need.channel][need.time] = (1 + se.gain) * truth + se.offset;
    for (std::size_t k = 0; k < pert.size(); ++k) {
      const Perturbation& q = pert[k];
      o.d[k][need.channel][need.time] =
          q.measurement ? measurement_derivative(q, ch, se, truth, model, y, need.t > r.t0)
                        : model_derivative(q, ch, se, t, U, y,
                                           ode.sensitivities()[static_cast<std::size_t>(ode_index[k])], model, yp, ym);
    }
  }
  o.stats = ode.stats();
  return o;
}

}  // namespace diaphragm::dynamics
