// Every sweep of the example converges over its whole stroke across the design range (issue 9): RD walls
// 0.4-1.0 mm, CD thicknesses 0.3-1.0 mm, liquid pressures 0-0.05 MPa. A coarse version of the benchmark's
// matrix (bench/solver_bench.sh matrix runs mesh levels 1-4 and the middle values): the extremes at mesh
// level 1 (RD) and levels 1 and 2 (CD).
#include "calib/case_config.hpp"
#include "calib/diaphragm_sweep.hpp"
#include "common/format.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

using namespace diaphragm;

namespace {

std::string example() {
  std::ifstream in(std::string(DIAPHRAGM_SOURCE_DIR) + "/examples/hfam.toml");
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Sweeps `name` over its configured stroke at pressure p; expects every station.
// step: the station spacing (mm; 0: the configured one).
void expect_whole_stroke(const std::vector<Override>& overrides, const std::string& name, double p,
                         double step = 0) {
  std::vector<Override> on_stable_path = overrides;  // stable-path following is opt-in
  on_stable_path.push_back({"solver.stepping.stable_path", "true"});
  const calib::Case c = calib::build_case_from_text(example(), "hfam.toml", on_stable_path);
  const calib::DiaphragmCase* d = c.find(name);
  ASSERT_NE(d, nullptr);
  calib::StrokeSweepOptions o = d->options.sweep;
  o.pressure = p;
  if (step > 0) o.step = step;
  const calib::SweepResult r = calib::sweep_stroke(d->setup, o);
  std::string what = name + " at p = " + format("%g", p) + " MPa with";
  for (const auto& ov : overrides) what += " " + ov.text();
  ASSERT_TRUE(r.completed) << what << ": " << r.failure;
  const int stations = static_cast<int>(std::lround((o.x_max - o.x_min) / o.step)) + 1;
  EXPECT_EQ(static_cast<int>(r.rows.size()), stations) << what;
  EXPECT_NEAR(r.rows.front().x_mm, o.x_min, 1e-9) << what;
  EXPECT_NEAR(r.rows.back().x_mm, o.x_max, 1e-9) << what;
  // Only stable states recorded (the LDL^T inertia is known for the mixed system).
  EXPECT_EQ(r.max_unstable_modes, 0) << what;
  for (const auto& s : r.snaps) {
    // A snap moves the stroke by at most one snap step (stable_path: snap_step = 2e-3 of the branch's 6 mm)
    // and releases energy (the damping's work is positive; the end state has no damping in it).
    EXPECT_LT(std::abs(s.x_mm - s.x_before_mm), 0.05) << what;
    EXPECT_GT(s.energy_released_mJ, 0) << what;
    // The energy descent (the default where the operator has a potential, as here) has no damping; the
    // damped flow's damping does positive work.
    EXPECT_EQ(s.relaxation_method, "descent") << what;
    EXPECT_EQ(s.energy_dissipated_mJ, 0.0) << what;
    EXPECT_EQ(s.final_damping, 0.0) << what;
  }
  std::string snaps;
  for (const auto& s : r.snaps)
    snaps += format(" [snap at x %.3f -> %.3f mm, F %.3f -> %.3f N, %.3g mJ]", s.x_before_mm, s.x_mm, s.F_before_N,
                    s.F_after_N, s.energy_released_mJ);
  std::printf(
      "  %s: %d stations, %d equations, %d load steps (%d failed attempts, %d relaxations), %d Newton iterations, "
      "unstable modes %d, %.1f s;%s\n",
      what.c_str(), static_cast<int>(r.rows.size()), r.equations, r.load_steps, r.failed_attempts, r.relaxations,
      r.newton_iterations, r.max_unstable_modes, r.seconds, snaps.empty() ? " no snap" : snaps.c_str());
}

}  // namespace

// The RD at mesh level 1 where the stroke used to stall at the fold: the 0.4 mm wall at p = 0 (14507
// equations: the thin wall is meshed finer). Past x ~ 4.3-4.6 mm the path the stroke started on turns
// unstable (a bifurcation); on the stable path (LoadSteppingOptions::stable_path, switched on here) the sweep
// follows the stable branch, relaxes where that ends in a fold (near 5.96 mm here) and continues; every
// recorded state is stable (max_unstable_modes 0). Stations every 0.5 mm. It costs about two CPU-minutes (the
// relaxation on the crease's soft mode, fem/relaxation.hpp), so the other corners of the matrix (1.0 mm at
// 0.05 MPa, the example's 0.6 mm at 0.05 MPa) and levels 2-4 run in the benchmark only
// (bench/solver_bench.sh matrix).
TEST(SweepMatrix, RollingDiaphragmThinWallPassesItsFold) {
  expect_whole_stroke({{"rd.wall_thickness", "0.4"}}, "rd", 0.0, 0.5);
}

namespace {
// The example's RD swept at p = 0 on the stable path, with one more override.
calib::SweepResult example_rd_on_stable_path(const Override& extra) {
  const calib::Case c =
      calib::build_case_from_text(example(), "hfam.toml", {{"solver.stepping.stable_path", "true"}, extra});
  const calib::DiaphragmCase* d = c.find("rd");
  calib::StrokeSweepOptions o = d->options.sweep;
  o.pressure = 0;
  return calib::sweep_stroke(d->setup, o);
}
}  // namespace

// The relaxation's two methods (fem/relaxation.hpp) on the example's RD at p = 0, whose stable branch ends in
// a fold near 5.73 mm: the energy descent and the damped flow must find the same stable state after the snap,
// so the same stations (to 1e-6 of the force and volume; both end states are equilibria to Newton's
// tolerance, 1e-8 relative) and the same release (both exact, Pi before - Pi after); the descent with fewer
// Newton iterations (it solves one linear system per step, the flow a nonlinear problem per pseudo-step).
TEST(SweepMatrix, TheEnergyDescentAndTheDampedFlowFindTheSameSnap) {
  const calib::SweepResult descent = example_rd_on_stable_path({"solver.stepping.relaxation.method", "descent"});
  const calib::SweepResult flow = example_rd_on_stable_path({"solver.stepping.relaxation.method", "flow"});
  ASSERT_TRUE(descent.completed) << descent.failure;
  ASSERT_TRUE(flow.completed) << flow.failure;
  ASSERT_EQ(descent.snaps.size(), 1u);
  ASSERT_EQ(flow.snaps.size(), 1u);
  const auto &a = descent.snaps[0], &b = flow.snaps[0];
  EXPECT_EQ(a.relaxation_method, "descent");
  EXPECT_EQ(b.relaxation_method, "flow");
  EXPECT_EQ(a.x_before_mm, b.x_before_mm);  // the same branch up to the fold
  EXPECT_NEAR(a.F_after_N, b.F_after_N, 1e-6 * std::abs(b.F_after_N));
  EXPECT_NEAR(a.energy_released_mJ, b.energy_released_mJ, 1e-6 * b.energy_released_mJ);
  ASSERT_EQ(descent.rows.size(), flow.rows.size());
  for (std::size_t i = 0; i < flow.rows.size(); ++i) {
    EXPECT_NEAR(descent.rows[i].F_N, flow.rows[i].F_N, 1e-6 * std::max(1.0, std::abs(flow.rows[i].F_N))) << i;
    EXPECT_NEAR(descent.rows[i].V_mm3, flow.rows[i].V_mm3, 1e-6 * std::max(1.0, std::abs(flow.rows[i].V_mm3))) << i;
  }
  EXPECT_LT(2 * a.newton_iterations, b.newton_iterations);
  std::printf("  snap: descent %d steps, %d iterations; flow %d pseudo-steps, %d iterations; %.4f mJ\n",
              a.pseudo_steps, a.newton_iterations, b.pseudo_steps, b.newton_iterations, a.energy_released_mJ);
}

// The stable path with the energy descent gives the same numbers, bit for bit, whatever the assembly's
// thread count (its reductions are in a fixed order): the example's RD at p = 0, with a snap, on 1 and 2
// threads.
TEST(SweepMatrix, TheStablePathIsBitIdenticalWithOneAndTwoThreads) {
  const calib::SweepResult one = example_rd_on_stable_path({"solver.threads", "1"});
  const calib::SweepResult two = example_rd_on_stable_path({"solver.threads", "2"});
  ASSERT_TRUE(one.completed) << one.failure;
  ASSERT_TRUE(two.completed) << two.failure;
  ASSERT_EQ(one.snaps.size(), 1u);
  ASSERT_EQ(two.snaps.size(), 1u);
  EXPECT_EQ(one.snaps[0].energy_released_mJ, two.snaps[0].energy_released_mJ);
  EXPECT_EQ(one.snaps[0].x_mm, two.snaps[0].x_mm);
  ASSERT_EQ(one.rows.size(), two.rows.size());
  for (std::size_t i = 0; i < one.rows.size(); ++i) {
    EXPECT_EQ(one.rows[i].F_N, two.rows[i].F_N) << i;
    EXPECT_EQ(one.rows[i].V_mm3, two.rows[i].V_mm3) << i;
    EXPECT_EQ(one.rows[i].max_von_mises_MPa, two.rows[i].max_von_mises_MPa) << i;
  }
}

// The CD from 0.3 to 1.0 mm at levels 1 and 2; at 1.0 mm two corrugations 0.5 mm deep do not fit in the
// 4.15 mm annulus (the builder says so), so the thick one has 0.35 mm deep corrugations.
TEST(SweepMatrix, CorrugatedDiaphragmThicknessesPressuresAndLevels) {
  for (const char* level : {"1", "0.7"})
    for (double p : {0.0, 0.05}) {
      expect_whole_stroke({{"mesh.level_scale", level}, {"cd.thickness", "0.3"}}, "cd", p);
      expect_whole_stroke(
          {{"mesh.level_scale", level}, {"cd.thickness", "1.0"}, {"cd.corrugation_depth", "0.35"}}, "cd", p);
    }
}

// The default stepping (fem::SolverSettings::stable_path_on_stall): a sweep that plain stepping cannot finish
// is run again from the mounted state on the stable path, and says so. The 1.0 mm RD wall at 0.05 MPa (level 1)
// stalls with plain stepping near x = 4.47 mm (a step not contracting at the minimum increment, on the
// unstable branch past the bifurcation); on the stable path it passes two snaps and ends at 6 mm. The states
// the station callback had from the stalled run are void (the restart callback says so), so what it sees after
// the restart are the result's stations; the stalled run's cost is counted in the result's.
TEST(SweepMatrix, APlainSweepThatStallsIsRunAgainOnTheStablePath) {
  const calib::Case c = calib::build_case_from_text(example(), "hfam.toml", {{"rd.wall_thickness", "1.0"}});
  const calib::DiaphragmCase* d = c.find("rd");
  ASSERT_NE(d, nullptr);
  calib::StrokeSweepOptions o = d->options.sweep;
  o.pressure = 0.05;
  o.step = 0.5;
  ASSERT_FALSE(d->setup.solver.stepping.stable_path);  // plain stepping is the default
  calib::DiaphragmSetup stop = d->setup;
  stop.solver.stable_path_on_stall = false;  // on_stall = "stop"
  const calib::SweepResult plain = calib::sweep_stroke(stop, o);
  ASSERT_FALSE(plain.completed);
  EXPECT_EQ(plain.stepping, "plain");
  EXPECT_FALSE(plain.stable_path_after_stall);
  EXPECT_GT(plain.max_unstable_modes, 0);  // it had left the stable branch before it stalled

  int restarts = 0, states = 0, rows = 0;
  const calib::SweepResult r = calib::sweep_stroke(
      d->setup, o,
      [&](const fem::AxisymmetricSolid&, const fem::Vector&, const calib::SweepRow* row) {
        ++states;
        rows += row != nullptr;
      },
      {},
      [&] {
        ++restarts;
        states = rows = 0;
      });
  ASSERT_TRUE(r.completed) << r.failure;
  EXPECT_EQ(r.stepping, "stable path");
  EXPECT_TRUE(r.stable_path_after_stall);
  EXPECT_EQ(r.plain_stall, plain.failure.substr(0, plain.failure.find('\n')));
  EXPECT_NE(r.plain_stall.find("rd stroke + (towards x = 6 mm)"), std::string::npos) << r.plain_stall;
  EXPECT_EQ(restarts, 1);
  EXPECT_EQ(rows, static_cast<int>(r.rows.size()));
  EXPECT_GE(states, rows);  // and the converged steps between stations
  const int stations = static_cast<int>(std::lround((o.x_max - o.x_min) / o.step)) + 1;
  EXPECT_EQ(static_cast<int>(r.rows.size()), stations);
  EXPECT_NEAR(r.rows.back().x_mm, o.x_max, 1e-9);
  EXPECT_EQ(r.max_unstable_modes, 0);
  EXPECT_FALSE(r.snaps.empty());
  EXPECT_GT(r.attempted_iterations, plain.attempted_iterations);  // the stalled run's included
  // Past the crease (from x = 4.07 mm at p = 0 in the field files) its flanks pass through each other, the
  // model having no self-contact: the 4.5 mm station and those beyond cross themselves, none before.
  for (const auto& row : r.rows)
    EXPECT_EQ(row.surface_crossings > 0, row.x_mm > 4.25) << "x = " << row.x_mm << ": " << row.surface_crossings;
  std::printf("  plain stepping stalled after %d attempted iterations (%.1f s); the stable path's run: %d snaps, %d "
              "load steps, %d attempted iterations in all, %.1f s in all\n",
              plain.attempted_iterations, plain.seconds, static_cast<int>(r.snaps.size()), r.load_steps,
              r.attempted_iterations, r.seconds);
}
