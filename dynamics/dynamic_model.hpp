#pragma once
// The lumped dynamic model of the amplifier as a sum of terms (Yang et al., Appl. Sci. 2025, 15, 2754,
// Eqs. 1-15). The core knows only three things:
//   - one electrical loop whose state is the coil current I:   (sum of inductances) dI/dt = U(t) - sum u_k,
//     u_k the voltage drops of the terms (R I, a back-EMF, ...)                                  (Eq. 4)
//   - the shafts' motion through a Transmission with generalised coordinates q: shaft positions x = G q,
//     M q'' = H^T f with M = H^T diag(m) G and f the sum of the terms' forces on the shafts       (Eqs. 1, 2)
//   - the terms' own states (an effect with memory: sensor lag, liquid pressure, temperature, ...).
// Every physical law is a Term (voice_coil.hpp, shaft_forces.hpp, static_friction.hpp), the liquid coupling a
// Transmission (liquid_transmission.hpp); effects.hpp declares the laws with their named parameters and
// amplifier_model.hpp assembles a model from a parameter set. A later effect is a new Term; the core equations
// do not change.
//
// Units inside the model: length mm, force N, time s, current A, voltage V. Hence velocity mm/s, mass
// N s^2/mm (= 1e-3 x kg, since kg = N s^2/m), damping N s/mm (= 1e-3 x N s/m), stiffness N/mm, mechanical power
// N mm/s (= 1e-3 W). The parameter file keeps Table 6's units; amplifier_model.cpp converts.
//
// State layout: y = [I, q_0..q_{n-1}, q'_0..q'_{n-1}, own states of each term in order, energy meters].
// Energy meters (optional) integrate powers in J: the source U I first, then the power each term takes out of
// the system (u_k I - f_k . v), then the transmission's (- sum_b c_b v_b, c_b its force on shaft b).
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace diaphragm::dynamics {

inline constexpr int kShafts = 2;  // shaft 0: shaft 1 of the paper (RD, VCM side); shaft 1: shaft 2 (CD, load)
inline constexpr int kMaxDofs = 2;
inline constexpr double kMechanicalPowerToW = 1e-3;  // N mm/s -> W

// What a term sees at one instant. `own` points at the term's own states (state_count() values).
struct TermInput {
  double t = 0;                // s
  double U = 0;                // V, the voltage applied to the coil
  double I = 0;                // A, the coil current
  double x[kShafts] = {0, 0};  // mm
  double v[kShafts] = {0, 0};  // mm/s
  const double* own = nullptr;
};

// What a term adds. The model zeroes voltage and force before the call; own_rate (state_count() values) and
// signals (signal_names().size() values) point into the model's buffers and must all be written.
struct TermOutput {
  double voltage = 0;              // V, drop around the coil loop
  double force[kShafts] = {0, 0};  // N on each shaft, positive along +x
  double* own_rate = nullptr;      // d/dt of the own states
  double* signals = nullptr;       // reported quantities (not used by the core)
};

// One physical law. Stateless apart from its parameters (const evaluate); safe to share between threads.
class Term {
 public:
  virtual ~Term() = default;
  virtual std::string name() const = 0;      // unique in a model: the paper's symbol ("R", "Ff1")
  virtual std::string describe() const = 0;  // "R = 6.8 Ohm: coil resistance, U_R = R I (Eq. 4)"
  // Constant inertias: coil inductance (H) and shaft masses (N s^2/mm).
  virtual double inductance() const { return 0; }
  virtual double mass(int shaft) const {
    (void)shaft;
    return 0;
  }
  // Own states: names with units, values at rest and typical magnitudes (absolute tolerances scale with them).
  virtual int state_count() const { return 0; }
  virtual std::vector<std::string> state_names() const { return {}; }
  virtual std::vector<double> initial_state() const { return std::vector<double>(state_count(), 0.0); }
  virtual std::vector<double> state_scales() const { return std::vector<double>(state_count(), 1.0); }
  // Reported quantities, names with units ("Ff1_N").
  virtual std::vector<std::string> signal_names() const { return {}; }
  // Kinks: functions g whose zeros are where the law's derivative jumps (friction leaving its linear zone);
  // the integrator may stop and restart there (IntegratorOptions::kink_roots).
  virtual int kink_count() const { return 0; }
  virtual void kinks(const TermInput& in, double* g) const {
    (void)in;
    (void)g;
  }
  // True when the term's forces are the liquid's pressure forces (a compliant chamber), so that they count in
  // F1V, F2V (ModelEvaluation::liquid) beside the transmission's.
  virtual bool liquid() const { return false; }
  virtual void evaluate(const TermInput& in, TermOutput& out) const = 0;
};

// How the shafts move together: shaft positions x_b = sum_j G(b, j) q_j (mm), and the generalised force
// Q_j = sum_b H(b, j) f_b of the shaft forces f. H = G conserves power; the paper's liquid does not (kp1 kp2 != 1).
class Transmission {
 public:
  virtual ~Transmission() = default;
  virtual std::string name() const = 0;
  virtual std::string describe() const = 0;
  virtual int dofs() const = 0;  // 1..kMaxDofs
  // The coordinate's name without unit ("x2"): states are "x2_mm" and "x2_dot_mm_per_s".
  virtual std::string coordinate_name(int dof) const { return "q" + std::to_string(dof); }
  virtual double G(int shaft, int dof) const = 0;
  virtual double H(int shaft, int dof) const = 0;
  // x_b = sum_j G(b, j) q_j + offset(b) (mm): where shaft b is when every coordinate is 0.
  virtual double offset(int shaft) const {
    (void)shaft;
    return 0;
  }
};

// Everything at one instant, for output and checks (not used inside the integration).
struct ModelEvaluation {
  double t = 0, U = 0, I = 0, dI_dt = 0;
  double x[kShafts] = {0, 0}, v[kShafts] = {0, 0}, a[kShafts] = {0, 0};  // mm, mm/s, mm/s^2
  double f[kShafts] = {0, 0};                                            // N, sum of the terms' forces on each shaft
  double transmission[kShafts] = {0, 0};  // N, the transmission's force on each shaft: m_b a_b - f_b
  double liquid[kShafts] = {0, 0};        // N, the liquid's force on each shaft: transmission + liquid() terms
  std::vector<double> signals;            // in signal_names() order
  std::vector<double> power;              // W taken out of the system by each term, in term order
  double source_power = 0;                // W, U I
  double transmission_power = 0;          // W taken out by the transmission
};

// What a channel's sensor adds to the true signal: it reads (1 + gain) y(t - delay) + offset.
struct SensorError {
  double delay_s = 0, gain = 0, offset = 0;  // s, -, the channel's unit
};
// The rig's sensors: a delay common to the displacement channels and each channel's own error, by signal
// name ("x2_mm"). A property of the measurement, not of the motion: the states and evaluate() are the true
// ones, observers (dynamics/observation.hpp, the discrepancy workflow) apply these.
struct Sensors {
  double displacement_delay_s = 0;
  std::map<std::string, SensorError> channel;
  // The whole error of one channel: its own, its delay plus the common one for a displacement channel.
  SensorError of(const std::string& name, bool displacement) const;
};

class DynamicModel {
 public:
  // Throws InputError when the total inductance is not > 0, the mass matrix is not invertible, term names repeat
  // or the transmission has an unsupported number of coordinates.
  // `sensors`: what the rig's sensors add (Sensors); throws InputError for a negative delay or a gain <= -1.
  DynamicModel(std::unique_ptr<Transmission> transmission, std::vector<std::unique_ptr<Term>> terms,
               bool energy_meters = false, Sensors sensors = {});

  int size() const { return size_; }
  int dofs() const { return n_; }
  const std::vector<std::string>& state_names() const { return state_names_; }
  const std::vector<double>& state_scales() const { return state_scales_; }
  std::vector<double> initial_state() const;  // every coordinate 0 and the terms' initial states, meters at 0
  // At rest under U = 0: velocities and current 0, coordinates where the forces balance (static equilibrium,
  // Newton on M q'' = 0). Equals initial_state() unless a term or the transmission offset preloads the shafts
  // (a pre-filled chamber). Throws std::runtime_error when no equilibrium is found.
  std::vector<double> rest_state() const;
  double sensor_delay() const { return sensors_.displacement_delay_s; }  // s, common to x1 and x2
  const Sensors& sensors() const { return sensors_; }
  const std::vector<std::string>& signal_names() const { return signal_names_; }
  int kink_count() const { return kink_count_; }
  bool energy_meters() const { return meters_; }
  int meter_offset() const { return meter_offset_; }  // index of the source meter; -1 without meters
  // States that are not energy meters (for steady-state checks).
  int dynamic_size() const { return meters_ ? meter_offset_ : size_; }

  const std::vector<std::unique_ptr<Term>>& terms() const { return terms_; }
  const Term* term(std::string_view name) const;  // nullptr when absent
  int term_index(std::string_view name) const;    // -1 when absent
  const Transmission& transmission() const { return *transmission_; }
  double inductance() const { return inductance_; }
  double mass(int shaft) const { return mass_[shaft]; }

  double position(const double* y, int shaft) const;  // mm
  double velocity(const double* y, int shaft) const;  // mm/s

  // Scratch buffers for rhs(); one per integrator (the model itself stays const and shareable).
  struct Workspace {
    std::vector<double> signals;
  };
  Workspace workspace() const { return Workspace{std::vector<double>(signal_names_.size(), 0.0)}; }

  // dy/dt at (t, y) under the coil voltage U. y and ydot have size() values.
  void rhs(double t, double U, const double* y, double* ydot, Workspace& ws) const;
  // The kink functions of all terms, kink_count() values.
  void kinks(double t, double U, const double* y, double* g) const;
  ModelEvaluation evaluate(double t, double U, const double* y) const;

 private:
  template <bool kFull>
  void eval(double t, double U, const double* y, double* ydot, double* signals, ModelEvaluation* full) const;
  TermInput input_of(double t, double U, const double* y) const;

  std::unique_ptr<Transmission> transmission_;
  std::vector<std::unique_ptr<Term>> terms_;
  bool meters_;
  Sensors sensors_;
  int n_ = 0, size_ = 0, kink_count_ = 0, meter_offset_ = -1;
  std::vector<int> own_offset_, signal_offset_;
  std::vector<std::string> state_names_, signal_names_;
  std::vector<double> state_scales_;
  double inductance_ = 0;
  double mass_[kShafts] = {0, 0};
  double G_[kShafts][kMaxDofs] = {}, H_[kShafts][kMaxDofs] = {}, offset_[kShafts] = {0, 0};
  double MinvHt_[kMaxDofs][kShafts] = {};  // q'' = M^-1 H^T f
};

}  // namespace diaphragm::dynamics
