#pragma once
// Verification problems with closed-form solutions, shared by the test suite and
// `diaphragm verify`. Each runs the full nonlinear solver (mesh, element, Newton, load stepping) and returns
// computed and analytic values side by side.
#include "fem/solve.hpp"
#include "materials/rubber.hpp"

#include <string>
#include <vector>

namespace diaphragm::fem {

struct VerificationRow {
  std::string quantity;  // e.g. "axial force at stretch 1.50"
  std::string unit;      // "N", "MPa", "-"
  double computed = 0, reference = 0;
  double tolerance = 0;  // relative
  std::string reference_name;  // "exact (compressible)", "incompressible closed form"
  double relative_error() const;
  bool pass() const { return relative_error() <= tolerance; }
};

struct VerificationCase {
  std::string name;
  std::vector<VerificationRow> rows;
  int equations = 0, elements = 0, load_steps = 0, newton_iterations = 0;
  bool solved = false;
  std::string failure;
  // The solved problems (one per load case), for field output.
  std::vector<std::shared_ptr<SolvedProblem>> solutions;
  std::vector<std::string> solution_names;
};

// Case 1: solid cylinder radius 5, height 10 mm, bottom held axially, top pulled to stretch lambda, radial
// faces free. Axial force against the exact homogeneous solution of the same compressible energy
// (tolerance 1e-6) and against the incompressible closed form F = pi R^2 2 (l - l^-2)(C10 + C01 / l).
// Each case meshes with 6-node triangles (two per cell of its structured grid) or, with `shape`, 9-node
// quadrilaterals (one per cell).
VerificationCase uniaxial_tension_case(const materials::RubberSpec& rubber, const std::vector<double>& stretches,
                                       int nr, int nz, const SolverSettings& s,
                                       mesh::CellShape shape = mesh::CellShape::triangle);

// Case 2: thick cylinder A = 5, B = 10 mm in plane strain along the axis, internal follower pressure
// p(lambda_a) = mu [ln(la/lb) + 1/(2 lb^2) - 1/(2 la^2)], lb^2 = 1 + (la^2 - 1) A^2/B^2.
VerificationCase thick_cylinder_case(const materials::RubberSpec& rubber, double lambda_a, int nr,
                                     const SolverSettings& s, mesh::CellShape shape = mesh::CellShape::triangle);
double thick_cylinder_pressure(double mu, double A, double B, double lambda_a);
// Inner stretch at pressure p (inverse of the above, by bisection).
double thick_cylinder_stretch(double mu, double A, double B, double p);

// Case 3: thick sphere A = 5, B = 10 mm (quarter annulus in r-z), internal follower pressure
// p = C10 [4/lb + lb^-4 - 4/la - la^-4] + C01 [4 la - 2 la^-2 - 4 lb + 2 lb^-2], lb^3 = 1 + (la^3 - 1) A^3/B^3.
VerificationCase thick_sphere_case(const materials::RubberSpec& rubber, double lambda_a, int nrho, int ntheta,
                                   const SolverSettings& s, mesh::CellShape shape = mesh::CellShape::triangle);
double thick_sphere_pressure(double C10, double C01, double A, double B, double lambda_a);



}  // namespace diaphragm::fem
