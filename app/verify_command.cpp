#include "app/verify_command.hpp"

#include "app/command.hpp"
#include "common/output_folder.hpp"
#include "common/provenance.hpp"
#include "app/progress.hpp"
#include "fem/solver_config.hpp"
#include "fem/verification.hpp"
#include "materials/library.hpp"
#include "common/atomic_file.hpp"
#include "common/config.hpp"
#include "fem/field_output.hpp"

#include <cstdio>
#include <filesystem>
#include <optional>
#include <sstream>

namespace diaphragm::app {

namespace {

// The cases' names in the table and the messages.
const char* const kCaseNames[3] = {"case 1", "case 2", "case 3"};

// The [verify] table: the cases' stretches and meshes.
struct VerifyPlan {
  std::vector<double> stretches{1.5, 2.0};
  double cyl = 1.5, sph = 1.5;
  std::vector<double> uni_mesh{2, 4}, sph_mesh{6, 8};
  long cyl_mesh = 8;
};

// The configuration with the --set overrides applied (the defaults without a file).
ConfigTable read_root(const VerifyArgs& args) {
  const std::vector<Override> overrides = overrides_of(args.set);
  return args.config.empty() ? ConfigTable::parse_string("", "(defaults)", overrides)
                             : ConfigTable::parse_file(args.config, overrides);
}

// The [verify] table read, each value checked; the defaults without one.
VerifyPlan read_verify_plan(ConfigTable& root) {
  VerifyPlan p;
  if (auto v = root.subtable("verify")) {
    p.stretches =
        v->get_numbers("uniaxial_stretches", p.stretches, "axial stretches of case 1", Range{1, 5, true, false});
    p.cyl = v->get_number("cylinder_stretch", p.cyl, "inner stretch of case 2", Range{1, 3, true, false});
    p.sph = v->get_number("sphere_stretch", p.sph, "inner stretch of case 3", Range{1, 3, true, false});
    p.uni_mesh =
        v->get_numbers("uniaxial_mesh", p.uni_mesh, "cells [radial, axial] of case 1", Range::closed(1, 200));
    p.cyl_mesh = v->get_int("cylinder_mesh", p.cyl_mesh, "radial cells of case 2", Range::closed(1, 1000));
    p.sph_mesh =
        v->get_numbers("sphere_mesh", p.sph_mesh, "cells [radial, angular] of case 3", Range::closed(1, 200));
    if (p.uni_mesh.size() != 2) v->fail("uniaxial_mesh", "needs two numbers [radial, axial]");
    if (p.sph_mesh.size() != 2) v->fail("sphere_mesh", "needs two numbers [radial, angular]");
    if (p.stretches.empty()) v->fail("uniaxial_stretches", "needs at least one stretch");
    v->finish();
  }
  return p;
}

// The three cases solved in turn, each one's Newton progress and outcome on stderr.
std::vector<fem::VerificationCase> solve_cases(const materials::RubberSpec& rubber, const VerifyPlan& p,
                                               fem::SolverSettings& solver, Progress& progress) {
  std::vector<fem::VerificationCase> cases;
  for (int k = 0; k < 3; ++k) {
    solver.progress = [&, k](int step, double t, double dt, const fem::NewtonSummary& s) {
      progress.attempt(kCaseNames[k], step, t, dt, s);
    };
    if (k == 0)
      cases.push_back(fem::uniaxial_tension_case(rubber, p.stretches, int(p.uni_mesh[0]), int(p.uni_mesh[1]), solver));
    if (k == 1) cases.push_back(fem::thick_cylinder_case(rubber, p.cyl, int(p.cyl_mesh), solver));
    if (k == 2) cases.push_back(fem::thick_sphere_case(rubber, p.sph, int(p.sph_mesh[0]), int(p.sph_mesh[1]), solver));
    progress.say(std::string(kCaseNames[k]) + ": " + cases.back().name +
                 (cases.back().solved ? ": solved" : ": FAILED"));
  }
  return cases;
}

// The table of computed against reference values and whether every value passed.
struct VerifyTable {
  std::string text;
  bool all_pass = true;
};

// The table printed on stdout and written to verify.txt; a case that did not converge is reported on stderr.
VerifyTable verify_table(const materials::RubberSpec& rubber, const fem::SolverSettings& solver,
                         const std::vector<fem::VerificationCase>& cases) {
  bool all_pass = true, any_failed = false;
  std::ostringstream table;
  table << "diaphragm verify: material " << rubber.name << " (C10 = " << rubber.C10 << ", C01 = " << rubber.C01
        << " MPa, K/mu = " << rubber.bulk_ratio << ", " << rubber.volumetric << "), element "
        << fem::to_string(solver.element) << "\n";
  for (std::size_t k = 0; k < cases.size(); ++k) {
    const auto& c = cases[k];
    table << "\n" << kCaseNames[k] << ": " << c.name << "\n";
    if (!c.solved) {
      table << "  solver failed:\n" << c.failure << "\n";
      std::fprintf(stderr, "diaphragm: %s (%s) did not converge:\n%s\n", kCaseNames[k], c.name.c_str(),
                   c.failure.c_str());
      all_pass = false;
      any_failed = true;
      continue;
    }
    char b[512];
    std::snprintf(b, sizeof b, "  %d elements, %d equations, %d load steps, %d Newton iterations\n", c.elements,
                  c.equations, c.load_steps, c.newton_iterations);
    table << b;
    std::snprintf(b, sizeof b, "  %-44s %14s %14s %10s %8s  %s\n", "quantity", "computed", "reference", "rel.err",
                  "tol", "reference");
    table << b;
    for (const auto& r : c.rows) {
      std::snprintf(b, sizeof b, "  %-44s %14.8g %14.8g %10.2e %8.0e  %s %s\n",
                    (r.quantity + " (" + r.unit + ")").c_str(), r.computed, r.reference, r.relative_error(),
                    r.tolerance, r.reference_name.c_str(), r.pass() ? "PASS" : "FAIL");
      table << b;
      all_pass = all_pass && r.pass();
    }
  }
  table << "\n"
        << (all_pass     ? "PASS: every value within its tolerance"
            : any_failed ? "FAIL: a case did not converge (its report is above)"
                         : "FAIL: see the rows marked FAIL")
        << "\n";
  return {table.str(), all_pass};
}

// verify.csv: every row of every case.
std::string verify_csv(const std::vector<fem::VerificationCase>& cases) {
  std::ostringstream csv;
  csv << "case,quantity,unit,computed,reference,reference_name,relative_error,tolerance,pass\n";
  for (std::size_t k = 0; k < cases.size(); ++k)
    for (const auto& r : cases[k].rows) {
      char b[512];
      std::snprintf(b, sizeof b, "%zu,\"%s\",%s,%.12g,%.12g,\"%s\",%.6e,%.1e,%s\n", k + 1, r.quantity.c_str(),
                    r.unit.c_str(), r.computed, r.reference, r.reference_name.c_str(), r.relative_error(),
                    r.tolerance, r.pass() ? "true" : "false");
      csv << b;
    }
  return csv.str();
}

// The --out folder: verify.csv, the solved cases' fields, verify.txt (the table under the provenance header)
// and provenance.json.
void write_verify_files(OutputFolder& out, const ConfigTable& root, const fem::SolverSettings& solver,
                        const std::vector<fem::VerificationCase>& cases, const std::string& table) {
  Provenance prov = make_provenance(root);
  prov.note("solver", fem::describe(solver));
  write_text_atomically(out.path("verify.csv"), verify_csv(cases));
  for (const auto& c : cases)
    for (std::size_t i = 0; i < c.solutions.size(); ++i) {
      const auto& sp = *c.solutions[i];
      if (!sp.summary.completed) continue;
      fem::write_solution_vtu(out.path(c.solution_names[i] + ".vtu"), *sp.solid, sp.x);
      fem::write_quadrature_vtu(out.path(c.solution_names[i] + "_qp.vtu"), *sp.solid, sp.x);
    }
  write_text_atomically(out.path("verify.txt"), prov.text_header() + table);
  write_text_atomically(out.path("provenance.json"), prov.to_json().dump(2) + "\n");
  out.commit();
}

}  // namespace

namespace {
// A verification file: its material, solver and [verify] plan, every key checked.
struct VerifyConfig {
  materials::RubberSpec rubber;
  fem::SolverSettings solver;
  VerifyPlan plan;
};
VerifyConfig read_config(ConfigTable& root) {
  VerifyConfig c{materials::read_material(root), fem::read_solver(root), {}};
  c.plan = read_verify_plan(root);
  root.finish();
  return c;
}
}  // namespace

void read_verify_config(ConfigTable& root) { (void)read_config(root); }

int verify_command(const VerifyArgs& args) {
  ConfigTable root = read_root(args);
  VerifyConfig config = read_config(root);
  const materials::RubberSpec& rubber = config.rubber;
  fem::SolverSettings& solver = config.solver;
  const VerifyPlan& plan = config.plan;
  std::optional<OutputFolder> out;  // an --out that cannot be written is found before the solves
  if (!args.out.empty()) out.emplace(args.out);

  Progress progress(args.quiet);
  const std::vector<fem::VerificationCase> cases = solve_cases(rubber, plan, solver, progress);
  const VerifyTable table = verify_table(rubber, solver, cases);
  std::fputs(table.text.c_str(), stdout);
  if (out) {
    write_verify_files(*out, root, solver, cases, table.text);
    progress.say("wrote " + args.out + "/verify.csv, verify.txt and a .vtu (nodal fields) and _qp.vtu (quadrature points) per solved case");
  }
  return table.all_pass ? 0 : 1;
}

Command add_verify_command(CLI::App& app) {
  auto args = std::make_shared<VerifyArgs>();
  Command c;
  c.sub = app.add_subcommand("verify", "Run the verification cases (uniaxial tension, thick cylinder, thick sphere) "
                                       "and print computed against analytic values");
  c.sub->add_option("config", args->config, "TOML file ([material], [solver], [verify]); defaults if omitted")
      ->check(CLI::ExistingFile);
  c.sub->add_option("--out", args->out, "directory for verify.csv, verify.txt and the fields (.vtu)");
  add_set_option(c.sub, args->set);
  add_quiet_flag(c.sub, args->quiet);
  c.run = [args] { return verify_command(*args); };
  return c;
}

}  // namespace diaphragm::app
