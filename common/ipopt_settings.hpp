#pragma once
// The Ipopt options our two calibrations share (calib/calibration_nlp.cpp: the geometry; dynamics/diagnose/
// calibration.cpp: the lumped model's parameters), in one place. Both objectives are expensive and noisy
// (each evaluation a characterisation or an integration), so both stop on the objective's change, backtrack
// fast and not for long, take no second-order corrections, and keep every trial point inside the bounds.
// Header only: the libraries that use it link Ipopt, common does not.
//
// The environment variable DIAPHRAGM_IPOPT_PRINT (any value) turns Ipopt's own iteration log on (print
// level 5, on stdout), for looking into a calibration that does not settle.
#include <IpIpoptApplication.hpp>

#include <cstdlib>

namespace diaphragm {

struct IpoptSettings {
  int max_iterations = 100;
  double tol = 1e-8;                        // Ipopt's convergence tolerance
  double acceptable_tol = 1e-4;             // ... and the "acceptable" one, with:
  double acceptable_obj_change_tol = 1e-6;  // the objective's relative change counted as settled
  int acceptable_iter = 3;                  // over this many iterations
  double alpha_red_factor = 0.3;            // backtracking factor

  void apply(Ipopt::IpoptApplication& app) const {
    auto& o = *app.Options();
    o.SetIntegerValue("print_level", std::getenv("DIAPHRAGM_IPOPT_PRINT") ? 5 : 0);
    o.SetStringValue("sb", "yes");
    o.SetIntegerValue("max_iter", max_iterations);
    o.SetNumericValue("tol", tol);
    o.SetNumericValue("acceptable_tol", acceptable_tol);
    o.SetNumericValue("acceptable_obj_change_tol", acceptable_obj_change_tol);
    o.SetIntegerValue("acceptable_iter", acceptable_iter);
    o.SetStringValue("mu_strategy", "adaptive");
    o.SetStringValue("nlp_scaling_method", "none");
    o.SetNumericValue("alpha_red_factor", alpha_red_factor);
    o.SetIntegerValue("max_soc", 0);
    o.SetNumericValue("bound_push", 1e-6);
    o.SetNumericValue("bound_frac", 1e-6);
    o.SetStringValue("honor_original_bounds", "yes");
  }
};

}  // namespace diaphragm
