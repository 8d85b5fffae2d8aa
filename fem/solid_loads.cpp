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

double AxisymmetricSolid::load_factor(LoadHistory h) const {
  switch (h) {
    case LoadHistory::follows_t:
      return t_;
    case LoadHistory::liquid:
      return liquid_factor();
    case LoadHistory::shaft:
      return shaft_factor();
    case LoadHistory::none:
      break;
  }
  return 1;
}

void AxisymmetricSolid::add_loads(const Vector& u, bool per_unit_t, Vector& r_full, SparseMatrix* K, const Vector* dgdt,
                                  Vector* kd, double& ext2) const {
  SolidAssembly out(*this, &AxisymmetricSolid::scatter, u, r_full, K, dgdt, kd, ext2);
  const LoadSite site = load_site();
  for (const auto& load : loads_) {
    const LoadHistory h = load->history();
    double factor = load_factor(h);
    if (per_unit_t) {  // d f_ext / dt: 1 where the load follows t, 0 where its history is held or it has none
      if (h == LoadHistory::none) continue;
      factor = h == LoadHistory::liquid  ? (liquid_scale_ >= 0 ? 0.0 : 1.0)
               : h == LoadHistory::shaft ? (shaft_scale_ >= 0 ? 0.0 : 1.0)
                                         : 1.0;
    }
    load->add(site, factor, out);
  }
}

}  // namespace diaphragm::fem
