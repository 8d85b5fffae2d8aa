// The Newton solver and the load stepper on problems whose behaviour is known, independent of the FE code.
#include "fem/loads.hpp"
#include "fem/load_stepping.hpp"
#include "fem/verification.hpp"
#include "mesh/structured.hpp"

#include <algorithm>
#include <numbers>

#include <gtest/gtest.h>

#include <cmath>

using namespace diaphragm::fem;

namespace {

// R(x) = atan(x - 1) (componentwise): plain Newton from |x - 1| > 1.39 diverges; with the line search it
// converges.
class Atan : public ParametrizedOperator {
 public:
  explicit Atan(int n) : n_(n) {}
  Eigen::Index size() const override { return n_; }
  bool residual(const Vector& x, Vector& r) const override {
    r = ((x.array() - t_ * target_).atan()).matrix();
    return x.allFinite();
  }
  bool linearize(const Vector& x, Vector& r, SparseMatrix& J) const override {
    residual(x, r);
    J.resize(n_, n_);
    std::vector<Eigen::Triplet<double>> tr;
    for (int i = 0; i < n_; ++i) tr.emplace_back(i, i, 1.0 / (1.0 + std::pow(x[i] - t_ * target_, 2)));
    J.setFromTriplets(tr.begin(), tr.end());
    return true;
  }
  void set_parameter(double t) override { t_ = t; }
  double target_ = 1.0;
  double t_ = 1.0;
  int n_;
};

// x / (1 - x) = 1000 t: states with x >= 1 are inadmissible, like an element turned inside out.
class Barrier : public ParametrizedOperator {
 public:
  Eigen::Index size() const override { return 1; }
  bool residual(const Vector& x, Vector& r) const override {
    if (x[0] >= 1.0) return false;
    r.resize(1);
    r[0] = x[0] / (1.0 - x[0]) - 1000.0 * t_;  // x -> 1000 t / (1 + 1000 t) < 1
    return true;
  }
  bool linearize(const Vector& x, Vector& r, SparseMatrix& J) const override {
    if (!residual(x, r)) return false;
    J.resize(1, 1);
    J.insert(0, 0) = 1.0 / std::pow(1.0 - x[0], 2);
    return true;
  }
  void set_parameter(double t) override { t_ = t; }
  double t_ = 0;
};

}  // namespace

TEST(Newton, LineSearchRescuesAtan) {
  Atan op(3);
  auto solver = make_umfpack();
  Vector x = Vector::Constant(3, 4.0);  // |x - 1| = 3: plain Newton overshoots and diverges
  NewtonOptions o;
  o.line_search = false;
  NewtonSummary plain = newton_solve(op, *solver, x, o);
  EXPECT_FALSE(plain.converged);
  x = Vector::Constant(3, 4.0);
  o.line_search = true;
  NewtonSummary ls = newton_solve(op, *solver, x, o);
  ASSERT_TRUE(ls.converged) << ls.full_report();
  // Near the root |x_i - 1| ~ |atan(x_i - 1)| <= ||r|| <= rtol ||r_0||, ||r_0|| = sqrt(3) atan(3) = 2.16.
  EXPECT_NEAR(x[0], 1.0, o.residual_rtol * 2.2);
}

TEST(Newton, ReportsHistoryAndReason) {
  Atan op(1);
  auto solver = make_umfpack();
  Vector x = Vector::Constant(1, 1.5);
  NewtonOptions o;
  o.max_iterations = 1;
  NewtonSummary s = newton_solve(op, *solver, x, o);
  EXPECT_FALSE(s.converged);
  EXPECT_EQ(s.reason, "iteration limit reached");
  EXPECT_EQ(s.history.size(), 2u);
  EXPECT_NE(s.full_report().find("iter"), std::string::npos);
}

TEST(LoadStepping, CutsHardStepsAndReachesTheEnd) {
  Barrier op;
  auto solver = make_umfpack();
  Vector x = Vector::Zero(1);
  LoadSteppingOptions o;
  o.initial_step = 1.0;
  o.max_step = 1.0;
  o.predictor = false;
  // The full step from x = 0 overshoots the barrier by a factor 1000: no line-search step (>= 1/64) is
  // admissible, so the stepper must cut.
  auto s = step_load(op, *solver, x, NewtonOptions{}, o);
  ASSERT_TRUE(s.completed) << s.failure;
  EXPECT_NEAR(x[0], 1000.0 / 1001.0, 1e-9);
  int cuts = 0;
  for (const auto& st : s.steps) cuts += st.cuts;
  EXPECT_GT(cuts, 0);
}

TEST(LoadStepping, FailureKeepsConvergedStepsAndSaysWhere) {
  Barrier op;
  auto solver = make_umfpack();
  Vector x = Vector::Zero(1);
  LoadSteppingOptions o;
  o.initial_step = 0.5;
  o.max_step = 0.5;
  o.min_step = 0.4;  // no room to cut
  o.predictor = false;
  NewtonOptions n;
  n.max_iterations = 2;
  auto s = step_load(op, *solver, x, n, o);
  EXPECT_FALSE(s.completed);
  EXPECT_NE(s.failure.find("load step"), std::string::npos);
  EXPECT_NE(s.failure.find("try:"), std::string::npos);
  EXPECT_NE(s.failure.find("iter"), std::string::npos);  // residual history included
}

namespace {

// Steps the one-equation Atan problem from 0 to 1 with these options; the t of every converged step in ts.
LoadSteppingSummary step_atan(const LoadSteppingOptions& o, std::vector<double>& ts, Vector& x) {
  Atan op(1);
  auto solver = make_umfpack();
  x = Vector::Zero(1);
  op.t_ = 0;
  return step_load(op, *solver, x, NewtonOptions{}, o, [&](const StepRecord& r, const Vector&) {
    ts.push_back(r.t);
    return true;
  });
}

}  // namespace

TEST(LoadStepping, LandsOnStations) {
  LoadSteppingOptions o;
  o.initial_step = 0.3;
  o.max_step = 0.3;
  o.stations = {0.25, 0.5, 0.8};
  std::vector<double> ts;
  Vector x;
  auto s = step_atan(o, ts, x);
  ASSERT_TRUE(s.completed);
  for (double st : {0.25, 0.5, 0.8, 1.0})
    EXPECT_TRUE(std::find(ts.begin(), ts.end(), st) != ts.end()) << st;
}

TEST(Newton, QuadraticConvergenceOnThickSphere) {
  // Near the solution the residual falls quadratically. One large step of the sphere
  // problem; for consecutive iterations in the asymptotic range (residual below 1e-2 of the first and
  // above the round-off floor), log r_{k+1} / log r_k >= 1.7 in units of the first residual.
  auto rubber = diaphragm::materials::rubber_from_shore("HNBR70", 70, 0.25);
  SolverSettings s;
  s.stepping.initial_step = 0.5;
  s.stepping.max_step = 0.5;
  s.stepping.predictor = false;
  s.newton.residual_rtol = 1e-14;
  s.newton.residual_atol = 0;
  s.newton.increment_rtol = 1e-14;
  Model m;
  m.mesh = std::make_shared<diaphragm::mesh::Mesh>(
      diaphragm::mesh::annular_sector_mesh(5, 10, 0, std::numbers::pi / 2, 4, 6));
  m.material = rubber.make();
  m.displacements = {{"start", kZ, 0.0}};
  m.loads.push_back(follower_pressure("inner", thick_sphere_pressure(rubber.C10, rubber.C01, 5, 10, 1.5)));
  SolvedProblem sp = solve(m, s);
  ASSERT_FALSE(sp.summary.steps.empty());
  const auto& h = sp.summary.steps.front().newton.history;
  const double r0 = h.front().residual;
  int checked = 0;
  for (std::size_t k = 1; k + 1 < h.size(); ++k) {
    const double a = h[k].residual / r0, b = h[k + 1].residual / r0;
    if (a < 1e-2 && b > 1e-13) {
      EXPECT_GE(std::log(b) / std::log(a), 1.7) << "iteration " << k << ": " << a << " -> " << b;
      ++checked;
    }
  }
  EXPECT_GE(checked, 1) << sp.summary.steps.front().newton.full_report();
}

// Ten steps of 0.1 add up to 0.99999999999999989, not 1 (rounding), and with the step capped at 0.1 the
// landing rule had no room (1 - 0.89999999999999991 > 0.1): the stepper then took a step of 1e-16 to reach
// 1 (an extra predictor solve and, at times, a Newton iteration; seen in the main job's pressure ramps). A
// step that ends within rounding of its station lands on it.
TEST(LoadStepping, AStepEndingARoundingShortOfAStationLandsOnIt) {
  double sum = 0;
  for (int k = 0; k < 10; ++k) sum += 0.1;
  ASSERT_LT(sum, 1.0);  // the rounding this is about
  LoadSteppingOptions o;
  o.initial_step = 0.1;
  o.max_step = 0.1;
  std::vector<double> ts;
  Vector x;
  auto s = step_atan(o, ts, x);
  ASSERT_TRUE(s.completed) << s.failure;
  ASSERT_FALSE(ts.empty());
  EXPECT_EQ(ts.back(), 1.0);
  for (std::size_t k = 1; k < ts.size(); ++k) EXPECT_GT(ts[k] - ts[k - 1], 0.05) << "step " << k;
  EXPECT_EQ(ts.size(), 10u);
}

// A station a hair below 1 (11 x 0.12 / 1.32 = 0.99999999999999989, a sweep to 1.32 mm in 0.12 mm
// stations) is one with 1: the stepper lands on t = 1 exactly and ends. Before, once on that station it had
// no target left, read past its list and stepped to whatever it found there: 10,000 steps at a t going
// nowhere (a CD sweep of the calibration).
TEST(LoadStepping, AStationAHairBelowTheEndIsTheEnd) {
  const double hair = 11 * 0.12 / 1.32;
  ASSERT_LT(hair, 1.0);
  ASSERT_GT(hair, 1.0 - 1e-12);
  LoadSteppingOptions o;
  o.initial_step = 0.12 / 1.32;
  o.max_step = 0.12 / 1.32;
  for (int k = 1; k <= 11; ++k) o.stations.push_back(k * 0.12 / 1.32);
  std::vector<double> ts;
  Vector x;
  auto s = step_atan(o, ts, x);
  ASSERT_TRUE(s.completed) << s.failure;
  EXPECT_EQ(ts.size(), 11u);
  ASSERT_FALSE(ts.empty());
  EXPECT_EQ(ts.back(), 1.0);
  for (std::size_t k = 1; k < ts.size(); ++k) EXPECT_GT(ts[k], ts[k - 1]);
  EXPECT_NEAR(x[0], 1.0, 1e-9);
}
