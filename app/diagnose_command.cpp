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
#include "app/diagnose_static_output.hpp"
#include "calib/static_diagnosis.hpp"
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
#include "app/amplifier_files.hpp"
#include "version.hpp"

namespace diaphragm::app {

namespace {

struct DiagnoseArgs {
  std::string params, data, out;
  std::vector<std::string> candidates, recalibrate, uncertainty;
  int max_effects = 3, threads = 2;
  bool quiet = false;
};

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ",") + x;
  return s;
}

// A static dataset: the coupled amplifier's static model from the response data the dataset names.
int diagnose_static_command(const DiagnoseArgs& a) {
  if (!a.params.empty())
    throw ConfigError("command line: option '--params': a static dataset names its model in dataset.toml [model]");
  if (!a.recalibrate.empty() || !a.uncertainty.empty())
    throw ConfigError("command line: options '--recalibrate' and '--uncertainty' are for dynamic datasets (a static "
                      "one sets uncertainties in dataset.toml [uncertainty])");
  const calib::StaticDataset data = calib::read_static_dataset(a.data);
  calib::StaticDiagnoseOptions o;
  o.threads = a.threads;
  o.max_effects = a.max_effects;
  for (const auto& id : a.candidates) {
    const calib::StaticEffect* e = calib::find_static_effect(id);
    if (!e || e->nominal) {
      std::string all;
      for (const auto& x : calib::added_static_effect_ids()) all += (all.empty() ? "" : ", ") + x;
      throw ConfigError("command line: option '--candidates': '" + id + "' is not a static effect (" + all + ")");
    }
    o.candidates.push_back(id);
  }
  Progress progress(a.quiet);
  o.progress = [&](const std::string& s) { progress.say(s); };
  std::optional<OutputFolder> folder;
  if (!a.out.empty()) folder.emplace(a.out);
  const auto samples = [&](const std::string& path) {
    try {
      return read_response_csv(path);
    } catch (const InputError& e) {
      throw ConfigError(data.file + ": key 'model': " + e.what());
    }
  };
  const calib::SampledResponse driver(samples(data.driver_response), data.extrapolate_mm);
  const calib::SampledResponse driven(samples(data.driven_response), data.extrapolate_mm);
  const calib::StaticDiagnosis d = calib::diagnose_static(data, driver, driven, o);
  std::fputs(static_summary_text(d).c_str(), stdout);
  if (!folder) return 0;
  Provenance prov;
  prov.tool = std::string("diaphragm ") + kVersion;
  prov.input_path = a.data;
  prov.input_hash = data.input_hash;
  prov.note("dataset", a.data + " (" + data.name + "; dataset.toml, its record files and the response files)");
  prov.note("model", "coupled amplifier, static (calib/static_model.hpp); responses " + data.driver_response + ", " +
                         data.driven_response + "; extrapolate " + num(data.extrapolate_mm) + " mm");
  prov.note("options", "candidates=" + (a.candidates.empty() ? std::string("all") : joined(a.candidates)) +
                           " max_effects=" + std::to_string(a.max_effects));
  prov.note("optimiser", "bounded Levenberg-Marquardt, central-difference Jacobian");
  prov.case_hash = "fnv1a64:" + hash_hex(data.input_hash + joined(a.candidates) + std::to_string(a.max_effects));
  write_static_diagnosis_files(*folder, d, data, prov);
  write_text_atomically(folder->path("provenance.json"), prov.to_json().dump(2) + "\n");
  folder->commit();
  progress.say("wrote " + a.out + ": diagnosis.json, observations.csv, static_params.json, report.md, "
               "static_gaps.png/svg, provenance.json");
  return 0;
}

int diagnose_command(const DiagnoseArgs& a) {
  if (calib::is_static_dataset(a.data)) return diagnose_static_command(a);
  if (a.params.empty())
    throw ConfigError("command line: option '--params': required for a dynamic dataset (the parameter file)");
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
  prov.input_hash = "fnv1a64:" + hash_hex(file_text(a.params));
  std::string data_hash;
  for (const auto& e : data.experiments) data_hash += e.id + ":" + hash_hex(file_text(e.file)) + " ";
  const std::string dataset_toml = (std::filesystem::path(a.data) / "dataset.toml").string();
  prov.note("dataset",
            a.data + " (" + data.name + "; dataset.toml fnv1a64:" +
                (std::filesystem::exists(dataset_toml) ? hash_hex(file_text(dataset_toml)) : std::string("none")) + ")");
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
                             "Find where the model and measurements disagree (dynamic or static data), name the "
                             "missing effect, add it and show the gap shrink (the discrepancy workflow)");
  c.sub->add_option("--params", a->params,
                    "parameter file (JSON with a dynamic_model object); not for a static dataset, which names its "
                    "model in dataset.toml")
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
  add_quiet_flag(c.sub, a->quiet);
  c.run = [a] { return diagnose_command(*a); };
  return c;
}

}  // namespace diaphragm::app
