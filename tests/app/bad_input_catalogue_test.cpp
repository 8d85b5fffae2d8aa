// The bad-input catalogue: malformed inputs generated from the shipped examples (TOML configurations, the
// parameter file, a voltage series, command-line options), each run as a user would. For every case: exit
// code 2, exactly one line on stderr naming the file (and the line, where there is one) and the key the user
// wrote, and no --out left behind. Nothing in a case may start a solve: every mutation is invalid by
// construction (NaN, infinity, wrong types, numbers TOML cannot hold, unknown keys and tables, broken syntax,
// values outside a stated bound), so a run that is not rejected is a failure, and `timeout` bounds it.
#include <gtest/gtest.h>

#include "tests/support/program.hpp"

#include <algorithm>
#include <cstdlib>
#include <cctype>
#include <map>
#include <set>
#include <tuple>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using diaphragm::testing::slurp;

namespace {

const std::string kSource = DIAPHRAGM_SOURCE_DIR;

struct BadInput {
  std::string name;     // unique, a gtest parameter name
  std::string command;  // with {F} for the input file's path and {O} for --out
  std::string file_name, content;
  std::vector<std::string> copy;  // example files copied beside the input (e.g. the parameter file)
  std::string key;                // the key the message must name ('' quoted); empty: none to name
  int line = 0;                   // the line the message must name; 0: none
};

void PrintTo(const BadInput& c, std::ostream* os) { *os << c.name; }

std::string sanitize(std::string s) {
  for (char& c : s)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  return s;
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::string l;
  for (char c : text) {
    if (c == '\n') {
      out.push_back(l);
      l.clear();
    } else {
      l += c;
    }
  }
  if (!l.empty()) out.push_back(l);
  return out;
}

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& l : v) s += l + "\n";
  return s;
}

// The dotted prefix of the table a TOML line belongs to, tracking [[array]] indices.
struct TableTracker {
  std::string prefix;
  std::map<std::string, int> counts;  // array-of-tables path -> elements seen
  std::map<std::string, std::string> resolved;  // "profile" -> "profile[0]" (the current element)
  void header(const std::string& line) {
    const bool array = line.rfind("[[", 0) == 0;
    std::string path = line.substr(array ? 2 : 1, line.find(']') - (array ? 2 : 1));
    // Resolve parents that are arrays of tables to their current element ("profile.mesh" -> "profile[0].mesh").
    std::string out, part;
    std::string cur;
    std::size_t i = 0;
    while (i <= path.size()) {
      const std::size_t dot = std::min(path.find('.', i), path.size());
      part = path.substr(i, dot - i);
      cur += (cur.empty() ? "" : ".") + part;
      const bool last = dot == path.size();
      if (last && array) {
        const int k = counts[cur]++;
        out += (out.empty() ? "" : ".") + part + "[" + std::to_string(k) + "]";
        resolved[cur] = out;
      } else if (resolved.count(cur)) {
        out = resolved[cur];
      } else {
        out += (out.empty() ? "" : ".") + part;
      }
      i = dot + 1;
      if (last) break;
    }
    prefix = out;
  }
};

struct Example {
  std::string file, command;
  std::vector<std::string> copy;
};

// Mutations of a numeric value that no key accepts. Each key gets two, in turn, so the catalogue covers them
// all without running every one on every key.
const std::vector<std::pair<std::string, std::string>> kValueMutations{
    {"nan", "nan"},          {"inf", "inf"},           {"minus_inf", "-inf"},         {"string", "\"abc\""},
    {"boolean", "true"},     {"array", "[1.0, 2.0]"},  {"overflow", "1e999"},          {"table", "{ a = 1 }"}};

void toml_cases(const Example& ex, std::vector<BadInput>& out) {
  const std::string text = slurp(kSource + "/examples/" + ex.file);
  const auto lines = lines_of(text);
  const std::regex assign(R"(^([A-Za-z_][A-Za-z0-9_]*)\s*=\s*(-?[0-9][0-9.eE+-]*)\s*(#.*)?$)");
  TableTracker tables;
  int turn = 0;
  std::set<std::string> tables_seen;
  const std::string stem = sanitize(ex.file.substr(0, ex.file.find('.')));
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::string& l = lines[i];
    if (!l.empty() && l[0] == '[') {
      tables.header(l);
      // An unknown key in every table, on the line after its header.
      if (tables_seen.insert(tables.prefix).second) {
        auto m = lines;
        m.insert(m.begin() + static_cast<std::ptrdiff_t>(i) + 1, "bogus_key = 1");
        out.push_back({stem + "_unknown_key_in_" + sanitize(tables.prefix), ex.command, ex.file, join(m), ex.copy,
                       tables.prefix + ".bogus_key", static_cast<int>(i) + 2});
      }
      continue;
    }
    std::smatch sm;
    if (!std::regex_match(l, sm, assign)) continue;
    const std::string key = (tables.prefix.empty() ? "" : tables.prefix + ".") + sm[1].str();
    for (int k = 0; k < 2; ++k) {
      const auto& [mname, value] = kValueMutations[static_cast<std::size_t>(turn++) % kValueMutations.size()];
      auto m = lines;
      m[i] = sm[1].str() + " = " + value;
      out.push_back({stem + "_" + sanitize(key) + "_" + mname, ex.command, ex.file, join(m), ex.copy, key,
                     static_cast<int>(i) + 1});
    }
  }
  // Whole-file mistakes.
  out.push_back({stem + "_unknown_table", ex.command, ex.file, text + "\n[bogus_table]\nx = 1\n", ex.copy,
                 "bogus_table", static_cast<int>(lines.size()) + 2});
  out.push_back({stem + "_unclosed_header", ex.command, ex.file, text + "\n[mesh\n", ex.copy, "",
                 static_cast<int>(lines.size()) + 2});
  out.push_back({stem + "_no_equals", ex.command, ex.file, text + "\nlonely_word\n", ex.copy, "",
                 static_cast<int>(lines.size()) + 2});
  out.push_back({stem + "_unterminated_string", ex.command, ex.file, "name = \"abc\n" + text, ex.copy, "", 1});
  out.push_back({stem + "_duplicate_key", ex.command, ex.file, "x = 1\nx = 2\n" + text, ex.copy, "", 2});
}

// The parameter file: each key's value broken in turn, plus missing, unknown and duplicated keys.
void json_cases(std::vector<BadInput>& out) {
  const std::string text = slurp(kSource + "/examples/table6_params.json");
  const auto lines = lines_of(text);
  const std::regex entry(R"re(^(\s*)"([A-Za-z0-9_]+)": (-?[0-9.eE+-]+)(,?)$)re");
  const std::string cmd = "dynamics --params {F} --frequencies 1 --out {O} -q";
  const std::vector<std::pair<std::string, std::string>> values{
      {"negative", "-1"}, {"string", "\"abc\""}, {"null", "null"}, {"overflow", "1e999"}, {"array", "[1]"}};
  int turn = 0;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    std::smatch sm;
    if (!std::regex_match(lines[i], sm, entry)) continue;
    const std::string key = sm[2].str();
    for (int k = 0; k < 2; ++k) {
      const auto& [mname, value] = values[static_cast<std::size_t>(turn++) % values.size()];
      // Friction and stiffness may be 0 but not negative; every key refuses the others.
      auto m = lines;
      m[i] = sm[1].str() + "\"" + key + "\": " + value + sm[4].str();
      out.push_back({"params_" + key + "_" + mname, cmd, "p.json", join(m), {}, "dynamic_model." + key,
                     static_cast<int>(i) + 1});
    }
    auto missing = lines;
    missing.erase(missing.begin() + static_cast<std::ptrdiff_t>(i));
    if (sm[4].str().empty()) missing[i - 1].pop_back();  // the previous entry loses its comma
    out.push_back({"params_missing_" + key, cmd, "p.json", join(missing), {}, key, 0});
    auto twice = lines;
    twice.insert(twice.begin() + static_cast<std::ptrdiff_t>(i), sm[1].str() + "\"" + key + "\": 1,");
    out.push_back({"params_duplicate_" + key, cmd, "p.json", join(twice), {}, "dynamic_model." + key,
                   static_cast<int>(i) + 2});
  }
  // Values inside the type's range but outside the physical one, which made CVODE fail at t = 0.
  for (const auto& [key, value] : std::vector<std::pair<std::string, std::string>>{{"L", "1e-300"}, {"m1", "1e-12"}})
    for (std::size_t i = 0; i < lines.size(); ++i) {
      std::smatch sm;
      if (!std::regex_match(lines[i], sm, entry) || sm[2].str() != key) continue;
      auto m = lines;
      m[i] = sm[1].str() + "\"" + key + "\": " + value + sm[4].str();
      out.push_back({"params_" + key + "_absurd", cmd, "p.json", join(m), {}, "dynamic_model." + key,
                     static_cast<int>(i) + 1});
    }
  auto unknown = lines;
  unknown.insert(unknown.begin() + 2, "    \"bogus_param\": 1,");
  out.push_back({"params_unknown_key", cmd, "p.json", join(unknown), {}, "dynamic_model.bogus_param", 3});
  out.push_back({"params_truncated", cmd, "p.json", text.substr(0, text.size() / 2), {}, "", 0});
  out.push_back({"params_not_an_object", cmd, "p.json", "[1, 2, 3]\n", {}, "", 0});
  out.push_back({"params_empty", cmd, "p.json", "", {}, "", 0});
}

void csv_cases(std::vector<BadInput>& out) {
  const std::string cmd = "dynamics --params " + kSource + "/examples/table6_params.json --csv {F} --out {O} -q";
  const std::vector<std::tuple<std::string, std::string, std::string, int>> rows{
      {"non_monotone_time", "t_s,U_V\n0,0\n0.2,1\n0.1,1\n", "t_s", 4},
      {"nan_value", "t_s,U_V\n0,0\n0.1,nan\n", "U_V", 3},
      {"text_value", "t_s,U_V\n0,0\n0.1,abc\n", "U_V", 3},
      {"missing_column", "t_s\n0\n0.1\n", "U_V", 1},
      {"short_row", "t_s,U_V\n0,0\n0.1\n", "", 3},
      {"empty", "", "", 0},
      {"header_only", "t_s,U_V\n", "", 0},
      {"inf_time", "t_s,U_V\n0,0\ninf,1\n", "t_s", 3},
      {"huge_span", "t_s,U_V\n0,0\n1e9,1\n", "", 0},
      {"absurd_voltage", "t_s,U_V\n0,0\n0.1,1e300\n", "U_V", 3},
  };
  for (const auto& [name, text, key, line] : rows) out.push_back({"csv_" + name, cmd, "u.csv", text, {}, key, line});
}

// Command-line options: no file of their own (the message names the option).
void option_cases(std::vector<BadInput>& out) {
  const std::string params = " --params " + kSource + "/examples/table6_params.json --out {O} -q";
  const std::vector<std::pair<std::string, std::string>> opts{
      {"duration_inf", "--input step --duration inf"},  {"duration_nan", "--input step --duration nan"},
      {"duration_huge", "--input step --duration 1e9"}, {"duration_negative", "--input step --duration -1"},
      {"level_nan", "--input step --level nan"},        {"frequency_zero", "--input sine --frequency 0"},
      {"frequency_text", "--frequency abc"},            {"frequencies_repeated", "--frequencies 1,1"},
      {"amplitude_zero", "--input sine --frequency 1 --amplitude 0"}, {"rtol_one", "--rtol 1"},
      {"unknown_input", "--input square"},              {"unknown_option", "--bogus 1"},
      // beyond ten times the model's fastest pole (the coil's, 433 Hz): refused up front, not run out of periods
      {"frequency_beyond_validity", "--input sine --frequency 1e7"},
      {"frequencies_beyond_validity", "--frequencies 1,2e5"}};
  for (const auto& [name, args] : opts) out.push_back({"option_" + name, "dynamics " + args + params, "", "", {}, "", 0});
  const std::string hfam = kSource + "/examples/hfam.toml";
  const std::vector<std::tuple<std::string, std::string, std::string>> sets{
      {"set_unknown_key", "--set rd.wal_thickness=0.7", "rd.wal_thickness"},
      {"set_wrong_type", "--set rd.wall_thickness=thick", "rd.wall_thickness"},
      {"set_nan", "--set rd.wall_thickness=nan", "rd.wall_thickness"},
      {"set_negative_step", "--set characterise.rd.step=-1", "characterise.rd.step"},
      {"set_no_value", "--set rd.wall_thickness", ""},
      {"set_not_a_table", "--set rd.wall_thickness.x=1", ""},
      {"set_unknown_table", "--set rdd.wall_thickness=1", "rdd"}};
  for (const auto& [name, args, key] : sets)
    out.push_back({"option_" + name, "characterise " + hfam + " --out {O} -q " + args, "", "", {}, key, 0});
  out.push_back({"option_missing_config", "characterise /nonexistent/c.toml --out {O} -q", "", "", {}, "", 0});
  out.push_back({"option_missing_params", "dynamics --params /nonexistent/p.json --out {O} -q", "", "", {}, "", 0});
  out.push_back({"option_level_unknown", "mesh " + kSource + "/examples/rd.toml --level nan --out {O} -q", "", "", {},
                 "", 0});
}

// Geometry that cannot be built: each named by the key the user wrote (not an internal segment).
void geometry_cases(std::vector<BadInput>& out) {
  const std::string cmd = "mesh {F} --out {O} -q";
  const std::vector<std::tuple<std::string, std::string, std::string, int>> g{
      {"rd_piston_wider_than_bore", "[rd]\npiston_diameter = 17\n", "rd.piston_diameter", 2},
      {"rd_wall_too_thick", "[rd]\nwall_thickness = 3\n", "rd.wall_thickness", 2},
      {"rd_huge_skirt", "[rd]\nskirt_length = 1e300\n", "rd.skirt_length", 2},
      {"rd_negative_wall", "[rd]\nwall_thickness = -0.6\n", "rd.wall_thickness", 2},
      {"cd_huge_clamp_width", "[cd]\nclamp_width = 1e300\n", "cd.clamp_width", 2},
      {"cd_huge_clamp", "[cd]\nclamp_diameter = 1e300\n", "cd.clamp_diameter", 2},
      {"cd_pieces_per_wave", "[cd]\npieces_per_wave = 100000000\n", "cd.pieces_per_wave", 2},
      {"cd_negative_corrugations", "[cd]\ncorrugations = -2\n", "cd.corrugations", 2},
      {"cd_plate_wider_than_clamp", "[cd]\ncentre_plate_diameter = 40\n", "cd.centre_plate_diameter", 2},
      {"cd_unknown_shape", "[cd]\nshape = \"square\"\n", "cd.shape", 2},
      {"mesh_smoothing_iterations", "[rd]\n[mesh]\nsmoothing_iterations = -1\n", "mesh.smoothing_iterations", 3},
      {"mesh_levels_not_decreasing", "[rd]\n[mesh]\nlevels = [1.0, 2.0]\n", "mesh.levels[1]", 3},
      {"mesh_too_many_levels", "[rd]\n[mesh]\nlevels = [1,0.9,0.8,0.7,0.6,0.5,0.4,0.3,0.2,0.19,0.18,0.17,0.16,0.15,"
                               "0.14,0.13,0.12,0.11,0.1,0.09,0.08]\n", "mesh.levels", 3},
      {"mesh_min_angle", "[rd]\n[mesh]\nmin_angle = 40\n", "mesh.min_angle", 3},
      {"mesh_tiny_size", "[rd]\n[mesh]\nsize = 1e-6\nmin_elements_through_thickness = 0\n", "mesh.size", 3},
      {"no_geometry", "[mesh]\nsize = 0.3\n", "", 0},
      {"misspelt_geometry", "[rdd]\nwall_thickness = 0.6\n", "rdd", 1},
      {"profile_open_chain",
       "[[profile]]\nname = \"a\"\nsegments = [\n  { start = [2.0, 0.0], end = [8.0, 0.0], tags = [\"free\"] },\n"
       "  { end = [8.0, 1.0], tags = [\"clamp\"] },\n]\n",
       "profile[0].segments", 0},
      {"profile_unknown_tag",
       "[[profile]]\nname = \"a\"\nsegments = [\n  { start = [2.0, 0.0], end = [8.0, 0.0], tags = [\"glued\"] },\n]\n",
       "profile[0].segments[0].tags", 4},
      {"profile_negative_radius_position",
       "[[profile]]\nname = \"a\"\nsegments = [\n  { start = [-2.0, 0.0], end = [8.0, 0.0], tags = [\"free\"] },\n"
       "  { end = [8.0, 1.0], tags = [\"clamp\"] },\n  { end = [-2.0, 0.0], tags = [\"shaft\"] },\n]\n",
       "profile[0].segments", 0},
      {"profile_bad_name", "[[profile]]\nname = \"a/b\"\nsegments = []\n", "profile[0].name", 2},
  };
  for (const auto& [name, text, key, line] : g) out.push_back({"geometry_" + name, cmd, "g.toml", text, {}, key, line});
  // A profile from CAD (examples/annulus.dxf beside the file): the reading's own keys. A malformed drawing is
  // tests/mesh/dxf_test.cpp's and the DXF fuzz harness's.
  const std::string dxf = "[[profile]]\nname = \"a\"\ndxf = \"annulus.dxf\"\n";
  const std::vector<std::tuple<std::string, std::string, std::string, int>> x{
      {"unknown_layer", dxf + "layer = \"SECTION\"\n", "profile[0].layer", 4},
      {"bad_units", dxf + "units = \"furlong\"\n", "profile[0].units", 4},
      {"bad_colour", dxf + "[profile.tags_by_colour]\nred = [\"free\"]\n", "profile[0].tags_by_colour.red", 5},
      {"bad_role", dxf + "[profile.tags_by_layer]\nfree = [\"glued\"]\n", "profile[0].tags_by_layer.free", 5},
      {"missing_file", "[[profile]]\nname = \"a\"\ndxf = \"none.dxf\"\n", "profile[0].dxf", 3},
      {"both", dxf + "segments = []\n", "profile[0].segments", 4},
  };
  for (const auto& [name, text, key, line] : x)
    out.push_back({"dxf_" + name, cmd, "g.toml", text, {"annulus.dxf"}, key, line});
  // Characterisation tables that cannot give a result, found before any solve.
  const std::string ch = "characterise {F} --out {O} -q";
  const std::vector<std::tuple<std::string, std::string, std::string, int>> c{
      {"repeated_pressure", "[rd]\n[characterise.rd]\npressures = [0.0, 0.0]\n", "characterise.rd.pressures", 3},
      {"no_pressure", "[rd]\n[characterise.rd]\npressures = []\n", "characterise.rd.pressures", 3},
      {"fit_outside", "[rd]\n[characterise.rd]\nfit = [-1.0, 9.0]\n", "characterise.rd.fit", 3},
      {"fit_one_station", "[rd]\n[characterise.rd]\nstep = 3.0\nfit = [0.5, 2.0]\n", "characterise.rd.fit", 4},
      {"stroke_beyond_geometry", "[cd]\n[characterise.cd]\nx_max = 9.0\nfit = [0.0, 1.0]\n", "characterise.cd.x_max", 3},
      {"too_many_stations", "[rd]\n[characterise.rd]\nstep = 1e-6\n", "characterise.rd.step", 3},
      {"unknown_diaphragm", "[rd]\n[characterise.rdd]\nstep = 0.5\n", "characterise.rdd", 2},
      {"force_with_x", "[rd]\n[characterise.rd]\ncontrol = \"force\"\nx_max = 2.0\n", "characterise.rd.x_max", 4},
      {"pressure_with_stroke", "[rd]\n[characterise.rd]\nload_case = \"pressure\"\nstep = 0.5\n",
       "characterise.rd.step", 4},
      {"ramp_zero", "[rd]\n[characterise.rd]\nload_case = \"pressure\"\np_max = 0.0\n", "characterise.rd.p_max", 4},
      {"pair_unknown", "[rd]\n[cd]\n[amplifier]\ndriver = \"xx\"\n", "amplifier.driver", 4},
      {"pair_same", "[rd]\n[cd]\n[amplifier]\ndriver = \"rd\"\ndriven = \"rd\"\n", "amplifier.driven", 5},
      {"dynamic_without_pair", "[rd]\n[dynamic_model]\nKf = 20.0\n", "dynamic_model.Kf", 3},
      {"k1_by_hand", "[rd]\n[cd]\n[dynamic_model]\nk1 = 2.0\n", "dynamic_model.k1", 4},
      {"reference_unknown", "[rd]\n[reference.xx]\nk = 1.0\n", "reference.xx", 2},
      {"profile_without_table",
       "[[profile]]\nname = \"a\"\nsegments = [\n  { start = [2.0, 0.0], end = [8.0, 0.0], tags = [\"wetted\"] },\n"
       "  { end = [8.0, 1.0], tags = [\"clamp\"] },\n  { end = [2.0, 1.0], tags = [\"free\"] },\n"
       "  { end = [2.0, 0.0], tags = [\"shaft\"] },\n]\n",
       "characterise", 0},
      {"bulk_ratio_huge", "[rd]\n[material]\nlibrary = \"HNBR70\"\nbulk_ratio = 1e300\n", "material.bulk_ratio", 0},
      {"unknown_material", "[rd]\n[material]\nlibrary = \"HNBR99\"\n", "material", 0},
  };
  for (const auto& [name, text, key, line] : c) out.push_back({"case_" + name, ch, "c.toml", text, {}, key, line});
}

std::vector<BadInput> catalogue() {
  std::vector<BadInput> out;
  const std::vector<Example> examples{
      {"hfam.toml", "characterise {F} --out {O} -q", {}},
      {"annulus.toml", "characterise {F} --out {O} -q", {}},
      {"rd.toml", "mesh {F} --out {O} -q", {}},
      {"cd.toml", "mesh {F} --out {O} -q", {}},
      {"custom_profile.toml", "mesh {F} --out {O} -q", {}},
      {"verify.toml", "verify {F} --out {O} -q", {}},
      {"bode.toml", "dynamics {F} --out {O} -q", {"table6_params.json"}},
  };
  for (const auto& ex : examples) toml_cases(ex, out);
  json_cases(out);
  csv_cases(out);
  option_cases(out);
  geometry_cases(out);
  return out;
}

class BadInputCatalogue : public ::testing::TestWithParam<BadInput> {};

std::string replace_all(std::string s, const std::string& what, const std::string& by) {
  for (std::size_t at = s.find(what); at != std::string::npos; at = s.find(what, at + by.size())) s.replace(at, what.size(), by);
  return s;
}

}  // namespace

TEST(BadInputCatalogueSize, AtLeast150Cases) {
  const auto all = catalogue();
  EXPECT_GE(all.size(), 150u);
  std::set<std::string> names;
  for (const auto& c : all) EXPECT_TRUE(names.insert(c.name).second) << "duplicate case name " << c.name;
  // scripts/fuzz.sh seeds its corpora with the catalogue: DIAPHRAGM_DUMP_CATALOGUE=DIR writes every case's
  // file to DIR/toml, DIR/json or DIR/csv.
  if (const char* dump = std::getenv("DIAPHRAGM_DUMP_CATALOGUE")) {
    for (const auto& c : all) {
      if (c.file_name.empty()) continue;
      const std::string ext = fs::path(c.file_name).extension().string().substr(1);
      fs::create_directories(fs::path(dump) / ext);
      std::ofstream(fs::path(dump) / ext / (c.name + "." + ext), std::ios::binary) << c.content;
    }
  }
}

TEST_P(BadInputCatalogue, OneLineExitTwoNothingWritten) {
  const BadInput& c = GetParam();
  const fs::path d = diaphragm::testing::scratch_dir("bad_" + c.name, true);
  const fs::path file = d / (c.file_name.empty() ? "unused" : c.file_name);
  if (!c.file_name.empty()) std::ofstream(file, std::ios::binary) << c.content;
  for (const auto& f : c.copy) fs::copy_file(kSource + "/examples/" + f, d / f);
  const fs::path out = d / "out";
  const std::string args = replace_all(replace_all(c.command, "{F}", file.string()), "{O}", out.string());
  const auto r = diaphragm::testing::run_program(args + " </dev/null", {}, "timeout 60 ");
  EXPECT_EQ(r.code, 2) << args << "\n" << r.err << r.out.substr(0, 300);
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "exactly one line on stderr:\n" << r.err;
  EXPECT_EQ(r.err.rfind("diaphragm: error: ", 0), 0u) << r.err;
  if (!c.file_name.empty()) {
    const std::string where = c.line > 0 ? c.file_name + ":" + std::to_string(c.line) : c.file_name;
    EXPECT_NE(r.err.find(where), std::string::npos) << "the file and line '" << where << "':\n" << r.err;
  }
  // The key as the message writes it ('profile[0].mesh.size'), or as the file spells it ('profile.mesh.size':
  // a syntax error, found before the tables are known, can only quote the line).
  const std::string spelt = std::regex_replace(c.key, std::regex(R"(\[[0-9]+\])"), "");
  // A CSV names its column as written in the header (no quotes).
  const std::string quote = c.file_name == "u.csv" ? "" : "'";
  if (!c.key.empty())
    EXPECT_TRUE(r.err.find(quote + c.key) != std::string::npos || r.err.find(quote + spelt) != std::string::npos)
        << "the key '" << c.key << "':\n" << r.err;
  EXPECT_FALSE(fs::exists(out)) << "bad input must leave no --out";
  for (const auto& e : fs::directory_iterator(d))
    EXPECT_EQ(e.path().filename().string().find(".out."), std::string::npos) << "staging left: " << e.path();
}

INSTANTIATE_TEST_SUITE_P(Catalogue, BadInputCatalogue, ::testing::ValuesIn(catalogue()),
                         [](const ::testing::TestParamInfo<BadInput>& i) { return i.param.name; });
