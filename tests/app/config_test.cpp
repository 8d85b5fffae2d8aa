// ConfigTable additions for geometry input: pairs of numbers, arrays of inline tables, and rethrow pointing
// at the deepest part of a physics key present in the file. The older behaviour is pinned here too.
#include "common/config.hpp"

#include <gtest/gtest.h>

#include <string>

using namespace diaphragm;

namespace {

// The ConfigError message of f(), or "" (with a failure) when nothing is thrown.
template <class F>
std::string config_error(F f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected a ConfigError";
  return {};
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

}  // namespace

TEST(ConfigPair, ReadsTwoNumbers) {
  ConfigTable t = ConfigTable::parse_string("a = [1, 2.5]\nb = [-3.0, 4]\n", "p.toml");
  const auto a = t.optional_pair("a", "[r, z], mm");
  ASSERT_TRUE(a);
  EXPECT_EQ((*a)[0], 1.0);
  EXPECT_EQ((*a)[1], 2.5);
  EXPECT_EQ(t.require_pair("b", "[r, z], mm")[0], -3.0);
  EXPECT_FALSE(t.optional_pair("c", "[r, z], mm"));
  EXPECT_EQ(t.resolved()->values.at("a"), "[1, 2.5]");
  EXPECT_NO_THROW(t.finish());
}

TEST(ConfigPair, ErrorsNameFileLineAndKey) {
  ConfigTable t = ConfigTable::parse_string("[s]\nx = 1\na = [1, 2, 3]\nb = [1, \"z\"]\nc = [-1, 0]\n", "p.toml");
  ConfigTable s = t.require_subtable("s");
  std::string e = config_error([&] { s.optional_pair("a", "[r, z], mm"); });
  EXPECT_TRUE(contains(e, "p.toml:3: key 's.a': must be an array of two numbers")) << e;
  e = config_error([&] { s.optional_pair("x", "[r, z], mm"); });
  EXPECT_TRUE(contains(e, "p.toml:2: key 's.x'")) << e;
  e = config_error([&] { s.optional_pair("b", "[r, z], mm"); });
  EXPECT_TRUE(contains(e, "p.toml:4: key 's.b': element 1 must be a number, got a string")) << e;
  e = config_error([&] { s.optional_pair("c", "[r, z], mm", Range::non_negative()); });
  EXPECT_TRUE(contains(e, "p.toml:5: key 's.c': element 0 must be >= 0, got -1")) << e;
  e = config_error([&] { s.require_pair("d", "[r, z], mm"); });
  EXPECT_TRUE(contains(e, "key 's.d': missing ([r, z], mm)")) << e;
}

TEST(ConfigArrayOfTables, InlineTablesAndDoubleBracketTablesAlike) {
  const std::string inline_form =
      "[p]\n"
      "segs = [\n"
      "  { r = 1.0 },\n"
      "  { r = 2.0, typo = 1 },\n"
      "]\n";
  const std::string table_form =
      "[[p.segs]]\n"
      "r = 1.0\n"
      "[[p.segs]]\n"
      "r = 2.0\n"
      "typo = 1\n";
  for (const auto& [text, line] : {std::pair{inline_form, 4}, std::pair{table_form, 5}}) {
    ConfigTable root = ConfigTable::parse_string(text, "a.toml");
    ConfigTable p = root.require_subtable("p");
    std::vector<ConfigTable> segs = p.array_of_tables("segs");
    ASSERT_EQ(segs.size(), 2u);
    EXPECT_EQ(segs[1].path(), "p.segs[1]");
    EXPECT_EQ(segs[0].get_number("r", 0, "r"), 1.0);
    EXPECT_EQ(segs[1].get_number("r", 0, "r"), 2.0);
    EXPECT_NO_THROW(segs[0].finish());
    const std::string e = config_error([&] { segs[1].finish(); });
    EXPECT_TRUE(contains(e, "a.toml:" + std::to_string(line) + ": key 'p.segs[1].typo': unknown key")) << e;
  }
}

TEST(ConfigRethrow, PointsAtTheDeepestPartOfTheKey) {
  const std::string text =
      "[p]\n"             // 1
      "name = \"x\"\n"    // 2
      "edges = [\n"       // 3
      "  { r = 1.0 },\n"  // 4
      "  { r = 2.0 },\n"  // 5
      "]\n"               // 6
      "[[p.segments]]\n"  // 7
      "r = 1.0\n"         // 8
      "[[p.segments]]\n"  // 9
      "r = 2.0\n"         // 10
      "radius = 3.0\n";   // 11
  ConfigTable root = ConfigTable::parse_string(text, "r.toml");
  ConfigTable p = root.require_subtable("p");
  auto message = [&](const std::string& key) { return config_error([&] { p.rethrow(InputError(key, "bad")); }); };
  EXPECT_EQ(message("segments[1].radius"), "r.toml:11: key 'p.segments[1].radius': bad");
  EXPECT_EQ(message("segments[1].tags"), "r.toml:9: key 'p.segments[1].tags': bad");  // absent: its table
  EXPECT_EQ(message("segments[0]"), "r.toml:7: key 'p.segments[0]': bad");
  EXPECT_EQ(message("edges[1].r"), "r.toml:5: key 'p.edges[1].r': bad");  // inline tables: their own lines
  EXPECT_EQ(message("edges[1].radius"), "r.toml:5: key 'p.edges[1].radius': bad");
  EXPECT_EQ(message("edges[9].radius"), "r.toml:3: key 'p.edges[9].radius': bad");  // no such element
  EXPECT_EQ(message("edges"), "r.toml:3: key 'p.edges': bad");
  EXPECT_EQ(message("name"), "r.toml:2: key 'p.name': bad");            // plain keys as before
  EXPECT_EQ(message("thickness"), "r.toml:1: key 'p.thickness': bad");  // absent: the table's line
  EXPECT_EQ(message("name.x[1]"), "r.toml:2: key 'p.name.x[1]': bad");  // a path through a value stops there
  EXPECT_EQ(message("edges[x]"), "r.toml:3: key 'p.edges[x]': bad");    // malformed index
}

// --set KEY=VALUE: applied to the document before reading, so it is checked exactly like the file.
namespace {

ConfigTable with(const std::string& text, std::vector<std::string> sets) {
  std::vector<Override> o;
  for (const auto& s : sets) o.push_back(parse_override(s));
  return ConfigTable::parse_string(text, "o.toml", o);
}

}  // namespace

TEST(ConfigOverride, ReplacesAddsAndCreatesTables) {
  ConfigTable root = with("[rd]\nwall_thickness = 0.6\n[mesh]\nsize = 0.3\n",
                          {"rd.wall_thickness=0.7", "rd.skirt_length = 5", "cd.mesh.size=0.2", "mesh.smoothing=odt"});
  auto rd = root.require_subtable("rd");
  EXPECT_DOUBLE_EQ(rd.get_number("wall_thickness", 0, ""), 0.7);
  EXPECT_DOUBLE_EQ(rd.get_number("skirt_length", 0, ""), 5.0);
  EXPECT_DOUBLE_EQ(root.require_subtable("cd").require_subtable("mesh").get_number("size", 0, ""), 0.2);
  EXPECT_EQ(root.require_subtable("mesh").get_string("smoothing", "none", ""), "odt");  // a bare word is a string
  EXPECT_DOUBLE_EQ(root.require_subtable("mesh").get_number("size", 0, ""), 0.3);    // untouched
  ASSERT_EQ(root.overrides().size(), 4u);
  EXPECT_EQ(root.overrides()[1].text(), "rd.skirt_length=5");
}

TEST(ConfigOverride, IndexedKeysReplaceArrayElements) {
  ConfigTable root = with("[[profile]]\nname = \"a\"\nlevels = [1.0, 0.5]\n[[profile]]\nname = \"b\"\n",
                          {"profile[1].name=\"c\"", "profile[0].levels[1]=0.25"});
  auto ps = root.array_of_tables("profile");
  EXPECT_EQ(ps[1].get_string("name", "", ""), "c");
  EXPECT_EQ(ps[0].get_numbers("levels", {}, ""), (std::vector<double>{1.0, 0.25}));
  EXPECT_TRUE(contains(config_error([] { with("[[profile]]\nname = \"a\"\n", {"profile[3].name=x"}); }),
                       "has 1 elements, no [3]"));
}

TEST(ConfigOverride, ErrorsNameTheOverride) {
  // A wrong type or an out-of-range value set on the command line names the --set, not a line of the file.
  ConfigTable a = with("[rd]\nwall_thickness = 0.6\n", {"rd.wall_thickness=thick"});
  const std::string e1 = config_error([&] { a.require_subtable("rd").get_number("wall_thickness", 0, "", Range::positive()); });
  EXPECT_EQ(e1, "--set rd.wall_thickness=thick: key 'rd.wall_thickness': must be a number, got a string");
  ConfigTable b = with("[rd]\n", {"rd.wall_thickness=-1"});
  const std::string e2 = config_error([&] { b.require_subtable("rd").get_number("wall_thickness", 0, "", Range::positive()); });
  EXPECT_EQ(e2, "--set rd.wall_thickness=-1: key 'rd.wall_thickness': must be > 0, got -1");
  // An unknown key is found by finish(), as in the file.
  ConfigTable c = with("[rd]\nwall_thickness = 0.6\n", {"rd.wal_thickness=0.7"});
  auto rd = c.require_subtable("rd");
  rd.get_number("wall_thickness", 0, "");
  EXPECT_EQ(config_error([&] { rd.finish(); }), "--set rd.wal_thickness=0.7: key 'rd.wal_thickness': unknown key (did you mean 'rd.wall_thickness'?)");
  // Values the file sets keep their line.
  ConfigTable d = with("[rd]\nwall_thickness = -0.6\n", {"rd.skirt_length=5"});
  EXPECT_TRUE(contains(config_error([&] { d.require_subtable("rd").get_number("wall_thickness", 0, "", Range::positive()); }),
                       "o.toml:2: key 'rd.wall_thickness'"));
}

TEST(ConfigOverride, MalformedOverridesAreRejected) {
  EXPECT_TRUE(contains(config_error([] { parse_override("rd.wall_thickness"); }), "expected KEY=VALUE"));
  EXPECT_TRUE(contains(config_error([] { parse_override("=1"); }), "the key is empty"));
  EXPECT_TRUE(contains(config_error([] { with("", {"rd..x=1"}); }), "is not a key"));
  EXPECT_TRUE(contains(config_error([] { with("", {"rd.x=[1,"}); }), "is not a value"));
  EXPECT_TRUE(contains(config_error([] { with("[rd]\nwall_thickness = 0.6\n", {"rd.wall_thickness.x=1"}); }),
                       "'rd.wall_thickness' is not a table"));
  EXPECT_TRUE(contains(config_error([] { with("[rd]\nwall_thickness = 0.6\n", {"rd=1"}); }), "is a table"));
}

TEST(ConfigOverride, NumericOverridesKeepEveryDigit) {
  const double v = 0.1 + 0.2;  // 0.30000000000000004
  ConfigTable root = ConfigTable::parse_string("[rd]\n", "o.toml", {numeric_override("rd.wall_thickness", v)});
  EXPECT_EQ(root.require_subtable("rd").get_number("wall_thickness", 0, ""), v);
}
