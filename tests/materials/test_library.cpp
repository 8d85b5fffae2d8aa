// Tests of the built-in rubber library and of reading rubbers from configuration tables.
#include "materials/library.hpp"

#include "check.hpp"

#include <fstream>
#include <sstream>

namespace diaphragm::materials {
namespace {

using test::expect_input_error;

TEST(MaterialLibrary, HNBR70) {
  const RubberSpec r = builtin_rubber("HNBR70");
  EXPECT_EQ(r.name, "HNBR70");
  EXPECT_NEAR(r.C10, 0.7389, 5e-5);  // Yang et al. 2025, Table 1 (see test_rubber.cpp)
  EXPECT_NEAR(r.C01, 0.1847, 5e-5);
  EXPECT_EQ(*r.shore_A, 70);
  EXPECT_EQ(*r.kr, 0.25);
  EXPECT_EQ(r.density, 1.3);
  EXPECT_EQ(r.strength.tensile_strength, 18.2);
  EXPECT_EQ(r.strength.safety_factor, 3);
  EXPECT_NEAR(r.strength.allowable(), 6.07, 5e-3);
  EXPECT_EQ(r.bulk_ratio, 1000);
  EXPECT_EQ(r.volumetric, "quadratic");
  EXPECT_NE(r.source.find("Yang"), std::string::npos);
}

TEST(MaterialLibrary, EveryEntryIsValid) {
  const auto names = builtin_rubber_names();
  ASSERT_FALSE(names.empty());
  EXPECT_EQ(names.front(), "HNBR70");
  for (const auto& n : names) {
    const RubberSpec r = builtin_rubber(n);
    EXPECT_EQ(r.name, n);
    EXPECT_NO_THROW((void)r.make()) << n;
  }
}

TEST(MaterialLibrary, UnknownMaterialListsTheKnownOnes) {
  const std::string problem = expect_input_error([] { builtin_rubber("EPDM99"); }, "material");
  EXPECT_NE(problem.find("unknown material 'EPDM99'"), std::string::npos) << problem;
  EXPECT_NE(problem.find("known: HNBR70"), std::string::npos) << problem;
}

TEST(MaterialLibrary, EmbeddedTextIsTheSourceFile) {
  // The build embeds materials/library.toml; CMake re-reads it when it changes.
  std::ifstream in(DIAPHRAGM_SOURCE_DIR "/materials/library.toml", std::ios::binary);
  ASSERT_TRUE(in);
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_EQ(builtin_library_toml(), ss.str());
}

// ---- rubber_from_config ----
RubberSpec read(const std::string& toml) {
  ConfigTable root = ConfigTable::parse_string(toml, "test.toml");
  ConfigTable t = root.require_subtable("material");
  return rubber_from_config(t);
}

// Expects a ConfigError mentioning every piece; returns its text.
std::string config_error(const std::string& toml, std::initializer_list<std::string> pieces) {
  try {
    read(toml);
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    for (const auto& p : pieces) EXPECT_NE(what.find(p), std::string::npos) << "'" << p << "' not in: " << what;
    return what;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected ConfigError, got: " << e.what();
    return {};
  }
  ADD_FAILURE() << "expected ConfigError for:\n" << toml;
  return {};
}

TEST(RubberConfig, FromShore) {
  const RubberSpec r = read("[material]\nshore_A = 70\nkr = 0.25\ntensile_strength = 18.2\nsafety_factor = 3\n");
  EXPECT_NEAR(r.C10, 0.7389, 5e-5);
  EXPECT_NEAR(r.C01, 0.1847, 5e-5);
  EXPECT_EQ(r.name, "material");  // no name key: the table's path
  EXPECT_DOUBLE_EQ(r.strength.allowable(), 18.2 / 3);
}

TEST(RubberConfig, FromConstants) {
  const RubberSpec r = read(
      "[material]\nname = \"soft\"\nC10 = 0.3\nC01 = 0.05\nbulk_ratio = 200\nvolumetric = \"simo_taylor\"\n"
      "density = 1.1\n");
  EXPECT_EQ(r.name, "soft");
  EXPECT_EQ(r.C10, 0.3);
  EXPECT_EQ(r.C01, 0.05);
  EXPECT_EQ(r.bulk_ratio, 200);
  EXPECT_EQ(r.volumetric, "simo_taylor");
  EXPECT_EQ(r.density, 1.1);
  EXPECT_FALSE(r.shore_A.has_value());
  EXPECT_FALSE(r.strength.known());
  // C01 defaults to 0 (neo-Hookean).
  EXPECT_EQ(read("[material]\nC10 = 0.3\n").C01, 0.0);
}

TEST(RubberConfig, FromLibraryWithOverrides) {
  const RubberSpec r = read("[material]\nlibrary = \"HNBR70\"\nvolumetric = \"incompressible\"\nsafety_factor = 2\n");
  EXPECT_EQ(r.name, "HNBR70");
  EXPECT_NEAR(r.C10, 0.7389, 5e-5);
  EXPECT_EQ(r.volumetric, "incompressible");
  EXPECT_EQ(r.strength.safety_factor, 2);
  EXPECT_EQ(r.strength.tensile_strength, 18.2);  // kept from the library
}

TEST(RubberConfig, Errors) {
  // Either group, not both: the error names the first key of the second group, with its line.
  config_error("[material]\nshore_A = 70\nkr = 0.25\nC10 = 0.7\n", {"test.toml:4", "'material.C10'", "not both"});
  config_error("[material]\nkr = 0.25\nC01 = 0.1\n", {"'material.C01'", "not both"});
  config_error("[material]\nlibrary = \"HNBR70\"\nC10 = 0.7\n", {"'material.C10'", "not both"});
  config_error("[material]\ndensity = 1.3\n", {"'material.shore_A'", "missing"});
  config_error("[material]\nshore_A = 70\n", {"'material.kr'", "missing"});
  config_error("[material]\nkr = 0.25\n", {"'material.shore_A'", "missing"});
  config_error("[material]\nlibrary = \"EPDM99\"\n", {"'material.library'", "HNBR70"});
  // Values: the physics checks, pointed at the key's line.
  config_error("[material]\nshore_A = 70\nkr = -0.25\n", {"test.toml:3", "'material.kr'"});
  config_error("[material]\nshore_A = 100\nkr = 0.25\n", {"test.toml:2", "'material.shore_A'", "(0, 100)"});
  config_error("[material]\nC10 = -0.1\nC01 = 0.5\n", {"'material.C10'", "negative"});
  config_error("[material]\nC10 = 0\nC01 = 0\n", {"'material.C10'", "C10 + C01"});
  config_error("[material]\nC10 = 0.5\nbulk_ratio = 0\n", {"test.toml:3", "'material.bulk_ratio'"});
  config_error("[material]\nC10 = 0.5\nsafety_factor = 0.5\n", {"'material.safety_factor'"});
  config_error("[material]\nC10 = 0.5\ntensile_strength = 0\n", {"'material.tensile_strength'", "> 0"});
  config_error("[material]\nC10 = 0.5\nvolumetric = \"ogden\"\n", {"'material.volumetric'", "'ogden'"});
  config_error("[material]\nC10 = \"0.5\"\n", {"'material.C10'", "must be a number"});
  config_error("[material]\nC10 = 0.5\nc01 = 0.1\n", {"'material.c01'", "unknown key"});  // typo
}

// ---- temperature ----

// A Shore A table against temperature: exact at its rows, linear between them (the constants then follow
// Eqs. 16-20 from the interpolated hardness); outside the table, a temperature without a table, or a table
// row count that does not match are errors naming the key.
TEST(Library, TemperatureTableInterpolatesShoreHardness) {
  const std::string table = "kr = 0.25\n[material.temperature]\ntemperature_C = [20, 60, 100]\nshore_A = [70, 66, 60]\n";
  const RubberSpec at20 = read("[material]\ntemperature_C = 20\n" + table);
  const RubberSpec ref = rubber_from_shore("", 70, 0.25);
  EXPECT_DOUBLE_EQ(at20.C10, ref.C10);
  EXPECT_DOUBLE_EQ(at20.C01, ref.C01);
  const RubberSpec at80 = read("[material]\ntemperature_C = 80\n" + table);
  EXPECT_DOUBLE_EQ(at80.C10, rubber_from_shore("", 63, 0.25).C10);
  EXPECT_LT(at80.C10, at20.C10);  // warmer rubber is softer
  const RubberSpec c = read(
      "[material]\ntemperature_C = 40\n[material.temperature]\ntemperature_C = [20, 60]\nC10 = [0.8, 0.6]\nC01 = [0.2, 0.1]\n");
  EXPECT_NEAR(c.C10, 0.7, 1e-12);
  EXPECT_NEAR(c.C01, 0.15, 1e-12);
  auto expect_error = [](const std::string& toml, const std::string& key) {
    try {
      read(toml);
      ADD_FAILURE() << "no error: " << toml;
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  };
  expect_error("[material]\ntemperature_C = 120\n" + table, "temperature_C");
  expect_error("[material]\nshore_A = 70\nkr = 0.25\ntemperature_C = 40\n", "material.temperature");
  expect_error("[material]\ntemperature_C = 40\nkr = 0.25\n[material.temperature]\ntemperature_C = [20, 60]\nshore_A = [70]\n",
               "shore_A");
  expect_error("[material]\ntemperature_C = 40\nkr = 0.25\n[material.temperature]\ntemperature_C = [60, 20]\nshore_A = [70, 66]\n",
               "increase");
}

}  // namespace
}  // namespace diaphragm::materials
