#include "calib/inp_export.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <set>
#include <sstream>

#include "common/error.hpp"
#include "common/format.hpp"

namespace diaphragm::calib {

namespace {

using Face = std::pair<long, int>;  // element number, face number (1-based)

// Sixteen node or element numbers per line at most (Abaqus' limit for data lines of sets).
void write_set(std::ostringstream& o, const std::string& kind, const std::string& name, const std::set<long>& ids) {
  o << "*" << kind << ", " << kind.substr(0, 1) << "SET=" << name << "\n";
  int k = 0;
  for (long id : ids) o << id << (++k % 16 == 0 || k == static_cast<int>(ids.size()) ? "\n" : ", ");
}

void write_surface(std::ostringstream& o, const std::string& name, const std::vector<Face>& faces) {
  o << "*SURFACE, NAME=" << name << ", TYPE=ELEMENT\n";
  for (const auto& [el, f] : faces) o << el << ", S" << f << "\n";
}

std::string upper(std::string s) {
  for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  for (char& c : s)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  return s;
}


// The rubber: nodes, elements, and each element face by its corner pair (either order).
struct RubberMesh {
  std::map<std::pair<int, int>, Face> faces;
  long elements = 0;
};

RubberMesh write_rubber(std::ostringstream& o, const mesh::Mesh& m, bool abaqus) {
  RubberMesh r;
  o << "*NODE, NSET=NRUBBER\n";
  for (std::size_t i = 0; i < m.nodes.size(); ++i) o << i + 1 << ", " << num(m.nodes[i].x(), 15) << ", " << num(m.nodes[i].y(), 15) << "\n";
  auto element = [&](const auto& nodes, int count, int corners) {
    ++r.elements;
    o << r.elements;
    for (int k = 0; k < count; ++k) o << ", " << nodes[static_cast<std::size_t>(k)] + 1;
    o << "\n";
    for (int f = 0; f < corners; ++f) {
      const int a = nodes[static_cast<std::size_t>(f)], b = nodes[static_cast<std::size_t>((f + 1) % corners)];
      r.faces[{std::min(a, b), std::max(a, b)}] = {r.elements, f + 1};
    }
  };
  if (!m.triangles.empty()) {
    o << "*ELEMENT, TYPE=" << (abaqus ? "CAX6H" : "CAX6") << ", ELSET=ERUBBER\n";
    for (const auto& t : m.triangles) element(t, 6, 3);
  }
  if (!m.quads.empty()) {
    o << "*ELEMENT, TYPE=" << (abaqus ? "CAX8H" : "CAX8R") << ", ELSET=ERUBBER\n";
    for (const auto& q : m.quads) element(q, 8, 4);  // the centre node dropped
  }
  return r;
}

// The element faces on the boundary edges `keep` selects, sorted.
template <class Keep>
std::vector<Face> boundary_faces(const mesh::Mesh& m, const RubberMesh& r, Keep keep) {
  std::vector<Face> out;
  for (const auto& e : m.edges)
    if (keep(e)) {
      const auto it = r.faces.find({std::min(e.nodes[0], e.nodes[1]), std::max(e.nodes[0], e.nodes[1])});
      if (it != r.faces.end()) out.push_back(it->second);
    }
  std::sort(out.begin(), out.end());
  return out;
}

// A rigid part's surface as points along it: lines cut into pieces of at most `piece` mm, arcs into chords
// whose sagitta is at most 1e-3 mm. On an arc that bends away from the body (a concave part: the arc runs
// counter-clockwise, its outward normal towards the centre) the chords would cut into the rubber lying on the
// true surface and the penalty would press it there, so those points move into the body by the sagitta: the
// chords then lie behind the true surface, as they do on a convex arc.
std::vector<mesh::Vec2> chord_points(const mesh::RigidPart& part, double piece) {
  std::vector<mesh::Vec2> pts{part.surface.front().start};
  for (const auto& e : part.surface) {
    int n = std::max(1, static_cast<int>(std::ceil(mesh::length(e) / piece)));
    double inward = 0;  // how far the points of this edge move into the body
    mesh::Vec2 centre(0, 0);
    if (e.is_arc()) {
      const auto a = mesh::arc_geometry(e);
      const double max_angle = 2 * std::acos(std::max(0.0, 1 - 1e-3 / a.radius));
      n = std::max(n, static_cast<int>(std::ceil(std::abs(a.sweep) / max_angle)));
      if (a.sweep > 0) inward = a.radius * (1 - std::cos(0.5 * std::abs(a.sweep) / n));
      centre = a.centre;
    }
    if (inward > 0) pts.back() += inward * (pts.back() - centre).normalized();
    for (int k = 1; k <= n; ++k) {
      mesh::Vec2 p = mesh::point_at(e, static_cast<double>(k) / n);
      if (inward > 0) p += inward * (p - centre).normalized();
      pts.push_back(p);
    }
  }
  return pts;
}

struct RigidOut {
  std::vector<std::string> masters;      // surface names
  std::set<long> moving_nodes;           // nodes that follow the shaft (CalculiX strips, Abaqus reference nodes)
  std::vector<std::string> fixed_sets;   // node sets held at u = 0
  std::vector<std::string> moving_sets;  // Abaqus: reference nodes of the parts that follow the shaft
  long last_node = 0;
};

// CalculiX: a strip of CAX4 elements one layer deep behind each part's surface, all its nodes prescribed.
// Element (a1, a0, b0, b1) with b = a - depth n is counter-clockwise and its face 1 (a1 a0) is the surface.
RigidOut write_rigid_strips(std::ostringstream& o, const std::vector<mesh::RigidPart>& parts, long first_node,
                            long first_element, double piece) {
  RigidOut out;
  long node = first_node, el = first_element;
  for (const auto& part : parts) {
    const auto pts = chord_points(part, piece);
    const std::string name = upper(part.name);
    // One layer half a contact face deep, shallower than half the tightest convex arc (its offset points
    // would cross behind it).
    double depth = 0.5 * piece;
    for (const auto& e : part.surface)
      if (e.is_arc() && mesh::arc_geometry(e).sweep < 0) depth = std::min(depth, 0.5 * mesh::arc_geometry(e).radius);
    std::vector<long> a_ids, b_ids;
    o << "*NODE, NSET=NRIG_" << name << "\n";
    for (std::size_t i = 0; i < pts.size(); ++i) {
      // The body's side: the right normal of the neighbouring chords' mean direction.
      const mesh::Vec2 t = (pts[std::min(i + 1, pts.size() - 1)] - pts[i == 0 ? 0 : i - 1]).normalized();
      const mesh::Vec2 b = pts[i] - depth * mesh::Vec2(-t.y(), t.x());
      a_ids.push_back(++node);
      o << node << ", " << num(pts[i].x(), 15) << ", " << num(pts[i].y(), 15) << "\n";
      b_ids.push_back(++node);
      o << node << ", " << num(b.x(), 15) << ", " << num(b.y(), 15) << "\n";
    }
    o << "*ELEMENT, TYPE=CAX4, ELSET=ERIGID\n";
    std::vector<Face> faces;
    for (std::size_t i = 0; i + 1 < pts.size(); ++i) {
      o << ++el << ", " << a_ids[i + 1] << ", " << a_ids[i] << ", " << b_ids[i] << ", " << b_ids[i + 1] << "\n";
      faces.push_back({el, 1});
    }
    write_surface(o, "R_" + name, faces);
    out.masters.push_back("R_" + name);
    if (part.moves_with_shaft) {
      out.moving_nodes.insert(a_ids.begin(), a_ids.end());
      out.moving_nodes.insert(b_ids.begin(), b_ids.end());
    } else {
      out.fixed_sets.push_back("NRIG_" + name);
    }
  }
  out.last_node = node;
  if (!parts.empty())
    o << "*MATERIAL, NAME=RIGID\n*ELASTIC\n210000., 0.3\n*SOLID SECTION, ELSET=ERIGID, MATERIAL=RIGID\n";
  return out;
}

// Abaqus: each part an analytical rigid surface (arcs over 170 degrees in halves) on a reference node of its
// own: held, or (a part that moves with the shaft) tied to the shaft's reference node.
RigidOut write_analytical_surfaces(std::ostringstream& o, const std::vector<mesh::RigidPart>& parts, long first_node) {
  RigidOut out;
  long node = first_node;
  for (const auto& part : parts) {
    const std::string name = upper(part.name);
    const mesh::Vec2 s = part.surface.front().start;
    o << "*SURFACE, TYPE=SEGMENTS, NAME=R_" << name << "\nSTART, " << num(s.x(), 15) << ", " << num(s.y(), 15) << "\n";
    for (const auto& e : part.surface) {
      if (!e.is_arc()) {
        o << "LINE, " << num(e.end.x(), 15) << ", " << num(e.end.y(), 15) << "\n";
        continue;
      }
      const auto a = mesh::arc_geometry(e);
      const int n = std::abs(a.sweep) > 170 * std::numbers::pi / 180 ? 2 : 1;
      for (int k = 1; k <= n; ++k) {
        const mesh::Vec2 p = mesh::point_at(e, static_cast<double>(k) / n);
        o << "CIRCL, " << num(p.x(), 15) << ", " << num(p.y(), 15) << ", " << num(a.centre.x(), 15) << ", " << num(a.centre.y(), 15) << "\n";
      }
    }
    out.masters.push_back("R_" + name);
    o << "*NODE, NSET=NREF_" << name << "\n" << ++node << ", " << num(s.x(), 15) << ", " << num(s.y(), 15) << "\n";
    o << "*RIGID BODY, ANALYTICAL SURFACE=R_" << name << ", REF NODE=" << node << "\n";
    if (part.moves_with_shaft) {
      out.moving_nodes.insert(node);
      out.moving_sets.push_back("NREF_" + name);
    } else {
      out.fixed_sets.push_back("NREF_" + name);
    }
  }
  out.last_node = node;
  return out;
}

double mean_face_length(const mesh::Mesh& m, const std::vector<Face>& faces, const RubberMesh& r) {
  std::set<Face> wanted(faces.begin(), faces.end());
  double sum = 0;
  int n = 0;
  for (const auto& e : m.edges) {
    const auto it = r.faces.find({std::min(e.nodes[0], e.nodes[1]), std::max(e.nodes[0], e.nodes[1])});
    if (it != r.faces.end() && wanted.count(it->second)) {
      sum += (m.nodes[static_cast<std::size_t>(e.nodes[0])] - m.nodes[static_cast<std::size_t>(e.nodes[1])]).norm();
      ++n;
    }
  }
  return n > 0 ? sum / n : 1.0;
}

using NodeSets = std::map<std::string, std::set<long>>;

// Node numbers (1-based) by boundary role. The shaft's nodes are driven; a clamp node on the shaft too stays
// clamped; an axis node on the shaft is the shaft's (its u_r = 0 either way).
NodeSets role_sets(const DiaphragmCase& d) {
  const mesh::Mesh& m = *d.setup.mesh;
  NodeSets sets;
  for (const auto& e : m.edges)
    for (const char* role : {"clamp", "shaft", "axis"})
      if (m.edge_has(e, m.tag_index(role)))
        for (int n : e.nodes) sets[role].insert(n + 1);
  if (sets["shaft"].empty()) throw InputError("shaft", "no edge of '" + d.name() + "' is tagged shaft: nothing drives it");
  if (sets["clamp"].empty()) throw InputError("clamp", "no edge of '" + d.name() + "' is tagged clamp");
  for (long n : sets["clamp"]) sets["shaft"].erase(n);
  for (long n : sets["shaft"]) sets["axis"].erase(n);
  return sets;
}

void write_material(std::ostringstream& o, const materials::RubberSpec& material) {
  const double K = material.K();  // D1 = 2 / K, the compressibility Abaqus and CalculiX take
  o << "*MATERIAL, NAME=RUBBER\n*HYPERELASTIC, MOONEY-RIVLIN\n" << format("%.10g", material.C10) << ", "
    << format("%.10g", material.C01) << ", " << format("%.10g", K > 0 ? 2 / K : 0.0) << "\n";
  o << "*SOLID SECTION, ELSET=ERUBBER, MATERIAL=RUBBER\n";
}

// Contact: the `contact` faces against every rigid part; self-contact on every free face (neither clamped,
// bonded nor on the axis), as our solver's (fem/solid_self_contact.cpp). Frictionless, with our penalty
// (eps = penalty_factor * E / h, E = 3 mu; fem/solid_contact.cpp) where CalculiX needs one; Abaqus enforces
// it exactly.
RigidOut write_contact(std::ostringstream& o, const DiaphragmCase& d, const materials::RubberSpec& material,
                       const RubberMesh& rubber, bool abaqus, InpDeck& deck) {
  const mesh::Mesh& m = *d.setup.mesh;
  const auto& rigid = d.setup.rigid;
  const auto contact = boundary_faces(m, rubber, [&](const auto& e) { return m.edge_has(e, m.tag_index("contact")); });
  const bool with_contact = !contact.empty() && !rigid.empty();
  const double piece = mean_face_length(m, contact, rubber);
  RigidOut r;
  r.last_node = deck.nodes;
  if (with_contact) {
    r = abaqus ? write_analytical_surfaces(o, rigid, deck.nodes) : write_rigid_strips(o, rigid, deck.nodes, deck.elements, piece);
    write_surface(o, "SCONTACT", contact);
    deck.contact_faces = static_cast<int>(contact.size());
    deck.rigid_parts = static_cast<int>(rigid.size());
  }
  const auto free_faces = boundary_faces(m, rubber, [&](const auto& e) {
    for (const char* held : {"clamp", "shaft", "axis"})
      if (m.edge_has(e, m.tag_index(held))) return false;
    return true;
  });
  const bool with_self = d.setup.contact.self.enabled && !free_faces.empty();
  if (with_self) {
    write_surface(o, "SFREE", free_faces);
    deck.self_contact_faces = static_cast<int>(free_faces.size());
  }
  if (!with_contact && !with_self) return r;
  o << "*SURFACE INTERACTION, NAME=FRICTIONLESS\n";
  if (abaqus)
    o << "*SURFACE BEHAVIOR, PRESSURE-OVERCLOSURE=HARD\n";
  else
    o << "*SURFACE BEHAVIOR, PRESSURE-OVERCLOSURE=LINEAR\n"
      << format("%.6g", d.setup.contact.penalty_factor * 3 * material.mu() / piece) << "\n";
  for (const auto& master : r.masters)
    o << "*CONTACT PAIR, INTERACTION=FRICTIONLESS, TYPE=SURFACE TO SURFACE\nSCONTACT, " << master << "\n";
  // Self-contact: the free surface paired with itself (Abaqus: the second surface left blank; CalculiX: the
  // same surface as both), each tool with its own rules for which faces may pair.
  if (with_self)
    o << (abaqus ? "*CONTACT PAIR, INTERACTION=FRICTIONLESS\nSFREE,\n"
                 : "*CONTACT PAIR, INTERACTION=FRICTIONLESS, TYPE=SURFACE TO SURFACE\nSFREE, SFREE\n");
  return r;
}

// The rigid shaft: a reference node carrying the bonded nodes (u_r = 0 on them; Abaqus: a rigid body tied to
// them, CalculiX: an equation u_z = u_z,ref per node) and, by equations, the parts that move with it; then
// every support. Its displacement is the stroke. Returns the node set the shaft force is read from: Abaqus
// reports the reaction at the reference node, whose boundary condition carries the rigid body and the
// equations; CalculiX reports reactions from the elements only (none at the reference node), so there the
// tied nodes' total.
std::string write_shaft_and_supports(std::ostringstream& o, const mesh::Mesh& m, NodeSets& sets, const RigidOut& r,
                                     bool abaqus) {
  const long ref = r.last_node + 1;
  const mesh::Vec2 ref_at = m.nodes[static_cast<std::size_t>(*sets["shaft"].begin() - 1)];
  o << "*NODE, NSET=NSHAFT_REF\n" << ref << ", " << num(ref_at.x(), 15) << ", " << num(ref_at.y(), 15) << "\n";
  std::set<long> tied = r.moving_nodes;
  if (abaqus)
    o << "*RIGID BODY, REF NODE=" << ref << ", TIE NSET=NSHAFT\n";
  else
    tied.insert(sets["shaft"].begin(), sets["shaft"].end());
  if (!tied.empty()) {
    o << "*EQUATION\n";
    for (long n : tied) o << "2\n" << n << ", 2, 1., " << ref << ", 2, -1.\n";
  }
  if (!r.moving_nodes.empty()) write_set(o, "NSET", "NON_SHAFT", r.moving_nodes);
  if (!abaqus) {
    std::set<long> driven = sets["shaft"];
    driven.insert(r.moving_nodes.begin(), r.moving_nodes.end());
    write_set(o, "NSET", "NDRIVEN", driven);
  }
  o << "*BOUNDARY\nNCLAMP, 1, 2\n";
  if (!sets["axis"].empty()) o << "NAXIS, 1, 1\n";
  // (Abaqus: the rigid body holds its nodes' u_r through the reference node's, which a boundary condition on
  // them would over-constrain.)
  o << (abaqus ? "" : "NSHAFT, 1, 1\n") << "NSHAFT_REF, 1, 1\nNSHAFT_REF, 2, 2, 0.\n" << (abaqus ? "NSHAFT_REF, 6, 6\n" : "");
  if (!r.moving_nodes.empty()) o << "NON_SHAFT, 1, 1\n" << (abaqus ? "NON_SHAFT, 6, 6\n" : "");
  for (const auto& s : r.fixed_sets) o << s << ", 1, 2\n" << (abaqus ? s + ", 6, 6\n" : "");
  return abaqus ? "NSHAFT_REF" : "NDRIVEN";
}

// The pressure (applied at x = 0 and held over a step of its own) and one step per station of the positive
// stroke branch, each printing the shaft force.
void write_steps(std::ostringstream& o, const DiaphragmCase& d, const RubberMesh& rubber, const std::string& force_set,
                 InpDeck& deck) {
  const mesh::Mesh& m = *d.setup.mesh;
  const std::vector<Face> wetted =
      boundary_faces(m, rubber, [&](const auto& e) { return m.edge_has(e, m.tag_index("wetted")); });
  const double p = d.options.pressures.empty() ? 0.0 : d.options.pressures.front();
  auto step = [&](const std::string& title, double x, bool with_pressure) {
    o << "*STEP, NLGEOM, INC=1000\n" << title << "\n*STATIC\n0.1, 1., 1e-6, 0.25\n";
    o << "*BOUNDARY\nNSHAFT_REF, 2, 2, " << format("%.10g", x) << "\n";
    if (with_pressure && p != 0 && !wetted.empty()) {
      o << "*DLOAD\n";
      for (const auto& [el, f] : wetted) o << el << ", P" << f << ", " << format("%.10g", p) << "\n";
    }
    o << "*NODE PRINT, NSET=" << force_set << ", TOTALS=ONLY\nRF\n*END STEP\n";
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
}

// What the deck leaves out, for its header.
std::vector<std::string> not_expressed(const DiaphragmCase& d, const InpDeck& deck, bool abaqus) {
  std::vector<std::string> out;
  if (!d.setup.rigid.empty() && deck.contact_faces == 0)
    out.push_back("contact: no face is tagged contact, so the rigid parts are not written");
  if (deck.self_contact_faces > 0)
    out.push_back("our self-contact's pairing rules (neighbours within two wall thicknesses pair only across a "
                  "concave turn; a pair acts once approached): the deck pairs the free surface with itself by the "
                  "solver's own rules");
  if (deck.rigid_parts > 0 && !abaqus)
    out.push_back("the rigid parts' arcs: chords within 1e-3 mm, behind the true surface (CalculiX has no analytical surfaces)");
  out.push_back("the moulded natural state (installation prestrain): not exported");
  if (!abaqus) out.push_back("hybrid (u-p) elements: CalculiX has none; compare at K / mu = 100 or 1000");
  if (!d.setup.mesh->quads.empty()) out.push_back("the quadrilaterals' centre nodes (CAX8 has 8)");
  return out;
}

}  // namespace

InpDeck inp_deck(const DiaphragmCase& d, const materials::RubberSpec& material, InpDialect dialect,
                 const std::string& header) {
  const mesh::Mesh& m = *d.setup.mesh;
  const bool abaqus = dialect == InpDialect::abaqus;
  NodeSets sets = role_sets(d);
  InpDeck deck;
  std::ostringstream body;
  const RubberMesh rubber = write_rubber(body, m, abaqus);
  deck.nodes = static_cast<long>(m.nodes.size());
  deck.elements = rubber.elements;
  for (const auto& [role, ids] : sets)
    if (!ids.empty()) write_set(body, "NSET", std::string("N").append(upper(role)), ids);
  write_material(body, material);
  const RigidOut rigid = write_contact(body, d, material, rubber, abaqus, deck);
  const std::string force_set = write_shaft_and_supports(body, m, sets, rigid, abaqus);
  write_steps(body, d, rubber, force_set, deck);
  deck.not_expressed = not_expressed(d, deck, abaqus);
  std::ostringstream o;
  o << "** " << header << "\n** diaphragm '" << d.name() << "', dialect " << (abaqus ? "abaqus" : "calculix")
    << "; units mm, N, MPa; axisymmetric: x = r, y = z\n";
  for (const auto& n : deck.not_expressed) o << "** not expressed: " << n << "\n";
  o << "*HEADING\n" << d.name() << " characterisation (diaphragm export)\n" << body.str();
  deck.text = o.str();
  return deck;
}

}  // namespace diaphragm::calib
