// `diaphragm grid-study`: the study's files (Table 2 columns, the GCI, the recommendation), jobs whose
// results do not depend on how many ran at once or where, and clear errors for studies that cannot be run.
#include <gtest/gtest.h>

#include "tests/support/program.hpp"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace fs = std::filesystem;
using diaphragm::testing::files_under;
using diaphragm::testing::ProgramRun;
using diaphragm::testing::run_program;
using diaphragm::testing::scratch_dir;
using diaphragm::testing::slurp;

namespace {

// A flat annulus on a hub (fast), pushed by the shaft: three mesh sizes.
const std::string kStudy = R"(
[[profile]]
name = "ring"
segments = [
  { start = [2.0, 0.0], end = [8.0, 0.0], tags = ["free"] },
  { end = [8.0, 1.0], tags = ["clamp"] },
  { end = [2.0, 1.0], tags = ["wetted"] },
  { end = [2.0, 0.0], tags = ["shaft"] },
]
[profile.mesh]
size = 0.5
min_elements_through_thickness = 0
[characterise.ring]
x_min = 0.0
x_max = 0.3
step = 0.3
[grid_study]
diaphragm = "ring"
load = "force"
value = 0.5
quantities = ["displacement", "volume"]
sizes = [0.5, 0.35, 0.25]
)";

fs::path write(const fs::path& dir, const std::string& name, const std::string& text) {
  std::ofstream(dir / name) << text;
  return dir / name;
}

bool has(const std::string& s, const std::string& p) { return s.find(p) != std::string::npos; }

ProgramRun bad(const std::string& toml) {
  const fs::path d = scratch_dir("grid_bad", true);
  return run_program("grid-study " + write(d, "g.toml", toml).string() + " --out " + (d / "out").string() + " -q");
}

}  // namespace

TEST(GridStudyCli, WritesTheTableTheGciAndTheRecommendation) {
  const fs::path d = scratch_dir("grid", true);
  const fs::path cfg = write(d, "g.toml", kStudy);
  const ProgramRun r = run_program("grid-study " + cfg.string() + " --out " + (d / "a").string() + " --jobs 2");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(has(r.err, "level 3 (triangle")) << "progress per level: " << r.err;
  const std::string csv = slurp(d / "a" / "grid_study.csv");
  EXPECT_EQ(csv.rfind("family,level,number,domain_elements,boundary_elements,h_mm,unknowns,displacement_mm,volume_mm3,"
                      "displacement_deviation_percent,volume_deviation_percent,newton_iterations,wall_s,",
                      0),
            0u)
      << csv;
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 4);
  const std::string gci = slurp(d / "a" / "gci.json");
  for (const char* k : {"\"studies\"", "\"quantity\": \"displacement\"", "\"family\": \"triangle\"", "\"levels\"",
                        "\"h_mm\"", "\"value\"", "\"elements\"", "\"apparent_order\"", "\"extrapolated\"",
                        "\"gci_fine_percent\"", "\"recommended_level\"", "\"warnings\""})
    EXPECT_TRUE(has(gci, k)) << k << "\n" << gci;
  for (const char* f : {"report.md", "grid_study.png", "grid_study.svg", "provenance.json", "jobs/triangle_1/triangle_1.json"})
    EXPECT_TRUE(fs::exists(d / "a" / f)) << f;

  // The same study one job at a time, and as a job array run elsewhere and collected: the same results.
  ASSERT_EQ(run_program("grid-study " + cfg.string() + " --out " + (d / "b").string() + " --jobs 1 -q").code, 0);
  for (const char* id : {"triangle_1", "triangle_2", "triangle_3"})
    ASSERT_EQ(run_program("grid-study " + cfg.string() + " --job " + id + " --out " + (d / "array" / id).string() + " -q").code,
              0);
  ASSERT_EQ(run_program("grid-study " + cfg.string() + " --from-jobs " + (d / "array").string() + " --out " +
                        (d / "c").string() + " -q")
                .code,
            0);
  EXPECT_EQ(slurp(d / "a" / "gci.json"), slurp(d / "b" / "gci.json"));
  EXPECT_EQ(slurp(d / "a" / "gci.json"), slurp(d / "c" / "gci.json"));
  for (const char* id : {"triangle_1", "triangle_2", "triangle_3"}) {
    const std::string file = std::string("jobs/") + id + "/" + id + ".json";
    EXPECT_EQ(slurp(d / "a" / file), slurp(d / "b" / file)) << id << ": --jobs 2 and --jobs 1 differ";
    EXPECT_EQ(slurp(d / "a" / file), slurp(d / "array" / id / (std::string(id) + ".json"))) << id;
  }
}

TEST(GridStudyCli, StudiesThatCannotBeRunAreNamed) {
  auto with = [](const std::string& from, const std::string& to) {
    std::string s = kStudy;
    s.replace(s.find(from), from.size(), to);
    return s;
  };
  const ProgramRun two = bad(with("sizes = [0.5, 0.35, 0.25]", "sizes = [0.5, 0.35]"));
  EXPECT_EQ(two.code, 2);
  EXPECT_TRUE(has(two.err, "grid_study.sizes': give at least three levels")) << two.err;
  const ProgramRun up = bad(with("sizes = [0.5, 0.35, 0.25]", "sizes = [0.5, 0.25, 0.35]"));
  EXPECT_EQ(up.code, 2);
  EXPECT_TRUE(has(up.err, "must decrease from coarse to fine")) << up.err;
  const ProgramRun q = bad(with("quantities = [\"displacement\", \"volume\"]", "quantities = [\"k\"]"));
  EXPECT_EQ(q.code, 2);
  EXPECT_TRUE(has(q.err, "the force load case does not produce 'k'")) << q.err;
  const ProgramRun f = bad(with("quantities = [", "families = [\"hexahedron\"]\nquantities = ["));
  EXPECT_EQ(f.code, 2);
  EXPECT_TRUE(has(f.err, "'hexahedron' is not an element family")) << f.err;
  const ProgramRun n = bad(with("diaphragm = \"ring\"", "diaphragm = \"rung\""));
  EXPECT_EQ(n.code, 2);
  EXPECT_TRUE(has(n.err, "no diaphragm named 'rung'")) << n.err;
  // A ring with a half-round bead on top is no strip (its sides have one and three pieces): the quadrilateral
  // family is refused up front, naming the study's key and the profile.
  std::string beaded = with("  { end = [2.0, 1.0], tags = [\"wetted\"] },",
                            "  { end = [6.0, 1.0], tags = [\"wetted\"] },\n"
                            "  { end = [4.0, 1.0], radius = 1.0, tags = [\"wetted\"] },\n"
                            "  { end = [2.0, 1.0], tags = [\"wetted\"] },");
  beaded.replace(beaded.find("quantities = ["), 14, "families = [\"triangle\", \"quadrilateral\"]\nquantities = [");
  const ProgramRun strip = bad(beaded);
  EXPECT_EQ(strip.code, 2);
  EXPECT_TRUE(has(strip.err, "key 'grid_study.families': quadrilateral: profile 'ring': the section is not a strip"))
      << strip.err;
  for (const auto* r : {&two, &up, &q, &f, &n, &strip})
    EXPECT_EQ(std::count(r->err.begin(), r->err.end(), '\n'), 1) << r->err;
}

TEST(GridStudyCli, AForceBeyondTheCreaseSaysWhereTheDiaphragmStopped) {
  // The example RD carries at most ~6.2 N (its force peaks near 4.5 mm), and its concave face creases near
  // 4.4 mm: 8.7 N, the paper's, lies beyond both. Force control rolls it into the crease, where the branch
  // stops; the job fails saying the load was not reached, why, and the largest force reached, with either
  // stepping (the stable path cannot go on past a crease either).
  const fs::path d = scratch_dir("grid_limit", true);
  const std::string cfg =
      "[rd]\n[mesh]\nsize = 0.3\nmin_elements_through_thickness = 2\n[grid_study]\ndiaphragm = \"rd\"\n"
      "load = \"force\"\nvalue = 8.7\nscales = [1.6, 1.3, 1.0]\n";
  for (const char* stepping : {"[solver.stepping]\non_stall = \"stop\"\n", ""}) {
    const ProgramRun r = run_program("grid-study " + write(d, "g.toml", cfg + stepping).string() + " --out " +
                                     (d / "out").string() + " -q --jobs 2");
    EXPECT_EQ(r.code, 1) << r.err;
    EXPECT_TRUE(has(r.err, "did not reach 8.7 N")) << r.err;
    EXPECT_TRUE(has(r.err, "creases on the way")) << r.err;
    EXPECT_TRUE(has(r.err, "largest force reached")) << r.err;
  }
}

TEST(GridStudyCli, AForceBeyondAFoldIsReachedPastASnapAndSaysSo) {
  // The snapping cap (tests/data/snapping_cap.toml) carries at most 0.031 N before its fold; at 0.05 N plain
  // stepping stalls there, and the stalled job is run again on the stable path, which snaps to the far
  // branch: the study completes and warns, for each level where that happened, that its value lies past a
  // snap (plain stepping jumps across the fold on the coarser meshes here).
  const fs::path d = scratch_dir("grid_snap", true);
  std::string cfg = slurp(fs::path(DIAPHRAGM_SOURCE_DIR) / "tests" / "data" / "snapping_cap.toml");
  cfg += "[grid_study]\ndiaphragm = \"cap\"\nload = \"force\"\nvalue = -0.05\nscales = [1.3, 1.15, 1.0]\n";
  const ProgramRun s =
      run_program("grid-study " + write(d, "g.toml", cfg).string() + " --out " + (d / "snap").string() + " -q --jobs 2");
  ASSERT_EQ(s.code, 0) << s.err;
  const std::string report = slurp(d / "snap" / "report.md");
  EXPECT_TRUE(has(report, "reached past 1 snap-through")) << report;
  EXPECT_TRUE(has(report, "snap-through")) << report;
  EXPECT_TRUE(has(report, "on the stable path after plain stepping stalled")) << report;
  EXPECT_TRUE(has(report, "post-snap branch")) << report;
}

TEST(GridStudyCli, BothElementFamiliesRunAndAreReportedApart) {
  // The ring as triangles (P2/P1) and as a mapped mesh of quadrilaterals (Q2/Q1): a row per level and family,
  // a GCI study per family, and the finest displacements of the two within 1% (the same physics, two
  // discretisations well inside the study's 2% deviation criterion).
  const fs::path d = scratch_dir("grid_families", true);
  std::string s = kStudy;
  s.replace(s.find("quantities = ["), 14, "families = [\"triangle\", \"quadrilateral\"]\nquantities = [");
  const ProgramRun r =
      run_program("grid-study " + write(d, "g.toml", s).string() + " --out " + (d / "a").string() + " --jobs 2");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(has(r.err, "(quadrilateral")) << r.err;
  const std::string csv = slurp(d / "a" / "grid_study.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 7) << csv;
  const std::string gci = slurp(d / "a" / "gci.json");
  EXPECT_TRUE(has(gci, "\"family\": \"triangle\"")) << gci;
  EXPECT_TRUE(has(gci, "\"family\": \"quadrilateral\"")) << gci;
  EXPECT_TRUE(fs::exists(d / "a" / "jobs/quadrilateral_3/quadrilateral_3.json"));
  EXPECT_TRUE(has(slurp(d / "a" / "report.md"), "quadrilateral"));
  // The finest level's displacement of each family (column 8 of its row).
  auto finest = [&](const std::string& family) {
    std::istringstream in(csv);
    std::string line, value;
    double x = 0;
    while (std::getline(in, line))
      if (line.rfind(family + ",3,", 0) == 0) {
        std::istringstream row(line);
        for (int c = 0; c < 8; ++c) std::getline(row, value, ',');
        x = std::stod(value);
      }
    return x;
  };
  const double tri = finest("triangle"), quad = finest("quadrilateral");
  EXPECT_GT(tri, 0);
  EXPECT_NEAR(quad / tri, 1.0, 0.01) << "triangles " << tri << " mm, quadrilaterals " << quad << " mm";
}

// The recommendation is per quantity: the RD's displacement settles at the first level even though the
// stress maximum at its singular corner never does; the family's overall recommendation names the quantity
// that decides it.
TEST(GridStudyCli, TheRollingDiaphragmRecommendsALevelForItsDisplacement) {
  const fs::path out = scratch_dir("grid_per_quantity", true) / "out";
  const ProgramRun r = run_program("grid-study " + std::string(DIAPHRAGM_SOURCE_DIR) + "/examples/grid_rd.toml --out " +
                                   out.string() + " --quiet --jobs 2 --set 'grid_study.families=[\"triangle\"]' " +
                                   "--set 'grid_study.scales=[1.0, 0.7, 0.45]'");
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string rep = slurp(out / "report.md");
  EXPECT_TRUE(has(rep, "| displacement | triangle |")) << rep;
  const auto row = rep.find("| displacement | triangle |");
  const std::string line = rep.substr(row, rep.find('\n', row) - row);
  EXPECT_TRUE(line.size() > 4 && line.substr(line.size() - 4) != "none" && line.find("none |") == std::string::npos)
      << line;
  EXPECT_TRUE(has(rep, "**Recommended for every quantity (triangle): ")) << rep;
  EXPECT_TRUE(has(rep, "decided by max_von_mises")) << rep;
  EXPECT_TRUE(has(slurp(out / "gci.json"), "\"decided_by\"")) << slurp(out / "gci.json");
}
