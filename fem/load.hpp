#pragma once
// A load on the axisymmetric solid as one piece (FElupe's items, MFEM's integrators): its share of the
// residual R = f_int - f_ext, of the tangent dR/du and of the total potential energy at a state. A new load is a
// class deriving from Load, registered on the model (Model::loads); the solid calls it in its assembly, its
// parameter derivative (the load-step predictor) and its energy (the stable path) without knowing what it is.
//
// Loads here have no state of their own between evaluations. Contact and self-contact, whose multipliers are
// updated between solves (augmented Lagrangian) and which change the tangent's sparsity pattern, are the
// solid's own (solid_contact.cpp, solid_self_contact.cpp).
#include "fem/linear_solver.hpp"
#include "mesh/mesh.hpp"

#include <optional>
#include <string>
#include <vector>

namespace diaphragm::fem {

// The history a load follows as the solid's load factor t goes from 0 to 1 (AxisymmetricSolid).
enum class LoadHistory {
  follows_t,  // scales with t (the default)
  liquid,     // the liquid's history (AxisymmetricSolid::set_liquid_scale: held while the shaft strokes)
  shaft,      // the shaft's (AxisymmetricSolid::set_shaft_scale)
  none,       // not scaled: a force of the state alone (a spring, an elastic foundation)
};

// What a load sees of the solid: the mesh, its dof numbering (displacements 2 * node + component, the
// shaft's axial displacement at shaft_dof) and the element's edges.
struct LoadSite {
  const mesh::Mesh& mesh;
  bool linear_edges = false;  // edges interpolated by their two corners (P1/Q1), else by three nodes
  int shaft_dof = -1;         // -1: no shaft
  const std::vector<int>& shaft_nodes;
  // The solid's liquid (Model::liquid) and its wetted surface, when it has one (wetted_volume.hpp).
  const class WettedVolume* wetted = nullptr;
};

// Where a load adds its share at the state u (every dof, AxisymmetricSolid::full_state).
class LoadAssembly {
 public:
  virtual ~LoadAssembly() = default;
  virtual const Vector& state() const = 0;
  // Whether the tangent is wanted: when false, add() may be given ke = nullptr.
  virtual bool wants_tangent() const = 0;
  // Add re (length n, a share of R = f_int - f_ext: minus the external force) over the dofs `dofs` (-1
  // entries skipped) and, where given, the row-major n x n block ke = d re / d u.
  virtual void add(const int* dofs, int n, const double* re, const double* ke) = 0;
  // The load's force level for the solid's residual scale (the norm of external forces and reactions, N):
  // add |f|^2 of the forces it applied.
  virtual void add_force_level(double squared) = 0;
};

class Load {
 public:
  virtual ~Load() = default;
  // The load's name in messages ("follower pressure on 'inner'").
  virtual std::string name() const = 0;
  virtual LoadHistory history() const { return LoadHistory::follows_t; }
  // Whether its tangent is symmetric (a conservative load): an unsymmetric one asks for an LU (fem/solve.cpp).
  virtual bool symmetric() const { return true; }
  // Once, when the solid is built: throws InputError naming the key and the problem (an unknown tag, a node
  // that does not exist, a shaft load without a shaft).
  virtual void check(const LoadSite&) const {}
  // Its share at out.state() at the history's factor (1 for LoadHistory::none).
  virtual void add(const LoadSite& site, double factor, LoadAssembly& out) const = 0;
  // Its share of the total potential energy at u (N mm), whose gradient is what add() adds; nothing when the
  // load has no potential (then the solid has none either).
  virtual std::optional<double> potential(const LoadSite& site, const Vector& u, double factor) const = 0;
};

}  // namespace diaphragm::fem
