// `diaphragm config-keys`: every configuration key the readers accept, with its type, default, accepted
// values and description, from the declarations the readers make as they read (common/config.hpp,
// KeyCatalogue). The files given are read by the readers their tables call for, as the commands would read
// them; what they declare is the list. docs/configuration.md's reference is this command's output over the
// shipped examples (a test compares them).
#include "app/command.hpp"
#include "app/dynamics_command.hpp"
#include "app/mesh_command.hpp"
#include "app/verify_command.hpp"
#include "calib/amplifier_study.hpp"
#include "calib/calibration.hpp"
#include "calib/case_config.hpp"
#include "calib/grid_study.hpp"
#include "calib/static_dataset.hpp"
#include "calib/study.hpp"
#include "common/config.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>

namespace diaphragm::app {

namespace fs = std::filesystem;

namespace {

struct ConfigKeysArgs {
  std::vector<std::string> paths;
  bool markdown = false;
};

// The files to read: each path a file, or a folder's *.toml and its subfolders' dataset.toml; sorted.
std::vector<std::string> files_of(const std::vector<std::string>& paths) {
  std::vector<std::string> out;
  for (const auto& p : paths) {
    if (!fs::is_directory(p)) {
      out.push_back(p);
      continue;
    }
    for (const auto& e : fs::directory_iterator(p)) {
      if (e.is_regular_file() && e.path().extension() == ".toml") out.push_back(e.path().string());
      if (e.is_directory() && fs::exists(e.path() / "dataset.toml")) out.push_back((e.path() / "dataset.toml").string());
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

// The kinds of file the readers take, in the order the reference lists them.
const std::vector<std::string>& kinds() {
  static const std::vector<std::string> k{
      "characterisation file (characterise, mesh, grid-study, calibrate, amplifier, export-inp)",
      "dynamics file (dynamics)", "study file (study)", "verification file (verify)",
      "static dataset (diagnose --data DIR: DIR/dataset.toml)"};
  return k;
}

// Read one file with the readers its tables call for, recording into the catalogue of its kind; returns
// what it was read as ("" when it is no configuration of its own).
std::string read_with_its_readers(const std::string& path, std::vector<KeyCatalogue>& catalogues) {
  toml::table doc;
  try {
    doc = toml::parse_file(path);
  } catch (const toml::parse_error& e) {
    throw ConfigError(path + ": malformed TOML: " + std::string(e.description()));
  }
  auto has = [&](const char* t) { return doc.contains(t); };
  auto recording = [&](std::size_t kind) { return KeyCatalogue::Recording(catalogues[kind]); };
  if (fs::path(path).filename() == "dataset.toml") {
    const std::string dir = fs::path(path).parent_path().string();
    if (!calib::is_static_dataset(dir)) return "";  // a dynamic dataset: read by toml++ alone
    const auto r = recording(4);
    (void)calib::read_static_dataset(dir);
    return "static dataset";
  }
  if (has("study")) {
    const auto r = recording(2);
    (void)calib::read_study(path);
    return "study";
  }
  if (has("verify")) {
    const auto r = recording(3);
    ConfigTable root = ConfigTable::parse_file(path);
    read_verify_config(root);
    return "verify";
  }
  if (has("input") || has("sweep") || has("integrator") || has("sensitivity") || has("params")) {
    const auto r = recording(1);
    ConfigTable root = ConfigTable::parse_file(path);
    read_dynamics_config(root, path);
    return "dynamics";
  }
  bool case_file = false;
  for (const auto& t : calib::case_tables()) case_file = case_file || has(t.c_str());
  if (!case_file) return "";  // data another file names (measurements): read through that file
  const auto r = recording(0);
  ConfigTable root = ConfigTable::parse_file(path);
  if (!has("characterise") && !has("grid_study") && !has("calibrate") && !has("amplifier")) {
    (void)read_mesh_config(root);
    return "mesh";
  }
  std::string as = "case";
  if (has("calibrate")) {
    (void)calib::read_calibration(root, path, root.source_text(), {});
    as += " + calibration";
  }
  if (has("grid_study")) {
    (void)calib::read_grid_study(root, path, {});
    as += " + grid study";
  }
  if (const auto* a = doc["amplifier"].as_table(); a && (a->contains("map") || a->contains("chamber"))) {
    (void)calib::read_amplifier_plan(root, path);
    as += " + amplifier";
  }
  (void)calib::read_case(root);
  return as;
}

int config_keys(const ConfigKeysArgs& a) {
  std::vector<KeyCatalogue> catalogues(kinds().size());
  std::vector<std::string> read, skipped;
  for (const auto& f : files_of(a.paths)) {
    const std::string as = read_with_its_readers(f, catalogues);
    const std::string name = fs::path(f).lexically_normal().generic_string();
    (as.empty() ? skipped : read).push_back(as.empty() ? name : name + " (" + as + ")");
  }
  // A profile's tables are named after it: one entry for any name.
  for (auto& c : catalogues) {
    KeyCatalogue named;
    for (KeyDeclaration d : c.keys()) {
      for (const char* table : {"characterise.", "reference."}) {
        const std::string t = table;
        if (d.key.rfind(t, 0) != 0) continue;
        const std::size_t dot = d.key.find('.', t.size());
        const std::string name = d.key.substr(t.size(), dot - t.size());
        if (dot != std::string::npos && name != "rd" && name != "cd" && name != "amplifier")
          d.key = t + "NAME" + d.key.substr(dot);
      }
      named.add(std::move(d));
    }
    c = std::move(named);
  }
  std::size_t n = 0;
  for (const auto& c : catalogues) n += c.keys().size();
  if (a.markdown) {
    std::printf("%zu keys, as the readers declare them reading", n);
    for (std::size_t i = 0; i < read.size(); ++i) std::printf("%s %s", i ? "," : "", read[i].c_str());
    std::printf(".\n");
  }
  for (std::size_t k = 0; k < kinds().size(); ++k) {
    if (catalogues[k].keys().empty()) continue;
    if (a.markdown)
      std::printf("\n### Keys of a %s\n\n%s", kinds()[k].c_str(), catalogues[k].markdown().c_str());
    else
      std::printf("# %s\n%s", kinds()[k].c_str(), catalogues[k].text().c_str());
  }
  for (const auto& s : skipped)
    std::fprintf(stderr, "config-keys: %s: not a configuration of its own (data another file names, or a dynamic "
                 "dataset, docs/commands/diagnose.md): skipped\n", s.c_str());
  return kExitCompleted;
}

}  // namespace

Command add_config_keys_command(CLI::App& app) {
  auto a = std::make_shared<ConfigKeysArgs>();
  Command c;
  c.sub = app.add_subcommand("config-keys",
                             "Every configuration key the readers accept (type, default, accepted values, "
                             "description), as the files given declare them");
  c.sub->add_option("paths", a->paths, "configuration files, or folders of them (*.toml and */dataset.toml)")
      ->required()
      ->check(CLI::ExistingPath);
  c.sub->add_flag("--markdown", a->markdown, "a Markdown table (docs/configuration.md's reference)");
  c.run = [a] { return config_keys(*a); };
  return c;
}

}  // namespace diaphragm::app
