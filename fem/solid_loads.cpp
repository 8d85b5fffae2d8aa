// The loads of the axisymmetric solid (fem/load.hpp) in its assembly: each adds its share at the factor of
// its history, through the solid's scatter.
#include "fem/axisymmetric_solid.hpp"

namespace diaphragm::fem {

namespace {

// A load's shares go into the solid's full residual, its tangent and the predictor's K_{eq,prescribed} dg/dt.
class SolidAssembly final : public LoadAssembly {
 public:
  using Scatter = void (AxisymmetricSolid::*)(const int*, int, const double*, const double*, Vector&, SparseMatrix*,
                                              const Vector*, Vector*) const;
  SolidAssembly(const AxisymmetricSolid& solid, Scatter scatter, const Vector& u, Vector& r_full, SparseMatrix* K,
                const Vector* dgdt, Vector* kd, double& ext2)
      : solid_(solid), scatter_(scatter), u_(u), r_full_(r_full), K_(K), dgdt_(dgdt), kd_(kd), ext2_(ext2) {}
  const Vector& state() const override { return u_; }
  bool wants_tangent() const override { return K_ || kd_; }
  void add(const int* dofs, int n, const double* re, const double* ke) override {
    (solid_.*scatter_)(dofs, n, re, wants_tangent() ? ke : nullptr, r_full_, K_, dgdt_, kd_);
  }
  void add_force_level(double squared) override { ext2_ += squared; }

 private:
  const AxisymmetricSolid& solid_;
  Scatter scatter_;
  const Vector& u_;
  Vector& r_full_;
  SparseMatrix* K_;
  const Vector* dgdt_;
  Vector* kd_;
  double& ext2_;
};

}  // namespace

LoadSite AxisymmetricSolid::load_site() const {
  return {mesh(), model_.element == ElementType::DisplacementP1, shaft_dof_, shaft_nodes_, wetted_.get()};
}

// The factor a load of history h acts at now or, per_unit_t, its rate d(factor)/dt: a history held at a
// fixed scale (set_liquid_scale, set_shaft_scale) does not move with t, and a load without one never does.
double AxisymmetricSolid::load_factor(LoadHistory h, bool per_unit_t) const {
  switch (h) {
    case LoadHistory::follows_t:
      return per_unit_t ? 1.0 : t_;
    case LoadHistory::liquid:
      return per_unit_t ? (liquid_scale_ >= 0 ? 0.0 : 1.0) : liquid_factor();
    case LoadHistory::shaft:
      return per_unit_t ? (shaft_scale_ >= 0 ? 0.0 : 1.0) : shaft_factor();
    case LoadHistory::none:
      break;
  }
  return per_unit_t ? 0.0 : 1.0;
}

void AxisymmetricSolid::add_loads(const Vector& u, bool per_unit_t, Vector& r_full, SparseMatrix* K, const Vector* dgdt,
                                  Vector* kd, double& ext2) const {
  SolidAssembly out(*this, &AxisymmetricSolid::scatter, u, r_full, K, dgdt, kd, ext2);
  const LoadSite site = load_site();
  for (const auto& load : loads_) {
    const LoadHistory h = load->history();
    if (per_unit_t && h == LoadHistory::none) continue;  // nothing of it moves with t
    load->add(site, load_factor(h, per_unit_t), out);
  }
}

}  // namespace diaphragm::fem
