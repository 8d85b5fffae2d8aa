// Snap-through in a sweep (fem/load_stepping.hpp, stable_path; calib/diaphragm_sweep.hpp): a shallow conical
// cap pushed under force control past its limit point (tests/data/snapping_cap.toml).
#include "calib/case_config.hpp"
#include "calib/diaphragm_sweep.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <sstream>

using namespace diaphragm;

namespace {

calib::Case cap(const std::vector<Override>& o = {}) {
  std::ifstream in(std::string(DIAPHRAGM_SOURCE_DIR) + "/tests/data/snapping_cap.toml");
  std::stringstream s;
  s << in.rdbuf();
  calib::Case c = calib::build_case_from_text(s.str(), "snapping_cap.toml", o);
  calib::mesh_case(c);
  return c;
}

calib::SweepResult sweep(const calib::Case& c, const std::function<void()>& on_restart = {}, int* stations = nullptr) {
  const calib::DiaphragmCase& d = c.diaphragms.at(0);
  calib::SweepObserver obs;
  obs.on_station = [&](const fem::AxisymmetricSolid&, const fem::Vector&, const calib::SweepRow* row) {
    if (stations && row) ++*stations;
  };
  obs.on_restart = on_restart;
  return calib::sweep_stroke(d.setup, d.options.sweep, obs);
}

}  // namespace

// The default stepping (fem::SolverSettings::stable_path_on_stall): a sweep that plain stepping cannot finish
// is run again from the mounted state on the stable path, and says so. Plain stepping stalls at the cap's
// limit point (0.031 N); on the stable path the sweep snaps to the far branch and ends at 0.06 N. The states
// the station callback had from the stalled run are void (the restart callback says so); the stalled run's
// cost is counted in the result's.
TEST(SnapSweep, APlainSweepThatStallsIsRunAgainOnTheStablePath) {
  const calib::SweepResult plain = sweep(cap({{"solver.stepping.on_stall", "stop"}}));
  ASSERT_FALSE(plain.completed());
  EXPECT_EQ(plain.stepping.path, "plain");
  EXPECT_FALSE(plain.stepping.after_stall);
  int restarts = 0, stations = 0;
  const calib::SweepResult r = sweep(cap(), [&] { ++restarts, stations = 0; }, &stations);
  ASSERT_TRUE(r.completed()) << r.failure->message;
  EXPECT_EQ(r.stepping.path, "stable path");
  EXPECT_TRUE(r.stepping.after_stall);
  EXPECT_EQ(r.stepping.plain_stall, plain.failure->message.substr(0, plain.failure->message.find('\n')));
  EXPECT_EQ(restarts, 1);
  EXPECT_EQ(stations, static_cast<int>(r.rows.size()));
  EXPECT_EQ(r.rows.size(), 13u);  // 0 and twelve forces of 0.005 N
  EXPECT_EQ(r.stats.max_unstable_modes, 0);
  ASSERT_EQ(r.snaps.size(), 1u);
  const auto& s = r.snaps[0];
  // From near the force peak (the fold) to the far branch, at the same force, releasing energy.
  EXPECT_NEAR(s.F_before_N, s.F_after_N, 1e-3);
  EXPECT_GT(s.x_before_mm, -0.4);
  EXPECT_LT(s.x_mm, -1.9);
  EXPECT_GT(s.energy_released_mJ, 0);
  EXPECT_GT(r.stats.attempted_iterations, plain.stats.attempted_iterations);  // the stalled run's included
}

// The relaxation's two methods (fem/relaxation.hpp) find the same stable state after the snap: the same
// stations (to 1e-6 of the stroke and volume; both end states are equilibria to Newton's tolerance, 1e-8
// relative) and the same release (both exact, Pi before - Pi after), the descent with fewer Newton
// iterations (one linear system per step against a nonlinear problem per pseudo-step).
TEST(SnapSweep, TheEnergyDescentAndTheDampedFlowFindTheSameSnap) {
  const calib::SweepResult descent = sweep(cap({{"solver.stepping.stable_path", "true"}}));
  const calib::SweepResult flow =
      sweep(cap({{"solver.stepping.stable_path", "true"}, {"solver.stepping.relaxation.method", "flow"}}));
  ASSERT_TRUE(descent.completed()) << descent.failure->message;
  ASSERT_TRUE(flow.completed()) << flow.failure->message;
  ASSERT_EQ(descent.snaps.size(), 1u);
  ASSERT_EQ(flow.snaps.size(), 1u);
  const auto &a = descent.snaps[0], &b = flow.snaps[0];
  EXPECT_EQ(a.relaxation_method, "descent");
  EXPECT_EQ(b.relaxation_method, "flow");
  EXPECT_EQ(a.x_before_mm, b.x_before_mm);  // the same branch up to the fold
  EXPECT_NEAR(a.x_mm, b.x_mm, 1e-6 * std::abs(b.x_mm));
  EXPECT_NEAR(a.energy_released_mJ, b.energy_released_mJ, 1e-6 * b.energy_released_mJ);
  ASSERT_EQ(descent.rows.size(), flow.rows.size());
  for (std::size_t i = 0; i < flow.rows.size(); ++i) {
    EXPECT_NEAR(descent.rows[i].x_mm, flow.rows[i].x_mm, 1e-6 * std::max(1.0, std::abs(flow.rows[i].x_mm))) << i;
    EXPECT_NEAR(descent.rows[i].V_mm3, flow.rows[i].V_mm3, 1e-6 * std::max(1.0, std::abs(flow.rows[i].V_mm3))) << i;
  }
  EXPECT_LT(2 * a.newton_iterations, b.newton_iterations);
}
