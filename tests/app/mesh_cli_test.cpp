// `diaphragm mesh` as a user meets it: the files it writes, byte-identical reruns, size levels, one-line
// errors naming file and key with exit code 2, no temporaries left behind.
#include <gtest/gtest.h>

#include "tests/support/program.hpp"
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

using CommandRun = diaphragm::testing::ProgramRun;
using diaphragm::testing::slurp;
fs::path scratch(const std::string& name) { return diaphragm::testing::scratch_dir(name, true); }
CommandRun run(const std::string& args) { return diaphragm::testing::run_program(args); }

std::string example(const char* name) { return std::string(DIAPHRAGM_SOURCE_DIR) + "/examples/" + name; }

fs::path write_config(const std::string& name, const std::string& text) {
  const fs::path p = scratch("cfg_" + name) / name;
  std::ofstream(p) << text;
  return p;
}

int lines(const std::string& s) { return static_cast<int>(std::count(s.begin(), s.end(), '\n')); }

std::vector<std::string> files(const fs::path& dir) {
  std::vector<std::string> f;
  for (const auto& e : fs::directory_iterator(dir)) f.push_back(e.path().filename().string());
  std::sort(f.begin(), f.end());
  return f;
}

// The data rows of mesh_summary.csv (no "#" provenance lines, no header) as column -> value maps.
std::vector<std::map<std::string, std::string>> summary_rows(const fs::path& csv) {
  std::istringstream in(slurp(csv));
  std::string line;
  std::vector<std::string> header;
  std::vector<std::map<std::string, std::string>> rows;
  auto split = [](const std::string& s) {
    std::vector<std::string> v;
    std::stringstream ss(s);
    std::string c;
    while (std::getline(ss, c, ',')) v.push_back(c);
    return v;
  };
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (header.empty()) {
      header = split(line);
      continue;
    }
    const auto cells = split(line);
    std::map<std::string, std::string> row;
    for (std::size_t i = 0; i < header.size() && i < cells.size(); ++i) row[header[i]] = cells[i];
    rows.push_back(row);
  }
  return rows;
}

}  // namespace

TEST(MeshCli, HelpListsTheCommand) {
  CommandRun r = run("--help");
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("mesh"), std::string::npos);
  CommandRun h = run("mesh --help");
  EXPECT_EQ(h.code, 0);
  EXPECT_NE(h.out.find("--all-levels"), std::string::npos);
}

TEST(MeshCli, WritesMeshesPicturesReportsAndSummary) {
  const fs::path out = scratch("rd");
  CommandRun r = run("mesh " + example("rd.toml") + " --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("mesh rd level 1"), std::string::npos) << "progress on stderr: " << r.err;
  const std::vector<std::string> expected{"mesh_summary.csv", "mesh_summary.txt", "provenance.json", "rd_1.png",
                                          "rd_1.svg",         "rd_1.vtu",         "rd_1_quality.txt"};
  EXPECT_EQ(files(out), expected);  // the first level only, and no temporaries
  EXPECT_NE(slurp(out / "rd_1.vtu").find("tag_clamp"), std::string::npos);
  EXPECT_EQ(slurp(out / "rd_1.png").substr(1, 3), "PNG");
  const std::string csv = slurp(out / "mesh_summary.csv");
  EXPECT_EQ(csv.rfind("geometry,kind,level,scale,element_size_mm,domain_elements,boundary_elements,nodes,"
                      "min_angle_deg,max_angle_deg",
                      0),
            0u)
      << "the header row first: " << csv;
  const std::string prov = slurp(out / "provenance.json");
  EXPECT_NE(prov.find("\"path\": \"" + example("rd.toml") + "\""), std::string::npos) << prov;
  EXPECT_NE(prov.find("\"hash\": \"fnv1a64:"), std::string::npos) << prov;
  const auto rows = summary_rows(out / "mesh_summary.csv");
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].at("geometry"), "rd");
  EXPECT_EQ(rows[0].at("level"), "1");
  EXPECT_GT(std::stoi(rows[0].at("domain_elements")), 100);
  EXPECT_GE(std::stoi(rows[0].at("elements_through_thickness_min")), 2);
  // The table on stdout has the same counts.
  EXPECT_NE(r.out.find(rows[0].at("domain_elements")), std::string::npos) << r.out;
  EXPECT_NE(slurp(out / "mesh_summary.txt").find("rd.wall_thickness = 0.6"), std::string::npos)
      << "resolved configuration echoed";
}

TEST(MeshCli, TwoRunsAreByteIdentical) {
  for (const char* f : {"rd.toml", "cd.toml", "custom_profile.toml"}) {
    const fs::path a = scratch(std::string("det_a_") + f), b = scratch(std::string("det_b_") + f);
    ASSERT_EQ(run("mesh " + example(f) + " -q --out " + a.string()).code, 0) << f;
    ASSERT_EQ(run("mesh " + example(f) + " -q --out " + b.string()).code, 0) << f;
    const auto names = files(a);
    EXPECT_EQ(names, files(b));
    EXPECT_EQ(names.size(), 4u + 3);  // 4 files per geometry, the summaries and the provenance
    for (const auto& n : names) EXPECT_EQ(slurp(a / n), slurp(b / n)) << n;
  }
}

TEST(MeshCli, ARunReplacesTheWholeFolder) {
  // A second run into the same --out leaves no file of the first one beside its own.
  const fs::path out = scratch("replace");
  ASSERT_EQ(run("mesh " + example("custom_profile.toml") + " -q --all-levels --out " + out.string()).code, 0);
  EXPECT_TRUE(fs::exists(out / "annulus_3.vtu"));
  ASSERT_EQ(run("mesh " + example("custom_profile.toml") + " -q --out " + out.string()).code, 0);
  EXPECT_TRUE(fs::exists(out / "annulus_1.vtu"));
  EXPECT_FALSE(fs::exists(out / "annulus_3.vtu"));
  // --set reaches the mesh options, checked like the file.
  ASSERT_EQ(run("mesh " + example("custom_profile.toml") + " -q --set profile[0].mesh.size=0.2 --out " +
                out.string())
                .code,
            0);
  CommandRun bad = run("mesh " + example("custom_profile.toml") + " -q --set profile[0].mesh.size=-1 --out " +
                       out.string());
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("--set profile[0].mesh.size=-1"), std::string::npos) << bad.err;
}

TEST(MeshCli, LevelsGiveStrictlyIncreasingElementCounts) {
  for (const char* f : {"custom_profile.toml", "cd.toml"}) {
    const fs::path out = scratch(std::string("levels_") + f);
    CommandRun r = run("mesh " + example(f) + " --all-levels --quiet --out " + out.string());
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_TRUE(r.err.empty()) << "--quiet: " << r.err;
    const auto rows = summary_rows(out / "mesh_summary.csv");
    ASSERT_EQ(rows.size(), 3u) << f;
    std::printf("  %s:", f);
    for (std::size_t i = 0; i < rows.size(); ++i) {
      std::printf(" level %s %s elements;", rows[i].at("level").c_str(), rows[i].at("domain_elements").c_str());
      if (i == 0) continue;
      EXPECT_GT(std::stoi(rows[i].at("domain_elements")), std::stoi(rows[i - 1].at("domain_elements")));
      EXPECT_GT(std::stoi(rows[i].at("boundary_elements")), std::stoi(rows[i - 1].at("boundary_elements")));
      EXPECT_GT(std::stoi(rows[i].at("nodes")), std::stoi(rows[i - 1].at("nodes")));
      EXPECT_LT(std::stod(rows[i].at("element_size_mm")), std::stod(rows[i - 1].at("element_size_mm")));
    }
    std::printf("\n");
    for (const auto& name : files(out)) EXPECT_EQ(name.find(".tmp"), std::string::npos) << name;
  }
}

TEST(MeshCli, OneNamedLevel) {
  const fs::path out = scratch("one_level");
  const fs::path cfg = write_config("named.toml",
                                    "[[profile]]\nname = \"ring\"\nsegments = [\n"
                                    "  { start = [2, 0], end = [6, 0], tags = [\"shaft\"] },\n"
                                    "  { end = [6, 1], tags = [\"clamp\"] },\n"
                                    "  { end = [2, 1], tags = [\"wetted\"] },\n"
                                    "  { end = [2, 0], tags = [\"free\"] },\n]\n"
                                    "[mesh]\nsize = 0.5\nlevels = [1.0, 0.5]\nlevel_names = [\"coarse\", \"fine\"]\n");
  CommandRun r = run("mesh " + cfg.string() + " --level fine -q --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(out / "ring_fine.vtu"));
  EXPECT_FALSE(fs::exists(out / "ring_coarse.vtu"));
  CommandRun bad = run("mesh " + cfg.string() + " --level medium -q --out " + out.string());
  EXPECT_EQ(bad.code, 2);
  EXPECT_EQ(lines(bad.err), 1) << bad.err;
  EXPECT_NE(bad.err.find("--level medium: geometry 'ring' has no such level (its levels: coarse, fine)"),
            std::string::npos)
      << bad.err;
}

TEST(MeshCli, BadInputIsOneLineNamingFileLineAndKey) {
  struct Case {
    std::string text, where, what;
  };
  const std::vector<Case> cases{
      {"[rd]\nwall_thickness = -0.6\n", ":2: key 'rd.wall_thickness'", "must be > 0"},
      {"[cd]\ncorrugations = 4\ncorrugation_depth = 1.5\n", ":3: key 'cd.corrugation_depth'", "do not fit"},
      {"[rd]\n[rd.mesh]\nsise = 0.1\n", ":3: key 'rd.mesh.sise'", "unknown key"},
      {"[[profile]]\nname = \"p\"\nsegments = [\n  { start = [2, 0], end = [6, 0], tags = [\"shaft\"] },\n"
       "  { end = [6, 1], radius = 0.5, centre = [6.2, 0.5], tags = [\"clamp\"] },\n"
       "  { end = [2, 1], tags = [\"wetted\"] },\n  { end = [2, 0], tags = [\"fre\"] },\n]\n",
       ":7: key 'profile[0].segments[3].tags'", "'fre' is not a boundary role"},
      {"[mesh]\nsize = 0.0001\nmin_elements_through_thickness = 0\n[rd]\n", ":2: key 'mesh.size'", "triangles"},
      {"[rd]\n[dynamics]\nx = 1\n", ":2: key 'dynamics'", "unknown table or key"},
      {"[mesh]\n", "", "no geometry"},
  };
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const fs::path cfg = write_config("bad" + std::to_string(i) + ".toml", cases[i].text);
    const fs::path out = scratch("bad_out" + std::to_string(i));
    CommandRun r = run("mesh " + cfg.string() + " --out " + out.string());
    EXPECT_EQ(r.code, 2) << cases[i].text << r.err;
    EXPECT_EQ(lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find("diaphragm: error: " + cfg.string() + cases[i].where), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(cases[i].what), std::string::npos) << r.err;
    EXPECT_TRUE(files(out).empty()) << "nothing written on bad input: " << cfg;
  }
}

TEST(MeshCli, BadArgumentsExitTwo) {
  const std::string cfg = example("rd.toml");
  EXPECT_EQ(run("mesh " + cfg).code, 2);  // --out is required
  EXPECT_EQ(run("mesh /nonexistent.toml --out " + scratch("x").string()).code, 2);
  EXPECT_EQ(run("mesh " + cfg + " --level 1 --all-levels --out " + scratch("y").string()).code, 2);
}

TEST(MeshCli, MaterialAndSolverTablesAreCheckedNotRejected) {
  // A file for `diaphragm characterise` also carries [material] and [solver]: mesh accepts and checks them.
  const fs::path ok = write_config("with_material.toml",
                                   "[material]\nlibrary = \"HNBR70\"\n[solver]\nelement = \"p2p1\"\n"
                                   "[[profile]]\nname = \"r\"\nsegments = [\n"
                                   "  { start = [2, 0], end = [6, 0], tags = [\"shaft\"] },\n"
                                   "  { end = [6, 1], tags = [\"clamp\"] },\n  { end = [2, 1], tags = [\"wetted\"] },\n"
                                   "  { end = [2, 0], tags = [\"free\"] },\n]\n[mesh]\nsize = 0.5\n");
  EXPECT_EQ(run("mesh " + ok.string() + " -q --out " + scratch("mat").string()).code, 0);
  const fs::path bad = write_config("bad_material.toml", "[material]\nlibrary = \"NBR99\"\n[rd]\n");
  CommandRun r = run("mesh " + bad.string() + " -q --out " + scratch("mat_bad").string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("material.library"), std::string::npos) << r.err;
}
