#include "app/failed_states.hpp"

#include "common/atomic_file.hpp"
#include "common/format.hpp"
#include "common/output_folder.hpp"
#include "fem/field_output.hpp"

#include <algorithm>
#include <set>
#include <sstream>

namespace diaphragm::app {

namespace fs = std::filesystem;

fs::path failed_folder(const OutputFolder& out) {
  return out.final_path().string() + ".failed";  // final_path() is normalised, with no trailing separator
}

void FailedStates::add(const calib::DiaphragmCase& d, int sweep, const fem::AxisymmetricSolid& solid,
                       const fem::Vector& x, const calib::SweepResult& so_far) {
  State s;
  s.diaphragm = d.name();
  s.sweep = sweep;
  const bool ramp = d.options.load_case == calib::LoadCase::pressure;
  s.pressure = so_far.pressure;  // a stroke's liquid pressure, or a ramp's p_max
  s.label = ramp ? "pressure ramp" : "p = " + num(s.pressure) + " MPa";
  s.file = d.name() + (ramp ? std::string("_ramp") : "_p" + num(s.pressure) + "MPa") + "_last_converged.vtu";
  s.x_mm = solid.shaft_displacement(x);
  // The state's load: the failed phase at the load factor it reached ("stroke +" towards 6 mm at t = 0.73).
  const calib::Failure& f = *so_far.failure;
  const bool pressure_phase = f.phase == "pressurise" || f.phase == "pressure ramp";
  const std::string unit = pressure_phase ? " MPa" : d.options.sweep.force_control ? " N" : " mm";
  s.where = "in the " + f.phase + " phase (towards " + num(f.target) + unit + ") at load factor " +
            format("%.6g", f.t_reached) + ", shaft at x = " + format("%.6g", s.x_mm) + " mm";
  s.vtu = fem::solution_vtu(solid, x);  // outside the lock: other sweeps may fail meanwhile
  std::lock_guard<std::mutex> lock(m_);
  states_.push_back(std::move(s));
}

std::string FailedStates::write(const fs::path& dir, const calib::Case& c, const StateCapture& capture,
                                const calib::Result& r) const {
  std::vector<const State*> states;
  {
    std::lock_guard<std::mutex> lock(m_);
    for (const auto& s : states_)
      for (const calib::Failure* f : r.failures())
        if (f->diaphragm == s.diaphragm && f->pressure_MPa == s.pressure) {
          states.push_back(&s);
          break;
        }
  }
  // The order the sweeps failed in depends on the threads: write by diaphragm and sweep.
  std::sort(states.begin(), states.end(), [](const State* a, const State* b) {
    return a->diaphragm != b->diaphragm ? a->diaphragm < b->diaphragm : a->sweep < b->sweep;
  });
  try {
    OutputFolder folder(dir);
    std::ostringstream txt;
    txt << "diaphragm characterise failed: these are diagnostics, not results (the results folder was not "
           "replaced).\n"
        << c.provenance.tool << ", case " << c.provenance.case_hash << "\n\n";
    for (const calib::Failure* f : r.failures()) txt << f->message << "\n\n";
    std::set<std::string> with_path;
    for (const State* s : states) {
      write_text_atomically(folder.path(s->file), s->vtu);
      txt << s->diaphragm << ", sweep " << s->sweep << " (" << s->label << "): the last converged state, " << s->where
          << ": " << s->file << "\n";
      // The reference sweep's converged steps are captured for the fields (with fields on): its path to
      // the failure, for ParaView's time slider.
      if (s->sweep == 0 && !with_path.count(s->diaphragm)) {
        if (capture.write_fields(folder, s->diaphragm, true)) {
          with_path.insert(s->diaphragm);
          txt << s->diaphragm << ": every converged step of that sweep up to the failure: " << s->diaphragm
              << ".pvd (fields/)\n";
        }
      }
    }
    if (states.empty()) txt << "No sweep left a state (the failure came before any solve, or in a fit).\n";
    write_text_atomically(folder.path("failure.txt"), txt.str());
    folder.commit();
  } catch (const std::exception& e) {
    return "the failed states could not be kept: " + std::string(e.what());
  }
  std::string line = "the failure and the last converged state of each failed sweep are in " + dir.string() + "/";
  if (!states.empty()) line += " (" + states.front()->file + (states.size() > 1 ? ", ..." : "") + ")";
  return line;
}

}  // namespace diaphragm::app
