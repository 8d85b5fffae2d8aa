#include "dynamics/dynamic_model.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <set>
#include <stdexcept>

#include "common/error.hpp"

namespace diaphragm::dynamics {

namespace {
// Typical magnitudes of the core states; absolute tolerances are atol times these. A coil current of amperes,
// displacements of a millimetre, velocities of tens of mm/s (the paper's test reaches ~30 mm/s at 10 Hz).
constexpr double kCurrentScale = 1.0;    // A
constexpr double kPositionScale = 1.0;   // mm
constexpr double kVelocityScale = 10.0;  // mm/s
constexpr double kEnergyScale = 1.0;     // J
}  // namespace

SensorError Sensors::of(const std::string& name, bool displacement) const {
  SensorError e;
  if (auto it = channel.find(name); it != channel.end()) e = it->second;
  if (displacement) e.delay_s += displacement_delay_s;
  return e;
}

DynamicModel::DynamicModel(std::unique_ptr<Transmission> transmission, std::vector<std::unique_ptr<Term>> terms,
                           bool energy_meters, Sensors sensors)
    : transmission_(std::move(transmission)),
      terms_(std::move(terms)),
      meters_(energy_meters),
      sensors_(std::move(sensors)) {
  const double td = sensors_.displacement_delay_s;
  if (!(td >= 0) || !std::isfinite(td)) throw InputError("Td", "must be >= 0 s");
  for (const auto& [name, e] : sensors_.channel) {
    if (!(e.delay_s >= 0) || !std::isfinite(e.delay_s)) throw InputError(name, "sensor delay must be >= 0 s");
    if (!(e.gain > -1) || !std::isfinite(e.gain)) throw InputError(name, "sensor gain error must be > -1");
    if (!std::isfinite(e.offset)) throw InputError(name, "sensor offset must be finite");
  }
  if (!transmission_) throw InputError("transmission", "missing");
  n_ = transmission_->dofs();
  if (n_ < 1 || n_ > kMaxDofs)
    throw InputError("transmission", "must have 1 to " + std::to_string(kMaxDofs) + " coordinates");
  for (int b = 0; b < kShafts; ++b) {
    offset_[b] = transmission_->offset(b);
    for (int j = 0; j < n_; ++j) {
      G_[b][j] = transmission_->G(b, j);
      H_[b][j] = transmission_->H(b, j);
    }
  }

  std::set<std::string> names;
  for (const auto& t : terms_) {
    if (!t) throw InputError("terms", "null term");
    if (!names.insert(t->name()).second) throw InputError(t->name(), "two terms share this name");
    inductance_ += t->inductance();
    for (int b = 0; b < kShafts; ++b) mass_[b] += t->mass(b);
  }
  if (!(inductance_ > 0)) throw InputError("L", "the coil loop needs an inductance > 0 (the current is a state)");

  // M = H^T diag(m) G; q'' = M^-1 H^T f.
  Eigen::MatrixXd G(kShafts, n_), H(kShafts, n_);
  for (int b = 0; b < kShafts; ++b)
    for (int j = 0; j < n_; ++j) G(b, j) = G_[b][j], H(b, j) = H_[b][j];
  const Eigen::MatrixXd M = H.transpose() * Eigen::Vector2d(mass_[0], mass_[1]).asDiagonal() * G;
  Eigen::FullPivLU<Eigen::MatrixXd> lu(M);
  if (!lu.isInvertible() || !(std::abs(M.determinant()) > 0))
    throw InputError("m1", "the generalised mass matrix of the shafts is singular (masses must be > 0)");
  const Eigen::MatrixXd A = lu.solve(H.transpose());
  for (int j = 0; j < n_; ++j)
    for (int b = 0; b < kShafts; ++b) MinvHt_[j][b] = A(j, b);

  // Layout.
  state_names_.push_back("I_A");
  state_scales_.push_back(kCurrentScale);
  for (int j = 0; j < n_; ++j) {
    state_names_.push_back(transmission_->coordinate_name(j) + "_mm");
    state_scales_.push_back(kPositionScale);
  }
  for (int j = 0; j < n_; ++j) {
    state_names_.push_back(transmission_->coordinate_name(j) + "_dot_mm_per_s");
    state_scales_.push_back(kVelocityScale);
  }
  int offset = 1 + 2 * n_, signals = 0;
  for (const auto& t : terms_) {
    own_offset_.push_back(offset);
    signal_offset_.push_back(signals);
    const auto sn = t->state_names();
    const auto sc = t->state_scales();
    if (static_cast<int>(sn.size()) != t->state_count() || static_cast<int>(sc.size()) != t->state_count())
      throw InputError(t->name(), "state names or scales do not match the state count");
    for (int i = 0; i < t->state_count(); ++i) {
      state_names_.push_back(t->name() + "." + sn[i]);
      state_scales_.push_back(sc[i]);
    }
    offset += t->state_count();
    for (const auto& s : t->signal_names()) signal_names_.push_back(s);
    signals += static_cast<int>(t->signal_names().size());
    kink_count_ += t->kink_count();
  }
  if (meters_) {
    meter_offset_ = offset;
    state_names_.push_back("E_source_J");
    for (const auto& t : terms_) state_names_.push_back("E_" + t->name() + "_J");
    state_names_.push_back("E_" + transmission_->name() + "_J");
    offset += static_cast<int>(terms_.size()) + 2;
    state_scales_.resize(offset, kEnergyScale);
  }
  size_ = offset;
}

std::vector<double> DynamicModel::initial_state() const {
  std::vector<double> y(size_, 0.0);
  for (std::size_t k = 0; k < terms_.size(); ++k) {
    const auto y0 = terms_[k]->initial_state();
    for (std::size_t i = 0; i < y0.size(); ++i) y[own_offset_[k] + i] = y0[i];
  }
  return y;
}

const Term* DynamicModel::term(std::string_view name) const {
  const int k = term_index(name);
  return k < 0 ? nullptr : terms_[k].get();
}

int DynamicModel::term_index(std::string_view name) const {
  for (std::size_t k = 0; k < terms_.size(); ++k)
    if (terms_[k]->name() == name) return static_cast<int>(k);
  return -1;
}

double DynamicModel::position(const double* y, int shaft) const {
  double x = 0;
  for (int j = 0; j < n_; ++j) x += G_[shaft][j] * y[1 + j];
  return offset_[shaft] == 0 ? x : x + offset_[shaft];
}

std::vector<double> DynamicModel::rest_state() const {
  std::vector<double> y = initial_state(), ydot(size_), yp, ym, fp(size_), fm(size_);
  Workspace ws = workspace();
  auto accel = [&](const std::vector<double>& s, std::vector<double>& out) { rhs(0, 0, s.data(), out.data(), ws); };
  // M q'' = H^T f(q) is linear for the paper's laws (one Newton step); friction is 0 at v = 0.
  for (int it = 0; it < 50; ++it) {
    accel(y, ydot);
    double r = 0;
    for (int j = 0; j < n_; ++j) r = std::max(r, std::abs(ydot[1 + n_ + j]));
    if (r == 0) return y;
    Eigen::MatrixXd J(n_, n_);
    Eigen::VectorXd g(n_);
    for (int k = 0; k < n_; ++k) {
      const double h = 1e-6 * kPositionScale;
      yp = y, ym = y;
      yp[1 + k] += h;
      ym[1 + k] -= h;
      accel(yp, fp);
      accel(ym, fm);
      for (int j = 0; j < n_; ++j) J(j, k) = (fp[1 + n_ + j] - fm[1 + n_ + j]) / (2 * h);
    }
    for (int j = 0; j < n_; ++j) g(j) = ydot[1 + n_ + j];
    Eigen::FullPivLU<Eigen::MatrixXd> lu(J);
    if (!lu.isInvertible()) throw std::runtime_error("rest state: the shafts have no stiffness holding them (k = 0)");
    const Eigen::VectorXd dq = lu.solve(g);
    for (int k = 0; k < n_; ++k) y[1 + k] -= dq(k);
    if (dq.lpNorm<Eigen::Infinity>() < 1e-13 * kPositionScale) return y;
  }
  throw std::runtime_error("rest state: static equilibrium not found in 50 Newton steps");
}

double DynamicModel::velocity(const double* y, int shaft) const {
  double v = 0;
  for (int j = 0; j < n_; ++j) v += G_[shaft][j] * y[1 + n_ + j];
  return v;
}

TermInput DynamicModel::input_of(double t, double U, const double* y) const {
  TermInput in;
  in.t = t;
  in.U = U;
  in.I = y[0];
  for (int b = 0; b < kShafts; ++b) {
    in.x[b] = position(y, b);
    in.v[b] = velocity(y, b);
  }
  return in;
}

template <bool kFull>
void DynamicModel::eval(double t, double U, const double* y, double* ydot, double* signals,
                        ModelEvaluation* full) const {
  TermInput in = input_of(t, U, y);
  double voltage = 0, f[kShafts] = {0, 0}, fl[kShafts] = {0, 0};  // fl: the liquid() terms' forces
  (void)fl;
  for (std::size_t k = 0; k < terms_.size(); ++k) {
    in.own = y + own_offset_[k];
    TermOutput out;
    out.own_rate = ydot + own_offset_[k];
    out.signals = signals + signal_offset_[k];
    terms_[k]->evaluate(in, out);
    voltage += out.voltage;
    for (int b = 0; b < kShafts; ++b) f[b] += out.force[b];
    if constexpr (kFull)
      if (terms_[k]->liquid())
        for (int b = 0; b < kShafts; ++b) fl[b] += out.force[b];
    if (meters_ || kFull) {
      const double p = out.voltage * in.I - (out.force[0] * in.v[0] + out.force[1] * in.v[1]) * kMechanicalPowerToW;
      if (meters_) ydot[meter_offset_ + 1 + k] = p;
      if constexpr (kFull) full->power[k] = p;
    }
  }
  // Eq. 4 with every voltage drop: L dI/dt = U - sum u_k.
  ydot[0] = (U - voltage) / inductance_;
  // Eqs. 1, 2 through the transmission: M q'' = H^T f.
  double qdd[kMaxDofs] = {0, 0};
  for (int j = 0; j < n_; ++j) {
    for (int b = 0; b < kShafts; ++b) qdd[j] += MinvHt_[j][b] * f[b];
    ydot[1 + j] = y[1 + n_ + j];
    ydot[1 + n_ + j] = qdd[j];
  }
  if (meters_ || kFull) {
    double a[kShafts], c[kShafts], p = 0;
    for (int b = 0; b < kShafts; ++b) {
      a[b] = 0;
      for (int j = 0; j < n_; ++j) a[b] += G_[b][j] * qdd[j];
      c[b] = mass_[b] * a[b] - f[b];
      p -= c[b] * in.v[b] * kMechanicalPowerToW;
    }
    if (meters_) {
      ydot[meter_offset_] = U * in.I;
      ydot[meter_offset_ + 1 + static_cast<int>(terms_.size())] = p;
    }
    if constexpr (kFull) {
      full->t = t;
      full->U = U;
      full->I = in.I;
      full->dI_dt = ydot[0];
      for (int b = 0; b < kShafts; ++b) {
        full->x[b] = in.x[b];
        full->v[b] = in.v[b];
        full->a[b] = a[b];
        full->f[b] = f[b];
        full->transmission[b] = c[b];
        full->liquid[b] = c[b] + fl[b];
      }
      full->source_power = U * in.I;
      full->transmission_power = p;
    }
  }
}

void DynamicModel::rhs(double t, double U, const double* y, double* ydot, Workspace& ws) const {
  eval<false>(t, U, y, ydot, ws.signals.data(), nullptr);
}

void DynamicModel::kinks(double t, double U, const double* y, double* g) const {
  TermInput in = input_of(t, U, y);
  int i = 0;
  for (std::size_t k = 0; k < terms_.size(); ++k) {
    if (terms_[k]->kink_count() == 0) continue;
    in.own = y + own_offset_[k];
    terms_[k]->kinks(in, g + i);
    i += terms_[k]->kink_count();
  }
}

ModelEvaluation DynamicModel::evaluate(double t, double U, const double* y) const {
  ModelEvaluation e;
  e.signals.assign(signal_names_.size(), 0.0);
  e.power.assign(terms_.size(), 0.0);
  std::vector<double> ydot(size_, 0.0);
  eval<true>(t, U, y, ydot.data(), e.signals.data(), &e);
  return e;
}

}  // namespace diaphragm::dynamics
