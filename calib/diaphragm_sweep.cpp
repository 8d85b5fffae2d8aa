#include "calib/diaphragm_sweep.hpp"

#include "fem/crease.hpp"
#include "mesh/surface_crossings.hpp"

#include "common/error.hpp"
#include "common/format.hpp"

#include <time.h>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <map>
#include <optional>
#include <set>
#include <utility>

namespace diaphragm::calib {

fem::Model diaphragm_model(const DiaphragmSetup& setup, double shaft_value, double pressure, bool force_control) {
  fem::Model m;
  m.mesh = setup.mesh;
  m.material = setup.material;
  m.element = setup.solver.element;
  const auto& mesh = *setup.mesh;
  if (mesh.tag_index("clamp") >= 0 && mesh.tag_index("clamp") < 32) {
    bool any = false;
    for (const auto& e : mesh.edges) any = any || mesh.edge_has(e, mesh.tag_index("clamp"));
    if (!any) throw InputError("clamp", "no edge of '" + setup.name + "' is tagged clamp: nothing holds it");
  }
  m.displacements = {{"clamp", fem::kR, 0.0}, {"clamp", fem::kZ, 0.0}};
  bool shaft = false;
  if (mesh.tag_index("shaft") >= 0)
    for (const auto& e : mesh.edges) shaft = shaft || mesh.edge_has(e, mesh.tag_index("shaft"));
  if (!shaft) throw InputError("shaft", "no edge of '" + setup.name + "' is tagged shaft: nothing drives it");
  m.shaft = fem::RigidShaft{"shaft", force_control, shaft_value};
  bool contact = false;
  if (mesh.tag_index("contact") >= 0)
    for (const auto& e : mesh.edges) contact = contact || mesh.edge_has(e, mesh.tag_index("contact"));
  if (contact)
    for (const auto& part : setup.rigid) m.contacts.push_back({"contact", part});
  m.contact = setup.contact;
  m.liquid = fem::LiquidPressure{"wetted", pressure};
  m.natural_state = setup.natural_state;
  return m;
}

std::vector<Eigen::Vector2d> singular_corners(const mesh::Mesh& mesh) {
  std::vector<Eigen::Vector2d> out;
  for (const char* name : {"shaft", "clamp"}) {
    const int tag = mesh.tag_index(name);
    if (tag < 0) continue;
    std::map<int, std::pair<bool, bool>> seen;  // node -> (touches a tagged edge, touches another edge)
    for (const auto& e : mesh.edges)
      for (int k = 0; k < 2; ++k) {
        auto& s = seen[e.nodes[k]];
        (mesh.edge_has(e, tag) ? s.first : s.second) = true;
      }
    const int axis = mesh.tag_index("axis");
    for (const auto& [node, s] : seen)
      if (s.first && s.second) {
        // Where the bond meets the axis there is no corner singularity (symmetry, not an edge).
        bool on_axis_only = false;
        if (axis >= 0 && std::abs(mesh.nodes[node].x()) < 1e-12) on_axis_only = true;
        if (!on_axis_only) out.push_back(mesh.nodes[node]);
      }
  }
  return out;
}

namespace {

// The largest mean of v over the points within `radius` of each point that `use` marks (a bucket grid of
// that cell size; the points are reference positions).
double max_patch_mean(const std::vector<Eigen::Vector2d>& X, const std::vector<double>& v, const std::vector<char>& use,
                      double radius) {
  if (!(radius > 0) || X.empty()) return 0;
  std::map<std::pair<long, long>, std::vector<int>> grid;
  auto cell = [&](const Eigen::Vector2d& p) {
    return std::pair<long, long>{std::lround(std::floor(p.x() / radius)), std::lround(std::floor(p.y() / radius))};
  };
  for (std::size_t i = 0; i < X.size(); ++i) grid[cell(X[i])].push_back(static_cast<int>(i));
  double best = 0;
  for (std::size_t i = 0; i < X.size(); ++i) {
    if (!use[i]) continue;
    const auto [cx, cy] = cell(X[i]);
    double sum = 0;
    int n = 0;
    for (long dx = -1; dx <= 1; ++dx)
      for (long dy = -1; dy <= 1; ++dy) {
        auto it = grid.find({cx + dx, cy + dy});
        if (it == grid.end()) continue;
        for (int j : it->second)
          if ((X[j] - X[i]).squaredNorm() <= radius * radius) sum += v[j], ++n;
      }
    if (n > 0) best = std::max(best, sum / n);
  }
  return best;
}

SweepRow measure(fem::AxisymmetricSolid& solid, const fem::Vector& x, const std::vector<Eigen::Vector2d>& corners,
                 double r_excl, int iterations, double pressure, double patch_radius) {
  SweepRow row;
  row.p_MPa = pressure;
  row.x_mm = solid.shaft_displacement(x);
  row.F_N = solid.shaft_force(x);
  row.V_mm3 = -solid.liquid_volume_change(x);
  if (const auto w = solid.stored_energy(x)) row.stored_energy_mJ = *w;
  const auto qs = solid.quadrature_stresses(x);
  const auto qx = solid.quadrature_points();
  double best = -1, best_excl = -1, best_p = -1e300;
  row.min_J = 1e300;
  std::vector<double> vms(qs.size());
  std::vector<char> outside(qs.size(), 0);
  for (std::size_t i = 0; i < qs.size(); ++i) {
    double dmin = 1e300;
    for (const auto& c : corners) dmin = std::min(dmin, (qx[i] - c).norm());
    const double vm = qs[i].von_mises;
    vms[i] = vm;
    outside[i] = dmin > r_excl;
    if (vm > best) {
      best = vm;
      row.max_r_mm = qx[i].x(), row.max_z_mm = qx[i].y();
      row.max_at_singular_corner = dmin <= r_excl;
    }
    if (dmin > r_excl && vm > best_excl) {
      best_excl = vm;
      row.excl_r_mm = qx[i].x(), row.excl_z_mm = qx[i].y();
    }
    best_p = std::max(best_p, qs[i].max_principal);
    row.min_J = std::min(row.min_J, qs[i].J);
    if (dmin > r_excl) row.min_J_excl = std::min(row.min_J_excl, qs[i].J);
  }
  row.max_von_mises_MPa = best;
  row.max_von_mises_excl_MPa = std::max(best_excl, 0.0);
  row.max_von_mises_patch_MPa = max_patch_mean(qx, vms, outside, patch_radius);
  row.max_principal_MPa = best_p;
  const auto cs = solid.contact_state(x);
  row.contact_length_mm = cs.part_length;
  row.max_penetration_mm = cs.max_penetration;
  row.newton_iterations = iterations;
  const mesh::SurfaceCrossings sc =
      mesh::surface_crossings(solid.mesh(), solid.deformed_nodes(x), solid.self_penetration_tolerance());
  row.surface_crossings = sc.count;
  if (sc.first) row.crossing_r_mm = sc.first->x(), row.crossing_z_mm = sc.first->y();
  const fem::SelfContactState self = solid.self_contact_state(x);
  row.self_contact_length_mm = self.length_mm;
  row.self_penetration_mm = self.max_penetration_mm;
  row.self_penetration_rel = self.max_penetration_rel;
  row.self_contact_r_mm = self.where.x(), row.self_contact_z_mm = self.where.y();
  const fem::SurfaceCompression sc2 = fem::surface_compression(solid, x, corners, r_excl);
  if (sc2.found) {
    row.crease_ratio = sc2.ratio, row.crease_lambda_t = sc2.lambda_t, row.crease_lambda_theta = sc2.lambda_theta;
    row.crease_r_mm = sc2.X.x(), row.crease_z_mm = sc2.X.y(), row.crease_curvature = sc2.curvature;
    const auto& m = solid.mesh();
    for (std::size_t k = 0; k < m.tag_names.size(); ++k)
      if (m.edge_has(m.edges[sc2.edge], static_cast<int>(k))) row.crease_tag += (row.crease_tag.empty() ? "" : "+") + m.tag_names[k];
  }
  row.min_hoop_stretch = sc2.min_lambda_theta, row.min_hoop_r_mm = sc2.min_hoop_X.x();
  return row;
}

}  // namespace

namespace {
// Counts and times of a load-stepping run and of the linear solver it used, added to the sweep's.
void account(SweepResult& res, const fem::LoadSteppingSummary& sum) {
  SweepStats& st = res.stats;
  st.unstable_rejected += sum.unstable_rejected;
  st.jumps_rejected += sum.jumps_rejected;
  st.relaxations += sum.relaxations;
  st.load_steps += static_cast<int>(sum.steps.size());
  st.newton_iterations += sum.total_iterations();
  st.attempted_iterations += sum.attempted_iterations;
  st.failed_attempts += sum.failed_attempts;
  st.assembly_seconds += sum.assembly_seconds;
}
void account(SweepResult& res, const fem::LinearSolver& ls) {
  SweepStats& st = res.stats;
  st.factorization_seconds += ls.stats().factorize_seconds + ls.stats().analyze_seconds;
  st.solve_seconds += ls.stats().solve_seconds;
  st.factorizations += ls.stats().factorizations;
  st.lu_fallbacks += ls.stats().fallbacks;
}
// The model's size and its contact tolerance into the result.
void note_model(SweepResult& res, const DiaphragmSetup& setup, const fem::AxisymmetricSolid& solid) {
  res.stats.equations = static_cast<int>(solid.size());
  res.stats.elements = static_cast<int>(setup.mesh->element_count());
  res.stats.nodes = static_cast<int>(setup.mesh->nodes.size());
  res.contact.gap_tolerance_mm = solid.gap_tolerance();
}
// The sweep's failure on branch `phase` towards `target`, as far as the stepping got (sum).
void fail(SweepResult& res, const std::string& phase, double target, const fem::LoadSteppingSummary& sum,
          std::string message) {
  res.failure = Failure{res.name, phase, res.pressure, target, sum.t_reached, static_cast<int>(sum.steps.size()),
                        std::move(message)};
}
// The tangent's negative eigenvalues beyond the pressure block's (linear_solver.hpp, Inertia).
// Returns them (-1: unknown).
int note_stability(SweepResult& res, const fem::AxisymmetricSolid& solid, const fem::LinearSolver& ls) {
  const fem::Inertia in = ls.inertia();
  if (!in.known()) return -1;
  int n_pressure = 0;
  for (bool p : solid.pressure_equations()) n_pressure += p;
  res.stats.max_unstable_modes = std::max(res.stats.max_unstable_modes, in.negative - n_pressure);
  return in.negative - n_pressure;
}
// Past the onset of creasing a failed step ends the branch (BranchStop): asked with the last converged state.
bool past_crease_onset(const fem::AxisymmetricSolid& solid, const fem::Vector& x,
                       const std::vector<Eigen::Vector2d>& corners, double radius) {
  const fem::SurfaceCompression c = fem::surface_compression(solid, x, corners, radius);
  return c.found && c.ratio >= fem::kCreaseStretchRatio;
}
// The solid's self-contact settings into the result.
void note_self_contact(SweepResult& res, const fem::AxisymmetricSolid& solid) {
  res.contact.self_contact = solid.has_self_contact();
  res.contact.self_gap_tolerance_mm = solid.self_gap_tolerance();
  res.contact.penetration_tolerance_mm = solid.self_penetration_tolerance();
}
// The snap that led to step `r` (solid at the step's load, x after the snap); p_at(t): the liquid pressure
// at load parameter t of this run.
template <class PressureAt>
SweepSnap record_snap(fem::AxisymmetricSolid& solid, const fem::StepRecord& r, const fem::Vector& x,
                      const PressureAt& p_at) {
  SweepSnap s;
  const auto& rs = r.snap.relaxation;
  solid.set_parameter(r.snap.t_before);
  s.x_before_mm = solid.shaft_displacement(r.snap.x_before);
  s.F_before_N = solid.shaft_force(r.snap.x_before);
  s.V_before_mm3 = -solid.liquid_volume_change(r.snap.x_before);
  s.p_before_MPa = p_at(r.snap.t_before);
  solid.set_parameter(r.t);
  s.x_mm = solid.shaft_displacement(x);
  s.F_after_N = solid.shaft_force(x);
  s.V_after_mm3 = -solid.liquid_volume_change(x);
  s.p_MPa = p_at(r.t);
  s.energy_released_mJ = rs.energy_released;
  s.energy_dissipated_mJ = rs.energy_dissipated;
  s.final_damping = rs.final_damping;
  s.pseudo_steps = rs.pseudo_steps;
  s.newton_iterations = rs.iterations;
  s.relaxation_method = rs.method;
  return s;
}
// The installation (a natural state other than the mesh's): the prestrain stepped on with the shaft held at
// x = 0 and no liquid pressure; then left on for what follows. The installed state goes into res.installed.
// False on a failure (res.failure says it). No predictor: dR/dt of a prestrain is not assembled.
bool install(fem::AxisymmetricSolid& solid, fem::LinearSolver& ls, fem::Vector& x, const DiaphragmSetup& setup,
             const std::vector<Eigen::Vector2d>& corners, SweepResult& res, const fem::AttemptCallback& on_attempt) {
  if (!solid.has_natural_state()) return true;
  solid.set_shaft_scale(0.0);
  solid.set_liquid_scale(0.0);
  solid.set_prestrain_scale(-1);
  solid.set_parameter(0.0);
  fem::LoadSteppingOptions st = setup.solver.stepping;
  st.predictor = false;
  st.stations.clear();
  st.stop_on_failure = [&](const fem::Vector& xs) { return past_crease_onset(solid, xs, corners, setup.exclusion_radius); };
  auto sum = fem::step_load(solid, ls, x, setup.solver.newton, st, {}, on_attempt);
  account(res, sum);
  if (sum.stopped) {
    // Creased before it was on: a finding about the design, but nothing to stroke from.
    const fem::SurfaceCompression c = fem::surface_compression(solid, x, corners, setup.exclusion_radius);
    fail(res, "install", 1, sum,
         setup.name + ": the moulded part creases on installation: at " + num(100 * sum.t_reached, 3) +
             " % of its natural state stepped on, lambda_n / lambda_t = " + num(c.ratio, 3) + " >= " +
             num(fem::kCreaseStretchRatio, 3) + " at (r, z) = (" + num(c.X.x(), 3) + ", " + num(c.X.y(), 3) +
             ") mm (meridional stretch " + num(c.lambda_t, 3) + ", hoop " + num(c.lambda_theta, 3) +
             " from the moulded shape); try a thinner wall, a wider gap, a moulded diameter nearer the walls, or "
             "natural_state = \"mounted\"");
    return false;
  }
  solid.set_prestrain_scale(1.0);
  if (!sum.completed) {
    fail(res, "install", 1, sum,
         setup.name + ": installing the moulded part (its natural state stepped on at x = 0): " + sum.failure);
    return false;
  }
  solid.set_parameter(0.0);
  res.installed = measure(solid, x, corners, setup.exclusion_radius, sum.total_iterations(), 0.0,
                          0.25 * setup.wall_thickness_mm);
  return true;
}
// CPU time of the calling thread (sweeps run concurrently: the process's would count the others'); the
// assembly workers' time is added per solid (AxisymmetricSolid::worker_cpu_seconds).
double cpu_now() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}
}  // namespace

namespace {
// One stroke sweep in its phases: mount (install the natural state, pressurise at x = 0, the station there),
// then stroke each way from that state, recording the stations; each branch a solid of its own.
class StrokeSweep {
 public:
  StrokeSweep(const DiaphragmSetup& setup, const StrokeSweepOptions& o, const SweepObserver& obs)
      : setup_(setup), o_(o), obs_(obs), t0_(std::chrono::steady_clock::now()), c0_(cpu_now()),
        corners_(singular_corners(*setup.mesh)) {
    res_.name = setup.name;
    res_.pressure = o.pressure;
    for (const auto& p : setup.rigid) res_.contact.part_names.push_back(p.name);
    // The liquid's pressure is conservative (p dV on the closed volume): the mixed system stays symmetric.
    ls_name_ = setup.solver.linear_solver == "auto"
                   ? fem::auto_linear_solver(diaphragm_model(setup, 1.0, o.pressure, o.force_control))
                   : setup.solver.linear_solver;
  }

  SweepResult run() {
    for (double x_end : {o_.x_max, o_.x_min}) {
      if (x_end == 0 && have_zero_) continue;
      fem::AxisymmetricSolid solid(diaphragm_model(setup_, x_end == 0 ? 1.0 : x_end, o_.pressure, o_.force_control));
      solid.set_threads(setup_.solver.threads);
      auto ls = fem::make_linear_solver(ls_name_);
      note_model(res_, setup_, solid);
      if (have_zero_) solid.set_prestrain_scale(1.0);  // x0 is installed
      if (!have_zero_ && !mount(solid, *ls)) return finished_early();
      if (x_end == 0) {
        workers_cpu_ += solid.worker_cpu_seconds();
        continue;
      }
      if (!stroke(solid, *ls, x_end)) break;
    }
    std::sort(res_.rows.begin(), res_.rows.end(), [](const SweepRow& a, const SweepRow& b) { return a.x_mm < b.x_mm; });
    res_.stats.seconds = seconds();
    res_.stats.cpu_seconds = cpu_now() - c0_ + workers_cpu_;
    return res_;
  }

 private:
  double seconds() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count(); }
  SweepResult finished_early() {
    res_.stats.seconds = seconds();
    return res_;
  }
  fem::AttemptCallback attempt(const std::string& what) const {
    return [this, what](int step, double t, double dt, const fem::NewtonSummary& s) {
      if (obs_.on_progress) obs_.on_progress(what, step, t, dt, s);
    };
  }

  // The natural state installed, the liquid's pressure applied with the shaft held at 0 (force control: with
  // no force on it), and the station at x = 0; false on a failure (res_ says it).
  bool mount(fem::AxisymmetricSolid& solid, fem::LinearSolver& ls) {
    x0_ = fem::Vector::Zero(solid.size());
    if (!install(solid, ls, x0_, setup_, corners_, res_, attempt(setup_.name + " install"))) {
      account(res_, ls);
      res_.stats.seconds = seconds();
      if (obs_.on_failed) obs_.on_failed(solid, x0_, res_);
      return false;
    }
    if (o_.pressure != 0) {
      solid.set_shaft_scale(0.0);
      auto sum = fem::step_load(solid, ls, x0_, setup_.solver.newton, setup_.solver.stepping, {},
                                attempt(setup_.name + " pressure"));
      account(res_, sum);
      if (!sum.completed) {
        account(res_, ls);
        fail(res_, "pressurise", o_.pressure, sum,
             setup_.name + ": pressurising to p = " + num(o_.pressure) + " MPa at x = 0: " + sum.failure);
        res_.stats.seconds = seconds();
        if (obs_.on_failed) obs_.on_failed(solid, x0_, res_);
        return false;
      }
    }
    solid.set_shaft_scale(0.0);
    solid.set_liquid_scale(1.0);
    solid.set_parameter(0.0);
    res_.rows.push_back(measure(solid, x0_, corners_, setup_.exclusion_radius, 0, o_.pressure, 0.25 * setup_.wall_thickness_mm));
    if (obs_.on_station) obs_.on_station(solid, x0_, &res_.rows.back());
    have_zero_ = true;
    return true;
  }

  // The stepping towards x_end: a station every o.step, steps no longer than the station spacing (the curve
  // is sampled where asked), and a failure past the crease onset ends the branch.
  fem::LoadSteppingOptions stepping_towards(const fem::AxisymmetricSolid& solid, double x_end) const {
    fem::LoadSteppingOptions st = setup_.solver.stepping;
    const int n = std::max(1, static_cast<int>(std::ceil(std::abs(x_end) / o_.step - 1e-9)));
    st.stations.clear();
    for (int k = 1; k <= n; ++k) st.stations.push_back(std::min(1.0, k * o_.step / std::abs(x_end)));
    st.max_step = std::min(st.max_step, o_.step / std::abs(x_end));
    st.initial_step = std::min(st.initial_step, st.max_step);
    st.min_step = std::min(st.min_step, st.initial_step);
    st.stop_on_failure = [&solid, this](const fem::Vector& xs) {
      return past_crease_onset(solid, xs, corners_, setup_.exclusion_radius);
    };
    return st;
  }

  // A converged step of the branch: its stability, a snap, and the station it lands on (measured, reported).
  struct Branch {
    std::string name;
    const fem::LoadSteppingOptions* st = nullptr;
    int its = 0, snaps = 0, modes = -1;
    std::size_t next = 0;
  };
  void on_step(fem::AxisymmetricSolid& solid, const fem::LinearSolver& ls, Branch& b, const fem::StepRecord& r,
               const fem::Vector& xs) {
    b.its += r.iterations;
    b.modes = note_stability(res_, solid, ls);
    if (r.snapped) {
      res_.snaps.push_back(record_snap(solid, r, xs, [&](double) { return o_.pressure; }));
      ++b.snaps;
    }
    const auto& stations = b.st->stations;
    while (b.next < stations.size() && stations[b.next] < r.t - 1e-12) ++b.next;
    if (!(b.next < stations.size() && std::abs(stations[b.next] - r.t) <= 1e-12)) {
      if (obs_.on_station) obs_.on_station(solid, xs, nullptr);
      return;
    }
    SweepRow row = measure(solid, xs, corners_, setup_.exclusion_radius, b.its, o_.pressure, 0.25 * setup_.wall_thickness_mm);
    row.snaps_passed = b.snaps;
    row.unstable_modes = r.unstable_modes >= 0 ? r.unstable_modes : b.modes;
    res_.rows.push_back(row);
    if (obs_.on_progress) {
      // A station reached: what a person follows (fem::NewtonSummary::progress_only carries the line).
      fem::NewtonSummary note;
      note.progress_only = true;
      note.converged = true;
      note.reason = format("station %zu of %zu: x = %.4g mm, F = %.4g N", b.next + 1, stations.size(), row.x_mm, row.F_N);
      obs_.on_progress(b.name + format(" at %g MPa", o_.pressure) + " station", static_cast<int>(b.next + 1), r.t, 0,
                       note);
    }
    if (obs_.on_station) obs_.on_station(solid, xs, &res_.rows.back());
    b.its = 0;
    ++b.next;
  }

  // The branch from the mounted state to x_end; false when it failed (res_ says it).
  bool stroke(fem::AxisymmetricSolid& solid, fem::LinearSolver& ls, double x_end) {
    Branch b;
    b.name = setup_.name + (x_end >= 0 ? " stroke +" : " stroke -");
    solid.set_shaft_scale(-1);
    solid.set_liquid_scale(1.0);
    solid.set_parameter(0.0);
    const fem::LoadSteppingOptions st = stepping_towards(solid, x_end);
    b.st = &st;
    note_self_contact(res_, solid);
    fem::Vector x = x0_;
    auto sum = fem::step_load(
        solid, ls, x, setup_.solver.newton, st,
        [&](const fem::StepRecord& r, const fem::Vector& xs) {
          on_step(solid, ls, b, r, xs);
          return true;
        },
        attempt(b.name));
    account(res_, sum);
    account(res_, ls);
    workers_cpu_ += solid.worker_cpu_seconds();
    res_.stats.pattern_changes += solid.pattern_changes();
    if (sum.stopped) {
      const fem::SurfaceCompression c = fem::surface_compression(solid, x, corners_, setup_.exclusion_radius);
      res_.stops.push_back({x_end >= 0 ? "stroke +" : "stroke -",
                            o_.force_control ? solid.shaft_force(x) : solid.shaft_displacement(x), x_end, c.ratio,
                            sum.stop_reason});
    }
    if (sum.completed) return true;
    fail(res_, x_end >= 0 ? "stroke +" : "stroke -", x_end, sum,
         b.name + " (towards " + (o_.force_control ? "F = " : "x = ") + num(x_end) +
             (o_.force_control ? " N): " : " mm): ") + sum.failure);
    if (obs_.on_failed) obs_.on_failed(solid, x, res_);
    return false;
  }

  const DiaphragmSetup& setup_;
  const StrokeSweepOptions& o_;
  const SweepObserver& obs_;
  std::chrono::steady_clock::time_point t0_;
  double c0_;
  std::vector<Eigen::Vector2d> corners_;
  std::string ls_name_;
  SweepResult res_;
  fem::Vector x0_;  // pressurised state at x = 0
  bool have_zero_ = false;
  double workers_cpu_ = 0;  // the assembly teams' workers, per branch's solid
};

SweepResult sweep_stroke_once(const DiaphragmSetup& setup, const StrokeSweepOptions& o, const SweepObserver& obs) {
  if (!(o.x_min <= 0))
    throw InputError(o.force_control ? "f_min" : "x_min", "must be <= 0 (the sweep starts from the mounted state)");
  if (!(o.x_max >= 0)) throw InputError(o.force_control ? "f_max" : "x_max", "must be >= 0");
  if (!(o.x_max > o.x_min)) throw InputError(o.force_control ? "f_max" : "x_max", "must be > the minimum");
  if (!(o.step > 0)) throw InputError(o.force_control ? "f_step" : "step", "must be > 0");
  return StrokeSweep(setup, o, obs).run();
}

// One pressure ramp in its phases: mount (install the natural state, move the shaft to hold_x with no
// pressure), then hold it there and ramp the pressure, landing on every station; one solid throughout.
class PressureRamp {
 public:
  PressureRamp(const DiaphragmSetup& setup, const PressureRampOptions& o, const SweepObserver& obs)
      : setup_(setup), o_(o), obs_(obs), t0_(std::chrono::steady_clock::now()), c0_(cpu_now()), res_(named(setup, o)),
        corners_(singular_corners(*setup.mesh)), model_(diaphragm_model(setup, o.hold_x_mm, o.p_max, false)),
        ls_name_(setup.solver.linear_solver == "auto" ? fem::auto_linear_solver(model_) : setup.solver.linear_solver),
        solid_(model_) {
    solid_.set_threads(setup.solver.threads);
    ls_ = fem::make_linear_solver(ls_name_);
    note_model(res_, setup, solid_);
  }

  SweepResult run() {
    x_ = fem::Vector::Zero(solid_.size());
    if (mount()) ramp();
    return finish();
  }

 private:
  // The result's name, pressure and rigid parts' names, before anything is solved.
  static SweepResult named(const DiaphragmSetup& setup, const PressureRampOptions& o) {
    SweepResult res;
    res.name = setup.name;
    res.pressure = o.p_max;
    for (const auto& p : setup.rigid) res.contact.part_names.push_back(p.name);
    return res;
  }
  // A load-step attempt's progress report, named what.
  fem::AttemptCallback attempt(const std::string& what) const {
    return [this, what](int step, double t, double dt, const fem::NewtonSummary& s) {
      if (obs_.on_progress) obs_.on_progress(what, step, t, dt, s);
    };
  }
  // The result as it stands: completed or not, the times, the linear solver's counts.
  SweepResult finish() {
    res_.stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
    res_.stats.cpu_seconds = cpu_now() - c0_ + solid_.worker_cpu_seconds();
    account(res_, *ls_);
    return res_;
  }

  // 0. Install a moulded part; 1. move the shaft to hold_x with no pressure. False on a failure (res_ says it).
  bool mount() {
    if (!install(solid_, *ls_, x_, setup_, corners_, res_, attempt(setup_.name + " install"))) {
      if (obs_.on_failed) obs_.on_failed(solid_, x_, res_);
      return false;
    }
    if (o_.hold_x_mm != 0) {
      solid_.set_liquid_scale(0.0);
      solid_.set_shaft_scale(-1);
      solid_.set_parameter(0.0);
      auto sum = fem::step_load(solid_, *ls_, x_, setup_.solver.newton, setup_.solver.stepping, {},
                                attempt(setup_.name + " move to hold"));
      account(res_, sum);
      if (!sum.completed) {
        fail(res_, "move to hold", o_.hold_x_mm, sum,
             setup_.name + ": moving the shaft to x = " + num(o_.hold_x_mm) + " mm: " + sum.failure);
        if (obs_.on_failed) obs_.on_failed(solid_, x_, res_);
        return false;
      }
    }
    return true;
  }

  // The stepping of the ramp: a station every o.p_step, steps no longer than the station spacing, and a
  // failure past the crease onset ends it.
  fem::LoadSteppingOptions ramp_stepping() const {
    fem::LoadSteppingOptions st = setup_.solver.stepping;
    const double span = std::abs(o_.p_max);
    const int n = std::max(1, static_cast<int>(std::ceil(span / o_.p_step - 1e-9)));
    st.stations.clear();
    for (int k = 1; k <= n; ++k) st.stations.push_back(std::min(1.0, k * o_.p_step / span));
    st.max_step = std::min(st.max_step, o_.p_step / span);
    st.initial_step = std::min(st.initial_step, st.max_step);
    st.min_step = std::min(st.min_step, st.initial_step);
    st.stop_on_failure = [this](const fem::Vector& xs) {
      return past_crease_onset(solid_, xs, corners_, setup_.exclusion_radius);
    };
    return st;
  }

  // A converged step of the ramp: its stability, a snap, and the station it lands on (measured, reported).
  void on_step(const fem::LoadSteppingOptions& st, const fem::StepRecord& r, const fem::Vector& xs) {
    its_ += r.iterations;
    modes_ = note_stability(res_, solid_, *ls_);
    if (r.snapped) {
      res_.snaps.push_back(record_snap(solid_, r, xs, [&](double t) { return t * o_.p_max; }));
      ++snaps_;
    }
    while (next_ < st.stations.size() && st.stations[next_] < r.t - 1e-12) ++next_;
    if (!(next_ < st.stations.size() && std::abs(st.stations[next_] - r.t) <= 1e-12)) {
      if (obs_.on_station) obs_.on_station(solid_, xs, nullptr);
      return;
    }
    res_.rows.push_back(
        measure(solid_, xs, corners_, setup_.exclusion_radius, its_, r.t * o_.p_max, 0.25 * setup_.wall_thickness_mm));
    res_.rows.back().snaps_passed = snaps_;
    if (obs_.on_progress) {
      fem::NewtonSummary note;
      note.progress_only = true;
      note.converged = true;
      note.reason = format("station %zu of %zu: p = %.4g MPa, F = %.4g N", next_ + 1, st.stations.size(),
                           r.t * o_.p_max, res_.rows.back().F_N);
      obs_.on_progress(setup_.name + " pressure ramp station", static_cast<int>(next_ + 1), r.t, 0, note);
    }
    res_.rows.back().unstable_modes = r.unstable_modes >= 0 ? r.unstable_modes : modes_;
    if (obs_.on_station) obs_.on_station(solid_, xs, &res_.rows.back());
    its_ = 0;
    ++next_;
  }

  // 2. Hold the shaft and ramp the pressure from the station at p = 0; a failure recorded in res_.
  void ramp() {
    solid_.set_shaft_scale(1.0);
    solid_.set_liquid_scale(0.0);
    solid_.set_parameter(0.0);
    res_.rows.push_back(
        measure(solid_, x_, corners_, setup_.exclusion_radius, 0, 0.0, 0.25 * setup_.wall_thickness_mm));
    if (obs_.on_station) obs_.on_station(solid_, x_, &res_.rows.back());
    solid_.set_liquid_scale(-1);
    const fem::LoadSteppingOptions st = ramp_stepping();
    note_self_contact(res_, solid_);
    auto sum = fem::step_load(
        solid_, *ls_, x_, setup_.solver.newton, st,
        [&](const fem::StepRecord& r, const fem::Vector& xs) {
          on_step(st, r, xs);
          return true;
        },
        attempt(setup_.name + " pressure ramp"));
    account(res_, sum);
    res_.stats.pattern_changes += solid_.pattern_changes();
    if (sum.stopped)
      res_.stops.push_back({"pressure ramp", sum.t_reached * o_.p_max, o_.p_max,
                            fem::surface_compression(solid_, x_, corners_, setup_.exclusion_radius).ratio,
                            sum.stop_reason});
    if (!sum.completed) {
      fail(res_, "pressure ramp", o_.p_max, sum,
           setup_.name + ": pressure ramp at x = " + num(o_.hold_x_mm) + " mm (towards p = " + num(o_.p_max) +
               " MPa): " + sum.failure);
      if (obs_.on_failed) obs_.on_failed(solid_, x_, res_);
    }
  }

  const DiaphragmSetup& setup_;
  const PressureRampOptions& o_;
  const SweepObserver& obs_;
  std::chrono::steady_clock::time_point t0_;
  double c0_;
  SweepResult res_;
  std::vector<Eigen::Vector2d> corners_;
  const fem::Model model_;
  std::string ls_name_;
  fem::AxisymmetricSolid solid_;
  std::unique_ptr<fem::LinearSolver> ls_;
  fem::Vector x_;
  int its_ = 0, snaps_ = 0, modes_ = -1;  // the ramp's iterations since its last station, snaps, unstable modes
  std::size_t next_ = 0;                  // the next station
};

SweepResult ramp_pressure_once(const DiaphragmSetup& setup, const PressureRampOptions& o, const SweepObserver& obs) {
  if (!std::isfinite(o.hold_x_mm)) throw InputError("hold_x", "must be a finite number");
  if (!(std::isfinite(o.p_max) && o.p_max != 0)) throw InputError("p_max", "must be a finite pressure != 0");
  if (!(o.p_step > 0 && o.p_step <= std::abs(o.p_max)))
    throw InputError("p_step", "must be > 0 and at most |p_max| = " + num(std::abs(o.p_max)) + " MPa");
  return PressureRamp(setup, o, obs).run();
}

// A sweep whose plain stepping stalled, run again on the stable path (fem::SolverSettings::stable_path_on_stall).
// From the mounted state, not from the stall: the plain run may have left the stable branch long before it
// stalled (past a bifurcation its states are equilibria, but unstable ones), and a result must come from one
// path. The stalled run's cost is added to the result's.
// on_failed hears only from the run whose failure is the sweep's: the plain run's only when no re-run follows.
template <class Run>
SweepResult rerun_stalled(const DiaphragmSetup& setup, const Run& run, const SweepObserver& obs) {
  const bool may_rerun = !setup.solver.stepping.stable_path && setup.solver.stable_path_on_stall;
  SweepObserver first_obs = obs;
  if (may_rerun) first_obs.on_failed = {};
  SweepResult first = run(setup, first_obs);
  first.stepping.path = setup.solver.stepping.stable_path ? "stable path" : "plain";
  // Plain stepping may also have landed on an unstable branch (past a bifurcation, the tangent has negative
  // modes) before the onset of a crease, where the states still mean something: that is a stall too.
  std::optional<double> unstable_x;
  for (const auto& r : first.rows)
    if (r.unstable_modes > 0 && r.crease_ratio < fem::kCreaseStretchRatio &&
        (!unstable_x || std::abs(r.x_mm) < std::abs(*unstable_x)))
      unstable_x = r.x_mm;
  if ((first.completed() && !unstable_x) || !may_rerun) return first;
  const std::string where =
      first.completed() ? setup.name + ": plain stepping landed on an unstable equilibrium at x = " +
                              num(*unstable_x) + " mm (before any crease)"
                        : first.failure->message.substr(0, first.failure->message.find('\n'));
  if (obs.on_progress) {
    fem::NewtonSummary note;
    note.progress_only = true;
    note.reason =
        "plain stepping stalled (" + where + "); running the sweep again from the mounted state on the stable path";
    obs.on_progress(setup.name + " sweep", 0, first.failure ? first.failure->t_reached : 0.0, 0.0, note);
  }
  if (obs.on_restart) obs.on_restart();
  DiaphragmSetup stable = setup;
  stable.solver.stepping.stable_path = true;
  SweepResult res = run(stable, obs);
  res.stepping = {"stable path", true, where};
  if (res.failure) res.failure->message += "\n  (plain stepping had stalled before: " + where + ")";
  res.stats.add_cost(first.stats);
  return res;
}
}  // namespace

void SweepStats::add_cost(const SweepStats& run) {
  seconds += run.seconds;
  cpu_seconds += run.cpu_seconds;
  assembly_seconds += run.assembly_seconds;
  factorization_seconds += run.factorization_seconds;
  solve_seconds += run.solve_seconds;
  attempted_iterations += run.attempted_iterations;
  failed_attempts += run.failed_attempts;
  factorizations += run.factorizations;
  lu_fallbacks += run.lu_fallbacks;
}

std::string SweepStats::brief() const {
  return format(
      "%.2f s wall, %.2f s CPU; assembly %.2f s, factorisation %.2f s (%d, %d LU fallbacks), solves %.2f s, rest "
      "%.2f s; %d equations, %d load steps (%d failed attempts), %d Newton iterations (%d attempted); unstable "
      "modes %d",
      seconds, cpu_seconds, assembly_seconds, factorization_seconds, factorizations, lu_fallbacks, solve_seconds,
      seconds - assembly_seconds - factorization_seconds - solve_seconds, equations, load_steps, failed_attempts,
      newton_iterations, attempted_iterations, max_unstable_modes);
}

bool beyond_crease_onset(const SweepResult& s, const SweepRow& r) {
  // A stroke sweep goes out from x = 0 on each side; a pressure ramp (every station at one x) from p = 0.
  const bool ramp = !s.rows.empty() && std::all_of(s.rows.begin(), s.rows.end(), [&](const SweepRow& q) {
    return q.x_mm == s.rows.front().x_mm;
  }) && s.rows.size() > 1;
  for (const auto& q : s.rows) {
    const bool before = ramp ? std::abs(q.p_MPa) <= std::abs(r.p_MPa) + 1e-15
                             : (q.x_mm >= 0) == (r.x_mm >= 0) && std::abs(q.x_mm) <= std::abs(r.x_mm) + 1e-12;
    if (before && q.crease_ratio >= fem::kCreaseStretchRatio) return true;
  }
  return false;
}

SweepResult sweep_stroke(const DiaphragmSetup& setup, const StrokeSweepOptions& o, const SweepObserver& observer) {
  return rerun_stalled(
      setup, [&](const DiaphragmSetup& s, const SweepObserver& obs) { return sweep_stroke_once(s, o, obs); }, observer);
}

SweepResult ramp_pressure(const DiaphragmSetup& setup, const PressureRampOptions& o, const SweepObserver& observer) {
  return rerun_stalled(
      setup, [&](const DiaphragmSetup& s, const SweepObserver& obs) { return ramp_pressure_once(s, o, obs); },
      observer);
}

}  // namespace diaphragm::calib
