// The parameter file of the dynamic model: Table 6 keys with units, missing/unknown/out-of-range keys named;
// added effects present when their parameters are; the declarations behind it (effects.hpp).
#include "dynamics/parameter_file.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <set>

#include "common/error.hpp"
#include "dynamics/effects.hpp"
#include "dynamics/parameter_config.hpp"

namespace fs = std::filesystem;
using namespace diaphragm;
using namespace diaphragm::dynamics;

namespace {

fs::path write(const std::string& name, const std::string& text) {
  const fs::path d = fs::temp_directory_path() / ("diaphragm_params_test_" + std::to_string(::getpid()));
  fs::create_directories(d);
  std::ofstream(d / name) << text;
  return d / name;
}

std::string error_of(const fs::path& p) {
  try {
    read_parameter_file(p.string());
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

const char* kGood = R"({
  "fits": {"k1": 99},
  "dynamic_model": {
    "Kf": 24.55, "R": 6.8, "L": 0.0025, "m1": 0.17189, "m2": 0.13383, "Ff1": 2.5, "Ff2": 0.2,
    "k1": 2.182, "k2": 1.13, "kp1": 4.2829, "kp2": 0.25, "cv1": 55, "cv2": 27,
    "ks": 2000
  }
})";

std::string replaced(std::string s, const std::string& from, const std::string& to) {
  s.replace(s.find(from), from.size(), to);
  return s;
}

}  // namespace

TEST(ParameterFile, ShippedExampleIsTable6) {
  const ParameterSet p = read_parameter_file(std::string(DIAPHRAGM_SOURCE_DIR) + "/examples/table6_params.json");
  EXPECT_EQ(p, paper_parameters());  // the same names, order and values
  const PaperValues v = paper_values(p);
  EXPECT_EQ(v.Kf, 24.55);
  EXPECT_EQ(v.m1, 0.17189);
  EXPECT_EQ(v.kp1, 4.2829);
  EXPECT_EQ(v.ks, 2000);
  EXPECT_EQ(p.names(), (std::vector<std::string>{"Kf", "R", "L", "m1", "m2", "Ff1", "Ff2", "k1", "k2", "kp1", "kp2",
                                                 "cv1", "cv2", "ks"}));
}

TEST(ParameterFile, OtherObjectsAreIgnored) {
  EXPECT_EQ(read_parameter_file(write("good.json", kGood).string()).get("k1"), 2.182);
}

TEST(ParameterFile, RoundTripsThroughJson) {
  ParameterSet t = paper_parameters();
  t.set("ks", 1234);
  const ParameterSet p = parameters_from_json(nlohmann::json::parse(to_json(t).dump()), "mem");
  EXPECT_EQ(p, t);
  // The keys written are exactly Table 6's symbols plus ks, in that order (params.json's contract).
  std::string keys;
  const auto j = to_json(t);
  for (const auto& [k, v] : j["dynamic_model"].items()) keys += k + " ";
  EXPECT_EQ(keys, "Kf R L m1 m2 Ff1 Ff2 k1 k2 kp1 kp2 cv1 cv2 ks ");
}

TEST(ParameterFile, MissingObjectIsNamed) {
  const std::string e = error_of(write("none.json", R"({"fits": {}})"));
  EXPECT_NE(e.find("none.json"), std::string::npos) << e;
  EXPECT_NE(e.find("key 'dynamic_model': missing"), std::string::npos) << e;
}

TEST(ParameterFile, MissingKeyIsNamed) {
  const std::string e = error_of(write("noks.json", replaced(kGood, ",\n    \"ks\": 2000", "")));
  EXPECT_NE(e.find("missing key 'ks' (N s/m)"), std::string::npos) << e;
}

TEST(ParameterFile, NegativeMassNamesFileLineAndKey) {
  const std::string e = error_of(write("neg.json", replaced(kGood, "\"m1\": 0.17189", "\"m1\": -0.17189")));
  EXPECT_NE(e.find("neg.json:4: key 'dynamic_model.m1': must be >= 0.0001 (kg), got -0.17189"), std::string::npos) << e;
}

TEST(ParameterFile, UnknownKeyIsRejected) {
  const std::string e = error_of(write("typo.json", replaced(kGood, "\"ks\": 2000", "\"ks\": 2000, \"kss\": 1")));
  EXPECT_NE(e.find("key 'dynamic_model.kss': unknown key"), std::string::npos) << e;
  EXPECT_NE(e.find("Ke, Cf, mf, Fc, x0, Td"), std::string::npos) << e;  // the message lists what is possible
}

TEST(ParameterFile, WrongTypeAndMalformedJson) {
  EXPECT_NE(error_of(write("str.json", replaced(kGood, "\"R\": 6.8", "\"R\": \"6.8\"")))
                .find("'dynamic_model.R': must be a number"),
            std::string::npos);
  EXPECT_NE(error_of(write("bad.json", "{\"dynamic_model\": {")).find("malformed JSON"), std::string::npos);
  EXPECT_NE(error_of(fs::path("/nonexistent/params.json")).find("cannot open"), std::string::npos);
}

// An added effect is present when its parameter is: a back-EMF term joins the model, and an out-of-range value
// is named like any other.
TEST(ParameterFile, AddedEffectsArePresentWhenTheirParametersAre) {
  const ParameterSet p =
      read_parameter_file(write("ke.json", replaced(kGood, "\"ks\": 2000", "\"ks\": 2000, \"Ke\": 20")).string());
  EXPECT_EQ(p.get("Ke"), 20);
  std::vector<std::string> ids;
  for (const Effect* e : active_effects(p)) ids.push_back(e->id);
  EXPECT_NE(std::find(ids.begin(), ids.end(), "back_emf"), ids.end());
  EXPECT_EQ(std::find(ids.begin(), ids.end(), "sensor_delay"), ids.end());
  EXPECT_EQ(to_json(p)["dynamic_model"]["Ke"], 20);
  const std::string e = error_of(write("td.json", replaced(kGood, "\"ks\": 2000", "\"ks\": 2000, \"Td\": -0.001")));
  EXPECT_NE(e.find("td.json:6: key 'dynamic_model.Td': must be >= 0 (s), got -0.001"), std::string::npos) << e;
}

TEST(Parameters, ValidateNamesTheKey) {
  ParameterSet p = paper_parameters();
  p.set("ks", 0);
  try {
    validate(p);
    FAIL() << "ks = 0 accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.key(), "ks");
  }
  p = paper_parameters();
  p.set("cv2", -1);
  EXPECT_THROW(validate(p), InputError);
  p = paper_parameters();
  p.set("Ff1", 0);  // no friction on shaft 1 is allowed
  EXPECT_NO_THROW(validate(p));
  p = paper_parameters();
  p.erase("L");
  try {
    validate(p);
    FAIL() << "missing L accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.key(), "L");
  }
}

// Every parameter is declared once, with a unit, a default in its own range, a description and the effect that
// owns it; every paper parameter carries an uncertainty, every added effect's default switches it off.
TEST(Parameters, EveryParameterIsDeclared) {
  std::set<std::string> names;
  for (const auto& s : parameter_catalogue()) {
    EXPECT_TRUE(names.insert(s.name).second) << s.name << " declared twice";
    EXPECT_FALSE(s.unit.empty()) << s.name;
    EXPECT_FALSE(s.description.empty()) << s.name;
    EXPECT_TRUE(s.range.contains(s.default_value)) << s.name;
    const Effect* e = find_effect(s.effect);
    ASSERT_NE(e, nullptr) << s.name;
    EXPECT_NE(std::find(e->parameters.begin(), e->parameters.end(), s.name), e->parameters.end()) << s.name;
    if (e->paper)
      EXPECT_NE(s.uncertainty.kind, Uncertainty::Kind::none) << s.name;
    else
      EXPECT_EQ(s.default_value, 0) << s.name;
  }
  for (const auto& e : effect_catalogue()) {
    EXPECT_FALSE(e.explanation.empty()) << e.id;
    for (const auto& n : e.parameters) EXPECT_NE(find_parameter(n), nullptr) << e.id << ": " << n;
  }
  for (const char* id :
       {"back_emf", "fluid_compliance", "fluid_inertia", "sensor_delay", "coulomb_friction", "initial_volume"})
    EXPECT_NE(find_effect(id), nullptr) << id;
}

// characterise's [dynamic_model] table: pass-through values checked against the declarations, the FE's refused.
TEST(Parameters, ConfigTableSetsPassThroughValues) {
  ConfigTable t = ConfigTable::parse_string("[dynamic_model]\nKf = 20\nKe = 3\n", "c.toml");
  auto dm = t.subtable("dynamic_model");
  ParameterSet p = paper_parameters();
  read_parameter_table(*dm, p, fe_parameter_names());
  dm->finish();
  EXPECT_EQ(p.get("Kf"), 20);
  EXPECT_EQ(p.get("Ke"), 3);
  EXPECT_EQ(p.get("R"), 6.8);
  EXPECT_NE(t.resolved()->to_toml().find("dynamic_model.R = 6.8"), std::string::npos);
  auto fails = [](const std::string& text) {
    ConfigTable c = ConfigTable::parse_string(text, "c.toml");
    auto d = c.subtable("dynamic_model");
    ParameterSet q = paper_parameters();
    try {
      read_parameter_table(*d, q, fe_parameter_names());
      d->finish();
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(fails("[dynamic_model]\nk1 = 2\n").find("c.toml:2: key 'dynamic_model.k1': comes from the FE"),
            std::string::npos);
  EXPECT_NE(fails("[dynamic_model]\nm1 = -1\n").find("key 'dynamic_model.m1': must be"), std::string::npos);
  EXPECT_NE(fails("[dynamic_model]\nKff = 1\n").find("key 'dynamic_model.Kff': unknown key"), std::string::npos);
}
