#pragma once
// The definition of an axisymmetric solid problem: mesh, material, element, supports and loads. Loads and prescribed
// values are given at load factor t = 1 and scale linearly with t. Units: mm, N, MPa.
#include "fem/load.hpp"
#include "fem/prestrain.hpp"
#include "fem/self_contact.hpp"
#include "materials/hyperelastic.hpp"
#include "mesh/mesh.hpp"
#include "mesh/rigid.hpp"

#include <optional>

#include <memory>
#include <string>
#include <vector>

namespace diaphragm::fem {

// The interpolation; the mesh's family gives the element's shape. On triangles the names say it; on
// quadrilaterals (9-node) the same choices are the tensor-product elements: Taylor-Hood Q2/Q1 (biquadratic
// displacement, continuous bilinear pressure; inf-sup stable like P2/P1: Brezzi & Fortin 1991, Sec. VI.6),
// Q2 and Q1 (the four corners, bilinear).
enum class ElementType {
  // Quadratic displacement, continuous linear pressure (Taylor-Hood P2/P1): inf-sup stable, locking-free for
  // any bulk modulus including the incompressible limit. Default.
  TaylorHoodP2P1,
  // Quadratic displacement only: fine for compressible materials, locks as K/mu grows.
  DisplacementP2,
  // Linear displacement only (uses the corner nodes): the classic locking element, for comparison.
  DisplacementP1,
};
std::string to_string(ElementType e);
ElementType element_type_from_string(const std::string& s);  // "p2p1", "p2", "p1"; throws std::invalid_argument

enum Component { kR = 0, kZ = 1 };

// u_component = value (mm) on every node of the edges tagged `tag`.
struct PrescribedDisplacement {
  std::string tag;
  int component = kZ;
  double value = 0;
};
// The rigid shaft bonded to the edges tagged `tag`: their nodes keep u_r = 0 and share one axial
// displacement, an extra unknown whose conjugate is the axial force on the shaft. Displacement control
// prescribes that displacement (value in mm at t = 1, the force is the reaction); force control applies an
// axial force (value in N at t = 1) and the displacement follows. An empty tag means a shaft bonded to no
// rubber that only drives rigid parts (a platen, a piston skirt).
struct RigidShaft {
  std::string tag = "shaft";
  bool force_control = false;
  double value = 0;
};

// Frictionless contact between the nodes of edges tagged `tag` and a rigid analytic surface (which follows
// the shaft's axial displacement when part.moves_with_shaft). Augmented Lagrangian on a penalty energy
// sum_a w_a / (2 eps) <lambda_a - eps g_a>^2 (w_a: the node's reference surface area 2 pi R ds; Simo & Laursen
// 1992): after each converged Newton solve the multipliers are updated until no node penetrates more than
// the tolerance.
struct ContactPair {
  std::string tag = "contact";
  mesh::RigidPart part;
};
struct ContactSettings {
  double penalty_factor = 10;   // eps = penalty_factor * E / h_contact (E = 3 mu; h: mean contact edge length)
  double gap_tolerance = 0;     // mm; 0 = 1% of h_contact
  int max_augmentations = 20;   // multiplier updates per load step
  double smoothing = 0.5;       // the contact law is C1-smoothed over penetrations up to 2 * smoothing * gap_tolerance, in (0, 1)
  // Self-contact of the rubber's own boundary (fem/self_contact.hpp), with the same law, penalty factor,
  // tolerance and multiplier updates (penalty on the mean length of the boundary edges that take part: every
  // boundary edge except those of a prescribed displacement, of the shaft and on the axis).
  SelfContactSettings self;
};

// Liquid pressure (MPa at t = 1) on the edges tagged `tag` (the liquid on the side away from the rubber):
// a follower load on the wetted surface plus, when the wetted chain ends on the shaft, the same pressure
// on the shaft's rigid face inside that end (axial force p pi r_end^2). This is exactly the load whose
// virtual work is p dV, V the liquid volume bounded by the wetted surface (see wetted_volume.hpp), so the
// shaft force and the volume obey Maxwell's reciprocity dF/dp = dV/dx.
struct LiquidPressure {
  std::string tag = "wetted";
  double pressure = 0;
};

struct Model {
  std::shared_ptr<const mesh::Mesh> mesh;
  std::shared_ptr<const materials::Hyperelastic> material;
  ElementType element = ElementType::TaylorHoodP2P1;
  std::vector<PrescribedDisplacement> displacements;
  // Loads on the solid (fem/load.hpp; the built-in ones in fem/loads.hpp), each checked when the solid is built.
  // The liquid's and the shaft's are given below: the solid measures their volume and displacement.
  std::vector<std::shared_ptr<const Load>> loads;
  std::optional<RigidShaft> shaft;
  std::vector<ContactPair> contacts;
  ContactSettings contact;
  std::optional<LiquidPressure> liquid;
  // A natural state other than the mesh's (fem/prestrain.hpp): empty, the mesh is stress-free. The solid then
  // starts with it off (AxisymmetricSolid::set_prestrain_scale) so that it can be stepped on.
  NaturalState natural_state;
  // Throws InputError naming the problem (unknown tag, bad component, incompressible law with a
  // displacement-only element, a mesh of both triangles and quadrilaterals, ...).
  void validate() const;
};

}  // namespace diaphragm::fem
