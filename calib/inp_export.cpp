#include "calib/inp_export.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <sstream>

#include "common/error.hpp"
#include "common/format.hpp"

namespace diaphragm::calib {

namespace {

// Sixteen node or element numbers per line at most (Abaqus' limit for data lines of sets).
void write_set(std::ostringstream& o, const std::string& kind, const std::string& name, const std::set<int>& ids) {
  o << "*" << kind << ", " << kind.substr(0, 1) << "SET=" << name << "\n";
  int k = 0;
  for (int id : ids) o << id << (++k % 16 == 0 || k == static_cast<int>(ids.size()) ? "\n" : ", ");
}

}  // namespace

InpDeck inp_deck(const DiaphragmCase& d, const materials::RubberSpec& material, InpDialect dialect,
                 const std::string& header) {
  const mesh::Mesh& m = *d.setup.mesh;
  const bool abaqus = dialect == InpDialect::abaqus;
  InpDeck deck;
  deck.not_expressed = {
      "contact of the rubber with the rigid parts (" + std::to_string(d.setup.rigid.size()) +
          " here) and self-contact: not exported; the deck is valid where no contact closes",
      "the moulded natural state (installation prestrain): not exported"};
  if (!abaqus) deck.not_expressed.push_back("hybrid (u-p) elements: CalculiX has none; compare at K / mu = 100 or 1000");
  if (!m.quads.empty()) deck.not_expressed.push_back("the quadrilaterals' centre nodes (CAX8 has 8)");
  // Node sets by boundary role.
  std::map<std::string, std::set<int>> sets;
  for (const auto& e : m.edges)
    for (const char* role : {"clamp", "shaft", "axis"})
      if (m.edge_has(e, m.tag_index(role)))
        for (int n : e.nodes) sets[role].insert(n + 1);
  if (sets["shaft"].empty()) throw InputError("shaft", "no edge of '" + d.name() + "' is tagged shaft: nothing drives it");
  if (sets["clamp"].empty()) throw InputError("clamp", "no edge of '" + d.name() + "' is tagged clamp");
  // The shaft's nodes are driven; a clamp node on the shaft too stays clamped.
  for (int n : sets["clamp"]) sets["shaft"].erase(n);

  std::ostringstream o;
  o << "** " << header << "\n** diaphragm '" << d.name() << "', dialect " << (abaqus ? "abaqus" : "calculix")
    << "; units mm, N, MPa; axisymmetric: x = r, y = z\n";
  for (const auto& n : deck.not_expressed) o << "** not expressed: " << n << "\n";
  o << "*HEADING\n" << d.name() << " characterisation (diaphragm export)\n*NODE, NSET=NALL\n";
  for (std::size_t i = 0; i < m.nodes.size(); ++i)
    o << i + 1 << ", " << format("%.15g", m.nodes[i].x()) << ", " << format("%.15g", m.nodes[i].y()) << "\n";
  deck.nodes = static_cast<long>(m.nodes.size());
  // Faces by their corner pair (either order): element and face number for the pressure.
  std::map<std::pair<int, int>, std::pair<long, int>> faces;
  long id = 0;
  if (!m.triangles.empty()) {
    o << "*ELEMENT, TYPE=" << (abaqus ? "CAX6H" : "CAX6") << ", ELSET=EALL\n";
    for (const auto& t : m.triangles) {
      ++id;
      o << id;
      for (int n : t) o << ", " << n + 1;
      o << "\n";
      for (int f = 0; f < 3; ++f) {
        const int a = t[static_cast<std::size_t>(f)], b = t[static_cast<std::size_t>((f + 1) % 3)];
        faces[{std::min(a, b), std::max(a, b)}] = {id, f + 1};
      }
    }
  }
  if (!m.quads.empty()) {
    o << "*ELEMENT, TYPE=" << (abaqus ? "CAX8H" : "CAX8R") << ", ELSET=EALL\n";
    for (const auto& q : m.quads) {
      ++id;
      o << id;
      for (int k = 0; k < 8; ++k) o << ", " << q[static_cast<std::size_t>(k)] + 1;  // the centre node dropped
      o << "\n";
      for (int f = 0; f < 4; ++f) {
        const int a = q[static_cast<std::size_t>(f)], b = q[static_cast<std::size_t>((f + 1) % 4)];
        faces[{std::min(a, b), std::max(a, b)}] = {id, f + 1};
      }
    }
  }
  deck.elements = id;
  for (const auto& [role, ids] : sets)
    if (!ids.empty()) write_set(o, "NSET", "N" + std::string(role == "clamp" ? "CLAMP" : role == "shaft" ? "SHAFT" : "AXIS"), ids);
  // Material (Mooney-Rivlin; D1 = 2 / K, the compressibility Abaqus and CalculiX take).
  const double K = material.K();
  o << "*MATERIAL, NAME=RUBBER\n*HYPERELASTIC, MOONEY-RIVLIN\n" << format("%.10g", material.C10) << ", "
    << format("%.10g", material.C01) << ", " << format("%.10g", K > 0 ? 2 / K : 0.0) << "\n";
  o << "*SOLID SECTION, ELSET=EALL, MATERIAL=RUBBER\n";
  o << "*BOUNDARY\nNCLAMP, 1, 2\n";
  if (!sets["axis"].empty()) o << "NAXIS, 1, 1\n";
  o << "NSHAFT, 1, 1\nNSHAFT, 2, 2, 0.\n";
  // Wetted faces.
  std::vector<std::pair<long, int>> wetted;
  for (const auto& e : m.edges)
    if (m.edge_has(e, m.tag_index("wetted"))) {
      const auto it = faces.find({std::min(e.nodes[0], e.nodes[1]), std::max(e.nodes[0], e.nodes[1])});
      if (it != faces.end()) wetted.push_back(it->second);
    }
  std::sort(wetted.begin(), wetted.end());
  const double p = d.options.pressures.empty() ? 0.0 : d.options.pressures.front();
  auto step = [&](const std::string& title, double x, bool with_pressure) {
    o << "*STEP, NLGEOM, INC=1000\n" << title << "\n*STATIC\n0.1, 1., 1e-6, 0.25\n";
    o << "*BOUNDARY\nNSHAFT, 2, 2, " << format("%.10g", x) << "\n";
    if (with_pressure && p != 0 && !wetted.empty()) {
      o << "*DLOAD\n";
      for (const auto& [el, f] : wetted) o << el << ", P" << f << ", " << format("%.10g", p) << "\n";
    }
    o << "*NODE PRINT, NSET=NSHAFT, TOTALS=ONLY\nRF\n*END STEP\n";
  };
  if (p != 0) {
    step("** pressure " + num(p) + " MPa at x = 0", 0, true);
    step("** the pressure held (CalculiX checks a follower load against the previous iteration's)", 0, false);
  }
  const auto& s = d.options.sweep;
  for (double x = s.step; x <= s.x_max + 1e-9 * s.step; x += s.step) {
    deck.stations_mm.push_back(x);
    step("** stroke x = " + num(x) + " mm", x, false);
  }
  deck.text = o.str();
  return deck;
}

}  // namespace diaphragm::calib
