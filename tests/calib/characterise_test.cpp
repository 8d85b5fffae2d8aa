// The characterisation as a library call (calib/characterise.hpp): a case built from configuration text,
// characterised without the command line; the pressure-only load case against the stroke (Maxwell
// reciprocity); failures returned as values.
#include "calib/case_config.hpp"
#include "calib/characterise.hpp"
#include "calib/diaphragm_sweep.hpp"
#include "fem/axisymmetric_solid.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <map>
#include <mutex>
#include <string>
#include <vector>

using namespace diaphragm;

namespace {

// A flat annulus (R 2..10 mm, 1 mm thick) bonded to a hub inside, clamped outside, liquid on top.
const std::string kAnnulus = R"(
[[profile]]
name = "annulus"
segments = [
  { start = [2.0, 0.0], end = [10.0, 0.0], tags = ["free"] },
  { end = [10.0, 1.0], tags = ["clamp"] },
  { end = [2.0, 1.0], tags = ["wetted"] },
  { end = [2.0, 0.0], tags = ["shaft"] },
]
[profile.mesh]
size = 0.5
)";

calib::Case annulus(const std::string& characterise, const std::vector<Override>& o = {}) {
  calib::Case c = calib::build_case_from_text(kAnnulus + characterise, "annulus.toml", o);
  calib::mesh_case(c);
  return c;
}

// A completed synthetic sweep of the annulus, one row per integer stroke x0..x1 (F = 2x, V = 100x), each
// row finished by set(row, x): stress-check cases with the answer known.
template <class Set>
calib::SweepResult synthetic_sweep(int x0, int x1, Set&& set) {
  calib::SweepResult s;
  s.name = "annulus";
  for (int k = x0; k <= x1; ++k) {
    calib::SweepRow r;
    r.x_mm = k, r.F_N = 2.0 * k, r.V_mm3 = 100.0 * k;
    set(r, k);
    s.rows.push_back(r);
  }
  return s;
}

}  // namespace

TEST(CharacteriseLibrary, OneDiaphragmWithoutAPair) {
  const calib::Case c = annulus("[characterise.annulus]\nx_min = -0.2\nx_max = 0.2\nstep = 0.1\npressures = [0.0, 0.01]\n");
  ASSERT_EQ(c.diaphragms.size(), 1u);
  EXPECT_FALSE(c.amplifier);  // one diaphragm: no kp1, kp2, no dynamic model
  const calib::Result r = calib::characterise(c);
  ASSERT_TRUE(r.ok()) << r.failures().front()->message;
  EXPECT_FALSE(r.amplifier);
  const auto& co = r.diaphragms.at(0).coefficients;
  EXPECT_EQ(co.sweeps.size(), 2u);
  EXPECT_EQ(co.sweeps[0].rows.size(), 5u);  // -0.2 .. 0.2 by 0.1
  EXPECT_GT(co.force_fit.slope, 0);
  // A flat annulus displaces about the mean-radius area: between the hub's and the clamp's circle.
  EXPECT_GT(co.area_from_volume_mm2, M_PI * 2 * 2);
  EXPECT_LT(co.area_from_volume_mm2, M_PI * 10 * 10);
  ASSERT_TRUE(co.area_from_pressure_mm2 && co.compliance_mm3_per_MPa);
  EXPECT_GT(*co.compliance_mm3_per_MPa, 0);  // pressure bulges the membrane out: the chamber grows
  EXPECT_TRUE(co.stress.pass);
  // Deterministic: the same case twice gives the same numbers to the last bit.
  const calib::Result again = calib::characterise(c);
  EXPECT_EQ(again.diaphragms[0].coefficients.force_fit.slope, co.force_fit.slope);
  EXPECT_EQ(again.diaphragms[0].coefficients.sweeps[1].rows.back().V_mm3, co.sweeps[1].rows.back().V_mm3);
}

TEST(CharacteriseLibrary, PressureRampAtAHeldShaftGivesTheAreaOfTheStroke) {
  // Maxwell reciprocity dF/dp|x = dV/dx|p for a conservative diaphragm: the effective area from the
  // pressure-only load case (ramp to 1 kPa at x = 0) equals the stroke's dV/dx at p = 0 (stroke +-0.02 mm).
  // Both are secants over small ranges, so they agree to O(range^2) of the curvature: 1e-3 relative allowed.
  const calib::Case ramp = annulus("[characterise.annulus]\nload_case = \"pressure\"\np_max = 0.001\np_step = 0.0005\n");
  const calib::Case stroke = annulus("[characterise.annulus]\nx_min = -0.02\nx_max = 0.02\nstep = 0.02\npressures = [0.0]\n");
  const calib::Result a = calib::characterise(ramp), b = calib::characterise(stroke);
  ASSERT_TRUE(a.ok() && b.ok());
  const auto& ca = a.diaphragms[0].coefficients;
  const auto& cb = b.diaphragms[0].coefficients;
  ASSERT_EQ(ca.sweeps[0].rows.size(), 3u);  // p = 0, 0.0005, 0.001
  EXPECT_DOUBLE_EQ(ca.sweeps[0].rows.back().p_MPa, 0.001);
  for (const auto& row : ca.sweeps[0].rows) EXPECT_NEAR(row.x_mm, 0.0, 1e-12);  // the shaft is held
  ASSERT_TRUE(ca.area_from_pressure_mm2);
  EXPECT_NEAR(*ca.area_from_pressure_mm2 / cb.area_from_volume_mm2, 1.0, 1e-3)
      << *ca.area_from_pressure_mm2 << " vs " << cb.area_from_volume_mm2;
  EXPECT_GT(*ca.compliance_mm3_per_MPa, 0);
}

TEST(CharacteriseLibrary, NamedParametersVaryTheCase) {
  // The mechanism behind --set, as a study or an optimiser uses it: a base configuration and named values.
  const std::string tables = "[characterise.annulus]\nx_min = 0.0\nx_max = 0.2\nstep = 0.2\npressures = [0.0]\n";
  const calib::Case base = annulus(tables);
  const calib::Case finer = annulus(tables, {numeric_override("profile[0].mesh.size", 0.2)});
  EXPECT_GT(finer.diaphragms[0].setup.mesh->triangles.size(), base.diaphragms[0].setup.mesh->triangles.size());
  // Doubling C10 and C01 (K/mu fixed) doubles the energy at every displacement field: the same equilibrium,
  // every force twice as large. Exact up to the solver's tolerances (1e-9 relative residual).
  const double C10 = base.material.C10, C01 = base.material.C01;
  auto constants = [&](double f) {
    return std::vector<Override>{numeric_override("material.C10", f * C10), numeric_override("material.C01", f * C01)};
  };
  const calib::Case soft = annulus(tables, constants(1)), stiff = annulus(tables, constants(2));
  EXPECT_DOUBLE_EQ(stiff.material.C10, 2 * C10);
  EXPECT_NE(stiff.provenance.case_hash, soft.provenance.case_hash);
  const calib::Result a = calib::characterise(soft), b = calib::characterise(stiff);
  ASSERT_TRUE(a.ok() && b.ok());
  const double Fa = a.diaphragms[0].coefficients.sweeps[0].rows.back().F_N;
  const double Fb = b.diaphragms[0].coefficients.sweeps[0].rows.back().F_N;
  EXPECT_NEAR(Fb / Fa, 2.0, 1e-7) << Fa << " " << Fb;
  // An unknown key is an error naming the override.
  try {
    annulus(tables, {{"profile[0].mesh.sise", "0.3"}});
    FAIL() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("--set profile[0].mesh.sise=0.3: key 'profile[0].mesh.sise': unknown key"),
              std::string::npos)
        << e.what();
  }
}

TEST(CharacteriseLibrary, AFailedSolveIsAValueSayingWhere) {
  // One Newton iteration per step and no room to cut: the first stroke step cannot converge with plain
  // stepping (the stable path's relaxation would get there: on_stall = "stop" keeps the failure).
  const calib::Case c = annulus(
      "[characterise.annulus]\nx_min = 0.0\nx_max = 0.5\nstep = 0.5\npressures = [0.0]\n"
      "[solver.newton]\nmax_iterations = 1\n[solver.stepping]\ninitial_step = 0.5\nmin_step = 0.5\nmax_step = 0.5\n"
      "on_stall = \"stop\"\n");
  const calib::Result r = calib::characterise(c);
  ASSERT_FALSE(r.ok());
  const calib::Failure& f = *r.failures().at(0);
  EXPECT_EQ(f.diaphragm, "annulus");
  EXPECT_EQ(f.phase, "stroke +");
  EXPECT_DOUBLE_EQ(f.target, 0.5);
  EXPECT_EQ(f.steps, 0);
  EXPECT_NE(f.message.find("annulus"), std::string::npos) << f.message;
  EXPECT_NE(f.message.find("residual"), std::string::npos) << f.message;  // the residual history
}

namespace {

// Two annuli (different meshes) in one case, each swept at three pressures: six independent sweeps.
calib::Case two_annuli(const std::string& pressures, int threads, const std::string& more = "") {
  std::string second = kAnnulus;
  second.replace(second.find("name = \"annulus\""), 16, "name = \"outer\"");
  second.replace(second.find("size = 0.5"), 10, "size = 0.4");
  const std::string sweep = "x_min = -0.2\nx_max = 0.2\nstep = 0.1\npressures = " + pressures + "\n";
  calib::Case c = calib::build_case_from_text(kAnnulus + second + "[characterise.annulus]\n" + sweep +
                                                  "[characterise.outer]\n" + sweep + more,
                                              "two.toml", {{"solver.threads", std::to_string(threads)}});
  calib::mesh_case(c);
  return c;
}

// 3 MPa inflates the annulus without bound: no equilibrium to reach, on any path. Cuts stop at 1/20 of the
// load, and the stall stops the sweep (on the stable path, on_stall's default, the relaxation would descend
// the unbounded energy for its max_steps first).
const std::string kUnreachable = "[solver.stepping]\nmin_step = 0.05\non_stall = \"stop\"\n";

// Every number of the result's sweeps, for a bitwise comparison.
std::vector<double> numbers(const calib::Result& r) {
  std::vector<double> v;
  for (const auto& d : r.diaphragms)
    for (const auto& s : d.coefficients.sweeps) {
      v.push_back(s.completed() ? 1.0 : 0.0);
      v.push_back(s.pressure);
      for (const auto& row : s.rows)
        for (double x : {row.x_mm, row.F_N, row.V_mm3, row.max_von_mises_MPa, row.min_J})
          v.push_back(x);
    }
  return v;
}

}  // namespace

TEST(CharacteriseLibrary, ConcurrentSweepsGiveTheBitsOfOneAfterAnother) {
  // calib::characterise runs every sweep of every diaphragm as an independent job, `threads` at a time (one
  // thread: one after another, in order). The result must not depend on the thread count, nor on which job
  // ended first: compared bit for bit.
  const calib::Result one = calib::characterise(two_annuli("[0.0, 0.01, 0.02]", 1));
  ASSERT_TRUE(one.ok()) << one.failures().front()->message;
  ASSERT_EQ(one.diaphragms.size(), 2u);
  EXPECT_EQ(one.diaphragms[1].name, "outer");
  EXPECT_EQ(one.diaphragms[1].coefficients.sweeps.size(), 3u);
  const std::vector<double> ref = numbers(one);
  for (int threads : {2, 3, 6}) {
    const calib::Result r = calib::characterise(two_annuli("[0.0, 0.01, 0.02]", threads));
    ASSERT_TRUE(r.ok()) << threads;
    const std::vector<double> v = numbers(r);
    ASSERT_EQ(v.size(), ref.size()) << threads;
    EXPECT_EQ(std::memcmp(v.data(), ref.data(), sizeof(double) * v.size()), 0) << threads << " threads";
    EXPECT_EQ(r.diaphragms[0].coefficients.force_fit.slope, one.diaphragms[0].coefficients.force_fit.slope);
    EXPECT_EQ(r.diaphragms[1].coefficients.area_from_pressure_mm2, one.diaphragms[1].coefficients.area_from_pressure_mm2);
  }
}

// Observer::on_diaphragm: each diaphragm once, as soon as its sweeps are done, with the result the call
// returns for it (bit for bit), whatever the thread count; never for a diaphragm whose sweep failed.
TEST(CharacteriseLibrary, EachFinishedDiaphragmIsReportedOnceWithItsResult) {
  for (int threads : {1, 2, 6}) {
    std::mutex m;
    std::map<std::string, std::vector<double>> seen;
    std::map<std::string, int> calls;
    calib::Observer obs;
    obs.on_diaphragm = [&](const calib::DiaphragmCase& d, const calib::DiaphragmResult& r) {
      std::lock_guard<std::mutex> lock(m);
      ++calls[d.name()];
      EXPECT_EQ(d.name(), r.name);
      EXPECT_FALSE(r.failure);
      seen[r.name] = {r.coefficients.force_fit.slope, r.coefficients.volume_fit.slope, r.seconds,
                      r.coefficients.sweeps.back().rows.back().F_N};
    };
    const calib::Result res = calib::characterise(two_annuli("[0.0, 0.01, 0.02]", threads), obs);
    ASSERT_TRUE(res.ok());
    ASSERT_EQ(calls.size(), 2u) << threads;
    for (const auto& d : res.diaphragms) {
      EXPECT_EQ(calls[d.name], 1) << d.name;
      const std::vector<double> want = {d.coefficients.force_fit.slope, d.coefficients.volume_fit.slope, d.seconds,
                                        d.coefficients.sweeps.back().rows.back().F_N};
      EXPECT_EQ(seen[d.name], want) << d.name << ", " << threads << " threads";
    }
  }
  // An unreachable second pressure: neither annulus is reported.
  int calls = 0;
  calib::Observer obs;
  obs.on_diaphragm = [&](const calib::DiaphragmCase&, const calib::DiaphragmResult&) { ++calls; };
  const calib::Result failed = calib::characterise(two_annuli("[0.0, 3.0]", 2, kUnreachable), obs);
  EXPECT_FALSE(failed.ok());
  EXPECT_EQ(calls, 0);
}

TEST(CharacteriseLibrary, WhatAFailureDropsDoesNotDependOnTheThreadCount) {
  // The second pressure (3 MPa on a 1 mm rubber annulus) cannot be reached: each diaphragm keeps its sweeps up
  // to the failed one, whatever ran beside it; with stop_on_failure the second diaphragm is absent.
  for (bool stop : {false, true}) {
    std::vector<double> ref;
    for (int threads : {1, 2, 6}) {
      // (Cuts stop at 1/20 of the pressure: the failure comes after a few attempts.)
      calib::Case c = two_annuli("[0.0, 3.0, 0.01]", threads, kUnreachable);
      c.stop_on_failure = stop;
      const calib::Result r = calib::characterise(c);
      ASSERT_FALSE(r.ok());
      ASSERT_EQ(r.diaphragms.size(), stop ? 1u : 2u) << threads;
      for (const auto& d : r.diaphragms) {
        ASSERT_EQ(d.coefficients.sweeps.size(), 2u) << d.name << ", " << threads << " threads";
        EXPECT_TRUE(d.coefficients.sweeps[0].completed());
        EXPECT_FALSE(d.coefficients.sweeps[1].completed());
        ASSERT_TRUE(d.failure);
        EXPECT_EQ(d.failure->pressure_MPa, 3.0);
      }
      const std::vector<double> v = numbers(r);
      if (ref.empty()) ref = v;
      ASSERT_EQ(v.size(), ref.size()) << threads;
      EXPECT_EQ(std::memcmp(v.data(), ref.data(), sizeof(double) * v.size()), 0) << threads << " threads";
    }
  }
}

// The stress check flags the stations where the mesh folds onto itself (J far below 1 in a nearly
// incompressible rubber, outside the singular corners) and whether the maximum sits at one: synthetic rows
// with the answer known, through fit_sweeps.
TEST(CharacteriseLibrary, TheStressCheckNamesAFoldedMeshAndIgnoresCornerJ) {
  const calib::Case c = annulus("[characterise.annulus]\nx_min = -1\nx_max = 6\nstep = 1\npressures = [0.0]\nfit = [-1, 4]\n");
  const auto& d = c.diaphragms.at(0);
  auto sweep = [](double corner_J) {
    return synthetic_sweep(-1, 6, [&](calib::SweepRow& r, int k) {
      r.max_von_mises_MPa = r.max_von_mises_excl_MPa = k >= 5 ? 50.0 : 1.0 + 0.1 * std::abs(k);
      r.min_J = std::min(corner_J, k >= 5 ? 0.1 : 0.97);  // the whole mesh, a singular corner included
      r.min_J_excl = k >= 5 ? 0.1 : 0.97;                 // away from the corners
      if (k == 4) r.min_J_excl = 0.55;                     // compressed, but not folded
    });
  };
  const auto co = calib::fit_sweeps(d.setup, d.options, c.material.strength, {sweep(1.0)});
  EXPECT_FALSE(co.stress.pass);
  ASSERT_TRUE(co.stress.fold_from_x_mm);
  EXPECT_EQ(*co.stress.fold_from_x_mm, 5.0);
  EXPECT_TRUE(co.stress.max_excl_at_fold);
  EXPECT_DOUBLE_EQ(co.stress.max_excl_min_J, 0.1);
  // A folded mesh only where the rows say; a distorted singular corner (min_J 0.2 everywhere) is no fold.
  auto unfolded = sweep(0.2);
  for (auto& r : unfolded.rows) r.min_J_excl = 0.97, r.max_von_mises_excl_MPa = r.max_von_mises_MPa = 1.0;
  const auto ok = calib::fit_sweeps(d.setup, d.options, c.material.strength, {unfolded});
  EXPECT_TRUE(ok.stress.pass);
  EXPECT_FALSE(ok.stress.fold_from_x_mm);
  EXPECT_FALSE(ok.stress.max_excl_at_fold);
}

// The stress check's self-penetration: the first station outwards from x = 0 (on either side, the smaller
// |x|) whose deformed surface crosses itself, with the crossing's position; none where no row crosses.
TEST(CharacteriseLibrary, TheStressCheckNamesWhereTheSurfacePassesThroughItself) {
  const calib::Case c = annulus("[characterise.annulus]\nx_min = -3\nx_max = 6\nstep = 1\npressures = [0.0]\nfit = [-1, 4]\n");
  const auto& d = c.diaphragms.at(0);
  calib::SweepResult s = synthetic_sweep(-3, 6, [](calib::SweepRow& r, int k) {
    r.max_von_mises_MPa = r.max_von_mises_excl_MPa = 1.0;
    r.surface_crossings = k == -3 ? 2 : k >= 4 ? 1 : 0;
    r.crossing_r_mm = 10.0 + k, r.crossing_z_mm = -k;
  });
  const auto co = calib::fit_sweeps(d.setup, d.options, c.material.strength, {s});
  ASSERT_TRUE(co.stress.self_penetration_from_x_mm);
  EXPECT_EQ(*co.stress.self_penetration_from_x_mm, -3.0);  // |-3| < |4|
  EXPECT_EQ(co.stress.self_penetration_r_mm, 7.0);
  EXPECT_EQ(co.stress.self_penetration_z_mm, 3.0);
  s.rows.front().surface_crossings = 0;
  const auto co4 = calib::fit_sweeps(d.setup, d.options, c.material.strength, {s});
  ASSERT_TRUE(co4.stress.self_penetration_from_x_mm);
  EXPECT_EQ(*co4.stress.self_penetration_from_x_mm, 4.0);
  EXPECT_EQ(co4.stress.self_penetration_r_mm, 14.0);
  for (auto& r : s.rows) r.surface_crossings = 0;
  EXPECT_FALSE(calib::fit_sweeps(d.setup, d.options, c.material.strength, {s}).stress.self_penetration_from_x_mm);
}

// The stroke at which the allowable (6.07 MPa for HNBR 70) is reached is interpolated between the bracketing
// stations only where the state is continuous: across a crease (the second station's mesh folds) or a snap
// the stress jumps, and a line through 3.3 and 46 MPa would put the limit a hair past the last safe station
// as if measured there. Synthetic rows with the answer known, through fit_sweeps.
TEST(CharacteriseLibrary, TheLimitStrokeIsNotInterpolatedAcrossACreaseOrASnap) {
  const calib::Case c = annulus("[characterise.annulus]\nx_min = -1\nx_max = 6\nstep = 1\npressures = [0.0]\nfit = [-1, 4]\n");
  const auto& d = c.diaphragms.at(0);
  const double allowable = c.material.strength.allowable();
  ASSERT_NEAR(allowable, 18.2 / 3, 1e-12);
  auto sweep = [](double s5, double J5, int snaps5) {
    return synthetic_sweep(-1, 6, [&](calib::SweepRow& r, int k) {
      r.max_von_mises_MPa = r.max_von_mises_excl_MPa = k < 5 ? 2.0 + 0.25 * k : s5 + (k - 5);
      r.min_J = r.min_J_excl = k < 5 ? 0.97 : J5;
      r.snaps_passed = k < 5 ? 0 : snaps5;
    });
  };
  // Continuous: 3.0 MPa at 4 mm, 8.0 at 5 mm, so 6.0667 is reached at 4 + 3.0667 / 5 mm.
  const auto smooth = calib::fit_sweeps(d.setup, d.options, c.material.strength, {sweep(8.0, 0.9, 0)});
  ASSERT_TRUE(smooth.stress.limit_stroke_mm);
  EXPECT_NEAR(*smooth.stress.limit_stroke_mm, 4.0 + (allowable - 3.0) / 5.0, 1e-12);
  EXPECT_FALSE(smooth.stress.limit_across_jump);
  ASSERT_TRUE(smooth.stress.limit_bracket_mm);
  EXPECT_EQ(smooth.stress.limit_bracket_mm->first, 4.0);
  EXPECT_EQ(smooth.stress.limit_bracket_mm->second, 5.0);
  // A crease at 5 mm (J 0.12) or a snap between 4 and 5 mm: the limit lies in [4, 5], 4 the last safe station.
  for (const auto& [J5, snaps5] : {std::pair{0.12, 0}, std::pair{0.9, 1}}) {
    const auto jump = calib::fit_sweeps(d.setup, d.options, c.material.strength, {sweep(46.0, J5, snaps5)});
    ASSERT_TRUE(jump.stress.limit_stroke_mm);
    EXPECT_EQ(*jump.stress.limit_stroke_mm, 4.0) << "J " << J5 << ", snaps " << snaps5;
    EXPECT_TRUE(jump.stress.limit_across_jump);
    EXPECT_EQ(jump.stress.limit_bracket_mm->second, 5.0);
    EXPECT_FALSE(jump.stress.pass);
  }
}

namespace {
double wetted_load_balance(const fem::AxisymmetricSolid& solid, const fem::Vector& x) {
  // Shaft and clamp hold the annulus and hub against the liquid: their axial forces sum to the liquid's
  // axial resultant, p pi r_clamp^2 (r_clamp = 10 mm, a clamped corner, so exact in the deformed state).
  return solid.shaft_force(x) + solid.reaction(x, "clamp", fem::kZ);
}
}  // namespace

TEST(CharacteriseLibrary, AStrokeHoldsTheLiquidPressureAtEveryStation) {
  // Regression: the wetted surface's follower pressure followed the stroke's load factor t instead of the
  // liquid's held factor, so a stroke "at p" had t p on the rubber (and p only on the shaft's face) at every
  // station but the branch ends. Checked two ways at every station: the axial force balance against p pi r^2
  // (1e-7 relative: the residual tolerance, 1e-8 of the load), and path independence, the station's force
  // against the same x reached first and pressurised there (1e-6 relative: two Newton solutions).
  const double p = 0.01;
  const calib::Case c = annulus("[characterise.annulus]\nx_min = -0.2\nx_max = 0.2\nstep = 0.1\npressures = [0.01]\n");
  const calib::DiaphragmSetup& setup = c.diaphragms.at(0).setup;
  calib::StrokeSweepOptions o;
  o.x_min = -0.2, o.x_max = 0.2, o.step = 0.1, o.pressure = p;
  int stations = 0;
  std::map<long, double> force_at;  // x in 0.1 mm -> F
  calib::SweepObserver obs;
  obs.on_station = [&](const fem::AxisymmetricSolid& solid, const fem::Vector& x, const calib::SweepRow* row) {
    if (!row) return;
    ++stations;
    EXPECT_NEAR(wetted_load_balance(solid, x) / (p * M_PI * 100), 1.0, 1e-7) << "x = " << row->x_mm;
    force_at[std::lround(row->x_mm * 10)] = row->F_N;
  };
  const calib::SweepResult s = calib::sweep_stroke(setup, o, obs);
  ASSERT_TRUE(s.completed()) << s.failure->message;
  EXPECT_EQ(stations, 5);
  for (double hold : {-0.1, 0.1}) {
    calib::PressureRampOptions r;
    r.hold_x_mm = hold, r.p_max = p, r.p_step = p;
    const calib::SweepResult ramp = calib::ramp_pressure(setup, r);
    ASSERT_TRUE(ramp.completed()) << ramp.failure->message;
    const double F = ramp.rows.back().F_N, F_stroke = force_at.at(std::lround(hold * 10));
    EXPECT_NEAR(F_stroke / F, 1.0, 1e-6) << "x = " << hold << ": stroke " << F_stroke << " N, ramp " << F << " N";
  }
}

// An unreachable load on the stable path fails fast: 3 MPa inflates the annulus without bound, plain stepping
// stalls, the sweep is run again on the stable path (on_stall's default), and there the relaxation's energy
// descent stagnates (fem::RelaxationOptions::stagnation_window: 9033 N mm released, then under 1 in 50 steps)
// instead of descending for its 1000 steps and then handing over to the flow for 1000 more (2 min of CPU
// before the test was added; 3 s now).
TEST(CharacteriseLibrary, AnUnreachableLoadFailsFastOnTheStablePath) {
  const calib::Case c = annulus("[characterise.annulus]\nx_min = -0.2\nx_max = 0.2\nstep = 0.1\npressures = [3.0]\n"
                                "[solver.stepping]\nmin_step = 0.05\n");
  const calib::Result r = calib::characterise(c);
  ASSERT_FALSE(r.ok());
  const calib::Failure& f = *r.failures().at(0);
  EXPECT_NE(f.message.find("stagnated"), std::string::npos) << f.message;
  EXPECT_NE(f.message.find("plain stepping had stalled before"), std::string::npos) << f.message;
  const calib::SweepResult& s = r.diaphragms.at(0).coefficients.sweeps.at(0);
  EXPECT_TRUE(s.stepping.after_stall);
  EXPECT_LT(s.stats.attempted_iterations, 1000);
}
