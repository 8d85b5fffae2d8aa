#include "calib/gci.hpp"

#include "common/format.hpp"

#include <cmath>
#include <stdexcept>

namespace diaphragm::calib {

double representative_size(double area, long cells) { return std::sqrt(area / static_cast<double>(cells)); }

GciResult grid_convergence_index(const std::vector<GridValue>& g, const GciOptions& o) {
  if (g.size() < 3) throw std::invalid_argument("the GCI needs at least three grids, got " + std::to_string(g.size()));
  for (std::size_t i = 1; i < g.size(); ++i)
    if (!(g[i].h > g[i - 1].h))
      throw std::invalid_argument("grid sizes must increase from fine to coarse: h = " + num(g[i].h) + " after " +
                                  num(g[i - 1].h));
  const double phi1 = g[0].value, phi2 = g[1].value, phi3 = g[2].value;
  GciResult r;
  r.r21 = g[1].h / g[0].h;
  r.r32 = g[2].h / g[1].h;
  const double e21 = phi2 - phi1, e32 = phi3 - phi2;
  if (e21 == 0 || e32 == 0) {
    // Nothing changes between two grids: the finest value stands, with no error to estimate.
    r.convergence = Convergence::none;
    r.extrapolated = phi1;
    r.approx_rel_error = phi1 != 0 ? std::abs(e21 / phi1) : 0;
    r.warnings.push_back("two grids give the same value: no apparent order (converged to round-off, or "
                         "the quantity does not depend on the mesh)");
    return r;
  }
  const double s = e32 / e21 > 0 ? 1.0 : -1.0;  // Eq. 3c
  r.convergence = s > 0 ? Convergence::monotonic : Convergence::oscillatory;
  // Eqs. 3a, 3b: p = |ln|e32/e21| + q(p)| / ln r21, q(p) = ln((r21^p - s) / (r32^p - s)); q = 0 when the
  // ratios are equal. Fixed-point iteration from q = 0.
  const double L = std::log(std::abs(e32 / e21));
  double p = std::abs(L) / std::log(r.r21);
  for (int it = 0; it < 200; ++it) {
    const double num_ = std::pow(r.r21, p) - s, den = std::pow(r.r32, p) - s;
    if (!(num_ > 0 && den > 0)) break;  // q undefined: keep the last p (only for s = +1 and tiny p)
    const double next = std::abs(L + std::log(num_ / den)) / std::log(r.r21);
    r.iterations = it + 1;
    if (std::abs(next - p) < 1e-12 * std::max(1.0, p)) {
      p = next;
      break;
    }
    p = next;
  }
  r.apparent_order = p;
  const double rp = std::pow(r.r21, p);
  r.extrapolated = (rp * phi1 - phi2) / (rp - 1);  // Eq. 4a
  r.approx_rel_error = std::abs((phi1 - phi2) / phi1);
  r.extrap_rel_error = std::abs((r.extrapolated - phi1) / r.extrapolated);
  r.gci_fine = o.safety_factor * r.approx_rel_error / (rp - 1);
  const bool noise = std::max(std::abs(e21), std::abs(e32)) <= o.solver_noise * std::abs(phi1);
  if (r.convergence == Convergence::oscillatory && !noise)
    r.warnings.push_back("oscillatory convergence (the differences change sign): the apparent order and the "
                         "extrapolated value are not reliable; refine further");
  if (noise && r.convergence == Convergence::oscillatory)
    r.warnings.push_back("the levels differ by less than the solver's tolerance (" + format("%.0e", o.solver_noise) +
                         " of the value): converged to it");
  if (r.r21 < 1.3 || r.r32 < 1.3)
    r.warnings.push_back("a refinement ratio below 1.3 (r21 = " + format("%.3g", r.r21) + ", r32 = " +
                         format("%.3g", r.r32) + "): Celik recommends > 1.3");
  if (o.expected_order > 0 && std::abs(p - o.expected_order) > o.order_tolerance * o.expected_order)
    r.warnings.push_back("apparent order " + format("%.3g", p) + " is far from the expected " +
                         format("%.3g", o.expected_order) + ": the grids may not be in the asymptotic range");
  return r;
}

}  // namespace diaphragm::calib
