// diagnose_make_dataset DIR [EFFECT=VALUE ...] [--frequencies 0.1,0.3,...] [--periods N] [--noise REL]
//   [--seed S] [--samples N] [--params PARAMS.json] [--signals I_A,x1_mm,x2_mm]
// Writes a synthetic measured dataset (tests/diagnose/generator.hpp) from the parameter file (default: Table 6)
// with the given parameters changed or added (Ke=15 adds a back-EMF): for the benchmark and the example.
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>

#include "dynamics/effects.hpp"
#include "dynamics/parameter_file.hpp"
#include "tests/diagnose/generator.hpp"

int main(int argc, char** argv) {
  using namespace diaphragm;
  if (argc < 2) {
    std::fprintf(stderr,
                 "usage: %s DIR [NAME=VALUE ...] [--frequencies F,F,...] [--periods N] [--noise REL] "
                 "[--seed S] [--samples N] [--params P.json] [--signals I_A,x1_mm,x2_mm]\n",
                 argv[0]);
    return 2;
  }
  testing::DatasetSpec spec;
  spec.truth = dynamics::paper_parameters();
  spec.frequencies = {0.1, 0.3, 0.5, 0.7, 1, 3, 5, 7, 10};
  try {
    for (int i = 2; i < argc; ++i) {
      const std::string a = argv[i];
      auto next = [&]() -> std::string {
        if (i + 1 >= argc) throw std::runtime_error(a + " needs a value");
        return argv[++i];
      };
      if (a == "--frequencies") {
        spec.frequencies.clear();
        std::stringstream s(next());
        for (std::string f; std::getline(s, f, ',');) spec.frequencies.push_back(std::stod(f));
      } else if (a == "--periods") {
        spec.periods = std::stoi(next());
      } else if (a == "--noise") {
        spec.noise = std::stod(next());
      } else if (a == "--seed") {
        spec.seed = static_cast<unsigned>(std::stoul(next()));
      } else if (a == "--samples") {
        spec.samples_per_period = std::stoi(next());
      } else if (a == "--params") {
        spec.truth = dynamics::read_parameter_file(next());
      } else if (a == "--signals") {
        spec.signals.clear();
        std::stringstream s(next());
        for (std::string f; std::getline(s, f, ',');) spec.signals.push_back(f);
      } else if (a == "--name") {
        spec.name = next();
      } else {
        const auto eq = a.find('=');
        if (eq == std::string::npos) throw std::runtime_error("unknown argument " + a);
        spec.truth.set(a.substr(0, eq), std::stod(a.substr(eq + 1)));
      }
    }
    spec.truth = dynamics::canonical(spec.truth);
    std::string args;
    for (int i = 2; i < argc; ++i) {
      const std::string x = argv[i];
      args += x.find(' ') == std::string::npos ? " " + x : " \"" + x + "\"";
    }
    spec.comment =
        "Synthetic measurements made by the model itself with hidden parameters and effects, plus noise:\n"
        "  diagnose_make_dataset DIR" +
        args + "\n(tests/diagnose/tools/make_dataset.cpp; built with the tests).";
    testing::write_dataset(argv[1], spec);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "diagnose_make_dataset: %s\n", e.what());
    return 2;
  }
  return 0;
}
