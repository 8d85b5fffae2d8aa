// `diaphragm characterise` as a user meets it: bad input is one line naming file, key and problem with exit 2
// and nothing written; outputs are complete, header-first, byte-identical across runs, across working folders
// and between --set and editing the file; a single diaphragm needs no partner.
#include <gtest/gtest.h>

#include "tests/support/program.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

namespace fs = std::filesystem;
using diaphragm::testing::files_under;
using diaphragm::testing::ProgramRun;
using diaphragm::testing::run_program;
using diaphragm::testing::scratch_dir;
using diaphragm::testing::slurp;

namespace {

const std::string kSource = DIAPHRAGM_SOURCE_DIR;

// Runs characterise on a config written from `toml`; bad input must leave no --out at all.
ProgramRun run_with(const std::string& toml, const std::string& extra = "") {
  const fs::path d = scratch_dir("case", true);
  std::ofstream(d / "c.toml") << toml;
  const fs::path out = d / "out";
  ProgramRun r = run_program("characterise " + (d / "c.toml").string() + " --out " + out.string() + " -q " + extra);
  if (r.code == 2) {
    EXPECT_FALSE(fs::exists(out)) << "bad input must leave nothing";
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
  return r;
}

const char* kBase = "[material]\nlibrary = \"HNBR70\"\n[rd]\n[cd]\n";

bool has(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

// A quick RD-only case: coarse mesh, three stations, one pressure.
const std::string kTinyRd =
    "[rd]\nwall_thickness = 0.6\n[mesh]\nsize = 0.3\nmin_elements_through_thickness = 2\n"
    "[characterise.rd]\nx_min = -0.5\nx_max = 0.5\nstep = 0.5\nfit = [-0.5, 0.5]\npressures = [0.0]\n";

}  // namespace

TEST(CharacteriseCli, FitWindowOutsideTheSweep) {
  ProgramRun r = run_with(std::string(kBase) + "[characterise.rd]\nx_min = -1.0\nx_max = 3.0\nfit = [-1.0, 4.0]\n");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(has(r.err, "c.toml:8: key 'characterise.rd.fit'")) << r.err;
  EXPECT_TRUE(has(r.err, "leaves the sweep")) << r.err;
}

TEST(CharacteriseCli, StrokeBeyondTheGeometry) {
  ProgramRun r = run_with(std::string(kBase) + "[characterise.cd]\nx_max = 9.0\nfit = [-0.12, 1.2]\n");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(has(r.err, "characterise.cd.x_max")) << r.err;
  EXPECT_TRUE(has(r.err, "beyond what the geometry allows")) << r.err;
}

TEST(CharacteriseCli, ConfigsThatCannotGiveAResultAreRejectedBeforeSolving) {
  ProgramRun a = run_with(std::string(kBase) + "[characterise.rd]\npressures = [0.0, 0.0]\n");
  EXPECT_EQ(a.code, 2);
  EXPECT_TRUE(has(a.err, "key 'characterise.rd.pressures': lists 0 MPa twice")) << a.err;
  ProgramRun b = run_with(std::string(kBase) + "[characterise.rd]\nstep = 2.0\nfit = [0.5, 1.5]\n");
  EXPECT_EQ(b.code, 2);
  EXPECT_TRUE(has(b.err, "holds 0 station(s)")) << b.err;
}

TEST(CharacteriseCli, UnknownTablesAreNamed) {
  ProgramRun a = run_with(std::string(kBase) + "[characterise.rdd]\nstep = 0.5\n");
  EXPECT_EQ(a.code, 2);
  EXPECT_TRUE(has(a.err, "c.toml:5: key 'characterise.rdd': no diaphragm named 'rdd'; the file has rd, cd")) << a.err;
  ProgramRun b = run_with("[rdd]\nwall_thickness = 0.6\n");
  EXPECT_EQ(b.code, 2);
  EXPECT_TRUE(has(b.err, "c.toml:1: key 'rdd': unknown table")) << b.err;
  ProgramRun c = run_with("[amplifier]\ndriver = \"rd\"\n[rd]\n[cd]\n[profile_x]\n");
  EXPECT_EQ(c.code, 2);
  EXPECT_TRUE(has(c.err, "key 'profile_x'")) << c.err;
}

TEST(CharacteriseCli, ShaftEdgeMissingInACustomProfile) {
  // A custom profile without any shaft edge cannot be driven: found before solving.
  ProgramRun r = run_with(
      "[[profile]]\nname = \"ring\"\nsegments = [\n"
      "  {start = [2.0, 0.0], end = [8.0, 0.0], tags = [\"wetted\"]},\n"
      "  {end = [8.0, 1.0], tags = [\"clamp\"]},\n"
      "  {end = [2.0, 1.0], tags = [\"free\"]},\n"
      "  {end = [2.0, 0.0], tags = [\"free\"]},\n]\n"
      "[characterise.ring]\nx_min = 0.0\nx_max = 0.5\nstep = 0.5\n");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(has(r.err, "key 'profile[0].segments'")) << r.err;
  EXPECT_TRUE(has(r.err, "tagged shaft")) << r.err;
}

TEST(CharacteriseCli, ACustomProfileNeedsItsStroke) {
  ProgramRun r = run_with(
      "[[profile]]\nname = \"ring\"\nsegments = [\n"
      "  {start = [2.0, 0.0], end = [8.0, 0.0], tags = [\"wetted\"]},\n"
      "  {end = [8.0, 1.0], tags = [\"clamp\"]},\n"
      "  {end = [2.0, 1.0], tags = [\"free\"]},\n"
      "  {end = [2.0, 0.0], tags = [\"shaft\"]},\n]\n");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(has(r.err, "no [characterise.ring] table")) << r.err;
}

TEST(CharacteriseCli, FitResultsCannotBeSetByHand) {
  ProgramRun r = run_with(std::string(kBase) + "[dynamic_model]\nk1 = 2.0\n");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(has(r.err, "dynamic_model.k1")) << r.err;
}

TEST(CharacteriseCli, TheDynamicModelNeedsAPair) {
  ProgramRun r = run_with("[rd]\n[dynamic_model]\nKf = 20\n");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(has(r.err, "need an amplifier pair")) << r.err;
}

TEST(CharacteriseCli, BadOverridesAreOneLineNamingTheKey) {
  ProgramRun a = run_with(kTinyRd, "--set rd.wal_thickness=0.7");
  EXPECT_EQ(a.code, 2);
  EXPECT_TRUE(has(a.err, "--set rd.wal_thickness=0.7: key 'rd.wal_thickness': unknown key")) << a.err;
  ProgramRun b = run_with(kTinyRd, "--set rd.wall_thickness=thick");
  EXPECT_EQ(b.code, 2);
  EXPECT_TRUE(has(b.err, "key 'rd.wall_thickness': must be a number, got a string")) << b.err;
  ProgramRun c = run_with(kTinyRd, "--set characterise.rd.step=-1");
  EXPECT_EQ(c.code, 2);
  EXPECT_TRUE(has(c.err, "--set characterise.rd.step=-1: key 'characterise.rd.step': must be > 0")) << c.err;
  ProgramRun d = run_with(kTinyRd, "--set rd.wall_thickness");
  EXPECT_EQ(d.code, 2);
  EXPECT_TRUE(has(d.err, "expected KEY=VALUE")) << d.err;
}

TEST(CharacteriseCli, UnwritableOutIsFoundBeforeTheSolve) {
  const fs::path d = scratch_dir("unwritable", true);
  std::ofstream(d / "c.toml") << kTinyRd;
  std::ofstream(d / "file") << "x";
  ProgramRun r = run_program("characterise " + (d / "c.toml").string() + " --out " + (d / "file").string() + " -q");
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(has(r.err, "key '--out'")) << r.err;
  EXPECT_TRUE(has(r.err, "is not a folder")) << r.err;
}

TEST(CharacteriseCli, SetAndFileEditGiveIdenticalOutputsFromAnyFolder) {
  // The same case three ways: the wall changed in the file; changed by --set; by --set from another
  // working folder with another relative path. Every result file is byte-identical; provenance.json says
  // how the case was given (the input and the overrides) and carries the same case hash, and report.md marks
  // the dimensions --set changed.
  const fs::path d = scratch_dir("set_vs_file", true);
  fs::create_directories(d / "a" / "deep");
  std::string edited = kTinyRd;
  edited.replace(edited.find("0.6"), 3, "0.7");
  std::ofstream(d / "a" / "edited.toml") << edited;
  std::ofstream(d / "a" / "base.toml") << kTinyRd;
  ProgramRun r1 = run_program("characterise edited.toml --out o1 -q --no-fields", d / "a");
  ProgramRun r2 = run_program("characterise base.toml --set rd.wall_thickness=0.7 --out o2 -q --no-fields", d / "a");
  ProgramRun r3 =
      run_program("characterise ../base.toml --out ../o3 --set rd.wall_thickness=0.7 -q --no-fields", d / "a" / "deep");
  ASSERT_EQ(r1.code, 0) << r1.err;
  ASSERT_EQ(r2.code, 0) << r2.err;
  ASSERT_EQ(r3.code, 0) << r3.err;
  const fs::path o1 = d / "a" / "o1", o2 = d / "a" / "o2", o3 = d / "a" / "o3";
  const auto files = files_under(o1);
  EXPECT_EQ(files, files_under(o2));
  EXPECT_EQ(files, files_under(o3));
  ASSERT_GE(files.size(), 8u);
  for (const auto& f : files) {
    if (f == "provenance.json") continue;
    // report.md marks the dimensions --set changed (it says how the case was given, as provenance.json
    // does); without the marks it is the same.
    auto unmarked = [&](const fs::path& p) {
      std::string t = slurp(p);
      for (auto at = t.find(" (**--set**)"); at != std::string::npos; at = t.find(" (**--set**)")) t.erase(at, 12);
      return t;
    };
    if (f == "report.md") {
      EXPECT_EQ(unmarked(o1 / f), unmarked(o2 / f)) << f << ": --set and the edited file differ";
      EXPECT_TRUE(has(slurp(o2 / f), "wall_thickness 0.7 mm (**--set**)")) << slurp(o2 / f);
      EXPECT_EQ(slurp(o2 / f), slurp(o3 / f)) << f << ": runs from two folders differ";
      continue;
    }
    EXPECT_EQ(slurp(o1 / f), slurp(o2 / f)) << f << ": --set and the edited file differ";
    EXPECT_EQ(slurp(o2 / f), slurp(o3 / f)) << f << ": runs from two folders differ";
  }
  const std::string p1 = slurp(o1 / "provenance.json"), p2 = slurp(o2 / "provenance.json"),
                    p3 = slurp(o3 / "provenance.json");
  auto case_hash = [](const std::string& p) { return p.substr(p.find("\"case_hash\""), 42); };
  EXPECT_EQ(case_hash(p1), case_hash(p2));
  EXPECT_TRUE(has(p2, "\"rd.wall_thickness=0.7\"")) << p2;  // the override is recorded
  EXPECT_TRUE(has(p2, "\"path\": \"base.toml\"")) << p2;
  EXPECT_TRUE(has(p3, "\"path\": \"../base.toml\"")) << p3;
  EXPECT_TRUE(has(p1, "\"rd.wall_thickness = 0.7\"")) << p1;  // in the resolved configuration
  // The wall really changed: a thinner wall gives another curve.
  std::ofstream(d / "a" / "thin.toml") << kTinyRd;
  ProgramRun r4 = run_program("characterise thin.toml --out o4 -q --no-fields", d / "a");
  ASSERT_EQ(r4.code, 0);
  EXPECT_NE(slurp(o1 / "rd_curve.csv"), slurp(d / "a" / "o4" / "rd_curve.csv"));
}

TEST(CharacteriseCli, ASingleProfileOnItsOwn) {
  // examples/annulus.toml: one custom diaphragm, no pair: curves, fits, area, compliance, stress check; no
  // dynamic-model file. Coarsened by --set to keep the test short.
  const fs::path out = scratch_dir("annulus", true) / "out";
  ProgramRun r = run_program("characterise " + kSource + "/examples/annulus.toml --out " + out.string() +
                             " -q --set profile[0].mesh.size=0.5 --set characterise.annulus.step=0.25");
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* f : {"annulus_curve.csv", "annulus_scan.csv", "annulus_curves.png", "annulus_shapes.svg",
                        "characterisation.json", "report.md", "provenance.json", "annulus.pvd"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  EXPECT_FALSE(fs::exists(out / "params.json"));
  EXPECT_FALSE(fs::exists(out / "params.m"));
  const std::string j = slurp(out / "characterisation.json");
  for (const char* k : {"\"annulus\"", "force_fit", "volume_fit", "effective_area_from_volume_mm2",
                        "effective_area_from_pressure_mm2", "volume_compliance_mm3_per_MPa", "stress_check"})
    EXPECT_TRUE(has(j, k)) << k;
  EXPECT_FALSE(has(j, "amplifier"));
  EXPECT_TRUE(has(r.out, "annulus: k = ")) << r.out;
  EXPECT_FALSE(has(r.out, "amplifier")) << r.out;
}

TEST(CharacteriseCli, PressureOnlyLoadCase) {
  const fs::path out = scratch_dir("ramp", true) / "out";
  ProgramRun r = run_program("characterise " + kSource + "/examples/annulus.toml --out " + out.string() +
                             " -q --set profile[0].mesh.size=0.5 --set characterise.annulus.load_case=pressure "
                             "--set characterise.annulus.p_max=0.01 --set characterise.annulus.p_step=0.005");
  // x_min, x_max, step and pressures stay in the file but belong to the stroke: named, exit 2.
  EXPECT_EQ(r.code, 2);
  EXPECT_TRUE(has(r.err, "not used with load_case = \"pressure\"")) << r.err;
  const fs::path d = scratch_dir("ramp_cfg", true);
  std::string cfg = slurp(kSource + "/examples/annulus.toml");
  cfg = cfg.substr(0, cfg.find("[characterise.annulus]")) +
        "[characterise.annulus]\nload_case = \"pressure\"\nhold_x = 0.2\np_max = 0.01\np_step = 0.005\n";
  std::ofstream(d / "ramp.toml") << cfg;
  ProgramRun ok = run_program("characterise ramp.toml --out out -q --set profile[0].mesh.size=0.5", d);
  ASSERT_EQ(ok.code, 0) << ok.err;
  const std::string csv = slurp(d / "out" / "annulus_pressure.csv");
  EXPECT_EQ(csv.rfind("p_MPa,x_mm,F_N,V_mm3,", 0), 0u) << csv;
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 4);  // header + p = 0, 0.005, 0.01
  EXPECT_TRUE(has(slurp(d / "out" / "characterisation.json"), "\"held_at_x_mm\": 0.2"));
  EXPECT_TRUE(has(ok.out, "held at x = 0.2 mm: effective area")) << ok.out;
}

namespace {

int run_small(const fs::path& out, const std::string& prefix = "") {
  const std::string cmd = prefix + std::string(DIAPHRAGM_BINARY) + " characterise " + kSource +
                          "/tests/data/characterise_small.toml --out " + out.string() + " -q >/dev/null 2>&1";
  return WEXITSTATUS(std::system(cmd.c_str()));
}

}  // namespace

TEST(CharacteriseCli, EndToEndOutputsAreCompleteAndByteIdentical) {
  const fs::path a = scratch_dir("run_a", true) / "out", b = scratch_dir("run_b", true) / "out";
  ASSERT_EQ(run_small(a), 0);
  ASSERT_EQ(run_small(b), 0);
  for (const char* f :
       {"params.json", "params.m", "rd_curve.csv", "cd_curve.csv", "rd_scan.csv", "cd_scan.csv",
        "characterisation.json", "provenance.json", "report.md", "rd_curves.png", "rd_curves.svg", "cd_shapes.png",
        "rd_shapes.svg", "rd.pvd", "fields/rd_x+01.000000.vtu", "fields/cd_x-00.060000.vtu",
        "fields/rigid_rd_x+01.000000.vtu"})
    ASSERT_TRUE(fs::exists(a / f)) << f;
  // The rigid parts are each state's second dataset, so that ParaView draws them with the rubber.
  EXPECT_TRUE(has(slurp(a / "rd.pvd"), "part=\"1\" file=\"fields/rigid_rd_x+01.000000.vtu\"")) << slurp(a / "rd.pvd");
  EXPECT_TRUE(has(slurp(a / "fields/rigid_rd_x+01.000000.vtu"), "0:piston")) << "the parts named";
  // Every pressure has its collection, with every station of its sweep (x = -0.5, 0, 0.5, 1 mm).
  const std::string p1 = slurp(a / "rd_p0.01MPa.pvd");
  for (const char* x : {"-00.500000", "+00.000000", "+00.500000", "+01.000000"})
    EXPECT_TRUE(has(p1, std::string("part=\"0\" file=\"fields/rd_p0.01MPa_x") + x + ".vtu\"")) << p1;
  EXPECT_TRUE(fs::exists(a / "cd_p0.01MPa.pvd"));
  EXPECT_EQ(files_under(a), files_under(b));
  for (const auto& f : files_under(a)) {
    EXPECT_EQ(slurp(a / f), slurp(b / f)) << f << " differs between two runs";
    EXPECT_EQ(fs::path(f).extension().string().find(".tmp"), std::string::npos) << f;
  }
  // Every CSV starts with its header row; units in the column names.
  for (const auto& f : files_under(a))
    if (fs::path(f).extension() == ".csv") {
      const std::string csv = slurp(a / f);
      EXPECT_TRUE(csv.rfind("x_mm,", 0) == 0 || csv.rfind("p_MPa,x_mm,", 0) == 0) << f << ": " << csv.substr(0, 40);
    }
  const std::string curve = slurp(a / "rd_curve.csv");
  EXPECT_EQ(curve.rfind("x_mm,F_N,V_mm3,max_von_mises_MPa,max_principal_MPa,", 0), 0u);
  EXPECT_TRUE(has(curve, "contact_length_piston_mm"));
  EXPECT_TRUE(has(curve, "newton_iterations"));
  EXPECT_TRUE(has(curve, ",min_J,min_J_excl,"));  // the fold flag's measure beside the whole mesh's
  // params.json: dynamic_model holds exactly Table 6's symbols plus ks.
  const std::string pj = slurp(a / "params.json");
  const auto start = pj.find("\"dynamic_model\": {"), end = pj.find("}", start);
  ASSERT_NE(start, std::string::npos);
  const std::string dm = pj.substr(start + 18, end - start - 18);  // the object's body
  int keys = 0;
  for (const char* k : {"Kf", "R", "L", "m1", "m2", "Ff1", "Ff2", "k1", "k2", "kp1", "kp2", "cv1", "cv2", "ks"}) {
    EXPECT_TRUE(has(dm, std::string("\"") + k + "\":")) << k;
    ++keys;
  }
  EXPECT_EQ(std::count(dm.begin(), dm.end(), ':'), keys) << dm;
  EXPECT_TRUE(has(pj, "\"provenance\""));
  EXPECT_TRUE(has(pj, "\"stress_check\""));
  EXPECT_TRUE(has(pj, "effective_area_from_pressure_mm2"));
  EXPECT_TRUE(has(slurp(a / "provenance.json"), "\"tool\": \"diaphragm "));
  // The parameter file feeds the dynamic model as is.
  const std::string cmd = std::string(DIAPHRAGM_BINARY) + " dynamics --params " + (a / "params.json").string() +
                          " --frequencies 1 -q >/dev/null 2>&1";
  EXPECT_EQ(WEXITSTATUS(std::system(cmd.c_str())), 0);
}

TEST(CharacteriseCli, InterruptedRunLeavesNoOutput) {
  const fs::path dir = scratch_dir("killed", true), out = dir / "out", err = dir / "err";
  // Killed (SIGKILL, no chance to clean up) while solving: results appear only when every solve succeeded.
  // The kill comes once the progress shows a load step (not after a fixed time, which a fast machine
  // outruns), and at the latest after 30 s.
  const std::string cmd = "sh -c '" + std::string(DIAPHRAGM_BINARY) + " characterise " + kSource +
                          "/tests/data/characterise_small.toml --out " + out.string() + " >/dev/null 2>" +
                          err.string() + " & pid=$!; i=0; while ! grep -q \"station\" " + err.string() +
                          " 2>/dev/null && [ $i -lt 600 ]; do sleep 0.05; i=$((i+1)); done; kill -KILL $pid; "
                          "wait $pid; exit 0'";
  ASSERT_EQ(WEXITSTATUS(std::system(cmd.c_str())), 0);
  EXPECT_TRUE(has(slurp(err), "station")) << "killed before it solved anything";
  EXPECT_FALSE(fs::exists(out));
}

TEST(CharacteriseCli, ProgressLinesGiveEachLoadStepsIncrement) {
  // "rd stroke + step 2: t = 0.5 (dt 0.25): converged ..." -- the increment is what a user reads to see the
  // stepper cutting (with --verbose); it once printed "(dt 0)" for every step.
  const fs::path d = scratch_dir("progress", true);
  std::ofstream(d / "c.toml") << kTinyRd;
  ProgramRun r = run_program("characterise " + (d / "c.toml").string() + " --out " + (d / "out").string() +
                             " --no-fields --threads 1 --verbose");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(has(r.err, "rd stroke + step 1: t = ")) << r.err;
  EXPECT_FALSE(has(r.err, "(dt 0)")) << r.err;
  EXPECT_TRUE(has(r.err, "(dt 0.")) << r.err;
}

TEST(CharacteriseCli, AFailedSweepLeavesItsLastConvergedStateBesideTheResults) {
  // 3 MPa at the second pressure inflates the annulus without bound: that sweep fails. The previous result
  // stays whole; OUT.failed/ holds the failure and the failed sweep's last converged state as a VTU (a
  // diagnostic, like an aborted Abaqus job's output database); the next run that succeeds removes it.
  const fs::path d = scratch_dir("failed_state", true);
  const fs::path out = d / "out", failed = d / "out.failed";
  const std::string base = "characterise " + kSource + "/examples/annulus.toml --out " + out.string() +
                           " -q --set profile[0].mesh.size=0.5 --set characterise.annulus.step=0.25";
  ASSERT_EQ(run_program(base).code, 0);
  const auto before = files_under(out);
  ProgramRun r = run_program(base + " --set 'characterise.annulus.pressures=[0.0, 3.0]'" +
                             " --set solver.stepping.min_step=0.05 --set solver.stepping.on_stall=stop");
  ASSERT_EQ(r.code, 1) << r.err;
  EXPECT_EQ(files_under(out), before) << "a failed run replaces nothing";
  EXPECT_TRUE(has(r.err, failed.string())) << "the folder is named: " << r.err;
  const std::string txt = slurp(failed / "failure.txt");
  EXPECT_TRUE(has(txt, "diagnostics, not results")) << txt;
  EXPECT_TRUE(has(txt, "pressurising to p = 3 MPa")) << txt;
  EXPECT_TRUE(has(txt,
                  "annulus, sweep 1 (p = 3 MPa): the last converged state, in the pressurise phase "
                  "(towards 3 MPa) at load factor 0."))
      << txt;
  const std::string vtu = slurp(failed / "annulus_p3MPa_last_converged.vtu");
  EXPECT_TRUE(has(vtu, "<VTKFile") && has(vtu, "</VTKFile>")) << "a whole VTU";
  EXPECT_FALSE(fs::exists(failed / "annulus.pvd")) << "sweep 0 did not fail: its path is not a diagnostic";
  for (const auto& e : fs::directory_iterator(d))
    EXPECT_EQ(e.path().filename().string()[0] != '.', true) << "staging left behind: " << e.path();
  ASSERT_EQ(run_program(base).code, 0);
  EXPECT_FALSE(fs::exists(failed)) << "a run that succeeds removes the stale diagnostics";
}

TEST(CharacteriseCli, AFailedReferenceSweepAlsoLeavesItsPathToTheFailure) {
  // One Newton iteration per step cannot converge a stroke step: the reference sweep (p = 0) fails on its
  // first step. With fields on, its converged states up to there (only x = 0 here) come as a .pvd, beside
  // its last converged state.
  const fs::path d = scratch_dir("failed_path", true);
  ProgramRun r = run_program("characterise " + kSource + "/examples/annulus.toml --out " + (d / "out").string() +
                             " -q --set profile[0].mesh.size=0.5 --set solver.newton.max_iterations=1" +
                             " --set solver.stepping.min_step=0.1 --set solver.stepping.on_stall=stop");
  ASSERT_EQ(r.code, 1) << r.err;
  EXPECT_FALSE(fs::exists(d / "out"));
  const fs::path failed = d / "out.failed";
  const std::string txt = slurp(failed / "failure.txt");
  EXPECT_TRUE(has(txt, "annulus, sweep 0 (p = 0 MPa): the last converged state, in the stroke + phase")) << txt;
  EXPECT_TRUE(has(txt, "every converged step of that sweep up to the failure: annulus.pvd")) << txt;
  EXPECT_TRUE(has(slurp(failed / "annulus.pvd"), "fields/annulus_x+00.000000.vtu"));
  EXPECT_TRUE(fs::exists(failed / "annulus_p0MPa_last_converged.vtu"));
  // The p = 0.01 MPa sweep fails too when it runs, but whether it ran before the first failure dropped it
  // depends on the threads: the folder keeps the result's failure only, so that it does not.
  EXPECT_FALSE(fs::exists(failed / "annulus_p0.01MPa_last_converged.vtu")) << txt;
}

// The main job's fields: every station of both pressures of both diaphragms, in at most a quarter of the
// 39 MB its ascii fields of one pressure took (9.75 MB), each readable by our reader.
TEST(CharacteriseCli, TheMainJobsFieldsCoverEveryPressureInAQuarterOfTheAsciiSize) {
  const fs::path out = scratch_dir("fields_size", true) / "out";
  const ProgramRun r = run_program("characterise " + kSource + "/examples/hfam.toml --out " + out.string() + " -q");
  ASSERT_EQ(r.code, 0) << r.err;
  std::uintmax_t bytes = 0;
  int sections = 0;
  for (const auto& e : fs::directory_iterator(out / "fields")) {
    bytes += fs::file_size(e.path());
    sections += e.path().filename().string().rfind("rigid_", 0) != 0;
  }
  EXPECT_LE(bytes, 9750000u);
  for (const char* pvd : {"rd.pvd", "rd_p0.01MPa.pvd", "cd.pvd", "cd_p0.01MPa.pvd"}) EXPECT_TRUE(fs::exists(out / pvd)) << pvd;
  // RD -1..6 mm every 0.5 (15 stations, the p = 0 branch stopping at the crease short of 6), CD -1.2..0.12
  // every 0.12 (12): at least 2 x (14 + 12) sections.
  EXPECT_GE(sections, 52);
}

// The shipped example's RD creases inside its stroke (calibrated wall, stress-free mounted shape): the report
// says where and from which stroke, which stroke is usable and where the branch stopped, in report.md and in
// characterisation.json, beside a stress verdict that says which states it covers.
TEST(CharacteriseCli, TheShippedExampleReportsItsCreaseAndUsableStroke) {
  const fs::path out = scratch_dir("shipped", true) / "out";
  const ProgramRun r =
      run_program("characterise " + kSource + "/examples/hfam.toml --out " + out.string() + " -q --no-fields");
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string rep = slurp(out / "report.md"), js = slurp(out / "characterisation.json");
  EXPECT_TRUE(has(rep, "**Crease**")) << rep;
  EXPECT_TRUE(has(rep, "the concave wetted face from x = ")) << rep;
  EXPECT_TRUE(has(rep, "over the stable states before any crease")) << rep;
  EXPECT_TRUE(has(rep, "Usable stroke -1..")) << rep;
  EXPECT_TRUE(has(rep, "branch at p = 0 MPa stopped past the crease")) << rep;
  EXPECT_TRUE(has(js, "\"usable_stroke_mm\"")) << js;
  EXPECT_TRUE(has(js, "\"threshold_ratio\"")) << js;
  EXPECT_TRUE(has(r.out, "rd creases: the concave wetted face")) << r.out;
  // The shape plot shows the stations that matter, the largest stress and the crease among them.
  EXPECT_TRUE(has(rep, "Shapes at x = -1 (end, fit), 0 (mounted), ")) << rep;
  EXPECT_TRUE(has(rep, "max stress")) << rep;
  EXPECT_TRUE(has(rep, "crease)")) << rep;
}

// The exit-code contract (README "Exit codes"): a failed design check is reported and exits 0; --strict turns
// it into 3 and still writes the results; a missing --out is bad input (2), said as a plain sentence.
TEST(CharacteriseCli, ExitCodesZeroForAFailedCheckThreeWithStrictTwoForBadInput) {
  const fs::path dir = scratch_dir("strict", true);
  const std::string base = "characterise " + kSource + "/tests/data/characterise_small.toml -q --no-fields";
  // A safety factor of 1000 makes the allowable 0.018 MPa: the stress check fails.
  const ProgramRun plain = run_program(base + " --out " + (dir / "a").string() + " --set material.safety_factor=1000");
  EXPECT_EQ(plain.code, 0) << plain.err;
  EXPECT_TRUE(has(plain.out, "FAIL")) << plain.out;
  const ProgramRun strict =
      run_program(base + " --out " + (dir / "b").string() + " --set material.safety_factor=1000 --strict");
  EXPECT_EQ(strict.code, 3) << strict.err;
  EXPECT_TRUE(has(strict.err, "--strict: ")) << strict.err;
  EXPECT_TRUE(has(strict.err, "stress check FAIL")) << strict.err;
  EXPECT_TRUE(fs::exists(dir / "b" / "report.md"));
  const ProgramRun passing = run_program(base + " --out " + (dir / "c").string() + " --strict");
  EXPECT_EQ(passing.code, 0) << passing.err;
  const ProgramRun no_out = run_program(base);
  EXPECT_EQ(no_out.code, 2);
  EXPECT_TRUE(has(no_out.err, "--out DIR is required")) << no_out.err;
  EXPECT_FALSE(has(no_out.err, "key '--out'")) << no_out.err;
  // The summary's header names the overrides.
  EXPECT_TRUE(has(plain.out, "--set material.safety_factor=1000")) << plain.out;
}

// A misspelt key is named with the declared key it most likely meant (edit distance within a third of its
// length); a key like no other gets no guess.
TEST(CharacteriseCli, AMisspeltKeySuggestsTheRightOne) {
  const ProgramRun a = run_with(kTinyRd, "--set rd.wal_thickness=0.7");
  EXPECT_EQ(a.code, 2);
  EXPECT_TRUE(has(a.err, "unknown key (did you mean 'rd.wall_thickness'?)")) << a.err;
  const ProgramRun b = run_with(std::string(kTinyRd) + "\n[solver]\nelemnt = \"p2p1\"\n");
  EXPECT_EQ(b.code, 2);
  EXPECT_TRUE(has(b.err, "did you mean 'solver.element'?")) << b.err;
  const ProgramRun c = run_with(kTinyRd, "--set rd.colour=3");
  EXPECT_EQ(c.code, 2);
  EXPECT_TRUE(has(c.err, "unknown key")) << c.err;
  EXPECT_FALSE(has(c.err, "did you mean")) << c.err;
}

// Reference values bound to a design (design_hash) are compared only with that design: the shipped example
// against the paper, but not after --set rd.bore_diameter=18 (a one-line note says why, and kp1, kp2 go too);
// reference.compare = false drops them; a mesh change keeps them (the design is the same).
TEST(CharacteriseCli, AChangedDesignIsNotComparedWithTheReference) {
  const fs::path dir = scratch_dir("reference", true);
  const std::string base = "characterise " + kSource + "/examples/hfam.toml -q --no-fields --set characterise.rd.x_max=1 "
                           "--set characterise.rd.fit=[-1.0,1.0] --set characterise.cd.x_max=0.24 "
                           "--set characterise.cd.fit=[-0.12,0.24]";
  const ProgramRun same = run_program(base + " --out " + (dir / "a").string());
  ASSERT_EQ(same.code, 0) << same.err;
  EXPECT_TRUE(has(same.out, "(paper 2.182)")) << same.out;
  const ProgramRun wider = run_program(base + " --out " + (dir / "b").string() + " --set rd.bore_diameter=18");
  ASSERT_EQ(wider.code, 0) << wider.err;
  EXPECT_FALSE(has(wider.out, "(paper 2.182)")) << wider.out;
  EXPECT_TRUE(has(wider.out, "(paper 1.13)")) << wider.out;  // the CD is the paper's still
  EXPECT_FALSE(has(wider.out, "(paper 4.2829)")) << wider.out;
  EXPECT_TRUE(has(wider.out, "note: rd: not compared with the paper's values, which belong to another design"))
      << wider.out;
  EXPECT_TRUE(has(slurp(dir / "b" / "report.md"), "Note: rd: not compared")) << slurp(dir / "b" / "report.md");
  // The report lists every dimension, the overridden one marked.
  EXPECT_TRUE(has(slurp(dir / "b" / "report.md"), "Geometry: bore_diameter 18 mm (**--set**), piston_diameter 10 mm"))
      << slurp(dir / "b" / "report.md");
  const ProgramRun off = run_program(base + " --out " + (dir / "c").string() + " --set reference.compare=false");
  ASSERT_EQ(off.code, 0) << off.err;
  EXPECT_FALSE(has(off.out, "(paper ")) << off.out;
  const ProgramRun finer = run_program(base + " --out " + (dir / "d").string() + " --set mesh.level_scale=0.9");
  ASSERT_EQ(finer.code, 0) << finer.err;
  EXPECT_TRUE(has(finer.out, "(paper 2.182)")) << finer.out;
}

// pressures = [0.01, 0]: the first is the fits' reference; it is not the lowest, so the run says so.
TEST(CharacteriseCli, AReferencePressureThatIsNotTheLowestIsSaid) {
  std::string toml = kTinyRd;
  toml.replace(toml.find("pressures = [0.0]"), 17, "pressures = [0.01, 0.0]");
  const ProgramRun r = run_with(toml);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(has(r.out, "warning: characterise.rd.pressures: the fits' reference is the first pressure, 0.01 MPa"))
      << r.out;
}

// A file without [dynamic_model]: the motor, masses and friction are the paper's, and every value of the
// parameter file says where it came from (params.json "sources", a row each in the report, a note in the
// summary); a value from --set says so.
TEST(CharacteriseCli, EveryParameterSaysWhereItCameFrom) {
  const fs::path dir = scratch_dir("sources", true);
  const std::string base = "characterise " + kSource + "/tests/data/characterise_small.toml -q --no-fields";
  const ProgramRun r = run_program(base + " --out " + (dir / "a").string());
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string pj = slurp(dir / "a" / "params.json"), rep = slurp(dir / "a" / "report.md");
  EXPECT_TRUE(has(pj, "\"sources\"")) << pj;
  EXPECT_TRUE(has(pj, "\"Kf\": \"built-in default (Yang et al. 2025, Table 6)\"")) << pj;
  EXPECT_TRUE(has(pj, "\"k1\": \"FE: rd force fit on")) << pj;
  EXPECT_TRUE(has(rep, "| Kf | 24.55 | N/A | built-in default (Yang et al. 2025, Table 6) |")) << rep;
  EXPECT_TRUE(has(rep, "The motor, masses and friction are the built-in defaults")) << rep;
  EXPECT_TRUE(has(r.out, "note: the motor, masses and friction in params.json are the built-in defaults")) << r.out;
  const ProgramRun s = run_program(base + " --out " + (dir / "b").string() + " --set dynamic_model.Kf=20");
  ASSERT_EQ(s.code, 0) << s.err;
  const std::string pj2 = slurp(dir / "b" / "params.json");
  EXPECT_TRUE(has(pj2, "\"Kf\": \"--set dynamic_model.Kf=20\"")) << pj2;
  EXPECT_TRUE(has(pj2, "\"m1\": \"built-in default")) << pj2;
  EXPECT_FALSE(has(s.out, "note: the motor, masses and friction")) << s.out;
}

namespace {
// The number after `key = ` (params.m) or `"key": ` (params.json).
double value_after(const std::string& text, const std::string& key) {
  const auto at = text.find(key);
  if (at == std::string::npos) return std::nan("");
  return std::strtod(text.c_str() + at + key.size(), nullptr);
}
}  // namespace

// params.m states each value's unit; with --units si its stiffnesses are N/m and its areas m^2: params.json's
// numbers times 1000 and 1e-6, the rest as they are.
TEST(CharacteriseCli, ParamsMInSIMatchesParamsJsonTimesTheUnitFactors) {
  const fs::path dir = scratch_dir("units", true);
  const ProgramRun r = run_program("characterise " + kSource + "/tests/data/characterise_small.toml -q --no-fields --out " +
                                   (dir / "si").string() + " --units si");
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string m = slurp(dir / "si" / "params.m"), j = slurp(dir / "si" / "params.json");
  EXPECT_TRUE(has(m, "% units: SI throughout")) << m;
  EXPECT_NEAR(value_after(m, "k1   = "), 1e3 * value_after(j, "\"k1\": "), 1e-6 * value_after(m, "k1   = "));
  EXPECT_NEAR(value_after(m, "k2   = "), 1e3 * value_after(j, "\"k2\": "), 1e-6 * value_after(m, "k2   = "));
  // params.m prints ten significant digits.
  EXPECT_NEAR(value_after(m, "kv1  = "), 1e-6 * value_after(j, "\"kv1_mm3_per_mm\": "), 1e-9 * value_after(m, "kv1  = "));
  EXPECT_NEAR(value_after(m, "m1   = "), value_after(j, "\"m1\": "), 1e-12);
  EXPECT_NEAR(value_after(m, "kp1  = "), value_after(j, "\"kp1\": "), 1e-9);
  for (const char* line : {"% N/m (FE)", "% kg", "% N*s/m", "% m^3/m = m^2"}) EXPECT_TRUE(has(m, line)) << line;
  EXPECT_EQ(run_program("characterise " + kSource + "/tests/data/characterise_small.toml -q --out " +
                        (dir / "x").string() + " --units furlongs")
                .code,
            2);
}

// An error blames the key that is wrong: a CD 6.3 mm thick (not its corrugation), a wall or a diameter given
// in metres (not the mesh size it makes absurd).
TEST(CharacteriseCli, ErrorsBlameTheKeyThatIsWrong) {
  const std::string base = "characterise " + kSource + "/examples/hfam.toml --out " +
                           (scratch_dir("blame", true) / "out").string() + " -q";
  const ProgramRun thick = run_program(base + " --set cd.thickness=6.3");
  EXPECT_EQ(thick.code, 2);
  EXPECT_TRUE(has(thick.err, "key 'cd.thickness': 6.3 mm is too thick")) << thick.err;
  const ProgramRun metres = run_program(base + " --set rd.wall_thickness=0.0007");
  EXPECT_EQ(metres.code, 2);
  EXPECT_TRUE(has(metres.err, "key 'rd.wall_thickness'")) << metres.err;
  EXPECT_TRUE(has(metres.err, "given in metres?")) << metres.err;
  const ProgramRun clamp = run_program(base + " --set cd.clamp_diameter=0.032");
  EXPECT_EQ(clamp.code, 2);
  EXPECT_TRUE(has(clamp.err, "key 'cd.clamp_diameter'")) << clamp.err;
}

// dynamics says when a simulated stroke leaves what the coefficients are valid for: the FE sweep's range
// (the diaphragm extrapolated) or the fit window, by how much, at which frequency; a parameter file without
// a characterisation (Table 6's) has nothing to check against and says nothing.
TEST(CharacteriseCli, DynamicsWarnsBeyondTheCharacterisedStroke) {
  const fs::path dir = scratch_dir("valid_stroke", true);
  ASSERT_EQ(run_program("characterise " + kSource + "/tests/data/characterise_small.toml -q --no-fields --out " +
                        (dir / "c").string())
                .code,
            0);
  const ProgramRun d = run_program("dynamics --params " + (dir / "c" / "params.json").string() +
                                   " --frequencies 0.1 --quiet");
  ASSERT_EQ(d.code, 0) << d.err;
  EXPECT_TRUE(has(d.err, "diaphragm: warning: at 0.1 Hz: x")) << d.err;
  EXPECT_TRUE(has(d.err, " mm beyond the ")) << d.err;
  const ProgramRun t6 = run_program("dynamics --params " + kSource + "/examples/table6_params.json --frequencies 0.1 --quiet");
  ASSERT_EQ(t6.code, 0) << t6.err;
  EXPECT_FALSE(has(t6.err, "warning")) << t6.err;
}

// Progress a person can read: off a terminal, a line per station reached (labelled by diaphragm, branch and
// pressure, with the stroke, the percentage and, when it is worth saying, the time left), not per attempt.
TEST(CharacteriseCli, ProgressOffATerminalIsAtMostOneLinePerStation) {
  const fs::path d = scratch_dir("progress_lines", true);
  const ProgramRun r = run_program("characterise " + kSource + "/tests/data/characterise_small.toml --out " +
                                   (d / "out").string() + " --no-fields");
  ASSERT_EQ(r.code, 0) << r.err;
  int stations = 0;
  for (const char* f : {"rd_scan.csv", "cd_scan.csv"}) {
    std::istringstream in(slurp(d / "out" / f));
    std::string line;
    std::getline(in, line);  // header
    while (std::getline(in, line))
      if (line.find(",0.000000,") == std::string::npos) ++stations;  // x = 0 is no station of a branch
  }
  int lines = 0, station_lines = 0;
  std::istringstream err(r.err);
  for (std::string line; std::getline(err, line);) {
    ++lines;
    if (line.find(" station ") != std::string::npos) ++station_lines;
  }
  EXPECT_EQ(station_lines, stations) << r.err;
  EXPECT_LE(lines, stations + 2 + 4) << r.err;  // and the two mesh lines, a timing line per sweep
  EXPECT_TRUE(has(r.err, "rd stroke + at 0 MPa station 1 of ")) << r.err;
  EXPECT_TRUE(has(r.err, " %")) << r.err;
  EXPECT_FALSE(has(r.err, " step 1: t = ")) << r.err;
}

// A missing file a dynamics configuration names is blamed on the key that named it, with its line.
TEST(CharacteriseCli, AMissingFileIsNamedByTheKeyThatGaveIt) {
  const fs::path d = scratch_dir("missing_files", true);
  std::ofstream(d / "a.toml") << "params = \"nope.json\"\n";
  const ProgramRun a = run_program("dynamics " + (d / "a.toml").string() + " --out " + (d / "oa").string() + " -q");
  EXPECT_EQ(a.code, 2);
  EXPECT_TRUE(has(a.err, "a.toml:1: key 'params': ")) << a.err;
  EXPECT_TRUE(has(a.err, "nope.json is not a readable file")) << a.err;
  std::ofstream(d / "b.toml") << "params = \"" + kSource + "/examples/table6_params.json\"\n[input]\nkind = \"csv\"\n"
                                 "file = \"nope.csv\"\n";
  const ProgramRun b = run_program("dynamics " + (d / "b.toml").string() + " --out " + (d / "ob").string() + " -q");
  EXPECT_EQ(b.code, 2);
  EXPECT_TRUE(has(b.err, "b.toml:4: key 'input.file': ")) << b.err;
}

// diagnose says when the measured strokes leave what the parameter file's coefficients are valid for.
TEST(CharacteriseCli, DiagnoseWarnsWhenTheMeasuredStrokeLeavesTheCharacterisedRange) {
  const fs::path dir = scratch_dir("diagnose_range", true);
  ASSERT_EQ(run_program("characterise " + kSource + "/tests/data/characterise_small.toml -q --no-fields --out " +
                        (dir / "c").string())
                .code,
            0);
  const ProgramRun d = run_program("diagnose --params " + (dir / "c" / "params.json").string() + " --data " + kSource +
                                   "/examples/diagnose --out " + (dir / "d").string() + " --quiet");
  ASSERT_EQ(d.code, 0) << d.err;
  EXPECT_TRUE(has(d.err, "diaphragm: warning: experiment sine_0.1Hz (measured): x1 spans ")) << d.err;
  EXPECT_TRUE(has(slurp(dir / "d" / "report.md"), "**Warning**: experiment ")) << slurp(dir / "d" / "report.md");
  EXPECT_TRUE(has(slurp(dir / "d" / "diagnosis.json"), "\"stroke_warnings\""));
}

// The lumped model's x2 is shaft 2 pushed out of the liquid; the characterisation sweeps each shaft into it.
// The dynamic model's warning gives the driven diaphragm's ranges in x2, mirrored: the small case's CD swept
// -0.06..0.12 mm is x2 -0.12..0.06 mm.
TEST(CharacteriseCli, DynamicsComparesX2WithTheDrivenSweepMirrored) {
  const fs::path dir = scratch_dir("x2_mirrored", true);
  ASSERT_EQ(run_program("characterise " + kSource + "/tests/data/characterise_small.toml -q --no-fields --out " +
                        (dir / "c").string())
                .code,
            0);
  const ProgramRun d = run_program("dynamics --params " + (dir / "c" / "params.json").string() +
                                   " --frequencies 1 --out " + (dir / "d").string() + " -q");
  ASSERT_EQ(d.code, 0) << d.err;
  EXPECT_TRUE(has(d.err, "beyond the cd's FE sweep (the model extrapolates the diaphragm there) -0.12..0.06 mm")) << d.err;
}
