// The configuration reference is generated: docs/configuration.md's list of keys is `diaphragm config-keys
// --markdown examples tests/data`, and the command lists what the readers declare as they read.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

namespace {

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// stdout of a command run from the repository's root, and its exit code.
std::string run(const std::string& args, int& code) {
  const std::string cmd = std::string("cd '") + DIAPHRAGM_SOURCE_DIR + "' && '" + DIAPHRAGM_BINARY + "' " + args +
                          " 2>/dev/null";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  char buf[4096];
  for (std::size_t n; p && (n = fread(buf, 1, sizeof buf, p)) > 0;) out.append(buf, n);
  code = p ? pclose(p) : -1;
  return out;
}

}  // namespace

TEST(ConfigKeys, TheReferenceIsTheGeneratedList) {
  int code = 0;
  const std::string generated = run("config-keys --markdown examples tests/data", code);
  ASSERT_EQ(code, 0);
  const std::string doc = slurp(std::string(DIAPHRAGM_SOURCE_DIR) + "/docs/configuration.md");
  const std::string begin = "<!-- config-keys: begin -->\n", end = "<!-- config-keys: end -->";
  const auto b = doc.find(begin), e = doc.find(end);
  ASSERT_NE(b, std::string::npos);
  ASSERT_NE(e, std::string::npos);
  const std::string listed = doc.substr(b + begin.size(), e - b - begin.size());
  EXPECT_EQ(listed, generated) << "docs/configuration.md's key list is stale: regenerate it with `diaphragm "
                                  "config-keys --markdown examples tests/data` from the repository's root";
}

TEST(ConfigKeys, ListsWhatTheReadersDeclareWithDefaultsAndRanges) {
  int code = 0;
  const std::string out = run("config-keys examples/hfam.toml", code);
  ASSERT_EQ(code, 0);
  // A key of each reader a characterisation file calls for, with its default and accepted values.
  EXPECT_NE(out.find("rd.wall_thickness  number  0.6  crown, walls and convolution, mm"), std::string::npos) << out;
  EXPECT_NE(out.find("characterise.rd.step  number  0.5  (> 0)  spacing of the stations (mm)"), std::string::npos);
  EXPECT_NE(out.find("material.volumetric  string  \"quadratic\"  (quadratic | simo_taylor | incompressible)"),
            std::string::npos);
  EXPECT_NE(out.find("amplifier.map.far_levels  numbers  [1, 1.5, 2]  (> 0)"), std::string::npos);
  // The built-in material library is data: its entries are no keys of the file.
  EXPECT_EQ(out.find("HNBR70."), std::string::npos);
  // A study's keys belong to a study file: not read from a characterisation file.
  EXPECT_EQ(out.find("study."), std::string::npos);
}

TEST(ConfigKeys, ABadFileIsAnErrorNamingIt) {
  int code = 0;
  (void)run("config-keys tests/data/no_such_file.toml", code);
  EXPECT_NE(code, 0);
}
