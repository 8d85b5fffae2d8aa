#pragma once
// Shaft-stroke sweeps of one diaphragm (Yang et al. 2025, Sec. 2.3): the shaft is driven (displacement
// control) from 0 to each end of the stroke at a fixed liquid pressure; at every station the shaft force,
// the liquid volume the diaphragm displaces, the stresses and the contact state are recorded. Knows nothing
// of files or the command line.
#include "fem/solve.hpp"
#include "materials/rubber.hpp"
#include "mesh/mesh.hpp"
#include "mesh/rigid.hpp"

#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace diaphragm::calib {

struct DiaphragmSetup {
  std::string name;  // "rd", "cd", ...
  std::shared_ptr<const mesh::Mesh> mesh;
  std::vector<mesh::RigidPart> rigid;  // contact surfaces for the `contact` edges
  std::shared_ptr<const materials::Hyperelastic> material;
  fem::SolverSettings solver;
  fem::ContactSettings contact;
  // Stress maxima closer than this to a singular corner (where a bonded or clamped edge ends) are reported
  // separately: there the maximum grows without bound under refinement. mm.
  double exclusion_radius = 0.3;
  // The wall's thickness (mm): a quarter of it is the radius of the patch the crease measure averages the
  // stress over (SweepRow::max_von_mises_patch_MPa); 0: no averaging.
  double wall_thickness_mm = 0;
  // The natural state (fem/prestrain.hpp; calib/moulded_state.hpp): empty, the mesh's shape is stress-free;
  // otherwise every sweep starts with the installation solve that steps it on at x = 0.
  fem::NaturalState natural_state;
};

// A stroke sweep: the shaft driven from 0 to each end of [x_min, x_max] at a held liquid pressure.
struct StrokeSweepOptions {
  double x_min = -1, x_max = 6;  // mm, the stroke; 0 must lie in [x_min, x_max]
  double step = 0.25;            // mm between stations
  double pressure = 0;           // MPa, liquid pressure held during the stroke
  // Force control: x_min, x_max and step are shaft forces (N) instead, and the displacement follows; the
  // reference state is then F = 0 at the given pressure (where the liquid has pushed the shaft).
  bool force_control = false;
};

// The pressure-only load case: the shaft is moved to hold_x (at zero pressure) and held there while the
// liquid pressure ramps from 0 to p_max; the stations are every p_step. dF/dp and -dV/dp over the ramp give
// the effective area and the volume compliance directly, without stroking.
struct PressureRampOptions {
  double hold_x_mm = 0;   // mm, where the shaft is held
  double p_max = 0.02;    // MPa, > 0 (or < 0 for suction)
  double p_step = 0.005;  // MPa between stations, > 0
};

struct SweepRow {
  double p_MPa = 0;  // liquid pressure at the station
  double x_mm = 0, F_N = 0;
  double V_mm3 = 0;  // liquid volume displaced by the diaphragm (shaft pushing into the liquid: > 0)
  // The energy stored in the rubber (fem::AxisymmetricSolid::stored_energy), N mm = mJ: dW = F dx - p dV on
  // an equilibrium path, what the amplifier's energy balance checks (calib/amplifier.hpp). NaN: not known.
  double stored_energy_mJ = std::numeric_limits<double>::quiet_NaN();
  double max_von_mises_MPa = 0, max_principal_MPa = 0;
  double max_r_mm = 0, max_z_mm = 0;  // reference position of the von Mises maximum
  bool max_at_singular_corner = false;
  double max_von_mises_excl_MPa = 0;  // maximum farther than exclusion_radius from every singular corner
  double excl_r_mm = 0, excl_z_mm = 0;
  // The largest von Mises stress averaged over a patch of radius wall_thickness / 4 (reference, the mean over
  // the integration points in it), outside the exclusion radius: at a crease's tip, where the stress is
  // singular and its maximum mesh-dependent, the measure to read (Sec. "Creases" of the docs).
  double max_von_mises_patch_MPa = 0;
  std::vector<double> contact_length_mm;  // per rigid part, reference length of rubber in contact
  double max_penetration_mm = 0;
  int newton_iterations = 0;  // to reach this station from the previous one
  double min_J = 1;
  double min_J_excl = 1;  // the same farther than exclusion_radius from every singular corner
  int snaps_passed = 0;   // snaps between x = 0 (or p = 0 on a ramp) and this station (SweepResult::snaps)
  // Pairs of boundary chords of the deformed section that cross deeper than the solid's tolerance
  // (mesh/surface_crossings.hpp, fem::AxisymmetricSolid::self_penetration_tolerance): > 0 where the surface
  // passes through itself (only without self-contact: a step ending so is rejected).
  int surface_crossings = 0;
  double crossing_r_mm = 0, crossing_z_mm = 0;  // deformed position of the first crossing
  // Self-contact (fem/self_contact.hpp): the length of the interface in contact (reference, each face once),
  // the deepest penetration, it over the local wall thickness, and where it is (deformed r, z).
  double self_contact_length_mm = 0, self_penetration_mm = 0, self_penetration_rel = 0;
  double self_contact_r_mm = 0, self_contact_z_mm = 0;
  // The most compressed point of the free surfaces (fem/crease.hpp): lambda_n / lambda_t there (the crease
  // criterion's ratio: 2.37 creases, 3.38 Biot), its meridional and hoop stretches, its reference (r, z), the
  // reference surface's curvature there (< 0 concave), and the tag of its edge; the smallest hoop stretch of
  // those surfaces.
  double crease_ratio = 1, crease_lambda_t = 1, crease_lambda_theta = 1;
  double crease_r_mm = 0, crease_z_mm = 0, crease_curvature = 0;
  std::string crease_tag;
  double min_hoop_stretch = 1, min_hoop_r_mm = 0;  // and its reference radius
  // The tangent's negative eigenvalues beyond the pressure block's at the station (-1: unknown, an LU or no
  // inertia read): > 0 is an unstable equilibrium (plain stepping past a bifurcation).
  int unstable_modes = -1;
};

// Where a sweep branch ended before its end because it met a crease: past the onset of creasing
// (SweepRow::crease_ratio >= fem::kCreaseStretchRatio at its last converged state), where the smooth states
// are metastable and the mesh creases at its own scale, a step that fails ends the branch. A finding, not a
// failure: the stations up to there are the branch's result.
struct BranchStop {
  std::string phase;       // "stroke +", "stroke -"
  double at = 0;           // the last converged shaft stroke (mm) or force (N)
  double target = 0;       // where the branch was going
  double crease_ratio = 0; // at the last converged state
  std::string why;         // the failed step's reason
};

// A snap-through passed on the way (fem/load_stepping.hpp, stable_path): the stable branch ended in a fold
// between x_before and x (or p_before and p on a ramp) and the diaphragm jumped to the next stable state.
struct SweepSnap {
  double p_before_MPa = 0, p_MPa = 0;
  double x_before_mm = 0, x_mm = 0;  // shaft stroke on the ended branch and after the snap
  double F_before_N = 0, F_after_N = 0;
  double V_before_mm3 = 0, V_after_mm3 = 0;
  double energy_released_mJ = 0;    // Pi(before) - Pi(after) at the snap's load (N mm = mJ)
  double energy_dissipated_mJ = 0;  // by the relaxation's damping (0 for the energy descent, which has none)
  double final_damping = 0;         // in the solve of the state after the snap: 0
  int pseudo_steps = 0, newton_iterations = 0;  // pseudo-steps of the flow, or steps of the descent
  std::string relaxation_method;                // fem::RelaxationSummary::method: "descent" or "flow (...)"
};

// Why a solve stopped short, and where: one type from a sweep up to the characterisation.
struct Failure {
  std::string diaphragm;
  std::string phase;        // "install", "pressurise", "stroke +", "stroke -", "move to hold", "pressure ramp",
                            // "stroke limit" (a force drove the shaft beyond the geometry), "fit"
  double pressure_MPa = 0;  // the liquid pressure of the failing sweep (a ramp's p_max)
  double target = 0;        // that branch's end: mm (displacement), N (force control) or MPa (ramp)
  double t_reached = 0;     // load factor reached on the branch, in [0, 1)
  int steps = 0;            // load steps converged on the branch
  std::string message;      // the whole story: where, the last attempt's residual history, what to try
};

// What a sweep cost and how its solves went. brief(): the line of it the timing note prints.
struct SweepStats {
  int equations = 0, elements = 0, nodes = 0;
  int load_steps = 0, newton_iterations = 0;  // converged; attempted_iterations counts failed attempts too
  int attempted_iterations = 0, failed_attempts = 0;
  // Wall time, CPU time (the sweep's thread and its assembly workers), and the split into assembly (residual
  // and tangent evaluations), factorisation (with the symbolic analyses) and solves; the rest is stress
  // recovery, contact updates, callbacks.
  double seconds = 0, cpu_seconds = 0, assembly_seconds = 0, factorization_seconds = 0, solve_seconds = 0;
  int factorizations = 0, lu_fallbacks = 0;
  int pattern_changes = 0;  // symbolic analyses the self-contact pattern asked for
  // Stability along the path, from the inertia of the LDL^T tangent at each converged step (-1: unknown, an
  // LU): the most negative eigenvalues beyond the one per pressure equation that the mixed system always has.
  // 0 everywhere: every recorded state is a stable equilibrium; > 0: past a limit point or bifurcation.
  int max_unstable_modes = -1;
  // The stable path's search for snaps: relaxations run, attempts rejected for landing on an unstable state
  // or off the path.
  int unstable_rejected = 0, jumps_rejected = 0, relaxations = 0;

  // Adds what another run of the sweep cost (a stalled run it replaced): times, attempts, factorisations.
  void add_cost(const SweepStats& run);
  // One line: the times and their split, the factorisations, the size, steps and iterations, the most unstable
  // modes.
  std::string brief() const;
};

// How a result was stepped: "plain" or "stable path" (fem::LoadSteppingOptions::stable_path). With
// fem::SolverSettings::stable_path_on_stall, a sweep whose plain stepping stalled is run again from the
// mounted state on the stable path: after_stall is then true and plain_stall says where and why (the first
// line of that run's failure, e.g. "rd stroke + (towards x = 6 mm): load step 31 failed at t = 0.973...").
// The rows, snaps and counts are the stable path's; the times, attempted iterations, failed attempts and
// factorisations include the stalled run's (what the sweep cost).
struct SweepStepping {
  std::string path = "plain";
  bool after_stall = false;
  std::string plain_stall;
};

// The contact in the sweep's model.
struct SweepContact {
  std::vector<std::string> part_names;  // the rigid parts, in SweepRow::contact_length_mm's order
  double gap_tolerance_mm = 0;          // the rigid contact's penetration tolerance (0 without contact)
  // Self-contact: on or off, its penetration tolerance and the gate's (fem::AxisymmetricSolid).
  bool self_contact = false;
  double self_gap_tolerance_mm = 0, penetration_tolerance_mm = 0;
};

// One sweep's (or ramp's) result: the stations and what happened on the way, a failure when it stopped short,
// how it was stepped, its contact, what it cost.
struct SweepResult {
  std::string name;
  double pressure = 0;            // MPa: the stroke's liquid pressure, or the ramp's p_max
  std::vector<SweepRow> rows;     // sorted by x (a ramp: by p), the mounted state included
  std::vector<SweepSnap> snaps;   // snaps passed (stable-path following), in the order met
  std::vector<BranchStop> stops;  // branches that ended at a crease (the sweep still completed)
  // The installed state at x = 0 and p = 0 (a natural state other than the mesh's): its stresses, its shaft
  // force (what holds the piston where it was mounted), its crease ratio. Empty for a stress-free mesh.
  std::optional<SweepRow> installed;
  std::optional<Failure> failure;  // set when the sweep did not complete: rows hold the converged stations
  SweepStepping stepping;
  SweepContact contact;
  SweepStats stats;

  bool completed() const { return !failure; }
};

using SweepProgress =
    std::function<void(const std::string& what, int step, double t, double dt, const fem::NewtonSummary&)>;

// What a sweep reports as it runs; every member may be empty.
struct SweepObserver {
  // Every converged load step with the state (for field output); `row` is the recorded station, or null for a
  // step between stations.
  std::function<void(const fem::AxisymmetricSolid&, const fem::Vector&, const SweepRow* row)> on_station;
  SweepProgress on_progress;  // every load-step attempt, and every station reached
  // The sweep starts again from the mounted state (plain stepping stalled and it is re-run on the stable
  // path): the states on_station had so far are void.
  std::function<void()> on_restart;
  // Once when the sweep fails (after any re-run on the stable path), while its solid still exists: the last
  // converged state of the phase that failed, and the result so far (its failure set). For a diagnostic field
  // file: where the sweep stood when it stopped. Never a result.
  std::function<void(const fem::AxisymmetricSolid&, const fem::Vector& last_converged, const SweepResult&)>
      on_failed;
};

// Whether row r of sweep s lies at or beyond the onset of creasing on its side of x = 0: its own or a station
// nearer x = 0 on that side has crease_ratio >= fem::kCreaseStretchRatio. Such states are metastable and,
// once the mesh creases at its own scale, mesh-dependent: kept out of fits' verdicts.
bool beyond_crease_onset(const SweepResult& s, const SweepRow& r);

SweepResult sweep_stroke(const DiaphragmSetup& setup, const StrokeSweepOptions& options,
                         const SweepObserver& observer = {});

// The pressure-only load case. rows are ordered by pressure (p = 0 first); `pressure` holds p_max.
// Throws InputError ("hold_x", "p_max", "p_step") for options that cannot give a ramp.
SweepResult ramp_pressure(const DiaphragmSetup& setup, const PressureRampOptions& options,
                          const SweepObserver& observer = {});

// The model a sweep solves: clamp edges fixed, the shaft bonded to `shaft` edges, frictionless contact of
// `contact` edges with every rigid part, liquid pressure on `wetted` edges.
// shaft_value is the displacement (mm), or with force_control the axial force (N).
fem::Model diaphragm_model(const DiaphragmSetup& setup, double shaft_value, double pressure,
                           bool force_control = false);

// Reference points where a bonded (`shaft`) or clamped (`clamp`) boundary ends next to another boundary.
std::vector<Eigen::Vector2d> singular_corners(const mesh::Mesh& mesh);

}  // namespace diaphragm::calib
