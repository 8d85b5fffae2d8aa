// `diaphragm dynamics` as a user meets it: the shipped example, one-line errors with exit code 2,
// byte-identical outputs, --quiet. Skipped when the program has not been built (tests/CMakeLists.txt does not
// make test_calib depend on it).
#include <gtest/gtest.h>

#include "tests/support/program.hpp"
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace fs = std::filesystem;

namespace {

using CliRun = diaphragm::testing::ProgramRun;
using diaphragm::testing::slurp;
fs::path scratch(const std::string& name) { return diaphragm::testing::scratch_dir(name, false); }
CliRun run(const std::string& args) { return diaphragm::testing::run_program(args); }

fs::path write(const std::string& name, const std::string& text) {
  const fs::path p = scratch("in") / name;
  std::ofstream(p) << text;
  return p;
}

int lines(const std::string& s) { return static_cast<int>(std::count(s.begin(), s.end(), '\n')); }

const std::string kSrc = DIAPHRAGM_SOURCE_DIR;
const std::string kParams = kSrc + "/examples/table6_params.json";

class DynamicsCli : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!fs::exists(DIAPHRAGM_BINARY)) GTEST_SKIP() << "diaphragm not built";
  }
};

}  // namespace

TEST_F(DynamicsCli, ExampleRunsQuietlyAndDeterministically) {
  const fs::path a = scratch("bode_a"), b = scratch("bode_b");
  const CliRun r = run("dynamics " + kSrc + "/examples/bode.toml --quiet --out " + a.string());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << "--quiet must silence progress: " << r.err;
  ASSERT_EQ(run("dynamics " + kSrc + "/examples/bode.toml -q --out " + b.string()).code, 0);
  for (const char* f : {"bode.csv", "bode.png", "bode.svg", "dynamics.txt", "time_0.1Hz.csv", "time_10Hz.csv",
                        "ks_sensitivity.csv", "ks_sensitivity.png"}) {
    ASSERT_TRUE(fs::exists(a / f)) << f;
    EXPECT_EQ(slurp(a / f), slurp(b / f)) << f << " differs between runs";
  }
  for (const auto& e : fs::directory_iterator(a)) EXPECT_NE(e.path().extension(), ".tmp");
  // CSVs start with their header row; the provenance is in provenance.json.
  const std::string csv = slurp(a / "bode.csv");
  EXPECT_EQ(csv.rfind("frequency_hz,magnitude_db,phase_deg,phase_crossing_deg,amplitude_x2_mm\n0.1,0.000000,", 0), 0u)
      << csv.substr(0, 80);
  const std::string prov = slurp(a / "provenance.json");
  EXPECT_NE(prov.find("\"tool\": \"diaphragm "), std::string::npos);
  EXPECT_NE(prov.find("\"params\": "), std::string::npos);
  const std::string ts = slurp(a / "time_1Hz.csv");
  EXPECT_EQ(ts.rfind("t_s,U_V,I_A,x1_mm,x2_mm,v1_mm_per_s,v2_mm_per_s,F1V_N,F2V_N,", 0), 0u);
  EXPECT_NE(ts.find("Ff1_N,Ff2_N"), std::string::npos);
}

TEST_F(DynamicsCli, ProgressByDefault) {
  const CliRun r = run("dynamics --params " + kParams + " --frequencies 1,3");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("frequency 2 of 2: 3 Hz"), std::string::npos) << r.err;
  EXPECT_NE(r.out.find("frequency response"), std::string::npos);
}

TEST_F(DynamicsCli, TimeInputs) {
  const fs::path d = scratch("time");
  const fs::path u = write("u.csv", "# a ramp\nt_s,U_V\n0,0\n0.1,2\n0.3,2\n");
  CliRun r = run("dynamics --params " + kParams + " --csv " + u.string() + " -q --out " + (d / "csv").string());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(lines(slurp(d / "csv" / "time.csv")) -
                lines(slurp(d / "csv" / "time.csv").substr(0, slurp(d / "csv" / "time.csv").find("t_s,"))),
            1 + 301);  // header + 0..0.3 s at 1 kHz
  r = run("dynamics --params " + kParams + " --input step --level 1.5 --no-friction -q --out " + (d / "step").string());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("static limit"), std::string::npos);
  r = run("dynamics --params " + kParams + " --frequency 2 --duration 0.5 -q --out " + (d / "sine").string());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(d / "sine" / "time.png"));
}

// Bad input: one line naming the file, the key and the problem; exit code 2.
TEST_F(DynamicsCli, BadInputIsOneLineAndExitTwo) {
  const fs::path none = write("none.json", "{\"fits\": {}}\n");
  CliRun r = run("dynamics --params " + none.string());
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("none.json: key 'dynamic_model': missing"), std::string::npos) << r.err;

  std::string text = slurp(kParams);
  text.replace(text.find("\"m2\": 0.13383"), 13, "\"m2\": -0.13383");
  const fs::path neg = write("neg.json", text);
  r = run("dynamics --params " + neg.string());
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("neg.json:7: key 'dynamic_model.m2': must be >= 0.0001 (kg), got -0.13383"), std::string::npos)
      << r.err;

  r = run("dynamics --params " + kParams + " --frequency -1");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("option '--frequency': must be > 0 Hz, got -1"), std::string::npos) << r.err;

  const fs::path cfg = write("bad.toml", "params = \"" + kParams + "\"\n[input]\nfrequencies = [0.1, 0]\n");
  r = run("dynamics " + cfg.string());
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("bad.toml:3: key 'input.frequencies': element 1 must be > 0"), std::string::npos) << r.err;

  const fs::path typo = write("typo.toml", "params = \"" + kParams + "\"\n[sweep]\nrefrence_frequency = 1\n");
  r = run("dynamics " + typo.string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("typo.toml:3: key 'sweep.refrence_frequency': unknown key"), std::string::npos) << r.err;

  r = run("dynamics --frequencies 1");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("no parameter file"), std::string::npos) << r.err;
}

TEST_F(DynamicsCli, MeasuredPointsAreOverlaid) {
  const fs::path d = scratch("measured");
  const fs::path good =
      write("m.csv", "# measured\nfrequency_hz,magnitude_db,phase_deg\n1,-1.5,-30\n10,-8.27,-62.28\n");
  CliRun r = run("dynamics --params " + kParams + " --frequencies 1,10 --measured " + good.string() + " -q --out " +
                 d.string());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(d / "bode.png"));
  const fs::path bad = write("bad.csv", "frequency_hz,magnitude_db\n1,-1.5\n-2,x\n");
  r = run("dynamics --params " + kParams + " --frequencies 1 --measured " + bad.string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("bad.csv:3: frequency_hz must be > 0"), std::string::npos) << r.err;
}

// A frequency that cannot reach steady state within max_periods fails (exit 1) and writes no Bode result.
TEST_F(DynamicsCli, NoSteadyStateIsAFailure) {
  const fs::path d = scratch("fail");
  const fs::path cfg =
      write("strict.toml", "params = \"" + kParams + "\"\n[sweep]\nsteady_tolerance = 1e-14\nmax_periods = 3\n");
  const CliRun r = run("dynamics " + cfg.string() + " -q --out " + d.string());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("no periodic steady state after 3 periods"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(d / "bode.csv"));
}

// A parameter file with an added effect's parameter runs that effect (here the back-EMF: the current falls),
// and the terms it holds are listed.
TEST_F(DynamicsCli, AddedEffectsComeFromTheParameterFile) {
  std::string text = slurp(kParams);
  text.replace(text.find("\"ks\": 2000"), 10, "\"ks\": 2000, \"Ke\": 24.55, \"Td\": 0.002");
  const fs::path p = write("ke.json", text);
  const CliRun r = run("dynamics --params " + p.string() + " --frequencies 5 -q");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("Ke = 24.55 V s/m: back-EMF"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("sensor_delay: the displacement sensors lag by Td = 0.002 s"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("Ke=24.55 V s/m Td=0.002 s"), std::string::npos) << r.out;
}
