#pragma once
// The characterisation as one call: case in, result out (Yang et al. 2025, Sec. 2.3). Every diaphragm of
// the case is swept (or pressure-ramped) and fitted; for a declared amplifier pair, kp1, kp2 and the
// dynamic model's parameters follow. Solver failures come back as values saying where; nothing is written.
// Deterministic: the same case gives the same result, whatever ran before or beside it.
#include "calib/case.hpp"

#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace diaphragm::calib {

struct DiaphragmResult {
  std::string name;
  DiaphragmCoefficients coefficients;  // curves, scans, fits, areas, compliance, stress check, run statistics
  // When set, the coefficients are incomplete: do not use them. The first failed sweep's failure (its message
  // led by which sweep), the fit's, or a force that drove the stroke beyond the geometry.
  std::optional<Failure> failure;
  double seconds = 0;
};

struct AmplifierResult {
  std::string driver, driven;
  double kv1_mm3_per_mm = 0, kv2_mm3_per_mm = 0;
  double kp1 = 0;          // kv2 / kv1 (Eq. 15)
  double kp2_nominal = 0;  // (d1 / d2)^2; 0 when a diameter is unknown
  double kp2_fe = 0;       // A1 / A2, the FE effective areas (dF/dp where scanned, else dV/dx)
  Kp2Source kp2_used = Kp2Source::nominal;
  dynamics::ParameterSet dynamic;  // the pair's parameter set: k1, k2, kp1, kp2 from the FE, the rest passed through
};

struct Result {
  std::vector<DiaphragmResult> diaphragms;   // in the case's order (those not run after a stop are absent)
  std::optional<AmplifierResult> amplifier;  // when a pair is declared and both of its diaphragms succeeded
  bool ok() const {
    for (const auto& d : diaphragms)
      if (d.failure) return false;
    return true;
  }
  std::vector<const Failure*> failures() const {
    std::vector<const Failure*> f;
    for (const auto& d : diaphragms)
      if (d.failure) f.push_back(&*d.failure);
    return f;
  }
  const DiaphragmResult* find(const std::string& name) const {
    for (const auto& d : diaphragms)
      if (d.name == name) return &d;
    return nullptr;
  }
};

// Optional hooks; every member may be empty. The sweeps run concurrently (up to [solver] threads at once),
// so on_state and progress may be called from several threads at the same time: for different diaphragms
// (on_state) or sweeps (progress); one diaphragm's on_state calls come from one thread, in order. note is
// called from the caller's thread after the solves.
struct Observer {
  // Every converged state of a diaphragm's reference sweep (the first pressure, or the ramp), with the
  // station's row, or null between stations: for field output and pictures.
  std::function<void(const DiaphragmCase&, const fem::AxisymmetricSolid&, const fem::Vector&, const SweepRow*)>
      on_state;
  // The reference sweep starts again from the mounted state (its plain stepping stalled and it is re-run on
  // the stable path, SweepStepping::after_stall): the states on_state had from it are void.
  std::function<void(const DiaphragmCase&)> on_restart;
  // A sweep failed (any sweep, k = 0, 1, ...): its last converged state and the result so far (failure,
  // phase, load factor reached), once, from the thread that ran it, before the sweep's solid is gone: for a
  // diagnostic field file. Never a result.
  std::function<void(const DiaphragmCase&, int sweep, const fem::AxisymmetricSolid&, const fem::Vector&,
                     const SweepResult&)>
      on_failed_state;
  // The stations of the other sweeps (every pressure after the reference), each with its row, from the
  // thread that ran it (for fields at every pressure); a sweep started again on the stable path calls
  // on_sweep_restart(d, k) first: its stations so far are void.
  std::function<void(const DiaphragmCase&, int sweep, const fem::AxisymmetricSolid&, const fem::Vector&,
                     const SweepRow&)>
      on_station;
  std::function<void(const DiaphragmCase&, int sweep)> on_sweep_restart;
  SweepProgress progress;                        // every load-step attempt
  std::function<void(const std::string&)> note;  // one-line notes: meshes, timing per sweep
  // A diaphragm whose sweeps have all completed, fitted and checked without failure: once, from the thread
  // that ran its last sweep, while other diaphragms' sweeps may still run (so that its outputs can be
  // written meanwhile). The same DiaphragmResult the returned Result holds for it, unless stop_on_failure
  // drops it after an earlier diaphragm failed.
  std::function<void(const DiaphragmCase&, const DiaphragmResult&)> on_diaphragm;
};

// Throws InputError only for a case that is not valid (options out of range, a mesh with no shaft edge, an
// amplifier pair naming an absent diaphragm or one without a stroke); every solver outcome is in the result.
Result characterise(const Case& c, const Observer& observer = {});

}  // namespace diaphragm::calib
