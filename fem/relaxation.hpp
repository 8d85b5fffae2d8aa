#pragma once
// Viscous (pseudo-dynamic) relaxation to a stable equilibrium at a fixed load: the way out of a fold of the
// equilibrium path, where the stable branch a load-stepped solve follows ends and the structure must snap.
//
// Implicit (backward Euler) steps of the gradient flow  c M du/dt = -R(u)  (viscous damping, no mass; for a
// conservative R = dPi/du it is the steepest descent of the energy Pi in the metric M): each pseudo-step
// solves
//     R(u_k) + eta_k M (u_k - u_{k-1}) = 0,        eta_k = c / dt_k,
// by Newton (with the inertia correction, NewtonOptions::stabilize), and the damping eta is driven to zero
// as the flow settles (dt grows geometrically after easy steps). Once the damping force eta M du is small
// (or, earlier, whenever the flow decelerates and a short plain Newton converges from the current state)
// the damping is dropped altogether and plain Newton solves R(u) = 0: the end state is an exact equilibrium
// to the usual tolerance, with no damping left in it (the final damping is 0, reported). M is the
// diagonal of |K| over the non-multiplier equations at the start (0 on multiplier equations, e.g. a mixed
// pressure, whose equations stay constraints); any positive definite M gives the same end points of the
// flow's steps in the limit, it only sets the path.
//
// Energy (the minimising-movement property of backward Euler on a gradient flow, e.g. Ambrosio, Gigli &
// Savare 2008, Ch. 2): the damping dissipates
// D = sum_k eta_k du_k^T M du_k, and the energy released, Pi(u_start) - Pi(u_end) = -int R . du along the
// relaxation path (composite Simpson on each pseudo-step; path-independent for a conservative R), is
// reported beside it. When each pseudo-step's solution minimises Pi(u) + eta/2 |u - u_{k-1}|_M^2,
// Pi(u_{k-1}) - Pi(u_k) >= (1/2) eta_k du_k^T M du_k, so D/2 is a lower bound of the release,
// and |D - released| measures how far the pseudo-steps are from the continuous flow (they agree as dt -> 0); it is
// reported as `energy_error`.
//
// Where the operator has a potential (NonlinearOperator::potential_energy) the relaxation first descends
// that energy directly instead (RelaxationMethod::descent): Newton with a Hessian modification (Nocedal &
// Wright 2006, Sec. 3.4), one linear solve per step, (K + mu M) d = -R with mu the smallest shift of a
// ladder (lowered x0.25 after a full step, raised x2 after a shortened one and x10 after a failed search)
// for which K + mu M has the inertia of a stable state, and a backtracking (Armijo) search on the energy.
// A mixed operator's potential is a saddle in its multipliers (the pressure of a u-p element), so there the
// merit is the reduced potential Pi_r(u) = max_p Pi(u, p): each trial's multipliers are re-solved from their
// own equations (one solve with -K_pp, factorised once; exact for the quadratic volumetric law, whose
// multiplier equations are linear in p). With the stable inertia the Schur complement of K + mu M is
// positive definite, so d is a descent direction of Pi_r, and the end state is a local minimum: a stable
// equilibrium, checked by the closing Newton solve's inertia. (A large shift of a mixed system scales its
// pressure pivots down until the LDL^T hands over to the LU, whose inertia is unknown: that direction is
// used too, kept only if it descends. Near the minimum, where the decrease left is below the energy's
// round-off, the closing Newton solve takes over.) Each pseudo-step of the flow solves a
// nonlinear problem (4-8 Newton iterations); a descent step is one iteration, so crossing the same fold
// costs several times fewer factorisations (README, "How the solver works"). Should the descent fail (no
// potential, a singular multiplier block as for the incompressible law, or no convergence) the flow runs
// from the start. The descent dissipates nothing: energy_dissipated is 0 and the release is exact.
// Knows nothing of finite elements.
#include "fem/newton.hpp"

#include <functional>
#include <string>

namespace diaphragm::fem {

enum class RelaxationMethod {
  descent,  // energy descent where the operator has a potential, else the damped flow
  flow,     // the damped flow always
};

struct RelaxationOptions {
  RelaxationMethod method = RelaxationMethod::descent;
  double initial_damping = 1.0;    // eta_0, relative to M = |diag K|
  double damping_decrease = 0.5;   // eta *= this after a pseudo-step converging in <= 4 iterations
  double damping_increase = 3.0;   // eta *= this after a failed pseudo-step
  double max_damping = 1e8;        // a pseudo-step failing at this damping ends the relaxation
  // The damping is dropped (plain Newton on R = 0 from the current state) once the damping force
  // |eta M du| falls below switch_rtol * max(|R(u_start)|, residual scale), or eta below min_damping.
  double switch_rtol = 1e-3;
  double min_damping = 1e-9;
  int max_steps = 1000;             // pseudo-steps (the 1.0 mm RD wall at 0.05 MPa needs more than 200 at a fold)
  int pseudo_step_iterations = 8;   // Newton iterations per pseudo-step before it counts as failed
  // While the flow decelerates (the damping force falling over two pseudo-steps), plain Newton is tried from
  // the current state with this iteration limit, at most every third pseudo-step.
  int probe_iterations = 8;
  int simpson_segments = 2;         // per pseudo-step for the energy integral (even; 2: one Simpson panel)
  // The descent has stagnated when, over the last stagnation_window accepted steps, the energy released is
  // below stagnation_rtol times all it released so far and |R| never fell below half its value at the
  // window's start: the state is pinned (at an element about to invert, or on an energy with no minimum,
  // such as a membrane inflated past its limit pressure: an annulus at 3 MPa released 9033 N mm in 450
  // steps, then 0.65 in the next 50 at a constant |R| of 13.7). It then fails and the flow is not tried
  // either: what pins the descent's states pins the flow's. A crease's crawl releases far more, or lowers |R|
  // (the 0.4 mm RD wall at level 3: 0.087 of 135.7 N mm in 50 steps, 6e-4, while |R| fell to 9e-3, on its
  // way to a stable state; with the energy test alone at 1e-3 that relaxation was stopped).
  int stagnation_window = 50;
  double stagnation_rtol = 1e-4;
  // Called every progress_every descent steps or pseudo-steps with a one-line report (a long relaxation
  // shows it is alive); empty: no reports.
  std::function<void(const std::string&)> on_progress;
  int progress_every = 25;
  void validate() const;            // throws std::invalid_argument naming the field
};

struct RelaxationSummary {
  bool converged = false;  // R(u) = 0 to the Newton tolerances with no damping
  std::string reason;
  std::string method = "flow";   // "descent" or "flow" (and why the descent was not used, if it failed)
  int pseudo_steps = 0;          // converged damped steps (descent: accepted steps)
  int failed_pseudo_steps = 0;   // damped steps that failed (damping raised; descent: searches that failed)
  int iterations = 0;            // Newton iterations, all damped and undamped solves
  double energy_dissipated = 0;  // D = sum eta du^T M du, operator units (N mm = mJ for N, mm)
  double energy_released = 0;    // Pi(start) - Pi(end) = -int R . du along the path
  double energy_error = 0;       // |D - released|
  double final_damping = -1;     // the damping in the solve that produced the end state: 0 when converged
  double final_residual = 0;     // |R(u_end)| (operator's norm), undamped
  int unstable_modes = -1;       // of the end state's tangent beyond the multiplier block (-1: unknown)
  double distance = 0;           // increment_norm(u_end - u_start)
  double assembly_seconds = 0;   // wall time in the inner Newton solves' operator evaluations
  bool stagnated = false;        // the descent stopped releasing energy (RelaxationOptions::stagnation_window)
  std::string brief() const;
};

// Relax x (updated in place: on success the stable equilibrium reached; on failure the last pseudo-step's
// state) at the operator's current load. newton: the options of every inner solve (stabilize is forced on).
RelaxationSummary relax_to_equilibrium(NonlinearOperator& op, LinearSolver& solver, Vector& x,
                                       const NewtonOptions& newton, const RelaxationOptions& options = {});

// Negative eigenvalues of the tangent beyond the multiplier block's, from the solver's last factorisation
// (-1 if the solver does not report inertia).
int unstable_modes(const NonlinearOperator& op, const LinearSolver& solver);

}  // namespace diaphragm::fem
