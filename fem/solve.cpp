#include "fem/solve.hpp"

#include <algorithm>

namespace diaphragm::fem {

std::string auto_linear_solver(const Model& model) {
  // An unsymmetric load stiffness (a follower pressure on an open surface) needs an LU.
  if (std::any_of(model.loads.begin(), model.loads.end(), [](const auto& l) { return !l->symmetric(); }))
    return "umfpack";
  return model.element != ElementType::TaylorHoodP2P1 ? "cholmod" : "ldlt";
}

SolvedProblem solve(Model model, const SolverSettings& s) {
  SolvedProblem sp;
  const std::string ls = s.linear_solver == "auto" ? auto_linear_solver(model) : s.linear_solver;
  sp.solid = std::make_unique<AxisymmetricSolid>(std::move(model));
  sp.solid->set_threads(s.threads);
  auto solver = make_linear_solver(ls);
  sp.x = Vector::Zero(sp.solid->size());
  sp.summary = step_load(*sp.solid, *solver, sp.x, s.newton, s.stepping, {}, s.progress);
  sp.solid->set_parameter(sp.summary.t_reached);
  return sp;
}

}  // namespace diaphragm::fem
