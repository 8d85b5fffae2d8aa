// Every sweep of the example converges across the design range: RD walls 0.4-1.0 mm, CD
// thicknesses 0.3-1.0 mm, liquid pressures 0-0.05 MPa, over the whole stroke or, where the RD's convolution
// creases, up to where its branch stops past the crease's onset; no state with its surface through itself.
// A coarse version of the benchmark's matrix (bench/solver_bench.sh matrix runs mesh levels 1-4 and the
// middle values): the extremes at mesh level 1 (RD) and levels 1 and 2 (CD).
#include "tests/support/program.hpp"
#include "calib/case_config.hpp"
#include "calib/diaphragm_sweep.hpp"
#include "common/format.hpp"
#include "fem/crease.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <optional>
#include <sstream>

using namespace diaphragm;

namespace {

std::string example() { return diaphragm::testing::slurp(std::string(DIAPHRAGM_SOURCE_DIR) + "/examples/hfam.toml"); }

// Sweeps `name` over its configured stroke at pressure p on the stable path; expects every station, or, where
// the sweep meets a crease, every station up to where its branch stopped past the crease's onset.
// step: the station spacing (mm; 0: the configured one). Returns the result.
calib::SweepResult expect_whole_stroke(const std::vector<Override>& overrides, const std::string& name, double p,
                                       double step = 0) {
  std::vector<Override> on_stable_path = overrides;  // stable-path following is opt-in
  on_stable_path.push_back({"solver.stepping.stable_path", "true"});
  calib::Case c = calib::build_case_from_text(example(), "hfam.toml", on_stable_path);
  calib::mesh_case(c);
  const calib::DiaphragmCase* d = c.find(name);
  EXPECT_NE(d, nullptr);
  if (!d) return {};
  calib::StrokeSweepOptions o = d->options.sweep;
  o.pressure = p;
  if (step > 0) o.step = step;
  const calib::SweepResult r = calib::sweep_stroke(d->setup, o);
  std::string what = name + " at p = " + format("%g", p) + " MPa with";
  for (const auto& ov : overrides) what += " " + ov.text();
  EXPECT_TRUE(r.completed()) << what << ": " << r.failure->message;
  if (!r.completed()) return r;
  int stations = static_cast<int>(std::lround((o.x_max - o.x_min) / o.step)) + 1;
  for (const auto& st : r.stops) {
    // A branch stops only past the onset of a crease, and its stations up to there are all there.
    EXPECT_GE(st.crease_ratio, fem::kCreaseStretchRatio) << what;
    const double reach = st.phase == "stroke +" ? o.x_max : o.x_min;
    // The stations beyond the last state reached (a step that stopped between two stations leaves the next).
    stations -= static_cast<int>(std::ceil((std::abs(reach) - std::abs(st.at)) / o.step - 1e-9));
  }
  EXPECT_EQ(static_cast<int>(r.rows.size()), stations) << what;
  EXPECT_NEAR(r.rows.front().x_mm, o.x_min, 1e-9) << what;
  if (r.stops.empty()) {
    EXPECT_NEAR(r.rows.back().x_mm, o.x_max, 1e-9) << what;
  }
  // Only stable states recorded (the LDL^T inertia is known for the mixed system); no surface through itself.
  EXPECT_EQ(r.stats.max_unstable_modes, 0) << what;
  for (const auto& row : r.rows) EXPECT_EQ(row.surface_crossings, 0) << what << ", x = " << row.x_mm;
  for (const auto& sn : r.snaps) {
    // A snap moves the stroke by at most one snap step (stable_path: snap_step = 2e-3 of the branch's 6 mm)
    // and releases energy; the energy descent (the default where the operator has a potential) has no damping.
    EXPECT_LT(std::abs(sn.x_mm - sn.x_before_mm), 0.05) << what;
    EXPECT_GT(sn.energy_released_mJ, 0) << what;
    EXPECT_EQ(sn.relaxation_method, "descent") << what;
    EXPECT_EQ(sn.energy_dissipated_mJ, 0.0) << what;
    EXPECT_EQ(sn.final_damping, 0.0) << what;
  }
  std::string stops;
  for (const auto& st : r.stops) stops += format(" [%s stopped at %.3g mm past a crease]", st.phase.c_str(), st.at);
  std::printf("  %s: %d stations, %d equations, %d load steps (%d failed attempts, %d relaxations), %d Newton "
              "iterations, unstable modes %d, %.1f s;%s\n",
              what.c_str(), static_cast<int>(r.rows.size()), r.stats.equations, r.stats.load_steps,
              r.stats.failed_attempts, r.stats.relaxations, r.stats.newton_iterations, r.stats.max_unstable_modes,
              r.stats.seconds,
              stops.empty() ? " whole stroke" : stops.c_str());
  return r;
}

// The first crease of a sweep's + side: the crease ratio against its threshold, station by station.
std::optional<double> crease_onset(const calib::SweepResult& r) {
  const calib::SweepRow* prev = nullptr;
  for (const auto& row : r.rows) {
    if (row.x_mm < 0) continue;
    if (row.crease_ratio >= fem::kCreaseStretchRatio)
      return prev ? prev->x_mm + (fem::kCreaseStretchRatio - prev->crease_ratio) /
                                     (row.crease_ratio - prev->crease_ratio) * (row.x_mm - prev->x_mm)
                  : row.x_mm;
    prev = &row;
  }
  return std::nullopt;
}

}  // namespace

// The RD's thin wall at mesh level 1 (0.4 mm, 14507 equations: the thin wall is meshed finer), on the stable
// path (LoadSteppingOptions::stable_path, switched on here). At p = 0 rolling compresses the concave face of
// the convolution until it creases: lambda_n / lambda_t passes 2.37 between the 4.5 and 5 mm stations; past
// it the smooth states are metastable and the mesh creases at its own scale, and the branch stops at the
// third cut of a failing step (a finding: the sweep completes). With the liquid at 0.05 MPa pressing the wall onto
// piston and bore the face stays below the threshold: the whole stroke, no crease. Every recorded state is
// a stable equilibrium, none with its surface through itself.
TEST(SweepMatrix, RollingDiaphragmThinWallCreasesAtZeroPressureNotUnderPressure) {
  const calib::SweepResult dry = expect_whole_stroke({{"rd.wall_thickness", "0.4"}}, "rd", 0.0, 0.5);
  const std::optional<double> onset = crease_onset(dry);
  ASSERT_TRUE(onset);
  EXPECT_GT(*onset, 4.5);
  EXPECT_LT(*onset, 5.0);
  ASSERT_EQ(dry.stops.size(), 1u);
  EXPECT_GT(dry.stops[0].at, *onset);
  const calib::SweepResult wet = expect_whole_stroke({{"rd.wall_thickness", "0.4"}}, "rd", 0.05, 0.5);
  EXPECT_FALSE(crease_onset(wet));
  EXPECT_TRUE(wet.stops.empty());
}

namespace {
// The example's RD swept at p = 0 on the stable path, with one more override.
calib::SweepResult example_rd_on_stable_path(const Override& extra) {
  calib::Case c =
      calib::build_case_from_text(example(), "hfam.toml", {{"solver.stepping.stable_path", "true"}, extra});
  calib::mesh_case(c);
  const calib::DiaphragmCase* d = c.find("rd");
  calib::StrokeSweepOptions o = d->options.sweep;
  o.pressure = 0;
  return calib::sweep_stroke(d->setup, o);
}
}  // namespace

// The stable path gives the same numbers, bit for bit, whatever the assembly's thread count (its reductions
// are in a fixed order, and so are the self-contact's pairs): the example's RD at p = 0, which rolls into its
// crease and stops there, on 1 and 2 threads.
TEST(SweepMatrix, TheStablePathIsBitIdenticalWithOneAndTwoThreads) {
  const calib::SweepResult one = example_rd_on_stable_path({"solver.threads", "1"});
  const calib::SweepResult two = example_rd_on_stable_path({"solver.threads", "2"});
  ASSERT_TRUE(one.completed()) << one.failure->message;
  ASSERT_TRUE(two.completed()) << two.failure->message;
  ASSERT_EQ(one.stops.size(), two.stops.size());
  for (std::size_t i = 0; i < one.stops.size(); ++i) EXPECT_EQ(one.stops[i].at, two.stops[i].at);
  ASSERT_EQ(one.rows.size(), two.rows.size());
  for (std::size_t i = 0; i < one.rows.size(); ++i) {
    EXPECT_EQ(one.rows[i].F_N, two.rows[i].F_N) << i;
    EXPECT_EQ(one.rows[i].V_mm3, two.rows[i].V_mm3) << i;
    EXPECT_EQ(one.rows[i].max_von_mises_MPa, two.rows[i].max_von_mises_MPa) << i;
    EXPECT_EQ(one.rows[i].crease_ratio, two.rows[i].crease_ratio) << i;
  }
}

// The CD from 0.3 to 1.0 mm at levels 1 and 2; at 1.0 mm two corrugations 0.5 mm deep do not fit in the
// 4.15 mm annulus (the builder says so), so the thick one has 0.35 mm deep corrugations.
TEST(SweepMatrix, CorrugatedDiaphragmThicknessesPressuresAndLevels) {
  for (const char* level : {"1", "0.7"})
    for (double p : {0.0, 0.05}) {
      // No crease: the surface next to the clamp's edge is compressed without bound (a singular corner), and
      // the crease measure leaves out the exclusion radius there as the stress check does (it found a
      // "crease" at (16.3, 0) at 0.05 MPa before).
      for (const auto& r : {expect_whole_stroke({{"mesh.level_scale", level}, {"cd.thickness", "0.3"}}, "cd", p),
                            expect_whole_stroke({{"mesh.level_scale", level}, {"cd.thickness", "1.0"},
                                                 {"cd.corrugation_depth", "0.35"}},
                                                "cd", p)})
        for (const auto& row : r.rows) EXPECT_LT(row.crease_ratio, fem::kCreaseStretchRatio) << level << ", " << p;
    }
}

