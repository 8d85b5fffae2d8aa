#include "dynamics/amplifier_model.hpp"

#include <cmath>

#include "common/error.hpp"
#include "dynamics/effects.hpp"

namespace diaphragm::dynamics {

namespace {
ParameterSet with_options(const ParameterSet& params, const AmplifierOptions& o) {
  if (!(o.back_emf >= 0) || !std::isfinite(o.back_emf)) throw InputError("back_emf", "must be >= 0 (V s/m)");
  ParameterSet p = params;
  if (o.back_emf > 0) {
    p.set("Ke", o.back_emf);
    p = canonical(p);
  }
  return p;
}
}  // namespace

DynamicModel make_amplifier_model(const ParameterSet& params, const AmplifierOptions& o) {
  const ParameterSet p = with_options(params, o);
  validate(p);
  return build_amplifier_model(p, {o.friction, 0, o.energy_meters});
}

DynamicModel build_amplifier_model(const ParameterSet& params, const AmplifierOptions& o) {
  const ParameterSet p = with_options(params, o);
  ModelBuilder b;
  b.friction = o.friction;
  b.energy_meters = o.energy_meters;
  for (const Effect* e : active_effects(p)) e->build(p, b);
  return b.finish();
}

}  // namespace diaphragm::dynamics
