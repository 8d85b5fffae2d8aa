#include "fem/solver_config.hpp"

#include "common/format.hpp"

#include <stdexcept>

namespace diaphragm::fem {

SolverSettings read_solver(ConfigTable& root) {
  SolverSettings s;
  auto t = root.subtable("solver");
  if (!t) return s;
  const std::string el = t->get_string("element", "p2p1",
                                       "p2p1 (Taylor-Hood, default), p2 or p1 (displacement only)", {"p2p1", "p2", "p1"});
  s.element = element_type_from_string(el);
  s.linear_solver = t->get_string("linear_solver", "auto",
                                  "auto, umfpack (LU), cholmod (Cholesky for SPD systems) or ldlt (symmetric "
                                  "indefinite); both fall back to LU",
                                  {"auto", "umfpack", "cholmod", "ldlt"});
  // Not part of describe(): results do not depend on it (bitwise), so neither does the provenance.
  s.threads = static_cast<int>(
      t->get_int("threads", s.threads, "threads for assembly; 0 = one per core", Range::closed(0, 256)));
  if (auto n = t->subtable("newton")) {
    auto& o = s.newton;
    o.max_iterations = static_cast<int>(n->get_int("max_iterations", o.max_iterations, "Newton iteration limit per step",
                                                   Range::closed(1, 1000)));
    o.residual_rtol = n->get_number("residual_rtol", o.residual_rtol, "relative residual tolerance", Range::open(0, 1));
    o.residual_atol = n->get_number("residual_atol", o.residual_atol, "absolute residual tolerance (N)",
                                    Range::non_negative());
    o.increment_rtol = n->get_number("increment_rtol", o.increment_rtol, "relative increment tolerance",
                                     Range::open(0, 1));
    o.line_search = n->get_bool("line_search", o.line_search, "backtracking line search on |R|");
    n->finish();
  }
  if (auto l = t->subtable("stepping")) {
    auto& o = s.stepping;
    o.initial_step = l->get_number("initial_step", o.initial_step, "first load increment (fraction of the load)",
                                   Range{0, 1, true, false});
    o.min_step = l->get_number("min_step", o.min_step, "smallest increment before giving up", Range{0, 1, true, false});
    o.max_step = l->get_number("max_step", o.max_step, "largest increment", Range{0, 1, true, false});
    o.grow_factor = l->get_number("grow_factor", o.grow_factor, "increment growth after easy steps", Range{1, 10});
    o.cut_factor = l->get_number("cut_factor", o.cut_factor, "increment cut after a failed step", Range::open(0, 1));
    o.easy_iterations = static_cast<int>(l->get_int("easy_iterations", o.easy_iterations,
                                                    "a step this easy lets the increment grow", Range::closed(1, 100)));
    o.predictor = l->get_bool("predictor", o.predictor, "tangent (Euler) predictor");
    o.stable_path = l->get_bool("stable_path", o.stable_path,
                                "follow the stable branch only (tangent inertia), relax and record a snap at its folds");
    s.stable_path_on_stall =
        l->get_string("on_stall", "stable_path",
                      "what a sweep does when plain stepping stalls: stable_path (run it again on the stable "
                      "path) or stop",
                      {"stable_path", "stop"}) == "stable_path";
    o.snap_step = l->get_number("snap_step", o.snap_step,
                                "stable_path: a failing step this short (fraction of the load) ends the branch",
                                Range{0, 1, true, false});
    if (auto r = l->subtable("relaxation")) {
      // The viscous relaxation at the end of a stable branch (stable_path; relaxation.hpp).
      auto& x = o.relaxation;
      x.max_steps = static_cast<int>(r->get_int("max_steps", x.max_steps,
                                                "pseudo-steps before the relaxation gives up", Range::closed(1, 100000)));
      x.pseudo_step_iterations = static_cast<int>(
          r->get_int("pseudo_step_iterations", x.pseudo_step_iterations,
                     "Newton iterations per pseudo-step before it counts as failed", Range::closed(1, 1000)));
      x.initial_damping = r->get_number("initial_damping", x.initial_damping,
                                        "first pseudo-step's damping, relative to |diag K|", Range::positive());
      x.method = r->get_string("method", "descent",
                               "descent (the energy's, where the operator has one; else the flow) or flow (the "
                               "damped flow always)",
                               {"descent", "flow"}) == "flow"
                     ? fem::RelaxationMethod::flow
                     : fem::RelaxationMethod::descent;
      r->finish();
    }
    if (o.min_step > o.initial_step) l->fail("min_step", "must not exceed initial_step");
    if (o.max_step < o.initial_step) l->fail("max_step", "must not be below initial_step");
    l->finish();
  }
  t->finish();
  return s;
}

ContactSettings read_contact(ConfigTable& root) {
  ContactSettings c;
  auto t = root.subtable("contact");
  if (!t) return c;
  c.penalty_factor = t->get_number("penalty_factor", c.penalty_factor, "penalty = factor * E / h_contact",
                                   Range::positive());
  c.gap_tolerance = t->get_number("gap_tolerance", c.gap_tolerance,
                                  "largest penetration accepted (mm); 0 = 1% of the contact edge length",
                                  Range::non_negative());
  c.smoothing = t->get_number("smoothing", c.smoothing, "C1 smoothing width / gap tolerance", Range::open(0, 1));
  c.max_augmentations = static_cast<int>(
      t->get_int("max_augmentations", c.max_augmentations, "multiplier updates per step", Range::closed(0, 200)));
  auto& s = c.self;
  s.enabled = t->get_bool("self", s.enabled,
                          "self-contact of the rubber's own boundary (folds, creases, a closing convolution)");
  s.near_factor = t->get_number("self_near_factor", s.near_factor,
                                "within this many wall thicknesses of arc length two boundary points pair only "
                                "across a concave turn of the boundary (a crease's flanks, not a convex bend)",
                                Range{0, 100});
  s.depth_factor = t->get_number("self_depth_factor", s.depth_factor,
                                 "deepest penetration taken as contact, x the local wall thickness (deeper is the "
                                 "wall's other face)",
                                 Range::open(0, 1));
  s.opposing = t->get_number("self_opposing", s.opposing,
                             "two boundary points pair only where n_slave . n_master < -self_opposing (the default "
                             "0.02: facing at more than about 91 degrees, so a corner pressed into a face pairs)",
                             Range{-1, 1, false, true});
  s.chatter_limit = static_cast<int>(t->get_int("self_chatter_limit", s.chatter_limit,
                                                "master changes of a point within a step before it is frozen",
                                                Range::closed(1, 1000)));
  t->finish();
  return c;
}

std::string describe(const SolverSettings& s) {
  return format(
                "element=%s linear_solver=%s newton(max_it=%d rtol=%g atol=%g inc_rtol=%g line_search=%d) "
                "stepping(initial=%g min=%g max=%g grow=%g cut=%g predictor=%d stable_path=%d on_stall=%s snap_step=%g relaxation(method=%s max_steps=%d pseudo_its=%d damping0=%g))",
                to_string(s.element).c_str(), s.linear_solver.c_str(), s.newton.max_iterations,
                s.newton.residual_rtol, s.newton.residual_atol, s.newton.increment_rtol, s.newton.line_search,
                s.stepping.initial_step, s.stepping.min_step, s.stepping.max_step, s.stepping.grow_factor,
                s.stepping.cut_factor, s.stepping.predictor, s.stepping.stable_path,
                s.stable_path_on_stall ? "stable_path" : "stop", s.stepping.snap_step,
                s.stepping.relaxation.method == fem::RelaxationMethod::flow ? "flow" : "descent",
                s.stepping.relaxation.max_steps, s.stepping.relaxation.pseudo_step_iterations,
                s.stepping.relaxation.initial_damping);
}

}  // namespace diaphragm::app
