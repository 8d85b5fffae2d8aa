#include "calib/characterise.hpp"

#include "common/error.hpp"
#include "common/format.hpp"
#include "common/parallel_for.hpp"

#include <algorithm>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <utility>
#include <vector>

namespace diaphragm::calib {

namespace {

// The sweep's failure, its message saying which sweep.
Failure sweep_failure(const SweepResult& s) {
  Failure f = *s.failure;
  f.message = s.name + " sweep at p = " + num(s.pressure) + " MPa did not complete:\n" + f.message;
  return f;
}

// A force-controlled sweep can drive the shaft beyond what the geometry allows.
std::optional<Failure> beyond_limit(const DiaphragmCase& d, const DiaphragmCoefficients& c) {
  for (const auto& s : c.sweeps)
    for (const auto& r : s.rows)
      if (!d.limit.contains(r.x_mm)) {
        Failure f;
        f.diaphragm = d.name();
        f.phase = "stroke limit";
        f.pressure_MPa = s.pressure;
        f.target = r.x_mm;
        f.message = d.name() + ": the force drives the stroke to " + num(r.x_mm) +
                    " mm, beyond what the geometry allows (" + d.limit.why + "); lower f_min/f_max";
        return f;
      }
  return std::nullopt;
}

void check_pair(const Case& c) {
  const AmplifierPair& p = *c.amplifier;
  for (const std::string* n : {&p.driver, &p.driven}) {
    const DiaphragmCase* d = c.find(*n);
    if (!d) throw InputError(n == &p.driver ? "driver" : "driven", "no diaphragm named '" + *n + "'");
    if (d->options.load_case != LoadCase::stroke)
      throw InputError(n == &p.driver ? "driver" : "driven",
                       "'" + *n + "' has the pressure-only load case: kp1 needs its stroke (load_case = \"stroke\")");
  }
  if (p.driver == p.driven) throw InputError("driven", "must differ from the driver");
}

AmplifierResult pair_result(const Case& c, const DiaphragmResult& R, const DiaphragmResult& C) {
  const AmplifierPair& p = *c.amplifier;
  const DiaphragmCoefficients& r = R.coefficients;
  const DiaphragmCoefficients& d = C.coefficients;
  AmplifierResult a;
  a.driver = p.driver, a.driven = p.driven;
  a.kv1_mm3_per_mm = r.volume_fit.slope;
  a.kv2_mm3_per_mm = d.volume_fit.slope;
  a.kp1 = stroke_ratio_kp1(r, d);
  const double d1 = c.find(p.driver)->nominal_diameter_mm, d2 = c.find(p.driven)->nominal_diameter_mm;
  a.kp2_nominal = (d1 > 0 && d2 > 0) ? (d1 / d2) * (d1 / d2) : 0.0;  // F1V / F2V = A1 / A2 (Eq. 5)
  const double A1 = r.area_from_pressure_mm2.value_or(r.area_from_volume_mm2);
  const double A2 = d.area_from_pressure_mm2.value_or(d.area_from_volume_mm2);
  a.kp2_fe = A1 / A2;
  a.kp2_used = (p.kp2 == Kp2Source::fe || a.kp2_nominal == 0) ? Kp2Source::fe : Kp2Source::nominal;
  a.dynamic = p.dynamic;
  a.dynamic.set("k1", r.force_fit.slope);
  a.dynamic.set("k2", d.force_fit.slope);
  a.dynamic.set("kp1", a.kp1);
  a.dynamic.set("kp2", a.kp2_used == Kp2Source::fe ? a.kp2_fe : a.kp2_nominal);
  return a;
}

}  // namespace

namespace {

// Threads for the whole characterisation: the largest [solver] threads of its diaphragms (0: one per core).
int resolved_threads(const Case& c) {
  int t = 1;
  for (const DiaphragmCase& d : c.diaphragms) t = std::max(t, resolve_threads(d.setup.solver.threads));
  return t;
}

// A diaphragm's result from its sweeps in order (each kept one ran; the last may have failed): the fits,
// the first failure.
DiaphragmResult diaphragm_result(const Case& c, const DiaphragmCase& d, std::vector<SweepResult> kept) {
  DiaphragmResult r;
  r.name = d.name();
  for (const auto& s : kept) r.seconds += s.stats.seconds;
  try {
    r.coefficients = fit_sweeps(d.setup, d.options, c.material.strength, std::move(kept));
  } catch (const FitError& e) {
    r.failure = Failure{d.name(), "fit", 0, 0, 1, 0, d.name() + ": " + e.what()};
  }
  for (const auto& s : r.coefficients.sweeps)
    if (!r.failure && !s.completed()) r.failure = sweep_failure(s);
  if (!r.failure) r.failure = beyond_limit(d, r.coefficients);
  return r;
}

}  // namespace

namespace {

// Every sweep of every diaphragm is an independent job (its own solid and solver, from the mounted state).
struct Job {
  std::size_t diaphragm;
  int sweep;
  double cost;  // estimate, for the order: the longest first
};

std::vector<Job> plan_jobs(const Case& c) {
  std::vector<Job> jobs;
  for (std::size_t i = 0; i < c.diaphragms.size(); ++i) {
    const DiaphragmCase& d = c.diaphragms[i];
    const CharacterisationOptions& o = d.options;
    for (int k = 0; k < sweep_count(o); ++k) {
      const bool pressurised = o.load_case == LoadCase::pressure || o.pressures[static_cast<std::size_t>(k)] != 0;
      jobs.push_back({i, k, static_cast<double>(d.setup.mesh->element_count()) * (pressurised ? 1.2 : 1.0)});
    }
  }
  std::stable_sort(jobs.begin(), jobs.end(), [](const Job& a, const Job& b) { return a.cost > b.cost; });
  return jobs;
}

// The jobs' results as they end, on any thread: each sweep in its slot, and a diaphragm fitted as soon as its
// last sweep has ended with every one completed. A sweep's result does not depend on what ran beside it, and
// what is kept does not depend on the order the jobs ended in: the sweeps of a diaphragm up to its first
// failed one, and (stop_on_failure) the diaphragms up to the first failed one in the case's order. A job whose
// result would be dropped by that rule is skipped when a failure is already known.
class Jobs {
 public:
  Jobs(const Case& c, const Observer& obs, int assembly_threads)
      : c_(c), obs_(obs), assembly_threads_(assembly_threads), sweeps_(c.diaphragms.size()), ran_(c.diaphragms.size()),
        fitted_(c.diaphragms.size()) {
    for (std::size_t i = 0; i < c.diaphragms.size(); ++i) {
      const auto n = static_cast<std::size_t>(sweep_count(c.diaphragms[i].options));
      sweeps_[i].resize(n);
      ran_[i].assign(n, 0);
    }
  }

  void run(const Job& job) {
    {
      std::lock_guard<std::mutex> lock(m_);
      if (dropped(job.diaphragm, job.sweep)) return;
    }
    const DiaphragmCase& d = c_.diaphragms[job.diaphragm];
    SweepResult s = sweep(d, job.sweep);
    bool whole = false;  // this was the diaphragm's last sweep to end, and every one completed
    {
      std::lock_guard<std::mutex> lock(m_);
      if (!s.completed()) failed_.push_back({job.diaphragm, job.sweep});
      sweeps_[job.diaphragm][static_cast<std::size_t>(job.sweep)] = std::move(s);
      ran_[job.diaphragm][static_cast<std::size_t>(job.sweep)] = 1;
      whole = true;
      for (std::size_t k = 0; k < sweeps_[job.diaphragm].size(); ++k)
        whole = whole && ran_[job.diaphragm][k] && sweeps_[job.diaphragm][k].completed();
    }
    // Its slots are final now (no other job writes them): fit it while other sweeps run, once, and report it.
    if (whole) {
      DiaphragmResult r = diaphragm_result(c_, d, std::move(sweeps_[job.diaphragm]));
      if (!r.failure && obs_.on_diaphragm) obs_.on_diaphragm(d, r);
      std::lock_guard<std::mutex> lock(m_);
      fitted_[job.diaphragm] = std::move(r);
    }
  }

  // After every job: diaphragm i's result, fitted as its last sweep ended, or from its sweeps in order up to
  // the first that failed (every one before it ran: none was dropped).
  DiaphragmResult result(std::size_t i) {
    if (fitted_[i]) return std::move(*fitted_[i]);
    std::vector<SweepResult> kept;
    for (std::size_t k = 0; k < sweeps_[i].size() && ran_[i][k]; ++k) {
      const bool completed = sweeps_[i][k].completed();
      kept.push_back(std::move(sweeps_[i][k]));
      if (!completed) break;
    }
    return diaphragm_result(c_, c_.diaphragms[i], std::move(kept));
  }

 private:
  bool dropped(std::size_t i, int k) const {  // by a failure already known (under m_)
    for (const auto& [fi, fk] : failed_)
      if ((fi == i && fk < k) || (c_.stop_on_failure && fi < i)) return true;
    return false;
  }

  // The sweep with the observer's callbacks: the first sweep's states, the others' stations.
  SweepResult sweep(const DiaphragmCase& d, int k) const {
    DiaphragmSetup setup = d.setup;
    setup.solver.threads = assembly_threads_;
    SweepObserver so;
    if (obs_.on_state && k == 0) {
      so.on_station = [&](const fem::AxisymmetricSolid& solid, const fem::Vector& x, const SweepRow* row) {
        obs_.on_state(d, solid, x, row);
      };
      if (obs_.on_restart) so.on_restart = [&] { obs_.on_restart(d); };
    } else if (obs_.on_station && k > 0) {
      so.on_station = [&, k](const fem::AxisymmetricSolid& solid, const fem::Vector& x, const SweepRow* row) {
        if (row) obs_.on_station(d, k, solid, x, *row);
      };
      if (obs_.on_sweep_restart) so.on_restart = [&, k] { obs_.on_sweep_restart(d, k); };
    }
    so.on_progress = obs_.progress;
    if (obs_.on_failed_state)
      so.on_failed = [&, k](const fem::AxisymmetricSolid& solid, const fem::Vector& x, const SweepResult& so_far) {
        obs_.on_failed_state(d, k, solid, x, so_far);
      };
    return run_sweep(setup, d.options, k, so);
  }

  const Case& c_;
  const Observer& obs_;
  const int assembly_threads_;
  std::mutex m_;
  std::vector<std::vector<SweepResult>> sweeps_;
  std::vector<std::vector<char>> ran_;
  std::vector<std::optional<DiaphragmResult>> fitted_;  // diaphragms whose sweeps all completed
  std::vector<std::pair<std::size_t, int>> failed_;    // (diaphragm, sweep) of every failed sweep so far
};

std::string timing_note(const DiaphragmCase& d, const SweepResult& s) {
  return format("timing %s %s=%g MPa: %s; snaps %d (%d relaxations, %d unstable and %d off-path attempts "
                "rejected); %s%s%s",
                d.name().c_str(), d.options.load_case == LoadCase::pressure ? "p_max" : "p", s.pressure,
                s.stats.brief().c_str(), static_cast<int>(s.snaps.size()), s.stats.relaxations,
                s.stats.unstable_rejected, s.stats.jumps_rejected, s.stepping.path.c_str(),
                s.stepping.after_stall ? " after plain stepping stalled" : "",
                s.completed() ? "" : "; DID NOT COMPLETE");
}

}  // namespace

// Plan the jobs, run them, pair the results. The jobs run concurrently, `workers` at a time, each assembling on
// threads / workers threads: on two cores two sweeps at once use them better than one sweep's threaded
// assembly, whose factorisation is serial.
Result characterise(const Case& c, const Observer& obs) {
  if (c.amplifier) check_pair(c);
  for (const DiaphragmCase& d : c.diaphragms) {
    if (!d.setup.mesh) throw std::logic_error(d.name() + ": not meshed (calib::mesh_case)");
    d.options.validate();
  }
  const std::vector<Job> plan = plan_jobs(c);
  const int threads = resolved_threads(c);
  const int workers = std::max(1, std::min(threads, static_cast<int>(plan.size())));
  Jobs jobs(c, obs, std::max(1, threads / workers));
  parallel_for(plan.size(), workers, [&](std::size_t j) { jobs.run(plan[j]); });

  Result res;
  for (std::size_t i = 0; i < c.diaphragms.size(); ++i) {
    DiaphragmResult r = jobs.result(i);
    if (obs.note)
      for (const auto& s : r.coefficients.sweeps) obs.note(timing_note(c.diaphragms[i], s));
    const bool failed_here = r.failure.has_value();
    res.diaphragms.push_back(std::move(r));
    if (failed_here && c.stop_on_failure) break;
  }
  if (c.amplifier) {
    const DiaphragmResult* R = res.find(c.amplifier->driver);
    const DiaphragmResult* C = res.find(c.amplifier->driven);
    if (R && C && !R->failure && !C->failure) res.amplifier = pair_result(c, *R, *C);
  }
  return res;
}

}  // namespace diaphragm::calib
