// A profile from CAD as a user gives it: the flat annulus of examples/annulus.toml drawn in a DXF (its edges on
// layers named by their roles) characterises to the same k and kv as the segments it was drawn from (the same
// edges to round-off, so the same mesh: agreement to 1e-9 relative, far inside the 0.1 %); a broken
// drawing is exit 2 with one line naming the file and the line.
#include <gtest/gtest.h>

#include <filesystem>
#include <cstdio>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "mesh/dxf.hpp"
#include "mesh/rolling_diaphragm.hpp"
#include "tests/support/program.hpp"

namespace fs = std::filesystem;
using diaphragm::testing::run_program;
using diaphragm::testing::slurp;

namespace {

// examples/annulus.toml with its segments replaced by `dxf = "annulus.dxf"`.
std::string with_dxf(const std::string& toml) {
  const auto a = toml.find("segments = [");
  const auto b = toml.find("]\n\n", a);
  return toml.substr(0, a) + "dxf = \"annulus.dxf\"" + toml.substr(b + 1);
}

const char* kAnnulusDxf =
    "0\nSECTION\n2\nENTITIES\n"
    "0\nLINE\n8\nfree\n10\n3\n20\n0\n11\n12\n21\n0\n"
    "0\nLINE\n8\nclamp\n10\n12\n20\n0\n11\n12\n21\n1\n"
    "0\nLINE\n8\nwetted\n10\n3\n20\n1\n11\n12\n21\n1\n"  // drawn the other way: the chain reverses it
    "0\nLINE\n8\nshaft\n10\n3\n20\n1\n11\n3\n21\n0\n"
    "0\nENDSEC\n0\nEOF\n";

}  // namespace

TEST(DxfCli, AProfileFromCadCharacterisesAsItsSegments) {
  if (!fs::exists(DIAPHRAGM_BINARY)) GTEST_SKIP() << "diaphragm not built";
  const fs::path d = diaphragm::testing::scratch_dir("dxf_cli", true);
  const std::string toml = slurp(fs::path(DIAPHRAGM_SOURCE_DIR) / "examples" / "annulus.toml");
  std::ofstream(d / "segments.toml") << toml;
  std::ofstream(d / "dxf.toml") << with_dxf(toml);
  std::ofstream(d / "annulus.dxf") << kAnnulusDxf;
  auto a = run_program("characterise " + (d / "segments.toml").string() + " --out " + (d / "a").string() + " -q --no-fields");
  ASSERT_EQ(a.code, 0) << a.err;
  auto b = run_program("characterise " + (d / "dxf.toml").string() + " --out " + (d / "b").string() + " -q --no-fields");
  ASSERT_EQ(b.code, 0) << b.err;
  const auto ja = nlohmann::json::parse(slurp(d / "a" / "characterisation.json"));
  const auto jb = nlohmann::json::parse(slurp(d / "b" / "characterisation.json"));
  const auto& da = ja.at("diaphragms").at("annulus");
  const auto& db = jb.at("diaphragms").at("annulus");
  for (const char* fit : {"force_fit", "volume_fit"}) {
    const double x = da.at(fit).at("slope").get<double>(), y = db.at(fit).at("slope").get<double>();
    EXPECT_NEAR(y, x, 1e-9 * std::abs(x)) << fit;
  }

  std::ofstream(d / "annulus.dxf") << "0\nSECTION\n2\nENTITIES\n0\nLINE\n8\nfree\n10\n3\n20\nx\n";
  auto c = run_program("characterise " + (d / "dxf.toml").string() + " --out " + (d / "c").string() + " -q");
  EXPECT_EQ(c.code, 2);
  EXPECT_NE(c.err.find("annulus.dxf:"), std::string::npos) << c.err;
  EXPECT_EQ(std::count(c.err.begin(), c.err.end(), '\n'), 1) << c.err;
}

// The example RD (examples/rd.toml, the builder's defaults) drawn in a DXF and given as a custom profile with
// the builder's rigid parts, its stroke and fit window and its wall thickness: k and kv within 0.1 % of the
// parametric RD's (the same edges to 1e-9 mm, tests/mesh/dxf_test.cpp; the mesher sees the same section).
TEST(DxfCli, TheExampleRollingDiaphragmFromCadCharacterisesAsTheBuilder) {
  if (!fs::exists(DIAPHRAGM_BINARY)) GTEST_SKIP() << "diaphragm not built";
  const fs::path d = diaphragm::testing::scratch_dir("dxf_cli_rd", true);
  const diaphragm::mesh::RollingDiaphragm rd;
  std::ofstream(d / "rd.dxf") << diaphragm::mesh::write_dxf(diaphragm::mesh::normalized(rd.profile()));
  auto v = [](const diaphragm::mesh::Vec2& p) {
    char b[96];
    std::snprintf(b, sizeof b, "[%.17g, %.17g]", p.x(), p.y());
    return std::string(b);
  };
  std::ostringstream t;
  t << "[[profile]]\nname = \"rd\"\ndxf = \"rd.dxf\"\n";
  for (const auto& part : rd.rigid_parts()) {
    t << "[[profile.rigid]]\nname = \"" << part.name << "\"\nrole = \"" << diaphragm::mesh::rigid_role_name(part.role)
      << "\"\nmoves_with_shaft = " << (part.moves_with_shaft ? "true" : "false") << "\nsegments = [\n";
    for (std::size_t i = 0; i < part.surface.size(); ++i) {
      const auto& e = part.surface[i];
      t << "  { " << (i == 0 ? "start = " + v(e.start) + ", " : "") << "end = " << v(e.end);
      if (e.is_arc()) {
        char b[48];
        std::snprintf(b, sizeof b, "%.17g", e.radius);
        t << ", radius = " << b;
        if (e.centre) t << ", centre = " << v(*e.centre);
      }
      t << " },\n";
    }
    t << "]\n";
  }
  t << "[profile.mesh]\nsize = 0.3\nmin_elements_through_thickness = 2\nthickness = 0.6\n"
       "[characterise.rd]\nx_min = -1.0\nx_max = 6.0\nstep = 0.5\nfit = [-1.0, 4.0]\n";
  std::ofstream(d / "custom.toml") << t.str();
  auto a = run_program("characterise " + (fs::path(DIAPHRAGM_SOURCE_DIR) / "examples" / "rd.toml").string() + " --out " +
                       (d / "a").string() + " -q --no-fields");
  ASSERT_EQ(a.code, 0) << a.err;
  auto b = run_program("characterise " + (d / "custom.toml").string() + " --out " + (d / "b").string() + " -q --no-fields");
  ASSERT_EQ(b.code, 0) << b.err;
  const auto ja = nlohmann::json::parse(slurp(d / "a" / "characterisation.json")).at("diaphragms").at("rd");
  const auto jb = nlohmann::json::parse(slurp(d / "b" / "characterisation.json")).at("diaphragms").at("rd");
  for (const char* fit : {"force_fit", "volume_fit"}) {
    const double x = ja.at(fit).at("slope").get<double>(), y = jb.at(fit).at("slope").get<double>();
    EXPECT_NEAR(y, x, 1e-3 * std::abs(x)) << fit;
  }
}
