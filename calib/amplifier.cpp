#include "calib/amplifier.hpp"

#include "common/format.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <limits>

namespace diaphragm::calib {

// Absolute pressure, kept positive for a Newton iterate that strays below vacuum.
static double absolute(double p) { return std::max(Chamber::kAtmosphere_MPa + p, 1e-3 * Chamber::kAtmosphere_MPa); }

double Chamber::taken_mm3(double p) const {
  return compliance() * p + (air_volume_mm3 > 0 ? air_volume_mm3 * (1 - kAtmosphere_MPa / absolute(p)) : 0.0);
}

double Chamber::taken_per_MPa(double p) const {
  const double a = absolute(p);
  return compliance() + (air_volume_mm3 > 0 ? air_volume_mm3 * kAtmosphere_MPa / (a * a) : 0.0);
}

double Chamber::energy_mJ(double p) const {
  // int_0^p q V_air p_atm / (p_atm + q)^2 dq = V_air p_atm (ln((p_atm + p) / p_atm) + p_atm / (p_atm + p) - 1).
  const double pa = kAtmosphere_MPa, air = air_volume_mm3 > 0
                                                 ? air_volume_mm3 * pa * (std::log(absolute(p) / pa) + pa / absolute(p) - 1)
                                                 : 0.0;
  return 0.5 * compliance() * p * p + air;
}

double ReplenishmentShaft::volume_per_degree_mm3() const {
  return thread_pitch_mm / 360.0 * M_PI / 4 * diameter_mm * diameter_mm;
}

namespace {

constexpr int kMaxIterations = 80;

// A scalar root by Newton's method with backtracking on |g|: g(y) returns nothing where the responses are
// unknown. Converged when |g| <= tol. Used for monotone g (the chamber's volume balance in p, the driven
// diaphragm's force balance in x2), where a backtracked Newton step always makes progress.
template <class G>
bool newton_1d(G g, double& y, double tol, int& iterations, std::string& why) {
  double gy = 0, dg = 0;
  if (!g(y, gy, dg)) {
    why = "the start is outside the responses' domain";
    return false;
  }
  for (int it = 0; it < kMaxIterations; ++it) {
    if (std::abs(gy) <= tol) return true;
    ++iterations;
    if (!(dg != 0) || !std::isfinite(dg)) {
      why = "zero slope";
      return false;
    }
    const double step = -gy / dg;
    bool moved = false;
    for (double a = 1; a > 1e-6; a *= 0.5) {
      double ga = 0, da = 0;
      if (g(y + a * step, ga, da) && std::abs(ga) < std::abs(gy)) {
        y += a * step, gy = ga, dg = da;
        moved = true;
        break;
      }
    }
    if (!moved) {
      why = "no step reduces the residual inside the responses' domain (towards " + num(y + step) + ")";
      return false;
    }
  }
  if (std::abs(gy) <= tol) return true;
  why = "no convergence in " + std::to_string(kMaxIterations) + " iterations";
  return false;
}

std::string where(const DiaphragmResponse& r, const char* name, double x, double p) {
  const auto s = r.stroke();
  const auto q = r.pressures();
  std::string w = std::string(name) + " at x = " + num(x, 4) + " mm, p = " + num(p, 4) + " MPa";
  if (x < s.first || x > s.second) w += " (its sweeps span x " + num(s.first) + ".." + num(s.second) + " mm)";
  else if (p < q.first || p > q.second) w += " (its sweeps span p " + num(q.first) + ".." + num(q.second) + " MPa)";
  else w += " (no two sweeps reach that stroke)";
  return w;
}

// One static solve at an operating point: on the stop when one is set and it pushes, else shaft 2 free; the
// state it builds and where a response was last unknown (for the message when the solve fails).
class StaticSolve {
 public:
  StaticSolve(const DiaphragmResponse& driver, const DiaphragmResponse& driven, const Chamber& chamber,
              const OperatingPoint& op)
      : driver_(driver), driven_(driven), chamber_(chamber), op_(op), x1_(op.x1_mm) {}

  AmplifierState run(const AmplifierState* guess) {
    s_.x1_mm = op_.x1_mm;
    const double p = start_pressure(guess);
    const double x2_free = guess && guess->ok ? guess->x2_mm : 0.0;
    // The volume scale of the tolerance: what the driver displaces over a millimetre.
    if (const auto a = driver_.at(x1_, p)) vscale_ = std::max(1.0, std::abs(a->V_x));
    vtol_ = 1e-12 * vscale_ * (1 + std::abs(x1_)) + 1e-12 * std::abs(op_.dV0_mm3);

    std::string held_why;
    // Not on the stop (or unknown there): shaft 2 may be short of it, free.
    if (op_.x2_stop_mm && on_stop(p, held_why)) return s_;
    double x2 = x2_free, q = p;
    if (free_state(x2, q)) {
      if (op_.x2_stop_mm && x2 > *op_.x2_stop_mm + 1e-9) {
        s_.why = "shaft 2 free would pass its stop (x2 = " + num(x2, 4) + " mm > " + num(*op_.x2_stop_mm) +
                 " mm) and on the stop " + held_why;
        if (held_why.rfind("the stop would pull", 0) != 0)
          s_.why = "on the stop the state lies outside the characterised responses: " + held_why;
        return s_;
      }
      finish(x2, q, false);
      return s_;
    }
    const std::string why = "no convergence of the free state";
    s_.why = "the state lies outside the characterised responses: " + (last_unknown_.empty() ? why : last_unknown_);
    return s_;
  }

 private:
  // The guess's pressure, else 0; where the driver is not known at p = 0 there (its p = 0 sweep stopped
  // short), a pressure inside its sweeps'.
  double start_pressure(const AmplifierState* guess) const {
    double p = guess && guess->ok ? guess->p_MPa : 0.0;
    if (!(guess && guess->ok) && !driver_.at(x1_, p)) {
      const auto [lo, hi] = driver_.pressures();
      for (double f : {0.5, 0.25, 0.75, 0.125, 0.875})
        if (driver_.at(x1_, lo + f * (hi - lo))) {
          p = lo + f * (hi - lo);
          break;
        }
    }
    return p;
  }

  // The volume balance g(p) at a fixed x2 (held), and dg/dp; false where a response is unknown.
  bool balance_held(double x2, double q, double& g, double& dg) {
    const auto a = driver_.at(x1_, q);
    const auto b = driven_.at(-x2, q);
    if (!a || !b) {
      last_unknown_ = !a ? where(driver_, "the driver", x1_, q) : where(driven_, "the driven diaphragm", -x2, q);
      return false;
    }
    g = a->V + b->V + op_.dV0_mm3 - chamber_.taken_mm3(q);
    dg = a->V_p + b->V_p - chamber_.taken_per_MPa(q);
    return true;
  }

  // The state at (x2, q) from the responses there.
  void finish(double x2, double q, bool held) {
    const auto a = driver_.at(x1_, q);
    const auto b = driven_.at(-x2, q);
    s_.x2_mm = x2, s_.p_MPa = q, s_.on_stop = held;
    s_.F1_N = a->F;
    s_.F2_N = held ? b->F : op_.load_N;  // free: the load, exactly (the balance holds it to round-off)
    s_.FAR = s_.F1_N != 0 ? s_.F2_N / s_.F1_N : std::numeric_limits<double>::quiet_NaN();
    s_.past_crease = a->past_crease || b->past_crease;
    s_.extrapolated = a->extrapolated || b->extrapolated;
    s_.unstable = a->unstable || b->unstable;
    s_.W1_mJ = a->W, s_.W2_mJ = b->W;
    s_.liquid_energy_mJ = chamber_.energy_mJ(q);
    s_.ok = true;
  }

  // On the stop: valid when the stop pushes (F2 >= load); true with the state finished, else false with why
  // not in held_why.
  bool on_stop(double p, std::string& held_why) {
    const double x2 = *op_.x2_stop_mm;
    double q = p;
    std::string why;
    last_unknown_.clear();
    auto g = [&](double y, double& gy, double& dg) { return balance_held(x2, y, gy, dg); };
    if (newton_1d(g, q, vtol_, s_.iterations, why)) {
      const auto b = driven_.at(-x2, q);
      if (b && b->F >= op_.load_N - 1e-12 * (1 + std::abs(op_.load_N))) {
        finish(x2, q, true);
        return true;
      }
      held_why = "the stop would pull (F2 = " + (b ? num(b->F, 4) : std::string("?")) + " N)";
    } else {
      held_why = last_unknown_.empty() ? why : last_unknown_;
    }
    return false;
  }

  // The force balance of shaft 2 and the volume balance at (x2, q), and their Jacobian; false where a
  // response is unknown.
  bool residual(double x2, double q, Eigen::Vector2d& g, Eigen::Matrix2d& J) {
    const auto a = driver_.at(x1_, q);
    const auto b = driven_.at(-x2, q);
    if (!a || !b) {
      last_unknown_ = !a ? where(driver_, "the driver", x1_, q) : where(driven_, "the driven diaphragm", -x2, q);
      return false;
    }
    g << b->F - op_.load_N, a->V + b->V + op_.dV0_mm3 - chamber_.taken_mm3(q);
    J << -b->F_x, b->F_p, -b->V_x, a->V_p + b->V_p - chamber_.taken_per_MPa(q);
    return true;
  }

  // Free: Newton on (x2, p) from (x2, q) for the force balance of shaft 2 and the volume balance, backtracking
  // on the scaled residual (N and mm^3 over the driver's mm^3/mm, i.e. N against mm); true when converged.
  bool free_state(double& x2, double& q) {
    last_unknown_.clear();
    const double ftol = 1e-11 * (1 + std::abs(op_.load_N));
    auto merit = [&](const Eigen::Vector2d& g) { return std::hypot(g[0], g[1] / vscale_); };
    Eigen::Vector2d g;
    Eigen::Matrix2d J;
    if (!residual(x2, q, g, J)) return false;
    for (int it = 0; it < kMaxIterations; ++it) {
      if (std::abs(g[0]) <= ftol && std::abs(g[1]) <= vtol_) return true;
      ++s_.iterations;
      const Eigen::Vector2d d = J.fullPivLu().solve(-g);
      if (!d.allFinite()) return false;
      bool moved = false;
      for (double a = 1; a > 1e-6; a *= 0.5) {
        Eigen::Vector2d ga;
        Eigen::Matrix2d Ja;
        if (residual(x2 + a * d[0], q + a * d[1], ga, Ja) && merit(ga) < merit(g)) {
          x2 += a * d[0], q += a * d[1], g = ga, J = Ja;
          moved = true;
          break;
        }
      }
      if (!moved) return false;
    }
    return false;
  }

  const DiaphragmResponse& driver_;
  const DiaphragmResponse& driven_;
  const Chamber& chamber_;
  const OperatingPoint& op_;
  const double x1_;
  AmplifierState s_;
  std::string last_unknown_;
  double vscale_ = 1, vtol_ = 0;
};

}  // namespace

AmplifierState solve_static(const DiaphragmResponse& driver, const DiaphragmResponse& driven, const Chamber& chamber,
                            const OperatingPoint& op, const AmplifierState* guess) {
  return StaticSolve(driver, driven, chamber, op).run(guess);
}

std::vector<MapPoint> far_map(const DiaphragmResponse& driver, const DiaphragmResponse& driven, const Chamber& chamber,
                              const MapOptions& o) {
  std::vector<MapPoint> out;
  std::vector<double> x1 = o.x1_mm;
  // Outwards from the stroke nearest 0, each state the next one's guess.
  std::size_t start = 0;
  for (std::size_t i = 0; i < x1.size(); ++i)
    if (std::abs(x1[i]) < std::abs(x1[start])) start = i;
  for (double angle : o.angles_deg)
    for (double x2s : o.x2_set_mm) {
      std::vector<MapPoint> col(x1.size());
      auto run = [&](std::size_t i, const AmplifierState* guess) {
        OperatingPoint op;
        op.x1_mm = x1[i], op.x2_stop_mm = x2s, op.load_N = o.load_N, op.dV0_mm3 = o.shaft.volume_mm3(angle);
        col[i].x2_set_mm = x2s, col[i].angle_deg = angle;
        col[i].state = solve_static(driver, driven, chamber, op, guess);
        if (!col[i].state.ok) col[i].state = solve_static(driver, driven, chamber, op, nullptr);
      };
      run(start, nullptr);
      for (std::size_t i = start + 1; i < x1.size(); ++i) run(i, &col[i - 1].state);
      for (std::size_t i = start; i-- > 0;) run(i, &col[i + 1].state);
      out.insert(out.end(), col.begin(), col.end());
    }
  return out;
}

const MapPoint* find_point(const std::vector<MapPoint>& map, double x1, double x2, double angle) {
  for (const auto& m : map)
    if (std::abs(m.state.x1_mm - x1) < 1e-9 && std::abs(m.x2_set_mm - x2) < 1e-9 && std::abs(m.angle_deg - angle) < 1e-9)
      return &m;
  return nullptr;
}

std::vector<double> polyfit(const std::vector<double>& x, const std::vector<double>& y, int order) {
  const int n = static_cast<int>(x.size());
  order = std::max(0, std::min(order, n - 1));
  Eigen::MatrixXd A(n, order + 1);
  Eigen::VectorXd b(n);
  for (int i = 0; i < n; ++i) {
    double v = 1;
    for (int k = 0; k <= order; ++k) A(i, k) = v, v *= x[i];
    b[i] = y[i];
  }
  const Eigen::VectorXd c = A.colPivHouseholderQr().solve(b);
  return std::vector<double>(c.data(), c.data() + c.size());
}

double polyval(const std::vector<double>& c, double x) {
  double v = 0;
  for (std::size_t k = c.size(); k-- > 0;) v = v * x + c[k];
  return v;
}

CriticalCurve critical_curve(const DiaphragmResponse& driver, const DiaphragmResponse& driven, const Chamber& chamber,
                             double level, const std::vector<double>& x1s, double x2_lo, double x2_hi, int order,
                             double load_N, double dV0) {
  CriticalCurve c;
  c.level = level;
  constexpr int kScan = 48;
  for (double x1 : x1s) {
    auto far = [&](double x2, const AmplifierState* guess, AmplifierState& st) {
      OperatingPoint op;
      op.x1_mm = x1, op.x2_stop_mm = x2, op.load_N = load_N, op.dV0_mm3 = dV0;
      st = solve_static(driver, driven, chamber, op, guess);
      return st.ok && st.on_stop && std::isfinite(st.FAR);
    };
    // The scan from the lowest stop setting up: the first bracket where FAR falls through the level.
    AmplifierState prev, cur;
    bool have_prev = false;
    double x2_prev = x2_lo;
    for (int k = 0; k <= kScan; ++k) {
      const double x2 = x2_lo + (x2_hi - x2_lo) * k / kScan;
      if (!far(x2, have_prev ? &prev : nullptr, cur)) {
        have_prev = false;
        continue;
      }
      if (have_prev && (prev.FAR - level) * (cur.FAR - level) <= 0 && prev.FAR != cur.FAR) {
        double a = x2_prev, b = x2, fa = prev.FAR - level;
        AmplifierState mid = prev;
        for (int it = 0; it < 60 && b - a > 1e-10; ++it) {
          const double m = 0.5 * (a + b);
          if (!far(m, &mid, mid)) break;
          if ((mid.FAR - level) * fa <= 0) b = m;
          else a = m, fa = mid.FAR - level;
        }
        c.x1_mm.push_back(x1), c.x2_mm.push_back(0.5 * (a + b));
        break;
      }
      prev = cur, have_prev = true, x2_prev = x2;
    }
  }
  if (!c.x1_mm.empty()) {
    c.poly = polyfit(c.x1_mm, c.x2_mm, order);
    double s = 0;
    for (std::size_t i = 0; i < c.x1_mm.size(); ++i) s += std::pow(polyval(c.poly, c.x1_mm[i]) - c.x2_mm[i], 2);
    c.rms_mm = std::sqrt(s / c.x1_mm.size());
  }
  return c;
}

VolumeInverse volume_for_increments(const DiaphragmResponse& driver, const DiaphragmResponse& driven,
                                    const Chamber& chamber, double x1, double x2_stop, double dF1, double dF2) {
  VolumeInverse v;
  v.dF1_target_N = dF1, v.dF2_target_N = dF2;
  OperatingPoint op;
  op.x1_mm = x1, op.x2_stop_mm = x2_stop;
  const AmplifierState base = solve_static(driver, driven, chamber, op);
  if (!base.ok) {
    v.why = base.why;
    return v;
  }
  auto forces = [&](double dV, double& f1, double& f2) {
    OperatingPoint o = op;
    o.dV0_mm3 = dV;
    const AmplifierState s = solve_static(driver, driven, chamber, o, &base);
    if (!s.ok) return false;
    f1 = s.F1_N - base.F1_N, f2 = s.F2_N - base.F2_N;
    return true;
  };
  // Each force rises monotonically with dV0 (more liquid, more pressure): bisection on [0, V] once bracketed.
  auto solve_for = [&](bool first, double target, double& dV) {
    double lo = 0, hi = 1;
    double f1 = 0, f2 = 0;
    for (int k = 0; k < 40; ++k, hi *= 2) {
      if (!forces(hi, f1, f2)) return false;
      if ((first ? f1 : f2) >= target) break;
      lo = hi;
    }
    for (int it = 0; it < 80 && hi - lo > 1e-9 * hi; ++it) {
      const double m = 0.5 * (lo + hi);
      if (!forces(m, f1, f2)) return false;
      ((first ? f1 : f2) < target ? lo : hi) = m;
    }
    dV = 0.5 * (lo + hi);
    return true;
  };
  double f1 = 0, f2 = 0;
  if (!solve_for(true, dF1, v.dV0_from_F1_mm3) || !solve_for(false, dF2, v.dV0_from_F2_mm3)) {
    v.why = "the forces leave the characterised responses before reaching the increments";
    return v;
  }
  forces(v.dV0_from_F1_mm3, f1, f2);
  v.dF2_at_F1_fit_N = f2;
  forces(v.dV0_from_F2_mm3, f1, f2);
  v.dF1_at_F2_fit_N = f1;
  // The compromise: minimise (dF1(V)/dF1 - 1)^2 + (dF2(V)/dF2 - 1)^2 by golden section between the two.
  double a = std::min(v.dV0_from_F1_mm3, v.dV0_from_F2_mm3), b = std::max(v.dV0_from_F1_mm3, v.dV0_from_F2_mm3);
  auto cost = [&](double V) {
    double g1 = 0, g2 = 0;
    if (!forces(V, g1, g2)) return 1e300;
    return std::pow(g1 / dF1 - 1, 2) + std::pow(g2 / dF2 - 1, 2);
  };
  const double phi = 0.5 * (std::sqrt(5.0) - 1);
  double c = b - phi * (b - a), d = a + phi * (b - a), fc = cost(c), fd = cost(d);
  for (int it = 0; it < 100 && b - a > 1e-9 * std::max(1.0, b); ++it) {
    if (fc < fd) b = d, d = c, fd = fc, c = b - phi * (b - a), fc = cost(c);
    else a = c, c = d, fc = fd, d = a + phi * (b - a), fd = cost(d);
  }
  v.dV0_both_mm3 = 0.5 * (a + b);
  forces(v.dV0_both_mm3, v.dF1_at_both_N, v.dF2_at_both_N);
  const double hi = std::max(v.dV0_from_F1_mm3, v.dV0_from_F2_mm3), lo = std::min(v.dV0_from_F1_mm3, v.dV0_from_F2_mm3);
  v.one_explains_both = hi <= 1.2 * lo;
  v.ok = true;
  return v;
}

std::optional<double> compliance_for_force(const DiaphragmResponse& driver, const DiaphragmResponse& driven,
                                           Chamber chamber, double x1, double x2_stop, double F2_target) {
  OperatingPoint op;
  op.x1_mm = x1, op.x2_stop_mm = x2_stop;
  // F2 falls as the chamber grows softer. A state outside the responses lies on the stiff side here (the
  // pressure is too high for the sweeps), so it counts as above the target. Doubling, then bisection on log C.
  auto above = [&](double C, bool& known) {
    chamber.extra_compliance_mm3_per_MPa = C;
    const AmplifierState s = solve_static(driver, driven, chamber, op);
    known = s.ok;
    return !s.ok || s.F2_N > F2_target;
  };
  bool known = false;
  if (!above(0, known)) return std::nullopt;  // the diaphragms alone give less
  double lo = 0, hi = 1;
  bool lo_known = known;
  for (int k = 0;; ++k, hi *= 2) {
    if (k > 60) return std::nullopt;
    if (!above(hi, known)) break;
    lo = hi, lo_known = known;
  }
  for (int it = 0; it < 100 && hi - lo > 1e-10 * hi; ++it) {
    const double m = lo > 0 ? std::sqrt(lo * hi) : 0.5 * hi;
    if (above(m, known)) lo = m, lo_known = known;
    else hi = m;
  }
  if (!lo_known) return std::nullopt;  // the target lies where the responses are not known
  return 0.5 * (lo + hi);
}

}  // namespace diaphragm::calib
