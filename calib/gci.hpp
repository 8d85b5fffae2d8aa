#pragma once
// Discretisation error from a series of grids: the Grid Convergence Index of Celik, Ghia, Roache, Freitas,
// Coleman & Raad, "Procedure for estimation and reporting of uncertainty due to discretization in CFD
// applications", J. Fluids Eng. 130 (2008) 078001 (the ASME procedure, after Roache 1994). Pure arithmetic on
// (representative size, value) pairs; knows nothing of meshes or solvers.
#include <string>
#include <vector>

namespace diaphragm::calib {

// One grid: its representative size h = (total area / N)^(1/2) for a 2D grid of N cells (Celik Eq. 1), and
// the quantity computed on it.
struct GridValue {
  double h = 0;
  double value = 0;
};

enum class Convergence {
  monotonic,    // eps32 / eps21 > 0
  oscillatory,  // eps32 / eps21 < 0: p from |eps|, the extrapolation is only indicative (Celik, step 3)
  none,         // two equal values: nothing to extrapolate
};

// The three-grid estimate on the finest three of a series (fine = 1, medium = 2, coarse = 3).
struct GciResult {
  double r21 = 0, r32 = 0;        // refinement ratios h2/h1, h3/h2 (> 1)
  double apparent_order = 0;      // p, Celik Eqs. 3a-3c (fixed-point iteration for unequal ratios)
  int iterations = 0;             // of that iteration
  double extrapolated = 0;        // phi_ext^21, Eq. 4a
  double approx_rel_error = 0;    // e_a^21 = |(phi1 - phi2) / phi1|, Eq. 5a
  double extrap_rel_error = 0;    // e_ext^21 = |(phi_ext - phi1) / phi_ext|, Eq. 5b
  double gci_fine = 0;            // GCI_fine^21 = Fs e_a / (r21^p - 1), Eq. 5c, Fs = safety factor
  Convergence convergence = Convergence::monotonic;
  std::vector<std::string> warnings;  // oscillatory, order far from the expected one, ratios below 1.3, ...
};

struct GciOptions {
  double safety_factor = 1.25;  // Celik's value for three or more grids
  double expected_order = 0;    // the element's formal order for this quantity; 0 = do not compare
  double order_tolerance = 0.3; // warn when |p - expected| > tolerance * expected
  // Differences below this share of the value are the solver's own tolerance (Newton stops at a relative
  // residual of 1e-8), not discretisation: their signs mean nothing, so no oscillation is reported for them.
  double solver_noise = 1e-6;
};

// grids ordered fine to coarse (h increasing); at least three, the finest three are used. Throws
// std::invalid_argument for fewer than three grids or sizes that do not increase.
GciResult grid_convergence_index(const std::vector<GridValue>& fine_to_coarse, const GciOptions& options = {});

// The representative size of a 2D grid of `cells` cells covering `area` (Celik Eq. 1).
double representative_size(double area, long cells);

}  // namespace diaphragm::calib
