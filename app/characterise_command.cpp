// `diaphragm characterise CONFIG.toml --out DIR [--set KEY=VALUE ...]`: the tool's main job. Reads the
// configuration into a case (calib/case_config.hpp), characterises it (calib/characterise.hpp) and writes
// the results (characterisation_files.hpp, characterisation_pictures.hpp), all or nothing.
#include "app/characterise_command.hpp"

#include "app/characterisation_files.hpp"
#include "app/characterisation_pictures.hpp"
#include "app/failed_states.hpp"
#include "app/progress.hpp"
#include "calib/case_config.hpp"
#include "calib/characterise.hpp"
#include "common/error.hpp"
#include "common/output_folder.hpp"

#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <set>

namespace diaphragm::app {

namespace {

struct Args {
  std::string config, out;
  std::vector<std::string> set;
  bool quiet = false, verbose = false, no_fields = false, check = false, strict = false;
  int threads = -1;  // -1: as configured ([solver] threads)
  std::string units = "paper";
};

int characterise(const Args& args) {
  const std::vector<Override> overrides = overrides_of(args.set);
  calib::Case c = calib::build_case(args.config, overrides);
  calib::mesh_case(c);
  if (args.threads >= 0)
    for (auto& d : c.diaphragms) d.setup.solver.threads = args.threads;
  if (args.check) {
    // Everything is read, checked and meshed; nothing is solved or written.
    std::printf("diaphragm characterise %s: the configuration is valid\n", args.config.c_str());
    for (const auto& d : c.diaphragms)
      std::printf("  %s (%s, %s load case): %zu elements, %zu boundary elements, %zu nodes\n", d.name().c_str(),
                  d.kind.c_str(), calib::to_string(d.options.load_case), d.setup.mesh->element_count(),
                  d.setup.mesh->edges.size(), d.setup.mesh->nodes.size());
    if (c.amplifier)
      std::printf("  amplifier pair: %s drives %s\n", c.amplifier->driver.c_str(), c.amplifier->driven.c_str());
    return 0;
  }
  OutputFolder out(args.out);  // an --out that cannot be written is found before the solve

  Progress progress(args.quiet, args.verbose);
  for (const auto& d : c.diaphragms)
    progress.say(d.name() + ": " + std::to_string(d.setup.mesh->element_count()) + " elements, " +
                 std::to_string(d.setup.mesh->edges.size()) + " boundary elements");
  StateCapture capture(!args.no_fields);
  calib::Observer obs;
  obs.on_state = [&](const calib::DiaphragmCase& d, const fem::AxisymmetricSolid& solid, const fem::Vector& x,
                     const calib::SweepRow* row) { capture(d, solid, x, row); };
  obs.on_restart = [&](const calib::DiaphragmCase& d) { capture.forget(d.name()); };
  obs.on_station = [&](const calib::DiaphragmCase& d, int sweep, const fem::AxisymmetricSolid& solid,
                       const fem::Vector& x, const calib::SweepRow& row) { capture.station(d, sweep, solid, x, row); };
  obs.on_sweep_restart = [&](const calib::DiaphragmCase& d, int sweep) { capture.forget(d.name(), sweep); };
  obs.progress = [&](const std::string& what, int step, double t, double dt, const fem::NewtonSummary& s) {
    progress.attempt(what, step, t, dt, s);
  };
  obs.note = [&](const std::string& line) { progress.say(line); };
  // A diaphragm's fields and pictures are staged as soon as its sweeps are done, while the others' still run
  // (the staging folder is discarded if anything fails). PLplot is not thread-safe: one diaphragm at a time.
  std::mutex staging;
  std::set<std::string> staged;
  std::map<std::string, std::string> captions;  // the shape plots' stations, for the report
  auto stage = [&](const calib::DiaphragmResult& d) {
    capture.write_fields(out, d.name);
    write_curve_plots(out, d);
    captions[d.name] = write_shape_plots(out, d.name, capture.shapes(d.name), d.coefficients.load_case, &d.coefficients);
    staged.insert(d.name);
  };
  obs.on_diaphragm = [&](const calib::DiaphragmCase&, const calib::DiaphragmResult& d) {
    std::lock_guard<std::mutex> lock(staging);
    stage(d);
  };
  FailedStates failed_states;
  obs.on_failed_state = [&](const calib::DiaphragmCase& d, int sweep, const fem::AxisymmetricSolid& solid,
                            const fem::Vector& x,
                            const calib::SweepResult& so_far) {
    if (sweep == 0) capture.materialize(d, solid);
    failed_states.add(d, sweep, solid, x, so_far);
  };
  const calib::Result r = calib::characterise(c, obs);
  const std::filesystem::path failed_dir = failed_folder(out);
  if (!r.ok()) {
    for (const calib::Failure* f : r.failures()) std::fprintf(stderr, "diaphragm: %s\n", f->message.c_str());
    const std::string kept = failed_states.write(failed_dir, c, capture, r);
    if (!kept.empty()) std::fprintf(stderr, "diaphragm: %s\n", kept.c_str());
    return 1;
  }

  // Every solve succeeded: write the rest, then move everything into place together.
  for (const auto& d : r.diaphragms)
    if (!staged.count(d.name)) stage(d);
  write_characterisation_files(out, c, r, args.units == "si", &captions);
  out.commit();
  // A failed run's diagnostics describe a case that now solves: they would only mislead.
  std::error_code ec;
  std::filesystem::remove_all(failed_dir, ec);
  std::fputs(characterisation_summary(c, r, args.out, !args.no_fields).c_str(), stdout);
  if (args.strict) {
    const std::vector<std::string> failed = failed_design_checks(r);
    for (const auto& f : failed) std::fprintf(stderr, "diaphragm: --strict: %s\n", f.c_str());
    if (!failed.empty()) return kExitDesignCheck;
  }
  return 0;
}

}  // namespace

Command add_characterise_command(CLI::App& app) {
  auto args = std::make_shared<Args>();
  Command c;
  c.sub = app.add_subcommand("characterise",
                             "Characterise diaphragms: stroke sweeps or pressure ramps, k/kv fits, "
                             "effective areas, stress check; kp1, kp2 and the dynamic model's "
                             "parameter file for an amplifier pair");
  c.sub
      ->add_option("config", args->config,
                   "TOML file ([rd], [cd], [[profile]], [mesh], [material], [characterise.NAME], [amplifier], ...)")
      ->required()
      ->check(CLI::ExistingFile);
  auto* out = c.sub->add_option("--out", args->out,
                                "output directory, required unless --check (replaced as a whole when the run "
                                "succeeds)");
  auto* check = c.sub->add_flag("--check", args->check,
                                "read, check and mesh the configuration, then stop: no solve, nothing written");
  out->excludes(check);
  add_set_option(c.sub, args->set);
  add_quiet_flag(c.sub, args->quiet);
  c.sub->add_flag("--verbose,-v", args->verbose, "every load-step attempt on stderr (default: a line per station)");
  c.sub->add_flag("--no-fields", args->no_fields, "skip the VTU field files");
  c.sub->add_option("--units", args->units,
                    "units of params.m: paper (N/mm, mm^3/mm, the rest SI; as params.json) or si (N/m, m^2)")
      ->check(CLI::IsMember({"paper", "si"}));
  c.sub->add_flag("--strict", args->strict,
                  "exit 3 when a design check fails (a stress check FAIL or a crease inside the stroke); the "
                  "results are written all the same");
  c.sub->add_option("--threads", args->threads, "threads for assembly (0: one per core; default [solver] threads)")
      ->check(CLI::Range(0, 256));
  c.run = [args] {
    if (!args->check && args->out.empty())
      throw ConfigError("--out DIR is required (or --check to only check the input)");
    return characterise(*args);
  };
  return c;
}

}  // namespace diaphragm::app
