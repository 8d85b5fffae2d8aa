#pragma once
// A characterisation case: everything `characterise` needs, as values. The diaphragms, their material,
// solver, contact and load options, optionally the amplifier pair they form, and the published values to
// compare with. Built from a configuration by case_config.hpp (read_case describes it, mesh_case meshes its
// diaphragms), or by hand (tests, studies). Units: mm, N, MPa.
#include "calib/characterisation.hpp"
#include "dynamics/parameters.hpp"
#include "common/provenance.hpp"
#include "materials/rubber.hpp"
#include "mesh/geometry_config.hpp"
#include "mesh/mesher.hpp"

#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace diaphragm::calib {

// The stroke a geometry allows, [lo, hi] mm, and why (checked against the strokes a force drives it to).
struct StrokeLimit {
  double lo = -std::numeric_limits<double>::infinity(), hi = std::numeric_limits<double>::infinity();
  std::string why;
  bool contains(double x) const { return x >= lo && x <= hi; }
};

// How a diaphragm is meshed, kept apart from its physics: the geometry as configured (section, mesh options,
// levels, and the tables that set them, so that a mesh error names its key) and the configuration key of its
// mesh table, which studies that vary the mesh override ("rd.mesh", "profile[0].mesh"). Once meshed, the
// meshed profile and, per boundary edge of the mesh, the profile edge it lies on: what a mesh morph
// (mesh/morph.hpp) needs to move this mesh onto a changed geometry with its topology kept (calibration).
struct DiaphragmMeshing {
  mesh::GeometryConfig geometry;
  std::string key;
  std::string description;  // mesh options and levels, for provenance
  mesh::Profile profile;
  std::vector<int> edge_source;
};

struct DiaphragmCase {
  DiaphragmSetup setup;  // name, mesh (once meshed: mesh_diaphragm), rigid parts, material, solver, contact, ...
  CharacterisationOptions options;
  std::string kind = "custom";           // "rolling", "corrugated" or "custom"
  double nominal_diameter_mm = 0;        // RD bore / CD clamp diameter, for the nominal kp2; 0 = unknown
  double nominal_effective_area_mm2 = 0; // the builder's formula or the profile's effective_area; 0 = unknown
  StrokeLimit limit;
  std::string design_hash;  // of its geometry and material (calib::design_hash): what a reference binds to
  std::vector<mesh::FieldInfo> geometry;  // every dimension as the builder describes it (reports)
  DiaphragmMeshing meshing;
  const std::string& name() const { return setup.name; }
};

enum class Kp2Source {
  nominal,  // (d_driver / d_driven)^2, the paper's (16/32)^2
  fe,       // A_driver / A_driven from the FE effective areas
};

// The two diaphragms of a force amplifier joined by the liquid: the driver on the motor's shaft (the paper's
// RD, shaft 1), the driven one on the load's (CD, shaft 2). kp1 = kv_driven / kv_driver (Eq. 15).
struct AmplifierPair {
  std::string driver = "rd", driven = "cd";  // names in Case::diaphragms
  Kp2Source kp2 = Kp2Source::nominal;
  dynamics::ParameterSet dynamic;  // the values the FE does not produce, passed through (k1, k2, kp1, kp2 are filled)
  // Where each passed-through value came from: "the configuration file", "--set", or "built-in default (Yang
  // et al. 2025, Table 6)"; by parameter name.
  std::map<std::string, std::string> sources;
  bool all_defaults() const {
    for (const auto& [k, v] : sources)
      if (v.rfind("built-in", 0) != 0) return false;
    return !sources.empty();
  }
};

// Published values to compare with: data from the configuration's [reference] table, never code. NaN where
// not given.
struct ReferenceValues {
  static constexpr double none = std::numeric_limits<double>::quiet_NaN();
  struct Diaphragm {
    double k = none, b = none, force_rmse = none;  // N/mm, N, N
    double kv = none, volume_rmse = none;          // mm^3/mm, mm^3
    double max_von_mises = none, max_at_x = none;  // MPa, mm
  };
  std::string label = "reference";  // how the reports name the source ("paper")
  std::string source;               // citation
  std::map<std::string, Diaphragm> diaphragms;
  double kp1 = none, kp2 = none;
  bool empty() const { return diaphragms.empty() && std::isnan(kp1) && std::isnan(kp2); }
  const Diaphragm* find(const std::string& name) const {
    auto it = diaphragms.find(name);
    return it == diaphragms.end() ? nullptr : &it->second;
  }
};

struct Case {
  std::vector<DiaphragmCase> diaphragms;
  materials::RubberSpec material;  // what setup.material was made from (names, constants, strength)
  std::optional<AmplifierPair> amplifier;
  ReferenceValues reference;
  // Why reference values were not compared (a changed design, reference.compare = false), one line each.
  std::vector<std::string> reference_notes;
  // What the input allows but probably did not mean (a fit reference that is not the lowest pressure, ...).
  std::vector<std::string> warnings;
  Provenance provenance;
  bool stop_on_failure = false;  // stop at the first diaphragm that fails (studies) instead of trying each
  const DiaphragmCase* find(std::string_view name) const {
    for (const auto& d : diaphragms)
      if (d.name() == name) return &d;
    return nullptr;
  }
  DiaphragmCase* find(std::string_view name) {
    return const_cast<DiaphragmCase*>(static_cast<const Case*>(this)->find(name));
  }
};

}  // namespace diaphragm::calib
