#pragma once
// What a failed characterisation leaves for diagnosis: the last converged state of every failed sweep as a
// VTU (and the reference sweep's converged steps up to its failure, when fields are on), with the failure
// messages, in OUT.failed/ beside --out. The results folder is not touched (a failed run replaces nothing),
// and OUT.failed/ is itself written all or nothing and removed by the next run that succeeds. Like
// Abaqus's output database of an aborted job: the user sees where the sweep stood when it stopped.
#include "app/characterisation_pictures.hpp"
#include "calib/characterise.hpp"
#include "common/output_folder.hpp"

#include <filesystem>
#include <mutex>
#include <string>
#include <vector>

namespace diaphragm::app {

// --out "out/hfam" (or "out/hfam/") -> "out/hfam.failed".
std::filesystem::path failed_folder(const OutputFolder& out);

class FailedStates {
 public:
  // calib::Observer::on_failed_state: from the sweep's thread, while its solid exists.
  void add(const calib::DiaphragmCase& d, int sweep, const fem::AxisymmetricSolid& solid, const fem::Vector& x,
           const calib::SweepResult& so_far);
  // Writes `dir` (replacing an older one) and returns the line to print, or why it could not be kept. Only the
  // sweeps whose failure is the result's (a diaphragm's first failed sweep in order) are kept: whether a
  // later sweep ran before the failure dropped it depends on the threads, and the folder must not.
  std::string write(const std::filesystem::path& dir, const calib::Case& c, const StateCapture& capture,
                    const calib::Result& r) const;

 private:
  struct State {
    std::string diaphragm, label, file, vtu, where;
    int sweep = 0;
    double x_mm = 0, pressure = 0;
  };
  std::vector<State> states_;
  mutable std::mutex m_;
};

}  // namespace diaphragm::app
