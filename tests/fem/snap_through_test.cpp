// Stable-path following and snap-through (fem/load_stepping.hpp stable_path, fem/relaxation.hpp) on a
// problem with a closed-form answer, independent of the FE code: a shallow two-bar (von Mises) truss whose
// apex is pulled down through two springs in series by a prescribed displacement delta (displacement control,
// as the diaphragm's shaft).
//
// Unknowns x = (w, y): the apex deflection and the node between the springs k2 (apex side) and k1.
//   Pi(w, y; delta) = V(w) + k2/2 (y - w)^2 + k1/2 (delta - y)^2,
//   V(w) = kappa (w^4/4 - h w^3 + h^2 w^2),  F(w) = V'(w) = kappa (w^3 - 3 h w^2 + 2 h^2 w)
// (the shallow-truss force, Bazant & Cedolin 1991, Sec. 2.3 / Crisfield 1991 Vol. 1 Ch. 9). Eliminating y,
// equilibrium is F(w) = k (delta - w) with the series stiffness k = k1 k2 / (k1 + k2). The path delta(w) =
// w + F(w)/k folds where F'(w) = -k: with kappa = h = 1 and k1 = k2 = 0.5 (k = 0.25), at
// w = h -+ sqrt((h^2 - k/kappa)/3) = 0.5 and 1.5, delta = 2.0 and 1.0. Driving delta up, the stable branch
// ends at (w, delta) = (0.5, 2.0); at delta = 2 the cubic k delta = k w + F(w) has the double root 0.5 and the
// third root 3h - 2(0.5) = 2.0 (sum of roots 3h): the truss snaps to w = 2.0, where F = 0 (the spring force
// drops from k (2 - 0.5) = 0.375 to 0) and releases Pi(0.5) - Pi(2.0) = (0.140625 + 0.28125) - 0 = 27/64.
#include "fem/load_stepping.hpp"
#include "fem/relaxation.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <string>
#include <vector>

using namespace diaphragm::fem;

namespace {

class SnapTruss : public ParametrizedOperator {
 public:
  static constexpr double kappa = 1, h = 1, k1 = 0.5, k2 = 0.5, delta_max = 3;
  Eigen::Index size() const override { return 2; }
  double delta() const { return t_ * delta_max; }
  static double F(double w) { return kappa * (w * w * w - 3 * h * w * w + 2 * h * h * w); }
  static double dF(double w) { return kappa * (3 * w * w - 6 * h * w + 2 * h * h); }
  double energy(const Vector& x) const {
    const double w = x[0], y = x[1];
    return kappa * (std::pow(w, 4) / 4 - h * std::pow(w, 3) + h * h * w * w) + 0.5 * k2 * (y - w) * (y - w) +
           0.5 * k1 * (delta() - y) * (delta() - y);
  }
  bool residual(const Vector& x, Vector& r) const override {
    r.resize(2);
    r[0] = F(x[0]) - k2 * (x[1] - x[0]);
    r[1] = k2 * (x[1] - x[0]) - k1 * (delta() - x[1]);
    return x.allFinite();
  }
  bool linearize(const Vector& x, Vector& r, SparseMatrix& J) const override {
    residual(x, r);
    J.resize(2, 2);
    std::vector<Eigen::Triplet<double>> tr{{0, 0, dF(x[0]) + k2}, {0, 1, -k2}, {1, 0, -k2}, {1, 1, k2 + k1}};
    J.setFromTriplets(tr.begin(), tr.end());
    return true;
  }
  bool parameter_derivative(const Vector&, Vector& drdt) const override {
    drdt = Vector::Zero(2);
    drdt[1] = -k1 * delta_max;
    return true;
  }
  void set_parameter(double t) override { t_ = t; }
  double t_ = 0;
};

// The same truss exposing its energy (NonlinearOperator::potential_energy): the relaxation then descends it.
class SnapTrussWithEnergy final : public SnapTruss {
 public:
  std::optional<double> potential_energy(const Vector& x) const override { return energy(x); }
};

constexpr double k_series = SnapTruss::k1 * SnapTruss::k2 / (SnapTruss::k1 + SnapTruss::k2);

// The fold state (w = 0.5, y at its equilibrium for delta = 2), and the truss set just past the fold
// (delta = 2.001): where the relaxation tests start.
Vector fold_start(SnapTruss& op) {
  op.set_parameter((2.0 + 1e-3) / SnapTruss::delta_max);
  Vector x(2);
  x[0] = 0.5;
  x[1] = (SnapTruss::k2 * 0.5 + SnapTruss::k1 * 2.0) / (SnapTruss::k1 + SnapTruss::k2);
  return x;
}

}  // namespace

// Followed on the stable path, the truss snaps once, at delta = 2 (t = 2/3), from w = 0.5 to w = 2, with the
// spring force 0.375 -> 0 and 27/64 of energy released; the relaxation ends with no damping at an exact,
// stable equilibrium, and the stepping continues to delta = 3.
TEST(SnapThrough, StablePathSnapsAtTheFoldOfAShallowTruss) {
  SnapTruss op;
  auto solver = make_ldlt_with_fallback();
  Vector x = Vector::Zero(2);
  NewtonOptions no;
  LoadSteppingOptions so;
  so.stable_path = true;
  so.initial_step = 0.05;
  so.max_step = 0.05;
  int unstable_states = 0;
  double max_w_before_snap = 0;
  const auto sum = step_load(op, *solver, x, no, so, [&](const StepRecord& r, const Vector& xs) {
    unstable_states += r.unstable_modes > 0;
    if (r.t < 2.0 / 3.0) max_w_before_snap = std::max(max_w_before_snap, xs[0]);
    return true;
  });
  ASSERT_TRUE(sum.completed) << sum.failure;
  EXPECT_EQ(unstable_states, 0);
  ASSERT_EQ(sum.snaps.size(), 1u);
  const SnapRecord& s = sum.snaps.front();
  // The fold lies between the last state of the branch and the snap's load; the snap load is at most one
  // snap_step past it (t units; delta = 3 t).
  EXPECT_LE(s.t_before, 2.0 / 3.0);
  EXPECT_GE(s.t, 2.0 / 3.0 - 1e-12);
  EXPECT_LE(s.t - 2.0 / 3.0, so.snap_step + 1e-12);
  // Before: near the fold w = 0.5. Within delta_f - delta <= 3 snap_step of it, w - 0.5 ~ sqrt(2 (delta_f -
  // delta) / |delta''(0.5)|), delta'' = F''(0.5)/k = -12: at most 0.032.
  EXPECT_NEAR(s.x_before[0], 0.5, 0.035);
  EXPECT_LT(max_w_before_snap, 0.5 + 1e-9);  // never past the fold on the stable branch
  // After: near w = 2 (dw/ddelta = 1/(1 + F'(2)/k) = 1/9 there, so within 3 snap_step / 9 of it). The
  // record keeps the state before; the state after is re-derived by relaxing again from it (deterministic).
  op.set_parameter(s.t);
  Vector after = s.x_before;
  const RelaxationSummary& rs = s.relaxation;
  EXPECT_TRUE(rs.converged) << rs.brief();
  EXPECT_EQ(rs.final_damping, 0.0);  // the end state solves R = 0 with no damping
  EXPECT_EQ(rs.unstable_modes, 0);
  EXPECT_LE(rs.final_residual, 1e-9);
  RelaxationSummary again = relax_to_equilibrium(op, *solver, after, no, so.relaxation);
  ASSERT_TRUE(again.converged) << again.brief();
  EXPECT_NEAR(after[0], 2.0, 3 * so.snap_step / 9 + 1e-9);
  EXPECT_NEAR(rs.distance, std::hypot(after[0] - s.x_before[0], after[1] - s.x_before[1]), 1e-12);
  // Spring force k (delta - w): 0.375 before (at the fold), k (delta - 2)(8/9) after, within k 3 snap_step.
  EXPECT_NEAR(k_series * (3 * s.t_before - s.x_before[0]), 0.375, 0.375 * 0.1);
  EXPECT_NEAR(k_series * (3 * s.t - after[0]), 0.0, k_series * 3 * so.snap_step);
  // Energy released: exactly Pi(before) - Pi(after) at the snap's load (Simpson integrates the cubic
  // residual along each straight pseudo-step exactly: round-off only), and near the fold's 27/64 (the load
  // and the start state are off the fold by O(snap_step): dRelease/ddelta = F(0.5) - F(2) = 0.375).
  const double exact = op.energy(s.x_before) - op.energy(after);
  EXPECT_NEAR(rs.energy_released, exact, 1e-10 * std::abs(exact));
  EXPECT_NEAR(rs.energy_released, 27.0 / 64.0, 0.375 * 3 * so.snap_step + 0.02);
  // Backward Euler on the gradient flow: released >= D/2 (fem/relaxation.hpp).
  EXPECT_GT(rs.energy_dissipated, 0);
  EXPECT_GE(rs.energy_released, 0.5 * rs.energy_dissipated - 1e-12);
  EXPECT_NEAR(rs.energy_error, std::abs(rs.energy_dissipated - rs.energy_released), 1e-15);
  // The end of the stroke: F(w) = k (3 - w), on the far branch (w > 2).
  EXPECT_NEAR(SnapTruss::F(x[0]), k_series * (3 - x[0]), 1e-9);
  EXPECT_GT(x[0], 2.0);
}

// The relaxation alone, from the fold state at a load just past the fold (delta = 2.001), finds the far
// branch: w = 2 + 0.001/9; the release is 27/64 less the spring force times the load offset,
// 0.375 * 0.001 (the start is not re-equilibrated), to second order.
TEST(SnapThrough, RelaxationFromTheFoldFindsTheFarBranch) {
  SnapTruss op;
  auto solver = make_ldlt_with_fallback();
  Vector x = fold_start(op);
  const Vector start = x;
  NewtonOptions no;
  const RelaxationSummary rs = relax_to_equilibrium(op, *solver, x, no);
  ASSERT_TRUE(rs.converged) << rs.brief();
  EXPECT_EQ(rs.final_damping, 0.0);
  EXPECT_EQ(rs.unstable_modes, 0);
  EXPECT_NEAR(x[0], 2.0 + 1e-3 / 9, 1e-4);  // dw/ddelta = 1/9 at w = 2
  const double exact = op.energy(start) - op.energy(x);
  EXPECT_NEAR(rs.energy_released, exact, 1e-10 * exact);
  EXPECT_NEAR(rs.energy_released, 27.0 / 64.0, 0.375 * 1e-3 + 1e-4);
  EXPECT_GE(rs.energy_released, 0.5 * rs.energy_dissipated - 1e-12);
  std::printf("  relaxation: %s\n", rs.brief().c_str());
}

// With the truss's energy the relaxation descends it (RelaxationMethod::descent, the default): the same far
// branch and release as the flow above, no damping, and fewer Newton iterations than the damped flow from the
// same start (method = flow, which ignores the energy).
TEST(SnapThrough, TheEnergyDescentFindsTheSameFarBranchAsTheFlow) {
  SnapTrussWithEnergy op;
  auto solver = make_ldlt_with_fallback();
  const Vector start = fold_start(op);
  NewtonOptions no;
  Vector x = start;
  const RelaxationSummary rs = relax_to_equilibrium(op, *solver, x, no);
  ASSERT_TRUE(rs.converged) << rs.brief();
  EXPECT_EQ(rs.method, "descent");
  EXPECT_EQ(rs.final_damping, 0.0);
  EXPECT_EQ(rs.energy_dissipated, 0.0);
  EXPECT_EQ(rs.unstable_modes, 0);
  EXPECT_NEAR(x[0], 2.0 + 1e-3 / 9, 1e-4);
  const double exact = op.energy(start) - op.energy(x);
  EXPECT_NEAR(rs.energy_released, exact, 1e-12);
  EXPECT_NEAR(rs.energy_released, 27.0 / 64.0, 0.375 * 1e-3 + 1e-4);
  RelaxationOptions flow;
  flow.method = RelaxationMethod::flow;
  Vector y = start;
  const RelaxationSummary fs = relax_to_equilibrium(op, *solver, y, no, flow);
  ASSERT_TRUE(fs.converged) << fs.brief();
  EXPECT_EQ(fs.method, "flow");
  EXPECT_GT(fs.energy_dissipated, 0);
  EXPECT_NEAR(y[0], x[0], 1e-9);
  EXPECT_NEAR(y[1], x[1], 1e-9);
  EXPECT_LT(rs.iterations, fs.iterations);
  std::printf("  descent: %s\n  flow: %s\n", rs.brief().c_str(), fs.brief().c_str());
}

// An operator without a potential (the truss above) is relaxed by the flow even when the descent is asked
// for, and the summary says so.
TEST(SnapThrough, WithoutAPotentialTheRelaxationFallsBackToTheFlow) {
  SnapTruss op;
  auto solver = make_ldlt_with_fallback();
  Vector x = fold_start(op);
  const RelaxationSummary rs = relax_to_equilibrium(op, *solver, x, NewtonOptions{});
  ASSERT_TRUE(rs.converged) << rs.brief();
  EXPECT_EQ(rs.method, "flow (the descent failed: the operator has no potential)");
  EXPECT_NEAR(x[0], 2.0 + 1e-3 / 9, 1e-4);
}

// A long relaxation reports progress every progress_every steps (descent) or pseudo-steps (flow), one line each.
TEST(SnapThrough, ALongRelaxationReportsProgress) {
  SnapTrussWithEnergy op;
  auto solver = make_ldlt_with_fallback();
  for (RelaxationMethod method : {RelaxationMethod::descent, RelaxationMethod::flow}) {
    Vector x = fold_start(op);
    RelaxationOptions o;
    o.method = method;
    o.progress_every = 2;
    std::vector<std::string> lines;
    o.on_progress = [&](const std::string& line) { lines.push_back(line); };
    const RelaxationSummary rs = relax_to_equilibrium(op, *solver, x, NewtonOptions{}, o);
    ASSERT_TRUE(rs.converged) << rs.brief();
    EXPECT_EQ(static_cast<int>(lines.size()), rs.pseudo_steps / 2) << rs.brief();
    const std::string head = method == RelaxationMethod::descent ? "relaxing by descent: step 2 " : "relaxing by the damped flow: pseudo-step 2 ";
    ASSERT_FALSE(lines.empty());
    EXPECT_EQ(lines.front().rfind(head, 0), 0u) << lines.front();
  }
}
