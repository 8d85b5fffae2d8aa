// [solver.stepping.relaxation]: the stable path's relaxation settings read from a file, described in the
// provenance line, and bad values refused naming the key.
#include "fem/solver_config.hpp"

#include <gtest/gtest.h>

#include <string>

using namespace diaphragm;

TEST(SolverConfig, RelaxationSettingsAreReadAndDescribed) {
  ConfigTable t = ConfigTable::parse_string(
      "[solver.stepping]\nstable_path = true\n[solver.stepping.relaxation]\nmax_steps = 1500\n"
      "pseudo_step_iterations = 12\ninitial_damping = 0.5\nmethod = \"flow\"\n",
      "s.toml");
  const fem::SolverSettings s = fem::read_solver(t);
  EXPECT_EQ(s.stepping.relaxation.max_steps, 1500);
  EXPECT_EQ(s.stepping.relaxation.pseudo_step_iterations, 12);
  EXPECT_EQ(s.stepping.relaxation.initial_damping, 0.5);
  EXPECT_EQ(s.stepping.relaxation.method, fem::RelaxationMethod::flow);
  const std::string d = fem::describe(s);
  EXPECT_NE(d.find("relaxation(method=flow max_steps=1500 pseudo_its=12 damping0=0.5)"), std::string::npos) << d;
  // Defaults when the table is absent.
  ConfigTable none = ConfigTable::parse_string("[solver]\n", "n.toml");
  EXPECT_EQ(fem::read_solver(none).stepping.relaxation.max_steps, fem::RelaxationOptions{}.max_steps);
  EXPECT_EQ(fem::read_solver(none).stepping.relaxation.method, fem::RelaxationMethod::descent);
}

TEST(SolverConfig, BadRelaxationValuesNameTheKey) {
  for (const std::string& bad : {std::string("max_steps = 0"), std::string("initial_damping = -1"),
                                 std::string("pseudo_steps = 3"), std::string("method = \"newton\"")}) {
    ConfigTable t = ConfigTable::parse_string("[solver.stepping.relaxation]\n" + bad + "\n", "s.toml");
    try {
      fem::read_solver(t);
      ADD_FAILURE() << bad << ": expected a ConfigError";
    } catch (const ConfigError& e) {
      const std::string key = bad.substr(0, bad.find(' '));
      EXPECT_NE(std::string(e.what()).find("s.toml:2: key 'solver.stepping.relaxation." + key + "'"),
                std::string::npos)
          << e.what();
    }
  }
}

// [solver.stepping] on_stall: a sweep whose plain stepping stalls is run again on the stable path (default) or
// stops; in the provenance line; a bad value names the key.
TEST(SolverConfig, OnStallIsReadDescribedAndChecked) {
  ConfigTable none = ConfigTable::parse_string("[solver]\n", "n.toml");
  const fem::SolverSettings def = fem::read_solver(none);
  EXPECT_TRUE(def.stable_path_on_stall);
  EXPECT_NE(fem::describe(def).find("stable_path=0 on_stall=stable_path"), std::string::npos) << fem::describe(def);
  ConfigTable stop = ConfigTable::parse_string("[solver.stepping]\non_stall = \"stop\"\n", "s.toml");
  const fem::SolverSettings s = fem::read_solver(stop);
  EXPECT_FALSE(s.stable_path_on_stall);
  EXPECT_NE(fem::describe(s).find("on_stall=stop"), std::string::npos) << fem::describe(s);
  ConfigTable bad = ConfigTable::parse_string("[solver.stepping]\non_stall = \"retry\"\n", "s.toml");
  try {
    fem::read_solver(bad);
    ADD_FAILURE() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("s.toml:2: key 'solver.stepping.on_stall'"), std::string::npos) << e.what();
  }
}
