// `diaphragm export-inp CONFIG.toml --out DIR [--level NAME] [--dialect calculix|abaqus] [--set KEY=VALUE]`:
// every diaphragm of the case as an input deck (calib/inp_export.hpp), NAME.inp, the same mesh and stations
// our characterisation uses, for running in CalculiX (`ccx -i NAME`) or Abaqus. Nothing physical here.
#include <algorithm>
#include <cstdio>
#include <memory>

#include "app/command.hpp"
#include "app/progress.hpp"
#include "calib/case_config.hpp"
#include "calib/inp_export.hpp"
#include "common/atomic_file.hpp"
#include "common/error.hpp"
#include "common/format.hpp"
#include "common/output_folder.hpp"
#include "version.hpp"

namespace diaphragm::app {

namespace {

struct ExportArgs {
  std::string config, out, level, dialect = "calculix";
  std::vector<std::string> set;
  bool quiet = false;
};

int export_inp(const ExportArgs& a) {
  const std::vector<Override> overrides = overrides_of(a.set);
  calib::Case c = calib::build_case(a.config, overrides);
  if (!a.level.empty()) {
    calib::mesh_case(c);  // the file's own meshes are checked first, as without --level
    // The level as a scale on each diaphragm's own level_scale (the grid study's way), then the case again.
    std::vector<Override> with = overrides;
    for (const auto& d : c.diaphragms) {
      const mesh::GeometryConfig& g = d.meshing.geometry;
      const auto it = std::find_if(g.levels.begin(), g.levels.end(), [&](const auto& l) { return l.name == a.level; });
      if (it == g.levels.end()) {
        std::string names;
        for (const auto& l : g.levels) names += (names.empty() ? "" : ", ") + l.name;
        throw ConfigError("command line: option '--level': '" + d.name() + "' has no level " + a.level + " (its levels: " +
                          names + ")");
      }
      with.push_back(numeric_override(d.meshing.key + ".level_scale", g.mesh.level_scale * it->scale));
    }
    c = calib::build_case(a.config, with);
  }
  calib::mesh_case(c);
  const calib::InpDialect dialect = a.dialect == "abaqus" ? calib::InpDialect::abaqus : calib::InpDialect::calculix;
  OutputFolder out(a.out);
  Progress progress(a.quiet);
  const std::string header = std::string("diaphragm ") + kVersion + " export of " + a.config + " (input " +
                             c.provenance.input_hash + ", case " + c.provenance.case_hash + ")";
  for (const auto& d : c.diaphragms) {
    calib::InpDeck deck;
    try {
      deck = calib::inp_deck(d, c.material, dialect, header);
    } catch (const InputError& e) {
      throw ConfigError(a.config + ": diaphragm '" + d.name() + "': " + e.what());
    }
    write_text_atomically(out.path(d.name() + ".inp"), deck.text);
    progress.say("export-inp: " + d.name() + ".inp: " + std::to_string(deck.elements) + " elements, " +
                 std::to_string(deck.nodes) + " nodes, " + std::to_string(deck.stations_mm.size()) + " stations");
  }
  out.commit();
  return 0;
}

}  // namespace

Command add_export_inp_command(CLI::App& app) {
  auto a = std::make_shared<ExportArgs>();
  Command c;
  c.sub = app.add_subcommand("export-inp", "Write each diaphragm as a CalculiX or Abaqus input deck (the same mesh, "
                                           "material, supports, pressure and stations)");
  c.sub->add_option("config", a->config, "configuration file")->required()->check(CLI::ExistingFile);
  c.sub->add_option("--out", a->out, "folder for NAME.inp")->required();
  c.sub->add_option("--level", a->level, "mesh size level by name (default: the configured mesh)");
  c.sub->add_option("--dialect", a->dialect, "calculix (CAX6, CAX8R) or abaqus (CAX6H, CAX8H)")
      ->check(CLI::IsMember({"calculix", "abaqus"}));
  add_set_option(c.sub, a->set);
  add_quiet_flag(c.sub, a->quiet);
  c.run = [a] { return export_inp(*a); };
  return c;
}

}  // namespace diaphragm::app
