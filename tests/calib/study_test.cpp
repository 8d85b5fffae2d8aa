// The study's designs (calib/study.hpp), without running a job: the full factorial's count and order, one at
// a time around the base, a Latin hypercube with exactly one sample per stratum of every parameter, Monte
// Carlo samples with the requested mean and spread (and the same samples for the same seed), truncation
// respected; bad plans as one-line errors naming the key.
#include "calib/study.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>

#include "common/error.hpp"

namespace fs = std::filesystem;
using namespace diaphragm;
using namespace diaphragm::calib;

namespace {

fs::path write_study(const std::string& name, const std::string& study) {
  const fs::path d = fs::temp_directory_path() / ("diaphragm_study_test_" + std::to_string(::getpid())) / name;
  fs::create_directories(d);
  std::ofstream(d / "base.toml") << "# any file: the designs do not read it\n";
  std::ofstream(d / "study.toml") << "[study]\nbase = \"base.toml\"\n" << study;
  return d / "study.toml";
}

}  // namespace

TEST(StudyDesign, FullFactorialAndOneAtATime) {
  const std::string params = "[[study.parameter]]\nkey = \"rd.wall_thickness\"\nrange = [0.6, 0.8]\ncount = 3\n"
                             "[[study.parameter]]\nkey = \"rd.bore_diameter\"\nvalues = [24, 25]\n";
  const auto ff = study_jobs(read_study(write_study("ff", params).string()));
  ASSERT_EQ(ff.size(), 6u);
  EXPECT_EQ(ff[1].overrides[1].text(), "rd.bore_diameter=25");  // the last parameter fastest
  EXPECT_EQ(ff[2].overrides[0].text(), "rd.wall_thickness=0.7");
  std::set<std::string> ids;
  for (const auto& j : ff) ids.insert(j.id);
  EXPECT_EQ(ids.size(), 6u);
  const auto oat =
      study_jobs(read_study(write_study("oat", "design = \"one_at_a_time\"\n" + params).string()));
  // The base (0.7, 24: the middle of each list, the lower middle for two), then each other value alone.
  ASSERT_EQ(oat.size(), 4u);
  EXPECT_EQ(oat[0].values, (std::vector<double>{0.7, 24}));
  EXPECT_EQ(oat[3].values, (std::vector<double>{0.7, 25}));
  EXPECT_EQ(oat[3].varied, "rd.bore_diameter");
}

TEST(StudyDesign, LatinHypercubeFillsEveryStratumOnce) {
  const auto path = write_study("lhs", "design = \"latin_hypercube\"\nsamples = 50\nseed = 3\n"
                                       "[[study.parameter]]\nkey = \"a\"\nrange = [0, 1]\n"
                                       "[[study.parameter]]\nkey = \"b\"\nrange = [10, 20]\n");
  const auto jobs = study_jobs(read_study(path.string()));
  ASSERT_EQ(jobs.size(), 50u);
  for (std::size_t i = 0; i < 2; ++i) {
    std::vector<int> hits(50, 0);
    for (const auto& j : jobs) {
      const double u = i == 0 ? j.values[0] : (j.values[1] - 10) / 10;
      ++hits[static_cast<std::size_t>(u * 50)];
    }
    for (int h : hits) EXPECT_EQ(h, 1);
  }
  EXPECT_EQ(study_jobs(read_study(path.string()))[17].values, jobs[17].values);  // the seed fixes them
}

// 4000 samples: the mean within 4 standard errors (sd / sqrt(n) = 0.0016 of sd), the sd within 5 %.
TEST(StudyDesign, MonteCarloHasTheRequestedMomentsAndBounds) {
  const auto jobs = study_jobs(read_study(
      write_study("mc", "design = \"monte_carlo\"\nsamples = 4000\nseed = 11\n"
                        "[[study.parameter]]\nkey = \"t\"\ndistribution = \"normal\"\nmean = 0.7\nsd = 0.02\n"
                        "[[study.parameter]]\nkey = \"s\"\ndistribution = \"truncated_normal\"\nmean = 70\nsd = 3\n"
                        "lo = 67\nhi = 73\n")
          .string()));
  ASSERT_EQ(jobs.size(), 4000u);
  double m = 0, v = 0;
  for (const auto& j : jobs) m += j.values[0];
  m /= 4000;
  for (const auto& j : jobs) v += (j.values[0] - m) * (j.values[0] - m);
  const double sd = std::sqrt(v / 3999);
  EXPECT_NEAR(m, 0.7, 4 * 0.02 / std::sqrt(4000.0));
  EXPECT_NEAR(sd, 0.02, 0.05 * 0.02);
  for (const auto& j : jobs) {
    EXPECT_GE(j.values[1], 67);
    EXPECT_LE(j.values[1], 73);
  }
}

TEST(StudyDesign, BadPlansNameTheKey) {
  auto expect = [](const std::string& name, const std::string& study, const std::string& needle) {
    try {
      read_study(write_study(name, study).string());
      ADD_FAILURE() << "no error: " << study;
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
    }
  };
  expect("none", "", "parameter");
  expect("novalues", "[[study.parameter]]\nkey = \"a\"\n", "values");
  expect("mc", "design = \"monte_carlo\"\nsamples = 5\n[[study.parameter]]\nkey = \"a\"\nvalues = [1]\n",
         "distribution");
  expect("lhs", "design = \"latin_hypercube\"\n[[study.parameter]]\nkey = \"a\"\nrange = [0, 1]\n", "samples");
  expect("twice", "[[study.parameter]]\nkey = \"a\"\nvalues = [1]\n[[study.parameter]]\nkey = \"a\"\nvalues = [2]\n",
         "twice");
  expect("design", "design = \"sobol\"\n[[study.parameter]]\nkey = \"a\"\nvalues = [1]\n", "design");
}
