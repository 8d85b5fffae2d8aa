#pragma once
// The coupled amplifier's static behaviour (Yang et al. 2025, Sec. 3.3): a driver diaphragm (the RD, shaft 1,
// driven by stroke) and a driven one (the CD, shaft 2, free under a load force or held by a stop) joined by a
// closed liquid chamber. Knows nothing of FE or files: each diaphragm is a DiaphragmResponse.
//
// Frames and signs. Each diaphragm's response is in its own sweep frame (x > 0 pushes its shaft into the
// liquid, V > 0 liquid displaced, F the force its shaft exerts on it). The amplifier's strokes are the paper's:
// x1 = the driver's x (pushed in by the motor), x2 = minus the driven one's (pushed out by the liquid, towards
// the load); F1 = F_driver(x1, p) is the motor's force, F2 = F_driven(-x2, p) the force shaft 2 exerts on the
// load or the stop; FAR = F2 / F1 (Eq. 26).
// The chamber conserves the liquid (mm^3):
//     V_driver(x1, p) + V_driven(-x2, p) + dV0 = C p,      C = C_extra + V_liquid / K
// dV0 the volume the replenishment shaft pushes in (angle / 360 x pitch x its cross-section), C_extra a
// compliance of the chamber itself (air, housing, seals; mm^3/MPa), K the liquid's bulk modulus.
// Shaft 2 free: F_driven(-x2, p) = load; held by the stop at x2_set: x2 = x2_set whenever the free solution
// would pass it (the stop only pushes, F2 >= load).
#include "calib/response_surface.hpp"

#include <optional>
#include <string>
#include <vector>

namespace diaphragm::calib {

struct Chamber {
  double extra_compliance_mm3_per_MPa = 0;  // housing, seals
  double bulk_modulus_MPa = 0;              // the liquid's; 0: incompressible
  double liquid_volume_mm3 = 0;             // the chamber's liquid volume, for the liquid's compressibility
  // Air trapped in the liquid, its volume at atmospheric pressure: compressed isothermally (Boyle), it frees
  // V_air p / (p_atm + p) at gauge pressure p, a compliance V_air p_atm / (p_atm + p)^2 falling with p.
  double air_volume_mm3 = 0;
  static constexpr double kAtmosphere_MPa = 0.101325;
  // The constant part, mm^3/MPa.
  double compliance() const {
    return extra_compliance_mm3_per_MPa + (bulk_modulus_MPa > 0 ? liquid_volume_mm3 / bulk_modulus_MPa : 0.0);
  }
  // The volume the chamber takes up at gauge pressure p (mm^3), its derivative (mm^3/MPa) and the energy
  // stored in it, the integral of p dV (mJ). p must exceed -p_atm.
  double taken_mm3(double p) const;
  double taken_per_MPa(double p) const;
  double energy_mJ(double p) const;
};

// The replenishment shaft: turning it by `angle` pushes angle / 360 x pitch x pi d^2 / 4 into the chamber.
struct ReplenishmentShaft {
  double thread_pitch_mm = 1.0;  // assumed (M10 x 1 fine thread): the paper gives neither
  double diameter_mm = 10.0;
  double volume_per_degree_mm3() const;
  double volume_mm3(double angle_deg) const { return angle_deg * volume_per_degree_mm3(); }
};

struct OperatingPoint {
  double x1_mm = 0;
  std::optional<double> x2_stop_mm;  // the stop's set displacement; none: shaft 2 free
  double load_N = 0;                 // the force the load exerts on shaft 2 (against the liquid)
  double dV0_mm3 = 0;
};

struct AmplifierState {
  bool ok = false;
  std::string why;  // when not ok: where the response is unknown or the solve failed
  double x1_mm = 0, x2_mm = 0, p_MPa = 0, F1_N = 0, F2_N = 0;
  double FAR = 0;                  // F2 / F1 (NaN when F1 = 0)
  bool on_stop = false;
  bool past_crease = false;        // a diaphragm's state interpolated from stations past a crease onset
  bool extrapolated = false;       // a diaphragm's state extrapolated beyond its sweep's end
  bool unstable = false;           // a diaphragm's state interpolated from unstable FE equilibria
  double W1_mJ = 0, W2_mJ = 0;     // energy stored in the diaphragms
  double liquid_energy_mJ = 0;     // C p^2 / 2
  int iterations = 0;
};

// The static state at one operating point. `guess` (a neighbouring state) speeds the Newton iteration and
// keeps it on the same branch; without it the solve starts from p = 0, x2 = 0. Never throws for a point
// outside the responses' domain: ok = false and why says which.
AmplifierState solve_static(const DiaphragmResponse& driver, const DiaphragmResponse& driven, const Chamber& chamber,
                            const OperatingPoint& op, const AmplifierState* guess = nullptr);

// ---- the map (Sec. 3.3.1-3.3.2) ----

struct MapOptions {
  std::vector<double> x1_mm;              // strokes of shaft 1
  std::vector<double> x2_set_mm;          // the stop's set displacements
  std::vector<double> angles_deg{0};      // replenishment shaft angles (initial volume)
  double load_N = 0;
  ReplenishmentShaft shaft;
};

struct MapPoint {
  double x2_set_mm = 0, angle_deg = 0;
  AmplifierState state;
};

// Every (angle, x2_set, x1), x1 varying fastest; each column of x1 is solved outwards from the point nearest
// x1 = 0, each state the next one's guess (so the path is the quasi-static one the experiment follows).
std::vector<MapPoint> far_map(const DiaphragmResponse& driver, const DiaphragmResponse& driven, const Chamber& chamber,
                              const MapOptions& options);
// The map's point at (x1, x2_set, angle), or null.
const MapPoint* find_point(const std::vector<MapPoint>& map, double x1_mm, double x2_set_mm, double angle_deg);

// ---- critical curves (Fig. 19, Table 5) ----

struct CriticalCurve {
  double level = 0;                   // FAR
  std::vector<double> x1_mm, x2_mm;   // points where FAR = level with the CD on its stop
  std::vector<double> poly;           // least-squares x2 = sum_k poly[k] x1^k (highest power last)
  double rms_mm = 0;                  // of the polynomial against the points
};

// For each x1 of `x1_mm`, the stop setting x2 at which FAR = level (the CD held; FAR falls as x2 rises), by
// bracketing on a fine scan of [x2_lo, x2_hi] and bisection; x1 where FAR never reaches the level in that
// range give no point. The polynomial has `order` (or fewer, with fewer points).
CriticalCurve critical_curve(const DiaphragmResponse& driver, const DiaphragmResponse& driven, const Chamber& chamber,
                             double level, const std::vector<double>& x1_mm, double x2_lo, double x2_hi, int order,
                             double load_N = 0, double dV0_mm3 = 0);

// Least squares polynomial of the given order through (x, y); coefficients lowest power first.
std::vector<double> polyfit(const std::vector<double>& x, const std::vector<double>& y, int order);
double polyval(const std::vector<double>& c, double x);

// ---- the initial volume's inverse (Sec. 3.3.3) ----

// The dV0 that makes the model's F1 and F2 at (x1, stop x2) rise by the given increments over dV0 = 0: from
// F1 alone, from F2 alone, and the least-squares compromise of both (relative residuals), with what each then
// gives for the other force.
struct VolumeInverse {
  double dF1_target_N = 0, dF2_target_N = 0;
  double dV0_from_F1_mm3 = 0, dV0_from_F2_mm3 = 0, dV0_both_mm3 = 0;
  double dF2_at_F1_fit_N = 0, dF1_at_F2_fit_N = 0;
  double dF1_at_both_N = 0, dF2_at_both_N = 0;
  bool one_explains_both = false;  // the two single-force volumes agree within 20 %
  bool ok = false;
  std::string why;
};
VolumeInverse volume_for_increments(const DiaphragmResponse& driver, const DiaphragmResponse& driven,
                                    const Chamber& chamber, double x1_mm, double x2_stop_mm, double dF1_N,
                                    double dF2_N);

// The extra chamber compliance C_extra with which F2 at (x1, stop x2, dV0 = 0) equals the target; nothing
// when even C_extra = 0 gives less. By bisection on log C.
std::optional<double> compliance_for_force(const DiaphragmResponse& driver, const DiaphragmResponse& driven,
                                           Chamber chamber, double x1_mm, double x2_stop_mm, double F2_target_N);

}  // namespace diaphragm::calib
