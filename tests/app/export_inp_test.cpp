// `diaphragm export-inp`: the deck holds our mesh (every node, every element, the element type of the
// dialect), the Mooney-Rivlin law with D1 = 2 / K, the supports and one step per station; where CalculiX is
// installed the deck of the flat annulus runs in ccx and its shaft force at the last station (times 180: ccx
// computes a 2-degree wedge) agrees with ours within 2 % at K / mu = 100 (the same mesh and law; the
// difference left is ccx's CAX6 against our mixed P2/P1 element at finite compressibility).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "tests/support/program.hpp"

namespace fs = std::filesystem;
using diaphragm::testing::run_program;
using diaphragm::testing::slurp;

namespace {

const std::string kAnnulus = std::string(DIAPHRAGM_SOURCE_DIR) + "/examples/annulus.toml";

int count(const std::string& s, const std::string& what) {
  int n = 0;
  for (auto p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
  return n;
}

}  // namespace

TEST(ExportInp, TheDeckHoldsTheMeshTheLawAndTheStations) {
  if (!fs::exists(DIAPHRAGM_BINARY)) GTEST_SKIP() << "diaphragm not built";
  const fs::path d = diaphragm::testing::scratch_dir("export_inp", true);
  for (const char* dialect : {"calculix", "abaqus"}) {
    const fs::path out = d / dialect;
    auto r = run_program("export-inp " + kAnnulus + " --out " + out.string() + " --dialect " + dialect +
                         " --set material.bulk_ratio=100");
    ASSERT_EQ(r.code, 0) << r.err;
    const std::string deck = slurp(out / "annulus.inp");
    EXPECT_NE(deck.find(std::string("*ELEMENT, TYPE=") + (dialect == std::string("abaqus") ? "CAX6H" : "CAX6,")),
              std::string::npos);
    // HNBR70 (C10 0.7389, C01 0.1847 MPa from Shore 70): D1 = 2 / K with K = 100 mu = 100 * 2 (C10 + C01).
    const auto law = deck.find("*HYPERELASTIC, MOONEY-RIVLIN\n");
    ASSERT_NE(law, std::string::npos);
    double C10 = 0, C01 = 0, D1 = 0;
    char comma;
    std::istringstream(deck.substr(law + 28)) >> C10 >> comma >> C01 >> comma >> D1;
    EXPECT_NEAR(C10, 0.7389, 1e-4);
    EXPECT_NEAR(C01, 0.1847, 1e-4);
    EXPECT_NEAR(D1, 2 / (100 * 2 * (C10 + C01)), 1e-9);
    EXPECT_EQ(count(deck, "*STEP, NLGEOM"), 4);  // the stations 0.125 .. 0.5 mm
    EXPECT_NE(deck.find("NSHAFT, 2, 2, 0.5\n"), std::string::npos);
    EXPECT_NE(deck.find("NCLAMP, 1, 2\n"), std::string::npos);
    EXPECT_NE(deck.find("** not expressed: contact"), std::string::npos);
    EXPECT_NE(r.err.find("769 elements, 1652 nodes"), std::string::npos) << r.err;
  }
}

TEST(ExportInp, TheAnnulusRunsInCalculixAndAgreesWithinTwoPercent) {
  if (!fs::exists(DIAPHRAGM_BINARY)) GTEST_SKIP() << "diaphragm not built";
  if (std::system("command -v ccx >/dev/null 2>&1") != 0)
    GTEST_SKIP() << "ccx (Debian calculix-ccx) not installed: scripts/install-deps.sh --peer installs it";
  const fs::path d = diaphragm::testing::scratch_dir("export_inp_ccx", true);
  auto r = run_program("export-inp " + kAnnulus + " --out " + (d / "deck").string() + " -q --set material.bulk_ratio=100");
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string cmd = "cd '" + (d / "deck").string() + "' && OMP_NUM_THREADS=1 ccx -i annulus > ccx.log 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << slurp(d / "deck" / "ccx.log");
  // The last "total force (fx,fy,fz) for set NSHAFT" block: fy is the axial force of the 2-degree wedge.
  std::istringstream dat(slurp(d / "deck" / "annulus.dat"));
  double fy = NAN;
  for (std::string line; std::getline(dat, line);)
    if (line.find("total force (fx,fy,fz) for set NSHAFT") != std::string::npos) {
      std::string blank, values;
      std::getline(dat, blank);
      std::getline(dat, values);
      double fx = 0, fz = 0;
      std::istringstream(values) >> fx >> fy >> fz;
    }
  ASSERT_TRUE(std::isfinite(fy)) << "no shaft force in annulus.dat";
  r = run_program("characterise " + kAnnulus + " --out " + (d / "ours").string() +
                  " -q --no-fields --set material.bulk_ratio=100");
  ASSERT_EQ(r.code, 0) << r.err;
  std::istringstream curve(slurp(d / "ours" / "annulus_curve.csv"));
  double ours = NAN;
  for (std::string line; std::getline(curve, line);)
    if (line.rfind("0.500000,", 0) == 0) ours = std::stod(line.substr(9));
  ASSERT_TRUE(std::isfinite(ours));
  EXPECT_NEAR(180 * fy, ours, 0.02 * std::abs(ours)) << "ccx " << 180 * fy << " N, ours " << ours << " N";
}
