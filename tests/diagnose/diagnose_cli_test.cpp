// `diaphragm diagnose` as a user meets it: the files it writes (CSV header first, diagnosis.json's keys,
// params_updated.json readable by `dynamics` and by `diagnose` itself, which then finds none), byte-identical
// outputs, --quiet; `diaphragm dynamics` output read as a dataset; bad data as one line naming file, row and
// column with exit code 2.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "dynamics/effects.hpp"
#include "tests/diagnose/generator.hpp"
#include "tests/support/program.hpp"

namespace fs = std::filesystem;
using diaphragm::testing::run_program;
using diaphragm::testing::slurp;

namespace {

const std::string kParams = std::string(DIAPHRAGM_SOURCE_DIR) + "/examples/table6_params.json";

fs::path scratch(const std::string& name) { return diaphragm::testing::scratch_dir("diagnose_cli/" + name, true); }

int lines(const std::string& s) { return static_cast<int>(std::count(s.begin(), s.end(), '\n')); }

// A small dataset with a back-EMF hidden in it: two frequencies, short and coarse (seconds to diagnose).
fs::path small_dataset() {
  static const fs::path dir = [] {
    const fs::path d = scratch("small");
    diaphragm::testing::DatasetSpec spec;
    spec.truth = diaphragm::dynamics::with_effect(diaphragm::dynamics::paper_parameters(), "back_emf");
    spec.truth.set("Ke", 12);
    spec.frequencies = {1, 5};
    spec.samples_per_period = 120;
    spec.seed = 21;
    spec.name = "small";
    diaphragm::testing::write_dataset(d.string(), spec);
    return d;
  }();
  return dir;
}

class DiagnoseCli : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!fs::exists(DIAPHRAGM_BINARY)) GTEST_SKIP() << "diaphragm not built";
  }
};

}  // namespace

TEST_F(DiagnoseCli, WritesItsFilesDeterministicallyAndTheUpdateReadsBack) {
  const fs::path a = scratch("a"), b = scratch("b");
  auto r = run_program("diagnose --params " + kParams + " --data " + small_dataset().string() + " --quiet --out " +
                       (a / "out").string());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << "--quiet must silence progress: " << r.err;
  EXPECT_NE(r.out.find("missing effect: back_emf"), std::string::npos) << r.out;
  ASSERT_EQ(run_program("diagnose --params " + kParams + " --data " + small_dataset().string() + " -q --out " +
                        (b / "out").string())
                .code,
            0);
  for (const char* f : {"diagnosis.json", "params_updated.json", "gaps.csv", "report.md", "overview.png", "bode.png",
                        "ranking.png", "traces_sine_1Hz.png", "provenance.json"}) {
    ASSERT_TRUE(fs::exists(a / "out" / f)) << f;
    EXPECT_EQ(slurp(a / "out" / f), slurp(b / "out" / f)) << f << " differs between runs";
  }
  const auto j = nlohmann::json::parse(slurp(a / "out" / "diagnosis.json"));
  for (const char* k :
       {"missing_effect", "effects_added", "gap_before", "gap_recalibrated", "gap_after", "noise_floor", "candidates"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_EQ(j["missing_effect"], "back_emf");
  const auto& c = j["candidates"][0];
  for (const char* k : {"id", "parameters", "gap", "bic", "verdict"}) EXPECT_TRUE(c.contains(k)) << k;
  EXPECT_EQ(slurp(a / "out" / "gaps.csv").rfind("experiment,frequency_hz,signal,", 0), 0u);
  EXPECT_NE(slurp(a / "out" / "report.md").find("![overview](overview.png)"), std::string::npos);
  // The updated parameter file holds the effect and runs in `dynamics`.
  const fs::path updated = a / "out" / "params_updated.json";
  EXPECT_TRUE(nlohmann::json::parse(slurp(updated))["dynamic_model"].contains("Ke"));
  r = run_program("dynamics --params " + updated.string() + " --frequencies 1 -q");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("back-EMF"), std::string::npos);
  // A second diagnosis from it finds nothing missing.
  r = run_program("diagnose --params " + updated.string() + " --data " + small_dataset().string() + " -q");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("missing effect: none"), std::string::npos) << r.out;
}

// What `diaphragm dynamics` writes (time_<f>Hz.csv, no dataset.toml) reads as a dataset, and the model it came
// from explains it: none.
TEST_F(DiagnoseCli, DynamicsOutputIsADatasetWithNothingMissing) {
  const fs::path d = scratch("dyn");
  ASSERT_EQ(
      run_program("dynamics --params " + kParams + " --frequencies 0.5,2,5 -q --out " + (d / "run").string()).code, 0);
  const auto r = run_program("diagnose --params " + kParams + " --data " + (d / "run").string() + " -q");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("missing effect: none"), std::string::npos) << r.out;
}

// Bad data: one line on stderr naming the file, the row and the column; exit code 2; nothing written.
TEST_F(DiagnoseCli, BadDataIsOneLineNamingFileRowAndColumn) {
  const fs::path d = scratch("bad");
  auto dataset = [&](const std::string& name, const std::string& csv) {
    const fs::path dir = d / name;
    fs::create_directories(dir);
    std::ofstream(dir / "dataset.toml") << "name = \"" << name
                                        << "\"\n[[experiment]]\nid = \"e1\"\nkind = \"dynamic\"\n"
                                        << "file = \"e1.csv\"\nfrequency_hz = 1\n";
    if (!csv.empty()) std::ofstream(dir / "e1.csv") << csv;
    return dir;
  };
  std::string rows;
  for (int i = 0; i < 20; ++i) rows += std::to_string(i * 0.1) + ",1,0.1\n";
  struct Case {
    std::string name, csv, expected;
  };
  const std::vector<Case> cases = {
      {"missing", "t_s,U_V\n0,1\n", "e1.csv:1: missing column 'x2_mm'"},
      {"units", "t_s,U,x2_mm\n" + rows, "e1.csv:1: column 2 'U': the header names each column with its unit"},
      {"nan", "t_s,U_V,x2_mm\n0,1,0.1\n0.1,1,nan\n" + rows,
       "e1.csv:3: column 'x2_mm' (data row 2): not a finite number"},
      {"time", "t_s,U_V,x2_mm\n0,1,0.1\n0.2,1,0.1\n0.1,1,0.1\n" + rows,
       "e1.csv:4: column 't_s' (data row 3): time must increase"},
      {"nofile", "", "key 'experiment[1].file': 'e1.csv' does not exist"},
  };
  for (const auto& c : cases) {
    const fs::path dir = dataset(c.name, c.csv);
    const auto r =
        run_program("diagnose --params " + kParams + " --data " + dir.string() + " --out " + (d / "o").string());
    EXPECT_EQ(r.code, 2) << c.name << ": " << r.err;
    EXPECT_EQ(lines(r.err), 1) << c.name << ": " << r.err;
    EXPECT_NE(r.err.find(c.expected), std::string::npos) << c.name << ": " << r.err;
    EXPECT_FALSE(fs::exists(d / "o")) << c.name;
  }
  // A bad option names itself.
  const auto r = run_program("diagnose --params " + kParams + " --data " + small_dataset().string() +
                             " --candidates back_emf,warp_drive");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("option '--candidates': 'warp_drive' is not an added effect"), std::string::npos) << r.err;
}

// The shipped example's report a reader can use: parameters that end on a bound of their uncertainty are
// flagged (in the table and in a paragraph saying what it means), intervals are in the unit and as a
// percentage or "not determined", and numbers are rounded to what they mean (no "-0 %", no BIC to seven
// digits).
TEST_F(DiagnoseCli, TheReportFlagsBoundsAndRoundsWhatItPrints) {
  const fs::path d = scratch("readable");
  const auto r = run_program("diagnose --params " + kParams + " --data " + std::string(DIAPHRAGM_SOURCE_DIR) +
                             "/examples/diagnose --out " + d.string() + " -q");
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string rep = diaphragm::testing::slurp(d / "report.md");
  EXPECT_NE(rep.find("(at its bound)"), std::string::npos) << rep;
  EXPECT_NE(rep.find("**At a bound:**"), std::string::npos) << rep;
  EXPECT_NE(rep.find("| 95 % interval |"), std::string::npos);
  EXPECT_EQ(rep.find("-0 %"), std::string::npos) << rep;
  EXPECT_EQ(rep.find("5798260"), std::string::npos) << "the BIC difference to seven digits";
  EXPECT_NE(diaphragm::testing::slurp(d / "diagnosis.json").find("\"at_bound\": true"), std::string::npos);
}

// The paper's static measurements (examples/hfam_static) as shipped: `diagnose --data` alone runs end to
// end, names at least one effect, and the gap after is at most half the gap before; the CSV starts with its
// header; a static dataset with --params is a one-line error (exit 2).
TEST_F(DiagnoseCli, ThePapersStaticMeasurementsAreDiagnosedAsShipped) {
  const std::string data = std::string(DIAPHRAGM_SOURCE_DIR) + "/examples/hfam_static";
  const fs::path out = scratch("static") / "out";
  auto r = run_program("diagnose --data " + data + " --quiet --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(slurp(out / "diagnosis.json"));
  EXPECT_EQ(j["kind"], "static");
  EXPECT_EQ(j["verdict"], "named");
  ASSERT_FALSE(j["effects_added"].empty());
  EXPECT_LE(j["gap_after"].get<double>(), 0.5 * j["gap_before"].get<double>());
  EXPECT_EQ(slurp(out / "observations.csv").rfind("id,quantity,of,unit,measured,sigma,model_before", 0), 0u);
  for (const char* f : {"report.md", "static_gaps.png", "static_gaps.svg", "static_params.json", "provenance.json"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  EXPECT_NE(slurp(out / "report.md").find("Sec. 3.3"), std::string::npos);  // the sources travel with the values

  r = run_program("diagnose --params " + kParams + " --data " + data + " --out " + (scratch("static2") / "o").string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--params"), std::string::npos) << r.err;
  EXPECT_EQ(lines(r.err), 1) << r.err;
}
