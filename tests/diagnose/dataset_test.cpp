// The dataset format and its preparation: columns with units (and their conversions), notes for ignored
// columns, extra keys kept, [uncertainty] overrides; the Fourier window (exact on a band-limited signal, the
// noise floor of white noise), and the gap measure from coefficients equal to the sample-by-sample one.
#include "dynamics/diagnose/dataset.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>

#include "common/error.hpp"
#include "dynamics/diagnose/diagnose.hpp"
#include "dynamics/diagnose/experiment.hpp"

namespace fs = std::filesystem;
using namespace diaphragm;
using namespace diaphragm::diagnose;

namespace {

fs::path folder(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("diaphragm_dataset_test_" + std::to_string(::getpid())) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

constexpr double kPi = std::numbers::pi;

// A 2 Hz record, 3.5 periods at 400 samples per period (1400 samples), x2 = 0.3 + 0.4 sin + 0.05 cos 3wt (+ noise).
std::string record(double noise, unsigned seed, const std::string& header = "t_s,U_V,x2_um,v_mm_per_s") {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0, 1);
  std::string s = header + "\n";
  for (int i = 0; i < 1400; ++i) {
    const double t = i / 800.0, w = 2 * kPi * 2;
    const double x = 0.3 + 0.4 * std::sin(w * t) + 0.05 * std::cos(3 * w * t) + noise * n(rng);
    s += std::to_string(t) + "," + std::to_string(1 + 2 * std::sin(w * t)) + "," + std::to_string(1000 * x) + ",0\n";
  }
  return s;
}

}  // namespace

TEST(Dataset, ColumnsUnitsNotesAndExtraKeys) {
  const fs::path d = folder("ok");
  std::ofstream(d / "a.csv") << record(0, 1);
  std::ofstream(d / "dataset.toml") << "name = \"rig\"\noperator = \"me\"\n[uncertainty]\nKf = \"5%\"\ncv1 = \"x2\"\n"
                                    << "[[experiment]]\nid = \"a\"\nkind = \"dynamic\"\nfile = \"a.csv\"\n"
                                    << "frequency_hz = 2\nload_g = 50\n"
                                    << "[[experiment]]\nid = \"s\"\nkind = \"static\"\nfile = \"none.csv\"\n";
  const Dataset ds = read_dataset(d.string());
  EXPECT_EQ(ds.name, "rig");
  ASSERT_EQ(ds.experiments.size(), 1u);  // the static one is skipped with a note
  const Experiment& e = ds.experiments[0];
  EXPECT_EQ(e.frequency_hz, 2);
  ASSERT_TRUE(e.signals.count("x2_mm"));
  EXPECT_NEAR(e.signals.at("x2_mm")[0], 0.35, 1e-6);  // um read as mm
  EXPECT_EQ(e.extra, (std::vector<std::pair<std::string, std::string>>{{"load_g", "50"}}));
  bool ignored = false, converted = false;
  for (const auto& n : e.notes)
    ignored |= n.find("v_mm_per_s ignored") != std::string::npos,
        converted |= n.find("x2_um read as x2_mm") != std::string::npos;
  EXPECT_TRUE(ignored);
  EXPECT_TRUE(converted);
  ASSERT_EQ(ds.uncertainty.size(), 2u);
  EXPECT_EQ(ds.uncertainty[0].name, "Kf");
  EXPECT_NE(ds.uncertainty[0].where.find("dataset.toml:4"), std::string::npos);
  dynamics::Uncertainty u;
  ASSERT_TRUE(parse_uncertainty(ds.uncertainty[0].text, u));
  EXPECT_EQ(u.kind, dynamics::Uncertainty::Kind::relative);
  EXPECT_DOUBLE_EQ(u.value, 0.05);
  ASSERT_TRUE(parse_uncertainty("x2", u));
  EXPECT_EQ(u.kind, dynamics::Uncertainty::Kind::factor);
  EXPECT_FALSE(parse_uncertainty("150%", u));
  EXPECT_FALSE(parse_uncertainty("x0.5", u));
  EXPECT_FALSE(parse_uncertainty("lots", u));
}

TEST(Dataset, ErrorsNameTheFile) {
  const fs::path d = folder("errors");
  EXPECT_THROW(read_dataset((d / "nothing").string()), ConfigError);
  try {
    read_dataset(d.string());  // no dataset.toml, no time_<f>Hz.csv
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("dataset.toml: cannot open"), std::string::npos) << e.what();
  }
  std::ofstream(d / "dataset.toml") << "name = \"x\"\n[[experiment]]\nid = \"a\"\nkind = \"dynamic\"\n";
  try {
    read_dataset(d.string());
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("key 'experiment[1].file': missing"), std::string::npos) << e.what();
  }
}

// A band-limited signal is recovered exactly; the noise floor of white noise is its sigma over the RMS; the window
// is the whole periods after the settling time.
TEST(Prepare, FourierWindowAndNoiseFloor) {
  const fs::path d = folder("fourier");
  std::ofstream(d / "a.csv") << record(0, 1);
  std::ofstream(d / "b.csv") << record(0.004, 2);
  const Experiment a = read_experiment_csv((d / "a.csv").string()), b = read_experiment_csv((d / "b.csv").string());
  Experiment ea = a, eb = b;
  ea.frequency_hz = eb.frequency_hz = 2;
  const PreparedExperiment pa = prepare(ea), pb = prepare(eb);
  // 3.5 periods: 1 to settle (0.25 s at 2 Hz is half a period: one whole one), 2 analysed.
  EXPECT_EQ(pa.periods, 2);
  EXPECT_DOUBLE_EQ(pa.window_start, 0.5);
  EXPECT_DOUBLE_EQ(pa.window_end, 1.5);
  const MeasuredSignal& s = *pa.signal("x2_mm");
  // Values written with 6 decimals (um): rounding ~3e-7 mm.
  EXPECT_NEAR(s.coef[0], 0.3, 1e-6);
  EXPECT_NEAR(s.coef[2], 0.4, 1e-6);   // B_1 (sin)
  EXPECT_NEAR(s.coef[5], 0.05, 1e-6);  // A_3 (cos)
  EXPECT_LT(s.sigma, 1e-6);
  const MeasuredSignal& n = *pb.signal("x2_mm");
  const double rms = std::sqrt(0.4 * 0.4 / 2 + 0.05 * 0.05 / 2);
  // 800 samples: the estimate of sigma is good to ~1/sqrt(2 * 800) = 2.5 %; 10 % allowed.
  EXPECT_NEAR(n.noise_floor() / (0.004 / rms), 1, 0.1);
}

// The gap from coefficients (diagnose.cpp) equals the RMS of the sample-by-sample residual on whole periods.
TEST(Prepare, GapFromCoefficientsEqualsSampleBySample) {
  const fs::path d = folder("gap");
  std::ofstream(d / "a.csv") << record(0.004, 3);
  Experiment e = read_experiment_csv((d / "a.csv").string());
  e.id = "a";
  e.frequency_hz = 2;
  const std::vector<PreparedExperiment> px = {prepare(e)};
  // A "model": the measured series shifted and scaled a little.
  std::vector<double> model = px[0].signals[0].coef;
  model[0] += 0.01;
  for (std::size_t q = 1; q < model.size(); ++q) model[q] *= 0.97;
  const GapReport g = gap_report(px, {{model}});
  double ss = 0;
  const auto& y = e.signals.at("x2_mm");
  for (std::size_t i = px[0].first; i < px[0].last; ++i) ss += std::pow(y[i] - px[0].value(model, e.t[i]), 2);
  const double direct = 100 * std::sqrt(ss / static_cast<double>(px[0].last - px[0].first)) / px[0].signals[0].rms;
  EXPECT_NEAR(g.experiments[0].signals[0].gap, direct, 1e-9 * direct);
}
