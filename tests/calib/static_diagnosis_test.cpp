// The discrepancy workflow on static records (calib/static_diagnosis.hpp). The records come from an
// independent formulation: two linear diaphragms (F = k x + A p, V = A x - c p, the moduli scaled by s as
// k s and c / s), the chamber's volume balance solved for p by bisection (not the model's Newton), the CD on
// its stop or, where the stop would pull, free; the rig's friction bands added by hand, with Gaussian noise.
// The workflow sees only the records and response files sampled from the same linear diaphragms.
#include "calib/static_diagnosis.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <tuple>

#include "common/error.hpp"
#include "common/format.hpp"

namespace fs = std::filesystem;
using namespace diaphragm;
using namespace diaphragm::calib;

namespace {

// The example design's orders of magnitude (tests/calib/amplifier_test.cpp): RD k 2.2 N/mm, area 130.5 mm^2,
// 340 mm^3/MPa; CD 1.12 N/mm, 574 mm^2, 3634 mm^3/MPa.
struct Linear {
  double k, A, c;
};
const Linear kRd{2.2, 130.5, 340}, kCd{1.12, 574, 3634};

struct Truth {
  double scale = 1, air_mm3 = 0, compliance = 0, Ff1 = 0, Ff2 = 0;
};

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("diaphragm_static_test_" + std::to_string(::getpid())) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// F1, F2 of the truth at a stroke and stop setting (CD frame: y = -x2), and whether the CD is held.
std::tuple<double, double, bool> truth_forces(const Truth& t, double x1, double set) {
  const double k1 = kRd.k * t.scale, c1 = kRd.c / t.scale, k2 = kCd.k * t.scale, c2 = kCd.c / t.scale;
  const double pa = 0.101325;
  auto taken = [&](double p) { return t.compliance * p + t.air_mm3 * p / (pa + p); };
  auto solve = [&](auto&& g) {  // the root of a decreasing g(p) on [-0.09, 2] MPa, by bisection
    double lo = -0.09, hi = 2.0;
    for (int i = 0; i < 200; ++i) {
      const double mid = 0.5 * (lo + hi);
      (g(mid) > 0 ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
  };
  // Held: A1 x1 - c1 p + A2 (-set) - c2 p = taken(p).
  const double p_held = solve([&](double p) { return kRd.A * x1 - c1 * p - kCd.A * set - c2 * p - taken(p); });
  const double F2_held = k2 * (-set) + kCd.A * p_held;
  if (F2_held >= 0) return {k1 * x1 + kRd.A * p_held, F2_held, true};
  // Free (the stop would pull): F_driven = 0, y = -A2 p / k2.
  const double p = solve([&](double p) { return kRd.A * x1 - c1 * p + kCd.A * (-kCd.A * p / k2) - c2 * p - taken(p); });
  return {k1 * x1 + kRd.A * p, 0.0, false};
}

void write_response(const fs::path& file, const Linear& d, double x_lo, double x_hi, double dx) {
  std::ofstream o(file);
  o << "x_mm,p_MPa,F_N,V_mm3,W_mJ,max_von_mises_MPa,past_crease,unstable\n";
  for (double p : {-0.05, 0.0, 0.05, 0.1, 0.2, 0.3, 0.45, 0.6})
    for (double x = x_lo; x <= x_hi + 1e-9; x += dx)
      o << format("%.12g,%.12g,%.12g,%.12g,%.12g,0,0,0\n", x, p, d.k * x + d.A * p, d.A * x - d.c * p,
                  0.5 * d.k * x * x + 0.5 * d.c * p * p);
}

// Records over -1 -> 6 -> -1 mm at three stop settings, sigma 0.05 N; returns the dataset's folder.
fs::path make_dataset(const std::string& name, const Truth& t, unsigned seed) {
  const fs::path dir = scratch(name);
  write_response(dir / "rd_response.csv", kRd, -2, 8, 0.25);
  write_response(dir / "cd_response.csv", kCd, -3, 1, 0.1);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0, 0.05);
  std::ofstream r(dir / "loops.csv");
  r << "x1_mm,x2_set_mm,direction,F1_N,F2_N\n";
  for (double set : {0.1, 0.45, 0.8})  // none at the contact itself (x1 = 0 with the stop at 0), where friction is ambiguous
    for (int dir : {1, -1})
      for (int i = 0; i <= 7; ++i) {
        const double x1 = dir > 0 ? -1 + i : 6 - i;
        // Shaft 2's friction reaches the stop's sensor only while the CD presses on it.
        const auto [F1, F2, held] = truth_forces(t, x1, set);
        const double b1 = dir * t.Ff1, b2 = held ? dir * t.Ff2 : 0.0;
        r << format("%.6g,%.6g,%d,%.6f,%.6f\n", x1, set, dir, F1 + b1 + noise(rng), F2 + b2 + noise(rng));
      }
  std::ofstream(dir / "dataset.toml") << "name = \"" << name << "\"\n"
                                      << "[model]\ndriver_response = \"rd_response.csv\"\n"
                                         "driven_response = \"cd_response.csv\"\n"
                                      << "[[experiment]]\nid = \"loops\"\nkind = \"static\"\nfile = \"loops.csv\"\n"
                                         "sigma_N = 0.05\n";
  return dir;
}

StaticDiagnosis run(const fs::path& dir) {
  const StaticDataset data = read_static_dataset(dir.string());
  auto samples = [](const std::string& path) {
    std::vector<ResponseSample> out;
    std::ifstream in(path);
    std::string line;
    std::getline(in, line);
    while (std::getline(in, line)) {
      ResponseSample s;
      std::sscanf(line.c_str(), "%lf,%lf,%lf,%lf,%lf", &s.x_mm, &s.p_MPa, &s.F_N, &s.V_mm3, &s.W_mJ);
      out.push_back(s);
    }
    return out;
  };
  const SampledResponse driver(samples(data.driver_response)), driven(samples(data.driven_response));
  return diagnose_static(data, driver, driven);
}

const diagnose::Estimate* estimate(const StaticDiagnosis& d, const std::string& name) {
  for (const auto& e : d.final_model.estimates)
    if (e.name == name) return &e;
  return nullptr;
}

bool added(const StaticDiagnosis& d, const std::string& id) {
  return std::find(d.effects_added.begin(), d.effects_added.end(), id) != d.effects_added.end();
}

}  // namespace

// Air in the liquid (0.4 cm^3 at 1 bar) and friction on both shafts (1 N, 0.5 N), the rubber 10 % stiffer
// than its FE: the air (not a constant compliance: the records span 0 to ~0.2 MPa, where Boyle's compliance
// falls tenfold) and both frictions are named, each value inside its 95 % interval, the gap brought to the
// noise.
TEST(StaticDiagnosis, FrictionAndAirAreFoundFromRecords) {
  Truth t;
  t.scale = 1.1;
  t.air_mm3 = 400;
  t.Ff1 = 1.0;
  t.Ff2 = 0.5;
  const StaticDiagnosis d = run(make_dataset("air_friction", t, 21));
  EXPECT_EQ(d.verdict, "named");
  EXPECT_TRUE(added(d, "trapped_air"));
  EXPECT_TRUE(added(d, "friction_rd"));
  EXPECT_TRUE(added(d, "friction_cd"));
  EXPECT_FALSE(added(d, "chamber_compliance"));
  for (const auto& [name, value] : std::vector<std::pair<std::string, double>>{
           {"V_air", t.air_mm3}, {"Ff1", t.Ff1}, {"Ff2", t.Ff2}, {"modulus_scale", t.scale}}) {
    const auto* e = estimate(d, name);
    ASSERT_NE(e, nullptr) << name;
    EXPECT_LE(e->lo, value) << name << " = " << e->value << " +- " << e->sigma;
    EXPECT_GE(e->hi, value) << name << " = " << e->value << " +- " << e->sigma;
  }
  EXPECT_LE(d.final_model.gap, 1.3);
  EXPECT_LT(d.final_model.gap, 0.5 * d.before.gap);
}

// The rubber 15 % softer than its FE (within its 30 % uncertainty), nothing else: recalibration explains it.
TEST(StaticDiagnosis, OffNominalWithinItsUncertaintyIsNone) {
  Truth t;
  t.scale = 0.85;
  const StaticDiagnosis d = run(make_dataset("control", t, 22));
  EXPECT_EQ(d.verdict, "none") << (d.effects_added.empty() ? "" : d.effects_added.front());
  EXPECT_LE(d.recalibrated.gap, 1.3);
  const auto* e = estimate(d, "modulus_scale");
  ASSERT_NE(e, nullptr);
  EXPECT_NEAR(e->value, 0.85, 0.02);
}

TEST(StaticDiagnosis, BadDatasetsGiveOneLineErrors) {
  const fs::path dir = make_dataset("bad", Truth{}, 23);
  auto expect_error = [&](const std::string& toml, const std::string& needle, const std::string& file = "dataset.toml") {
    std::ofstream(dir / "dataset.toml") << toml;
    try {
      read_static_dataset(dir.string());
      ADD_FAILURE() << "no error for: " << toml;
    } catch (const ConfigError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find(needle), std::string::npos) << m;
      EXPECT_EQ(m.find('\n'), std::string::npos) << m;
      EXPECT_NE(m.find(file), std::string::npos) << m;
    }
  };
  const std::string model = "[model]\ndriver_response = \"rd_response.csv\"\ndriven_response = \"cd_response.csv\"\n";
  expect_error("[[experiment]]\nid = \"a\"\nkind = \"static\"\nquantity = \"FAR\"\nx1_mm = 6\nvalue = 2\nsigma = 0.1\n",
               "model");
  expect_error(model + "[[experiment]]\nid = \"a\"\nkind = \"static\"\nquantity = \"torque\"\nvalue = 1\nsigma = 1\n",
               "quantity");
  expect_error(model + "[[experiment]]\nid = \"a\"\nkind = \"static\"\nquantity = \"FAR\"\nx1_mm = 6\nvalue = 2\nsigma = 0\n",
               "sigma");
  expect_error(model + "[[experiment]]\nid = \"a\"\nkind = \"static\"\nquantity = \"FAR\"\nx1_mm = 6\nvalue = 2\n"
                       "sigma = 0.1\nfit = false\n",
               "why");
  expect_error("[model]\ndriver_response = \"none.csv\"\ndriven_response = \"cd_response.csv\"\n", "none.csv");
  expect_error(model + "[[experiment]]\nid = \"a\"\nkind = \"static\"\nfile = \"loops.csv\"\nsigma_N = 0.05\n"
                       "[[experiment]]\nid = \"b\"\nkind = \"dynamic\"\nfile = \"x.csv\"\n",
               "kind");
  std::ofstream(dir / "broken.csv") << "x1_mm,x2_set_mm,F1_N\n1,0,2\n";
  expect_error(model + "[[experiment]]\nid = \"a\"\nkind = \"static\"\nfile = \"broken.csv\"\nsigma_N = 0.05\n", "F2_N",
               "broken.csv:1");
}
