// `diaphragm amplifier`: the files a user reads (header-first CSVs, the map's rows, the report's sections),
// the same bytes from a rerun that reuses the FE responses, and clear errors for what cannot be reused.
#include <gtest/gtest.h>

#include "tests/support/program.hpp"

#include <filesystem>
#include <sstream>
#include <string>

namespace fs = std::filesystem;
using diaphragm::testing::files_under;
using diaphragm::testing::run_program;
using diaphragm::testing::scratch_dir;
using diaphragm::testing::slurp;

namespace {

const std::string kSource = DIAPHRAGM_SOURCE_DIR;
// The shipped example on a coarse mesh, a short pressure grid and a sparse map: the command's whole path in
// ~15 s.
const std::string kFast =
    " --set mesh.size=0.45 --set 'amplifier.response.pressures=[0, 0.03, 0.06, 0.1]' "
    "--set 'amplifier.response.driver_stroke=[-1, 4]' --set amplifier.response.driver_step=0.5 "
    "--set amplifier.response.driven_step=0.2 --set amplifier.map.x1_max=4 --set amplifier.map.x1_step=1 "
    "--set amplifier.map.x2_set_step=0.3 --set 'amplifier.map.check_x1=[3]' --set 'amplifier.map.check_x2_set=[0.3]'";

int lines(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

TEST(AmplifierCli, WritesTheMapCurvesAndReportAndReusesItsResponsesToTheByte) {
  const fs::path out = scratch_dir("amp", true) / "a";
  const auto r = run_program("amplifier " + kSource + "/examples/hfam.toml --out " + out.string() + " -q" + kFast);
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* f : {"far_map.csv", "critical_curves.csv", "critical_curves.json", "rd_response.csv",
                        "cd_response.csv", "fe_check.csv", "comparison.csv", "amplifier.json", "report.md",
                        "provenance.json", "far_map.png", "far_map.svg", "far_vs_x1.png", "critical_curves.png",
                        "initial_volume.png", "comparison.png"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  const std::string map = slurp(out / "far_map.csv");
  EXPECT_EQ(map.rfind("x1_mm,x2_set_mm,initial_volume_deg,cd_on_stop,F1_N,F2_N,p_MPa,FAR,", 0), 0u);
  // x1 -1..4 step 1 (6), x2_set 0..1.2 step 0.3 (5), angles 0, 180, 360: 90 rows after the header.
  EXPECT_EQ(lines(map), 1 + 6 * 5 * 3);
  EXPECT_EQ(slurp(out / "rd_response.csv").rfind("x_mm,p_MPa,F_N,V_mm3,W_mJ,", 0), 0u);
  const std::string report = slurp(out / "report.md");
  for (const char* s : {"## Model", "## Response surfaces", "coupled directly", "## FAR map", "## Critical curves",
                        "## Initial volume", "## Stress over the operating envelope", "## Beside the measurements"})
    EXPECT_NE(report.find(s), std::string::npos) << s;
  EXPECT_NE(r.out.find("FE check at x1 = 3, x2 set 0.3: surface within"), std::string::npos) << r.out;

  // The map again from the saved responses: the same numbers, without a solve.
  const fs::path again = out.parent_path() / "b";
  const auto r2 = run_program("amplifier " + kSource + "/examples/hfam.toml --out " + again.string() + " -q --reuse " +
                              out.string() + kFast);
  ASSERT_EQ(r2.code, 0) << r2.err;
  for (const char* f : {"far_map.csv", "critical_curves.csv", "rd_response.csv", "cd_response.csv", "fe_check.csv",
                        "comparison.csv"})
    EXPECT_EQ(slurp(again / f), slurp(out / f)) << f;

  // A changed map reuses them too; a changed design cannot.
  const auto r3 = run_program("amplifier " + kSource + "/examples/hfam.toml --out " + again.string() + " -q --reuse " +
                              out.string() + kFast + " --set amplifier.chamber.extra_compliance=5000");
  ASSERT_EQ(r3.code, 0) << r3.err;
  EXPECT_NE(slurp(again / "far_map.csv"), map);
  const auto bad = run_program("amplifier " + kSource + "/examples/hfam.toml --out " + again.string() + " -q --reuse " +
                               out.string() + kFast + " --set rd.wall_thickness=0.75");
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("--reuse"), std::string::npos) << bad.err;
  EXPECT_NE(bad.err.find("another design"), std::string::npos) << bad.err;
  EXPECT_EQ(lines(bad.err), 1) << bad.err;
}

TEST(AmplifierCli, BadAmplifierKeysAreOneLineNamingTheKey) {
  const fs::path out = scratch_dir("amp_bad", true) / "a";
  auto r = run_program("amplifier " + kSource + "/examples/hfam.toml --out " + out.string() +
                       " -q --set amplifier.map.x1_stpe=0.5");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("amplifier.map.x1_stpe"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("did you mean 'amplifier.map.x1_step'"), std::string::npos) << r.err;
  r = run_program("amplifier " + kSource + "/examples/hfam.toml --out " + out.string() +
                  " -q --set amplifier.chamber.bulk_modulus=1500");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("amplifier.chamber.liquid_volume"), std::string::npos) << r.err;
  r = run_program("amplifier " + kSource + "/examples/hfam.toml --out " + out.string() +
                  " -q --set 'amplifier.map.check_x2_set=[0.1]'");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("check_x2_set"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
}

}  // namespace
