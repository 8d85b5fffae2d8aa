// `diaphragm diagnose --params PARAMS.json --data DATASET_DIR --out DIR`: reads the parameter file and the
// measured dataset, runs the discrepancy workflow (dynamics/diagnose/diagnose.hpp), writes diagnosis.json,
// params_updated.json, gaps.csv, report.md with its pictures and provenance.json (diagnose_output.hpp).
// Nothing physical here.
#include <cstdio>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>

#include "app/command.hpp"
#include "app/diagnose_output.hpp"
#include "app/progress.hpp"
#include "common/atomic_file.hpp"
#include "common/config.hpp"
#include "common/error.hpp"
#include "common/format.hpp"
#include "common/output_folder.hpp"
#include "common/provenance.hpp"
#include "dynamics/diagnose/diagnose.hpp"
#include "dynamics/effects.hpp"
#include "dynamics/parameter_file.hpp"
#include "version.hpp"

namespace diaphragm::app {

namespace {

struct DiagnoseArgs {
  std::string params, data, out;
  std::vector<std::string> candidates, recalibrate, uncertainty;
  int max_effects = 3, threads = 2;
  bool quiet = false;
};

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ",") + x;
  return s;
}

int diagnose_command(const DiagnoseArgs& a) {
  const dynamics::ParameterSet given = dynamics::read_parameter_file(a.params);
  const diagnose::Dataset data = diagnose::read_dataset(a.data);

  diagnose::DiagnoseOptions o;
  o.threads = a.threads;
  o.max_effects = a.max_effects;
  for (const auto& id : a.candidates) {
    const dynamics::Effect* e = dynamics::find_effect(id);
    if (!e || e->paper) {
      std::string all;
      for (const auto& x : dynamics::added_effect_ids()) all += (all.empty() ? "" : ", ") + x;
      throw ConfigError("command line: option '--candidates': '" + id + "' is not an added effect (" + all + ")");
    }
    o.candidates.push_back(id);
  }
  for (const auto& n : a.recalibrate) {
    const dynamics::ParameterSpec* s = dynamics::find_parameter(n);
    if (!s || !dynamics::find_effect(s->effect)->paper)
      throw ConfigError("command line: option '--recalibrate': '" + n + "' is not a parameter of the paper's model");
    o.recalibrate.push_back(n);
  }
  // Uncertainties: the dataset's [uncertainty] table, then the command line.
  auto set_uncertainty = [&](const std::string& where, const std::string& name, const std::string& text) {
    const dynamics::ParameterSpec* s = dynamics::find_parameter(name);
    if (!s || !dynamics::find_effect(s->effect)->paper)
      throw ConfigError(where + "'" + name + "' is not a nominal parameter (Table 6 symbols and ks)");
    dynamics::Uncertainty u;
    if (!diagnose::parse_uncertainty(text, u))
      throw ConfigError(where + "'" + name + " = " + text +
                        "': expected a relative uncertainty (\"5%\") or a factor "
                        "(\"x3\")");
    o.uncertainty[name] = u;
  };
  for (const auto& u : data.uncertainty)
    set_uncertainty(u.where + ": key 'uncertainty." + u.name + "': ", u.name, u.text);
  for (const auto& u : a.uncertainty) {
    const auto eq = u.find('=');
    if (eq == std::string::npos)
      throw ConfigError("command line: option '--uncertainty': '" + u + "': expected NAME=5% or NAME=x3");
    set_uncertainty("command line: option '--uncertainty': ", u.substr(0, eq), u.substr(eq + 1));
  }
  Progress progress(a.quiet);
  o.progress = [&](const std::string& s) { progress.say(s); };
  std::optional<OutputFolder> folder;
  if (!a.out.empty()) folder.emplace(a.out);  // an --out that cannot be written is found before the work

  const diagnose::Diagnosis d = diagnose::diagnose(data, given, o);
  progress.say("time: " + format("%.1f", d.wall_seconds) + " s wall; simulation " +
               format("%.1f", d.timing.simulation) + " s (" + std::to_string(d.timing.runs) + " runs), gradients " +
               format("%.1f", d.timing.gradients) + " s (" + std::to_string(d.timing.sensitivity_runs) +
               " runs with sensitivities), optimisation " + format("%.2f", d.timing.optimisation) + " s");
  std::fputs(summary_text(d).c_str(), stdout);
  if (!folder) return 0;

  // Provenance: the inputs as given with their hashes, the options (no configuration file here).
  Provenance prov;
  prov.tool = std::string("diaphragm ") + kVersion;
  prov.input_path = a.params;
  prov.input_hash = "fnv1a64:" + hash_hex(slurp(a.params));
  std::string data_hash;
  for (const auto& e : data.experiments) data_hash += e.id + ":" + hash_hex(slurp(e.file)) + " ";
  const std::string dataset_toml = (std::filesystem::path(a.data) / "dataset.toml").string();
  prov.note("dataset",
            a.data + " (" + data.name + "; dataset.toml fnv1a64:" +
                (std::filesystem::exists(dataset_toml) ? hash_hex(slurp(dataset_toml)) : std::string("none")) + ")");
  prov.note("dataset files", data_hash);
  prov.note("options",
            "candidates=" + (a.candidates.empty() ? std::string("all") : joined(a.candidates)) +
                " recalibrate=" + (a.recalibrate.empty() ? std::string("identified") : joined(a.recalibrate)) +
                " uncertainty=" + (a.uncertainty.empty() ? std::string("declared") : joined(a.uncertainty)) +
                " max_effects=" + std::to_string(a.max_effects));
  prov.note("integrator", o.integrator.describe());
  prov.note("optimiser", "Ipopt (Gauss-Newton Hessian, forward sensitivities by CVODES)");
  prov.resolved_config = "";
  prov.case_hash = "fnv1a64:" + hash_hex(prov.input_hash + data_hash + joined(a.candidates) + joined(a.recalibrate) +
                                         joined(a.uncertainty) + std::to_string(a.max_effects));
  for (const auto& w : stroke_warnings_of(d, a.params)) std::fprintf(stderr, "diaphragm: warning: %s\n", w.c_str());
  write_diagnosis_files(*folder, d, a.params, prov);
  write_text_atomically(folder->path("provenance.json"), prov.to_json().dump(2) + "\n");
  folder->commit();
  progress.say("wrote " + a.out +
               ": diagnosis.json, params_updated.json, gaps.csv, report.md and its pictures, "
               "provenance.json");
  return 0;
}

}  // namespace

Command add_diagnose_command(CLI::App& app) {
  auto a = std::make_shared<DiagnoseArgs>();
  Command c;
  c.sub = app.add_subcommand("diagnose",
                             "Find where the dynamic model and measurements disagree, name the missing effect, add "
                             "it and show the gap shrink (the discrepancy workflow)");
  c.sub->add_option("--params", a->params, "parameter file (JSON with a dynamic_model object)")
      ->required()
      ->check(CLI::ExistingFile);
  c.sub->add_option("--data", a->data, "measured dataset: a folder with dataset.toml and its CSV files")
      ->required()
      ->check(CLI::ExistingDirectory);
  c.sub->add_option("--out", a->out, "folder for diagnosis.json, params_updated.json, gaps.csv, report.md");
  c.sub->add_option("--candidates", a->candidates, "effects to try (comma-separated; default: every added effect)")
      ->delimiter(',');
  c.sub
      ->add_option("--recalibrate", a->recalibrate,
                   "nominal parameters to recalibrate (comma-separated; default: those the data identify)")
      ->delimiter(',');
  c.sub->add_option("--uncertainty", a->uncertainty,
                    "NAME=5% or NAME=x3: a nominal parameter's uncertainty (repeatable)");
  c.sub->add_option("--max-effects", a->max_effects, "effects to add at most (default 3)")->check(CLI::Range(0, 6));
  c.sub->add_option("--threads", a->threads, "threads for the simulations (default 2)")->check(CLI::Range(1, 64));
  c.sub->add_flag("--quiet,-q", a->quiet, "no progress on stderr");
  c.run = [a] { return diagnose_command(*a); };
  return c;
}

}  // namespace diaphragm::app
