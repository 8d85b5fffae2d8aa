// `diaphragm calibrate`: the files of a calibration, a calibrated configuration that `characterise` runs as it
// is, and bad input as one line with exit code 2.
#include <gtest/gtest.h>

#include "tests/support/program.hpp"

#include <filesystem>
#include <fstream>
#include <string>

namespace fs = std::filesystem;
using diaphragm::testing::run_program;
using diaphragm::testing::scratch_dir;
using diaphragm::testing::slurp;

namespace {

// A flat annulus whose thickness (the z of its two upper corners) is fitted to a force at 0.2 mm stroke.
const std::string kRing = R"(# a flat ring
[[profile]]
name = "ring"
segments = [
  { start = [2.0, 0.0], end = [8.0, 0.0], tags = ["free"] },
  { end = [8.0, 1.0], tags = ["clamp"] },
  { end = [2.0, 1.0], tags = ["wetted"] },
  { end = [2.0, 0.0], tags = ["shaft"] },
]
[profile.mesh]
size = 0.3
min_elements_through_thickness = 0
[characterise.ring]
x_min = 0.0
x_max = 0.2
step = 0.1
pressures = [0.0]
[calibrate]
constraints = ["stress"]
[[calibrate.parameter]]
name = "thickness"
keys = ["profile[0].segments[1].end[1]", "profile[0].segments[2].end[1]"]
lo = 0.6
hi = 1.4
start = 0.8
[[calibrate.target]]
quantity = "k"
diaphragm = "ring"
value = VALUE
relative_tolerance = 0.01
)";

fs::path write(const fs::path& dir, const std::string& text) {
  std::ofstream(dir / "c.toml") << text;
  return dir / "c.toml";
}

std::string with_value(const std::string& v) {
  std::string s = kRing;
  s.replace(s.find("VALUE"), 5, v);
  return s;
}

}  // namespace

TEST(CalibrateCli, WritesTheCalibrationAndTheCalibratedDesignsCharacterisation) {
  // k of the 1 mm ring as first characterised by `characterise`, then calibrated back from 0.8 mm.
  const fs::path d = scratch_dir("calibrate_ok", true);
  std::string ring = kRing.substr(0, kRing.find("[calibrate]"));
  std::ofstream(d / "ring.toml") << ring;
  const auto ch =
      run_program("characterise " + (d / "ring.toml").string() + " --out " + (d / "ring").string() + " -q --no-fields");
  ASSERT_EQ(ch.code, 0) << ch.err;
  const std::string json = slurp(d / "ring" / "characterisation.json");
  // "slope" of the ring's force fit, the first number after "force_fit".
  const auto f = json.find("\"force_fit\"");
  ASSERT_NE(f, std::string::npos);
  const auto s = json.find("\"slope\"", f);
  const double k = std::stod(json.substr(json.find(':', s) + 1));
  const auto r = run_program("calibrate " + write(d, with_value(std::to_string(k))).string() + " --out " +
                             (d / "out").string() + " --jobs 2");
  ASSERT_EQ(r.code, 0) << r.err << r.out;
  EXPECT_NE(r.err.find("iteration 0: objective"), std::string::npos) << r.err;
  for (const char* file :
       {"calibrated.toml", "calibration.json", "report.md", "provenance.json", "calibration_history.png",
        "characterisation/characterisation.json", "characterisation/ring_curves.png", "characterisation/report.md"})
    EXPECT_TRUE(fs::exists(d / "out" / file)) << file;
  const std::string cal = slurp(d / "out" / "calibration.json");
  EXPECT_NE(cal.find("\"all_met\": true"), std::string::npos) << cal;
  EXPECT_NE(cal.find("singular_values_scaled"), std::string::npos);
  // The calibrated configuration runs as it is.
  const auto again = run_program("characterise " + (d / "out" / "calibrated.toml").string() + " --check");
  EXPECT_EQ(again.code, 0) << again.err;
}

// The search meets its target under its evaluate_with overrides, but the calibrated design's own
// characterisation (every pressure of the file: 10 MPa bursts the ring) fails: the report says so, counts no
// target as met, writes no characterisation/, and the exit code is 1.
TEST(CalibrateCli, AFailedFinalCharacterisationIsReportedNotPassedOff) {
  const fs::path d = scratch_dir("calibrate_final_fails", true);
  std::string text = with_value("4.0");
  text.replace(text.find("pressures = [0.0]"), 17, "pressures = [0.0, 10.0]");
  text.replace(text.find("[calibrate]\n"), 12, "[calibrate]\nevaluate_with = [\"characterise.ring.pressures=[0.0]\"]\n");
  text.replace(text.find("relative_tolerance = 0.01"), 25, "relative_tolerance = 0.5");
  const auto r = run_program("calibrate " + write(d, text).string() + " --out " + (d / "out").string() + " -q");
  EXPECT_EQ(r.code, 1) << r.err << r.out;
  EXPECT_NE(r.err.find("the calibrated design's characterisation failed"), std::string::npos) << r.err;
  const std::string rep = slurp(d / "out" / "report.md");
  EXPECT_NE(rep.find("characterisation (the whole stroke, every pressure) failed"), std::string::npos) << rep;
  EXPECT_NE(rep.find("p = 10 MPa"), std::string::npos) << rep;
  EXPECT_NE(rep.find("there is no `characterisation/`"), std::string::npos) << rep;
  EXPECT_EQ(rep.find("| yes |"), std::string::npos) << rep;
  EXPECT_FALSE(fs::exists(d / "out" / "characterisation"));
  const std::string cal = slurp(d / "out" / "calibration.json");
  EXPECT_NE(cal.find("\"all_met\": false"), std::string::npos) << cal;
}

TEST(CalibrateCli, BadInputIsOneLineAndExitCodeTwo) {
  const fs::path d = scratch_dir("calibrate_bad", true);
  std::string text = with_value("1.0");
  text.replace(text.find("lo = 0.6"), 8, "lo = 2.0");
  const auto r = run_program("calibrate " + write(d, text).string() + " --out " + (d / "out").string() + " -q");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("calibrate.parameter[0].hi"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(fs::exists(d / "out"));
}
