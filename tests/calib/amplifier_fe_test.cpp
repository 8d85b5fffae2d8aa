// The coupled amplifier on the shipped design's FE responses (calib/amplifier_study.hpp): the surface model
// against the two FE models coupled directly, the energy balance on FE energies, the map's monotonicity.
// A coarser mesh than the example's and a short pressure grid keep it to ~20 s on two cores; the physics
// checked does not depend on the mesh.
#include "tests/support/program.hpp"
#include "calib/amplifier_study.hpp"
#include "calib/case_config.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>

namespace diaphragm::calib {
namespace {

std::string example() { return diaphragm::testing::slurp(std::string(DIAPHRAGM_SOURCE_DIR) + "/examples/hfam.toml"); }

struct Fixture {
  std::unique_ptr<Case> c;
  AmplifierPlan plan;
  ResponseData data;
  std::unique_ptr<SampledResponse> rd, cd;
};

const Fixture& fixture() {
  static const Fixture f = [] {
    Fixture x;
    const std::vector<Override> o{{"mesh.size", "0.45"},
                                  {"amplifier.response.pressures", "[0, 0.03, 0.06, 0.1, 0.15]"},
                                  {"amplifier.response.driver_stroke", "[-1, 5]"},
                                  {"amplifier.response.driver_step", "0.5"},
                                  {"amplifier.response.driven_step", "0.2"}};
    ConfigTable root = ConfigTable::parse_string(example(), std::string(DIAPHRAGM_SOURCE_DIR) + "/examples/hfam.toml", o);
    x.plan = read_amplifier_plan(root, std::string(DIAPHRAGM_SOURCE_DIR) + "/examples/hfam.toml");
    x.c = std::make_unique<Case>(read_case(root));
    mesh_case(*x.c);
    x.plan.jobs = 2;
    x.data = run_response_sweeps(*x.c, x.plan);
    x.rd = std::make_unique<SampledResponse>(response_samples(x.data.driver));
    x.cd = std::make_unique<SampledResponse>(response_samples(x.data.driven));
    return x;
  }();
  return f;
}

// The surfaces against the two FE models coupled through the chamber pressure at three map points on the
// stop: within 2 % in F1, F2 and p (the interpolation error the hold-out test measures is ~0.5 %; the FE
// solves' own tolerance is far below).
TEST(AmplifierFe, TheSurfaceModelAgreesWithTheCoupledFeModels) {
  const Fixture& f = fixture();
  ASSERT_TRUE(f.data.failures.empty()) << f.data.failures.front();
  for (const auto& [x1, x2] : std::vector<std::pair<double, double>>{{2.0, 0.1}, {3.0, 0.3}, {4.0, 0.5}}) {
    const CoupledCheck k = coupled_fe_check(*f.c, f.plan, *f.rd, *f.cd, x1, x2);
    ASSERT_TRUE(k.ok) << "x1 = " << x1 << ", x2 = " << x2 << ": " << k.why;
    std::printf("x1 %g x2 %g: p %.5g / %.5g, F1 %.5g / %.5g, F2 %.5g / %.5g (FE / surface)\n", x1, x2, k.fe.p_MPa,
                k.surface.p_MPa, k.fe.F1_N, k.surface.F1_N, k.fe.F2_N, k.surface.F2_N);
    EXPECT_LT(k.rel_F1, 0.02) << x1;
    EXPECT_LT(k.rel_F2, 0.02) << x1;
    EXPECT_LT(k.rel_p, 0.02) << x1;
    EXPECT_GT(k.fe.p_MPa, 0.01);  // a loaded point, not the trivial one
  }
}

// (One test for the three checks below: CTest runs each test in its own process, and the fixture's sweeps
// are most of the cost.)
// Along the quasi-static path x1 = 0 -> 4 mm with the CD held from where it meets its stop at 0.3 mm: the
// motor's work equals the work on the load plus the energy stored in both diaphragms, each from the FE's own
// strain energy (not from the forces), within 1 %. That holds only if the surfaces' F and V obey Maxwell's
// reciprocity dF/dp = dV/dx, as the FE does.
TEST(AmplifierFe, EnergyBalanceMonotoneMapAndHoldOutOnTheFeResponses) {
  const Fixture& f = fixture();
  Chamber ch;
  const int n = 400;
  double work1 = 0, work2 = 0;
  OperatingPoint op;
  op.x2_stop_mm = 0.3, op.load_N = 0.2;
  AmplifierState prev = solve_static(*f.rd, *f.cd, ch, op);
  ASSERT_TRUE(prev.ok) << prev.why;
  const AmplifierState first = prev;
  for (int i = 1; i <= n; ++i) {
    op.x1_mm = 4.0 * i / n;
    const AmplifierState s = solve_static(*f.rd, *f.cd, ch, op, &prev);
    ASSERT_TRUE(s.ok) << s.why;
    work1 += 0.5 * (s.F1_N + prev.F1_N) * (s.x1_mm - prev.x1_mm);
    work2 += 0.5 * (s.F2_N + prev.F2_N) * (s.x2_mm - prev.x2_mm);
    prev = s;
  }
  ASSERT_TRUE(prev.on_stop);
  const double stored = (prev.W1_mJ + prev.W2_mJ) - (first.W1_mJ + first.W2_mJ);
  EXPECT_NEAR(work1, work2 + stored, 0.01 * work1) << "work " << work1 << ", load " << work2 << ", stored " << stored;
  std::printf("energy: motor %.6g mJ, load %.6g mJ, stored %.6g mJ, imbalance %.3g %%\n", work1, work2, stored,
              100 * (work1 - work2 - stored) / work1);

  // On the stop, F2 falls as the stop is set further out at fixed x1 (less liquid left to pressurise it);
  // with no volume change the pressure stays at 0.
  MapOptions o;
  o.x1_mm = {1, 2, 3, 4, 5};
  for (int i = 0; i <= 12; ++i) o.x2_set_mm.push_back(0.1 * i);
  const auto map = far_map(*f.rd, *f.cd, Chamber{}, o);
  int compared = 0;
  for (std::size_t i = 0; i < map.size(); ++i)
    for (std::size_t j = 0; j < map.size(); ++j)
      if (map[i].state.ok && map[j].state.ok && map[i].state.on_stop && map[j].state.on_stop &&
          map[i].state.x1_mm == map[j].state.x1_mm && map[j].x2_set_mm > map[i].x2_set_mm + 1e-9) {
        EXPECT_LT(map[j].state.F2_N, map[i].state.F2_N) << "x1 " << map[i].state.x1_mm;
        ++compared;
      }
  EXPECT_GT(compared, 50);
  const AmplifierState rest = solve_static(*f.rd, *f.cd, Chamber{}, OperatingPoint{});
  ASSERT_TRUE(rest.ok);
  EXPECT_NEAR(rest.p_MPa, 0.0, 1e-9);
  EXPECT_NEAR(rest.F1_N, 0.0, 1e-9);
  EXPECT_NEAR(rest.x2_mm, 0.0, 1e-9);

  // The hold-out errors of the surfaces are small against the forces they carry (the RD's F is ~10-30 N, the
  // CD's ~10-90 N over this grid): 2 % of the largest force is the bound the coupled check asks for.
  for (const auto* d : {&f.data.driver, &f.data.driven}) {
    const auto samples = response_samples(*d);
    double fmax = 0;
    for (const auto& s : samples) fmax = std::max(fmax, std::abs(s.F_N));
    const auto h = hold_out_errors(samples);
    ASSERT_FALSE(h.empty());
    EXPECT_LT(h.front().max_F_N, 0.02 * fmax) << h.front().how;
  }
}

}  // namespace
}  // namespace diaphragm::calib
