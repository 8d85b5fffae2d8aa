#pragma once
// What a characterisation shows rather than tells: curves with their fits (PNG/SVG), deformed shapes
// coloured by von Mises stress, and the converged fields for ParaView (VTU + pvd). The states are captured
// while the solver runs (calib::Observer::on_state) and written only after every solve has succeeded.
#include "calib/characterise.hpp"
#include "common/output_folder.hpp"

#include <array>
#include <map>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

namespace diaphragm::app {

// A deformed shape coloured by von Mises stress, captured at a station for the picture.
struct ShapeSnapshot {
  double x_mm = 0, p_MPa = 0;
  std::vector<std::array<double, 6>> triangles;  // each 6-node triangle as four linear ones, deformed
  std::vector<std::array<int, 3>> nodes;         // their mesh nodes (shared vertices: plot::FieldLayer)
  std::vector<double> von_mises;
  std::vector<std::vector<std::pair<double, double>>> rigid;  // the rigid parts' polylines, moved
};

// Collects, per diaphragm, the snapshots of its stations and (unless fields are off) the VTU of every
// converged step of its reference sweep.
class StateCapture {
 public:
  explicit StateCapture(bool fields) : fields_(fields) {}
  void operator()(const calib::DiaphragmCase& d, const fem::AxisymmetricSolid& solid, const fem::Vector& x,
                  const calib::SweepRow* row);
  // A station of another sweep (calib::Observer::on_station): its fields, for that pressure's .pvd.
  void station(const calib::DiaphragmCase& d, int sweep, const fem::AxisymmetricSolid& solid, const fem::Vector& x,
               const calib::SweepRow& row);
  // The diaphragm's reference sweep starts again (calib::Observer::on_restart): drop what it captured; or
  // another sweep does (on_sweep_restart).
  void forget(const std::string& diaphragm);
  void forget(const std::string& diaphragm, int sweep);
  // The reference sweep failed (calib::Observer::on_failed_state, its solid still there): the fields of its
  // steps between stations, kept as states until now, for the diagnostics' whole path.
  void materialize(const calib::DiaphragmCase& d, const fem::AxisymmetricSolid& solid);
  // fields/*.vtu and, per diaphragm, NAME.pvd (its reference sweep's stations, ordered by stroke; a ramp's
  // by pressure) and NAME_pP.pvd for each other pressure P; or one diaphragm's, false when it has none
  // (fields off, or no state captured).
  // every_step: the reference sweep's every converged step, not only its stations (a failed run's path).
  void write_fields(const OutputFolder& out) const;
  bool write_fields(const OutputFolder& out, const std::string& diaphragm, bool every_step = false) const;
  // A copy: other diaphragms' sweeps may still be adding theirs.
  std::vector<ShapeSnapshot> shapes(const std::string& diaphragm) const;

 private:
  struct Field {
    double key;  // stroke (mm) or pressure (MPa): the pvd's timestep
    std::string file, vtu;
    std::string rigid_file, rigid_vtu;  // the rigid parts at that state (polylines), the pvd's part 1
    bool station = true;                // a station of the sweep (else a step between stations)
  };
  static Field field(const calib::DiaphragmCase& d, const fem::AxisymmetricSolid& solid, const fem::Vector& x,
                     double key, std::string file, const std::vector<fem::PointStress>* nodal = nullptr);
  struct Pending {
    double key;
    fem::Vector x;
  };
  static std::string field_file(const std::string& name, double key, bool ramp);
  bool fields_;
  std::map<std::string, std::vector<Pending>> pending_;  // steps between stations, as states
  std::map<std::string, std::vector<ShapeSnapshot>> shapes_;
  std::map<std::string, std::vector<Field>> fields_of_;
  // The other sweeps' stations: diaphragm -> sweep -> (pressure, fields).
  std::map<std::string, std::map<int, std::pair<double, std::vector<Field>>>> others_;
  mutable std::mutex m_;  // the maps, when sweeps call concurrently
};

// NAME_curves.png/.svg: stroke: F-x and V-x with the fitted lines over their windows, stress-x with the
// allowable; pressure ramp: F-p, V-p and stress-p.
void write_curve_plots(const OutputFolder& out, const calib::DiaphragmResult& r);
// The stations a shape plot shows, in stroke order, each with why (below).
struct ShapeStation {
  ShapeSnapshot shape;
  std::string why;  // "end, fit", "max stress (0.01 MPa)", "crease", ... ("" on a ramp)
};
std::vector<ShapeStation> shape_stations(std::vector<ShapeSnapshot> shapes, calib::LoadCase load_case,
                                         const calib::DiaphragmCoefficients* co);
// NAME_shapes.png/.svg: the stations that matter, each panel saying why: the stroke's ends, the mounted
// state, the fit window's ends, the largest stress, a crease's onset, a snap (co gives them; without it the
// ends and zero); along a ramp its start, thirds and end.
// Returns the caption the report puts under the picture: the stations and why each ("" when none).
std::string write_shape_plots(const OutputFolder& out, const std::string& name, std::vector<ShapeSnapshot> shapes,
                              calib::LoadCase load_case, const calib::DiaphragmCoefficients* co = nullptr);

}  // namespace diaphragm::app
