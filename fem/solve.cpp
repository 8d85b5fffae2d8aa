#include "fem/solve.hpp"

namespace diaphragm::fem {

std::string auto_linear_solver(const Model& model) {
  if (!model.pressures.empty()) return "umfpack";  // open-surface follower load: unsymmetric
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
