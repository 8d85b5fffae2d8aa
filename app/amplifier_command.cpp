// `diaphragm amplifier CONFIG.toml --out DIR [--jobs N] [--reuse DIR] [--set ...]`: the coupled amplifier's
// static behaviour predicted from the diaphragms' geometry (calib/amplifier_study.hpp): the response sweeps
// (independent jobs), the surfaces, the FAR map, critical curves, initial volume, the coupled FE check and the
// comparison with measurements; written all or nothing (amplifier_files.hpp).
#include "app/amplifier_files.hpp"
#include "app/command.hpp"
#include "app/progress.hpp"
#include "calib/case_config.hpp"
#include "fem/solver_config.hpp"
#include "common/error.hpp"
#include "common/format.hpp"
#include "common/output_folder.hpp"
#include "common/parallel_for.hpp"

#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdlib>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>

namespace diaphragm::app {

namespace {

namespace fs = std::filesystem;

struct Args {
  std::string config, out, reuse;
  std::vector<std::string> set;
  int jobs = 0;
  bool quiet = false, no_check = false;
};

// What the responses depend on: the two diaphragms' designs, meshes and solver, and the response grid's
// settings. A --reuse folder must carry the same.
std::string response_hash(const calib::Case& c, const calib::AmplifierPlan& p) {
  std::string t;
  for (const std::string& n : {c.amplifier->driver, c.amplifier->driven}) {
    const calib::DiaphragmCase* d = c.find(n);
    t += n + " " + d->design_hash + " " + d->meshing.description + " " + std::to_string(d->setup.mesh->element_count()) +
         " " + fem::describe(d->setup.solver) + "\n";
  }
  for (double v : p.pressures) t += num(v, 17) + ",";
  double angle = 0;
  for (double a : p.map.angles_deg) angle = std::max(angle, a);
  t += format("\nprobe %.17g margin %.17g steps %.17g %.17g strokes %.17g %.17g %.17g %.17g", p.probe_pressure_MPa,
              p.pressure_margin, p.driver_step_mm, p.driven_step_mm, p.driver_stroke[0], p.driver_stroke[1],
              p.driven_stroke[0], p.driven_stroke[1]);
  if (p.pressures.empty())  // the estimate uses these
    t += format(" x1max %.17g angle %.17g dV/deg %.17g C %.17g", p.map.x1_mm.back(), angle,
                p.map.shaft.volume_per_degree_mm3(), p.chamber.compliance());
  return "fnv1a64:" + hash_hex(t);
}

std::vector<calib::ResponseSample> as_written(std::vector<calib::ResponseSample> s) {
  auto round = [](double& v) { v = std::strtod(format("%.9g", v).c_str(), nullptr); };
  for (auto& a : s) {
    round(a.x_mm), round(a.p_MPa), round(a.F_N), round(a.V_mm3), round(a.W_mJ);
    a.max_von_mises_MPa = std::strtod(format("%.6g", a.max_von_mises_MPa).c_str(), nullptr);
  }
  return s;
}

// The responses of the earlier run in --reuse (which must have this run's response hash), its pressure grid and
// its sweeps' failures; returns its amplifier.json.
nlohmann::json reuse_responses(const Args& args, AmplifierRun& run, Progress& progress) {
  const std::string rd = run.c->amplifier->driver, cd = run.c->amplifier->driven;
  nlohmann::json previous;
  const fs::path dir = args.reuse;
  const fs::path meta = dir / "amplifier.json";
  std::ifstream in(meta);
  if (!in) throw InputError("--reuse", "no " + meta.string() + ": give the folder of an earlier amplifier run");
  try {
    previous = nlohmann::json::parse(in);
  } catch (const std::exception& e) {
    throw InputError("--reuse", meta.string() + ": not readable JSON (" + e.what() + ")");
  }
  const std::string h = previous.value("response_hash", "");
  if (h != run.response_hash)
    throw InputError("--reuse", args.reuse + " holds the responses of another design or response grid (response hash " +
                                    h + ", this run's " + run.response_hash + "); run without --reuse");
  run.driver_samples = read_response_csv((dir / (rd + "_response.csv")).string());
  run.driven_samples = read_response_csv((dir / (cd + "_response.csv")).string());
  run.reused_from = args.reuse;
  const auto& pr = previous["pressures"];
  run.estimate.grid = pr.value("grid_MPa", std::vector<double>{});
  run.estimate.p_max_MPa = pr.value("p_max_estimate_MPa", 0.0);
  run.estimate.how = pr.value("how", std::string());
  run.sweep_failures = previous.value("sweep_failures", std::vector<std::string>{});
  progress.say("amplifier: reusing the FE responses of " + args.reuse);
  return previous;
}

// The response sweeps of both diaphragms, run here: the pressure grid, the failures, the samples.
void sweep_responses(const calib::Case& c, const calib::AmplifierPlan& plan, AmplifierRun& run, Progress& progress) {
  const std::string rd = c.amplifier->driver, cd = c.amplifier->driven;
  progress.say("amplifier: response sweeps of " + rd + " and " + cd + ", " +
               std::to_string(resolve_threads(plan.jobs)) + " at once");
  calib::ResponseData data = calib::run_response_sweeps(c, plan, [&](const std::string& l) { progress.say("  " + l); });
  run.estimate = data.estimate;
  run.sweep_failures = data.failures;
  // As written to the response CSVs (9 digits, far below the FE's accuracy): a run that reuses them then
  // computes exactly what this one does.
  run.driver_samples = as_written(calib::response_samples(data.driver));
  run.driven_samples = as_written(calib::response_samples(data.driven));
}

// The earlier run's FE check (`previous`: its amplifier.json, null without --reuse) taken into run.checks when
// it checked the plan's points; returns whether it did.
bool reuse_checks(nlohmann::json& previous, const calib::AmplifierPlan& plan, AmplifierRun& run) {
  bool reused_checks = false;
  if (!previous.is_null() && previous.contains("fe_check") && previous["fe_check"].size() == plan.check_points.size()) {
    reused_checks = true;
    for (std::size_t i = 0; i < plan.check_points.size(); ++i) {
      const auto& e = previous["fe_check"][i];
      calib::CoupledCheck k;
      k.x1_mm = e.value("x1_mm", 0.0), k.x2_set_mm = e.value("x2_set_mm", 0.0);
      if (k.x1_mm != plan.check_points[i][0] || k.x2_set_mm != plan.check_points[i][1]) reused_checks = false;
      k.ok = e.value("ok", false);
      if (k.ok) {
        k.fe.ok = true;
        k.fe.p_MPa = e["fe"]["p_MPa"], k.fe.F1_N = e["fe"]["F1_N"], k.fe.F2_N = e["fe"]["F2_N"];
        k.surface.p_MPa = e["surface"]["p_MPa"], k.surface.F1_N = e["surface"]["F1_N"], k.surface.F2_N = e["surface"]["F2_N"];
        k.rel_p = e["rel"]["p"], k.rel_F1 = e["rel"]["F1"], k.rel_F2 = e["rel"]["F2"];
        k.fe_solves = e.value("fe_solves", 0);
      } else {
        k.why = e.value("why", std::string());
      }
      run.checks.push_back(k);
    }
    if (!reused_checks) run.checks.clear();
  }
  return reused_checks;
}

// The coupled FE check at the plan's points: independent jobs, each running its two FE solves side by side.
void run_fe_checks(const calib::Case& c, const calib::AmplifierPlan& plan, const calib::SampledResponse& driver,
                   const calib::SampledResponse& driven, AmplifierRun& run, Progress& progress) {
  progress.say("amplifier: the coupled FE check at " + std::to_string(plan.check_points.size()) + " points");
  run.checks.resize(plan.check_points.size());
  parallel_for(plan.check_points.size(), std::max(1, resolve_threads(plan.jobs) / 2), [&](std::size_t i) {
    run.checks[i] = calib::coupled_fe_check(c, plan, driver, driven, plan.check_points[i][0], plan.check_points[i][1]);
  });
}

int amplifier(const Args& args) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<Override> overrides = overrides_of(args.set);
  ConfigTable root = ConfigTable::parse_file(args.config, overrides);
  calib::AmplifierPlan plan = calib::read_amplifier_plan(root, args.config);
  calib::Case c = calib::read_case(root);
  calib::mesh_case(c);
  if (!c.amplifier)
    throw ConfigError(args.config + ": the amplifier needs a pair of diaphragms ([rd] and [cd], or [amplifier] "
                                    "driver and driven)");
  plan.jobs = args.jobs;
  OutputFolder out(args.out);
  Progress progress(args.quiet);

  AmplifierRun run;
  run.c = &c, run.plan = &plan;
  run.response_hash = response_hash(c, plan);
  nlohmann::json previous;
  if (!args.reuse.empty())
    previous = reuse_responses(args, run, progress);
  else
    sweep_responses(c, plan, run, progress);
  for (const auto& f : run.sweep_failures) progress.say("  note: " + f);
  std::unique_ptr<calib::SampledResponse> driver, driven;
  try {
    driver = std::make_unique<calib::SampledResponse>(run.driver_samples, plan.extrapolate_mm);
    driven = std::make_unique<calib::SampledResponse>(run.driven_samples, plan.extrapolate_mm);
  } catch (const InputError& e) {
    std::fprintf(stderr, "diaphragm: amplifier: the response sweeps left too little to interpolate (%s); see the "
                         "sweep failures above\n", e.problem().c_str());
    return kExitNoResult;
  }
  run.driver_holdout = calib::hold_out_errors(run.driver_samples);
  run.driven_holdout = calib::hold_out_errors(run.driven_samples);
  progress.say("amplifier: the map, " + std::to_string(plan.map.x1_mm.size() * plan.map.x2_set_mm.size() *
                                                       plan.map.angles_deg.size()) + " points");
  run.analysis = calib::analyse_amplifier(plan, *driver, *driven);

  // The FE check: reused with the responses when the earlier run checked the same points.
  const bool reused_checks = reuse_checks(previous, plan, run);
  if (!reused_checks && !args.no_check && !plan.check_points.empty())
    run_fe_checks(c, plan, *driver, *driven, run, progress);
  run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  write_amplifier_files(out, run);
  out.commit();
  std::fputs(amplifier_summary(run, args.out).c_str(), stdout);
  return kExitCompleted;
}

}  // namespace

Command add_amplifier_command(CLI::App& app) {
  auto args = std::make_shared<Args>();
  Command c;
  c.sub = app.add_subcommand("amplifier",
                             "The coupled amplifier's static behaviour from the diaphragms' FE: FAR map, critical "
                             "curves, initial volume, a coupled FE check, the comparison with measured data");
  c.sub->add_option("config", args->config, "TOML file (a characterisation file; [amplifier.chamber], [amplifier.map], "
                                            "[amplifier.response])")
      ->required()
      ->check(CLI::ExistingFile);
  c.sub->add_option("--out", args->out, "output directory (replaced as a whole when the run succeeds)")->required();
  add_set_option(c.sub, args->set);
  c.sub->add_option("--jobs", args->jobs, "FE sweeps at once (0: one per core)")->check(CLI::Range(0, 256));
  c.sub->add_option("--reuse", args->reuse,
                    "take the FE responses (and the FE check) from an earlier run's folder with the same response "
                    "hash instead of sweeping again")
      ->check(CLI::ExistingDirectory);
  c.sub->add_flag("--no-fe-check", args->no_check, "skip the coupled FE check");
  add_quiet_flag(c.sub, args->quiet);
  c.run = [args] { return amplifier(*args); };
  return c;
}

}  // namespace diaphragm::app
