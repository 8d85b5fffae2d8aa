#include "calib/grid_study.hpp"
#include "fem/crease.hpp"

#include "calib/case_config.hpp"
#include "calib/characterisation.hpp"
#include "common/error.hpp"
#include "common/format.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace diaphragm::calib {

namespace {

// Which quantities a load case produces.
bool produces(GridLoad load, GridQuantity q) {
  switch (q) {
    case GridQuantity::k:
    case GridQuantity::kv: return load == GridLoad::sweep;
    case GridQuantity::displacement: return load == GridLoad::force;
    case GridQuantity::force: return load == GridLoad::stroke || load == GridLoad::pressure;
    default: return load != GridLoad::sweep;  // volume, max_von_mises at the load
  }
}

std::string choices(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace

const std::vector<QuantityInfo>& grid_quantities() {
  static const std::vector<QuantityInfo> q{
      {GridQuantity::displacement, "displacement", "mm", "displacement_mm"},
      {GridQuantity::force, "force", "N", "force_N"},
      {GridQuantity::volume, "volume", "mm3", "volume_mm3"},
      {GridQuantity::max_von_mises, "max_von_mises", "MPa", "max_von_mises_excl_MPa"},
      {GridQuantity::k, "k", "N/mm", "k_N_per_mm"},
      {GridQuantity::kv, "kv", "mm3/mm", "kv_mm3_per_mm"},
  };
  return q;
}

const QuantityInfo& info(GridQuantity q) {
  for (const auto& i : grid_quantities())
    if (i.id == q) return i;
  return grid_quantities().front();
}

std::string GridJob::id() const { return family + "_" + std::to_string(level + 1); }

GridStudyPlan read_grid_study(ConfigTable& root, const std::string& config_path, const std::vector<Override>& overrides) {
  GridStudyPlan p;
  p.config_path = config_path;
  p.overrides = overrides;
  auto t = root.subtable("grid_study");
  if (!t) root.fail("grid_study", "missing: a grid study needs a [grid_study] table (diaphragm, load, value, ...)");
  p.diaphragm = t->require_string("diaphragm", "the diaphragm studied (rd, cd or a profile's name)");
  const std::string load = t->get_string("load", "force",
                                         "force (N, force control), stroke (mm), pressure (MPa at a held shaft) or "
                                         "sweep (the diaphragm's [characterise] sweep, for k and kv)",
                                         {"force", "stroke", "pressure", "sweep"});
  p.load = load == "force" ? GridLoad::force : load == "stroke" ? GridLoad::stroke
         : load == "pressure" ? GridLoad::pressure : GridLoad::sweep;
  if (p.load != GridLoad::sweep) {
    const char* unit = p.load == GridLoad::force ? "N" : p.load == GridLoad::stroke ? "mm" : "MPa";
    p.value = t->require_number("value", std::string("the load, ") + unit, Range{-1e4, 1e4});
    if (p.value == 0) t->fail("value", "must not be 0: a study of the unloaded diaphragm measures nothing");
  } else if (t->has("value")) {
    t->fail("value", "not used with load = \"sweep\" (the sweep is [characterise." + p.diaphragm + "])");
  }
  std::vector<std::string> names;
  for (const auto& q : grid_quantities()) names.push_back(q.name);
  const std::vector<std::string> def =
      p.load == GridLoad::force ? std::vector<std::string>{"displacement"}
      : p.load == GridLoad::sweep ? std::vector<std::string>{"k", "kv"}
                                  : std::vector<std::string>{"force", "volume"};
  for (const std::string& q : t->get_strings("quantities", def, "quantities of interest")) {
    auto it = std::find(names.begin(), names.end(), q);
    if (it == names.end()) t->fail("quantities", "'" + q + "' is not a quantity; use " + choices(names));
    const GridQuantity id = grid_quantities()[static_cast<std::size_t>(it - names.begin())].id;
    if (!produces(p.load, id))
      t->fail("quantities", "the " + load + " load case does not produce '" + q + "'");
    if (std::find(p.quantities.begin(), p.quantities.end(), id) != p.quantities.end())
      t->fail("quantities", "'" + q + "' is listed twice");
    p.quantities.push_back(id);
  }
  if (p.quantities.empty()) t->fail("quantities", "give at least one quantity");
  if (t->has("scales") && t->has("sizes")) t->fail("sizes", "give scales or sizes, not both");
  if (t->has("scales")) {
    const auto s = t->get_numbers("scales", {}, "factors on the mesh's level_scale, coarse to fine", Range::open(0, 100));
    for (std::size_t i = 0; i < s.size(); ++i) p.levels.push_back({std::to_string(i + 1), s[i], 0});
  } else if (t->has("sizes")) {
    const auto s = t->get_numbers("sizes", {}, "element sizes (mm), coarse to fine", Range::open(0, 100));
    for (std::size_t i = 0; i < s.size(); ++i) p.levels.push_back({std::to_string(i + 1), 0, s[i]});
  }
  const auto families = t->get_strings("families", {"triangle"},
                                       "element families: triangle (CGAL, P2/P1), quadrilateral (mapped, Q2/Q1)");
  for (const auto& f : families) {
    mesh::CellShape shape;
    if (!mesh::cell_shape_from_name(f, shape))
      t->fail("families", "'" + f + "' is not an element family; use triangle or quadrilateral");
    if (std::count(families.begin(), families.end(), f) > 1) t->fail("families", "'" + f + "' is listed twice");
  }
  if (families.empty()) t->fail("families", "give at least one element family");
  p.families = families;
  p.deviation_threshold = t->get_number("deviation_threshold", p.deviation_threshold,
                                        "largest deviation from the next finer level for the recommendation",
                                        Range::open(0, 1));
  p.gci_threshold = t->get_number("gci_threshold", p.gci_threshold,
                                  "largest error band Fs |q - q_ext| / |q_ext| for the recommendation",
                                  Range::open(0, 1));
  p.expected_order = t->get_number("expected_order", p.expected_order,
                                   "the formal order of the quantities (0: not compared); 3 for P2 and Q2 "
                                   "displacements of a smooth solution, less where corners are singular",
                                   Range::closed(0, 10));
  p.threads_per_job = static_cast<int>(t->get_int("threads_per_job", 0, "assembly threads per job (0: the solver's)",
                                                  Range::closed(0, 256)));
  // The levels must be a series: at least three for the GCI, coarse to fine.
  if (!p.levels.empty()) {
    const char* key = t->has("scales") ? "scales" : "sizes";
    if (p.levels.size() < 3) t->fail(key, "give at least three levels (the GCI needs three grids)");
    if (p.levels.size() > 12) t->fail(key, "at most 12 levels");
    for (std::size_t i = 1; i < p.levels.size(); ++i) {
      const double a = p.levels[i - 1].scale + p.levels[i - 1].size, b = p.levels[i].scale + p.levels[i].size;
      if (!(b < a)) t->fail(key, "must decrease from coarse to fine: " + num(b) + " follows " + num(a));
    }
  }
  t->finish();
  return p;
}

GridStudyPlan load_grid_study(const std::string& config_path, const std::vector<Override>& overrides) {
  ConfigTable root = ConfigTable::parse_file(config_path, overrides);
  GridStudyPlan plan = read_grid_study(root, config_path, overrides);
  Case base = read_case(root);
  mesh_case(base);  // the file's meshes are checked as `characterise` checks them, before any job
  const DiaphragmCase* d = base.find(plan.diaphragm);
  if (!d) {
    std::string names;
    for (const auto& x : base.diaphragms) names += (names.empty() ? "" : ", ") + x.name();
    ConfigTable again = ConfigTable::parse_file(config_path, overrides);
    again.require_subtable("grid_study").fail("diaphragm", "no diaphragm named '" + plan.diaphragm + "'; the file has " + names);
  }
  if (plan.levels.empty()) {
    const std::vector<mesh::SizeLevel>& levels = d->meshing.geometry.levels;
    if (levels.size() < 3) {
      ConfigTable again = ConfigTable::parse_file(config_path, overrides);
      again.require_subtable("grid_study")
          .fail("scales", "the diaphragm has " + std::to_string(levels.size()) +
                              " mesh level(s); give at least three (scales or sizes, or [mesh] levels)");
    }
    for (const auto& l : levels) plan.levels.push_back({l.name, l.scale, 0});
  }
  // A quadrilateral study needs a section the mapped mesher can do: say so here, naming the study's key,
  // rather than in every job.
  if (std::count(plan.families.begin(), plan.families.end(), "quadrilateral") > 0) {
    std::vector<Override> o = overrides;
    o.push_back({d->meshing.key + ".family", "quadrilateral"});
    try {
      Case quadrilateral = build_case(config_path, o);
      mesh_diaphragm(*quadrilateral.find(plan.diaphragm));  // the others' meshes are the base's
    } catch (const ConfigError& e) {
      std::string problem = e.what();
      const auto at = problem.find("': ", problem.find("key '"));  // keep the problem after "key '...': "
      if (at != std::string::npos) problem = problem.substr(at + 3);
      ConfigTable again = ConfigTable::parse_file(config_path, overrides);
      again.require_subtable("grid_study").fail("families", "quadrilateral: " + problem);
    }
  }
  if (plan.load == GridLoad::sweep && d->options.load_case != LoadCase::stroke) {
    ConfigTable again = ConfigTable::parse_file(config_path, overrides);
    again.require_subtable("grid_study").fail("load", "load = \"sweep\" needs the stroke load case of [characterise." + plan.diaphragm + "]");
  }
  return plan;
}

std::vector<GridJob> jobs(const GridStudyPlan& plan) {
  std::vector<GridJob> out;
  for (const auto& f : plan.families)
    for (std::size_t l = 0; l < plan.levels.size(); ++l) out.push_back({f, l});
  return out;
}

std::vector<Override> job_overrides(const GridStudyPlan& plan, const GridJob& job) {
  // The base case (described, not meshed) says which mesh table and level_scale the diaphragm has.
  const Case base = build_case(plan.config_path, plan.overrides);
  const DiaphragmMeshing& m = base.find(plan.diaphragm)->meshing;
  std::vector<Override> o = plan.overrides;
  const GridLevel& l = plan.levels.at(job.level);
  if (l.size > 0)
    o.push_back(numeric_override(m.key + ".size", l.size));
  else
    o.push_back(numeric_override(m.key + ".level_scale", m.geometry.mesh.level_scale * l.scale));
  o.push_back({m.key + ".family", job.family});  // the mesh (and so the element) of the job's family
  if (plan.threads_per_job > 0) o.push_back({"solver.threads", std::to_string(plan.threads_per_job)});
  return o;
}

namespace {

// The job's load case: one station at the load (force, stroke, pressure), or the diaphragm's own sweep.
// Throws FitError when the sweep's fits cannot be made.
DiaphragmCoefficients solve_load(const GridStudyPlan& plan, const Case& c, const DiaphragmCase& d) {
  DiaphragmCoefficients co;
  if (plan.load == GridLoad::pressure) {
    co.sweeps.push_back(ramp_pressure(d.setup, {0.0, plan.value, std::abs(plan.value)}));
  } else if (plan.load == GridLoad::sweep) {
    co = characterise_diaphragm(d.setup, d.options, c.material.strength);
  } else {
    StrokeSweepOptions so;
    so.x_min = std::min(0.0, plan.value), so.x_max = std::max(0.0, plan.value), so.step = std::abs(plan.value);
    so.force_control = plan.load == GridLoad::force;
    co.sweeps.push_back(sweep_stroke(d.setup, so));
  }
  return co;
}

// The snaps the job's path passed, as a note on which branch its value lies; empty without snaps.
std::string snap_note(const GridStudyPlan& plan, const DiaphragmCoefficients& co) {
  int n_snaps = 0;
  std::string passed;
  double F_fold = 0;  // the shaft force at the first fold
  for (const auto& s : co.sweeps)
    for (const auto& sn : s.snaps) {
      if (n_snaps == 0) F_fold = sn.F_before_N;
      ++n_snaps;
      passed += (passed.empty() ? "" : "; ") + format("x %.4g -> %.4g mm, F %.4g -> %.4g N", sn.x_before_mm, sn.x_mm,
                                                      sn.F_before_N, sn.F_after_N);
    }
  if (n_snaps == 0) return {};
  const bool after_stall = std::any_of(co.sweeps.begin(), co.sweeps.end(),
                                       [](const SweepResult& s) { return s.stepping.after_stall; });
  return "reached past " + std::to_string(n_snaps) + " snap-through" + (n_snaps > 1 ? "s" : "") + " (" + passed +
         "), on the stable path" + (after_stall ? " after plain stepping stalled" : "") +
         ": its value lies on the post-snap branch; for the path before the snap, study a " +
         (plan.load == GridLoad::force ? "force below the first fold's, " + format("%.4g", F_fold) + " N"
                                       : "load below the first fold's");
}

// Why the job has no value: a one-station branch that stopped at a crease (SweepResult::stops: past the
// crease's onset the smooth states are metastable and the mesh creases at its own scale) or a sweep that did
// not complete. Empty when it has one.
std::string job_failure(const GridStudyPlan& plan, const GridJob& job, const DiaphragmCase& d,
                        const DiaphragmCoefficients& co) {
  auto largest_force = [](const SweepResult& s) {
    double reached = 0;
    for (const auto& row : s.rows) reached = std::abs(row.F_N) > std::abs(reached) ? row.F_N : reached;
    return reached;
  };
  if (plan.load != GridLoad::sweep)
    for (const auto& s : co.sweeps)
      for (const auto& st : s.stops) {
        const double reached = largest_force(s);
        const char* unit = plan.load == GridLoad::force ? " N" : plan.load == GridLoad::stroke ? " mm" : " MPa";
        return d.name() + " did not reach " + num(plan.value) + unit + " on the " + job.id() +
               " mesh: its surface creases on the way (lambda_n/lambda_t " + format("%.3g", st.crease_ratio) +
               " past Hong, Zhao & Suo's " + format("%.3g", fem::kCreaseStretchRatio) + "), and the " + st.phase +
               " branch stopped there, at " + format("%.4g", st.at) + (plan.load == GridLoad::force ? " N" : " mm") +
               " (largest force reached " + format("%.4g", reached) +
               " N): study a load before the crease (characterise reports its onset)";
      }
  for (const auto& s : co.sweeps) {
    if (s.completed()) continue;
    if (plan.load != GridLoad::force) return s.failure->message;
    // The force the diaphragm carried before the solve failed: a load beyond its limit point.
    return d.name() + " did not carry " + num(plan.value) + " N on the " + job.id() + " mesh: the largest force " +
           "reached is " + format("%.4g", largest_force(s)) + " N (at load factor " +
           format("%.3g", s.failure->t_reached) +
           "); the load is likely beyond the diaphragm's limit point: lower [grid_study] value. " + s.failure->message;
  }
  return {};
}

// The studied quantities at the load: the far end of the one-station sweep or ramp (rows are ordered by x, or
// by p), or the sweep's fits.
std::vector<double> job_values(const GridStudyPlan& plan, const DiaphragmCoefficients& co) {
  const auto& rows = co.sweeps.front().rows;
  const SweepRow* at = &rows.back();
  if (plan.value < 0 && plan.load != GridLoad::pressure) at = &rows.front();
  std::vector<double> values;
  for (GridQuantity q : plan.quantities) {
    double v = kNaN;
    switch (q) {
      case GridQuantity::displacement: v = at->x_mm; break;
      case GridQuantity::force: v = at->F_N; break;
      case GridQuantity::volume: v = at->V_mm3; break;
      case GridQuantity::max_von_mises: v = at->max_von_mises_excl_MPa; break;
      case GridQuantity::k: v = co.force_fit.slope; break;
      case GridQuantity::kv: v = co.volume_fit.slope; break;
    }
    values.push_back(v);
  }
  return values;
}

}  // namespace

JobResult run_job(const GridStudyPlan& plan, const GridJob& job) {
  JobResult r;
  r.job = job;
  // The job's case: the base file with the study's overrides and the level's mesh size.
  Case c = build_case(plan.config_path, job_overrides(plan, job));
  DiaphragmCase* found = c.find(plan.diaphragm);
  if (!found) throw ConfigError(plan.config_path + ": no diaphragm named '" + plan.diaphragm + "'");
  mesh_diaphragm(*found);  // only the studied one: the others are not solved
  const DiaphragmCase& d = *found;
  r.domain_elements = static_cast<long>(d.setup.mesh->element_count());
  r.boundary_elements = static_cast<long>(d.setup.mesh->edges.size());
  r.h_mm = representative_size(mesh::area(d.meshing.geometry.profile), r.domain_elements);
  DiaphragmCoefficients co;
  try {
    co = solve_load(plan, c, d);
  } catch (const FitError& e) {
    r.failure = e.what();
    return r;
  }
  for (const auto& s : co.sweeps) r.newton_iterations += s.stats.newton_iterations, r.load_steps += s.stats.load_steps;
  r.path_note = snap_note(plan, co);
  if (!co.sweeps.empty()) r.unknowns = co.sweeps.front().stats.equations;
  r.failure = job_failure(plan, job, d, co);
  if (!r.failure.empty()) return r;
  r.values = job_values(plan, co);
  r.ok = true;
  return r;
}

GridStudyResult analyse(const GridStudyPlan& plan, const std::vector<JobResult>& results) {
  GridStudyResult out;
  for (const auto& j : results) {
    LevelRow row;
    row.job = &j;
    row.deviation.assign(plan.quantities.size(), kNaN);
    out.rows.push_back(row);
    if (!j.ok) out.failures.push_back(j.job.id() + ": " + j.failure);
  }
  for (const auto& family : plan.families) {
    // This family's rows, coarse to fine.
    std::vector<LevelRow*> fam;
    for (auto& row : out.rows)
      if (row.job->job.family == family) fam.push_back(&row);
    std::sort(fam.begin(), fam.end(), [](auto* a, auto* b) { return a->job->job.level < b->job->job.level; });
    for (std::size_t i = 0; i + 1 < fam.size(); ++i) {
      if (!fam[i]->job->ok || !fam[i + 1]->job->ok) continue;
      for (std::size_t q = 0; q < plan.quantities.size(); ++q) {
        const double a = fam[i]->job->values[q], b = fam[i + 1]->job->values[q];
        fam[i]->deviation[q] = b != 0 ? std::abs(a - b) / std::abs(b) : kNaN;
      }
    }
    for (std::size_t q = 0; q < plan.quantities.size(); ++q) {
      QuantityStudy st;
      st.quantity = plan.quantities[q];
      st.family = family;
      std::vector<GridValue> series;  // fine to coarse, successful levels only
      for (auto it = fam.rbegin(); it != fam.rend(); ++it)
        if ((*it)->job->ok) series.push_back({(*it)->job->h_mm, (*it)->job->values[q]});
      // Meshes that come out the same (a thickness cap, say) are one grid, not two.
      bool distinct = true;
      for (std::size_t i = 1; i < series.size(); ++i) distinct = distinct && series[i].h > series[i - 1].h;
      if (series.size() >= 3 && distinct) {
        GciOptions go;
        go.expected_order = plan.expected_order;
        st.gci = grid_convergence_index(series, go);
        st.warnings = st.gci->warnings;
      } else {
        st.warnings.push_back(series.size() < 3 ? "fewer than three levels succeeded: no GCI"
                                                : "two levels give the same mesh size: no GCI");
      }
      // A level whose path passed a snap: its value lies on a post-snap branch (past a crease the mesh folds,
      // and the value depends on where the snap landed more than on the mesh size).
      for (auto* row : fam)
        if (row->job->ok && !row->job->path_note.empty())
          st.warnings.push_back("level " + plan.levels[row->job->job.level].name + " " + row->job->path_note);
      out.studies.push_back(st);
    }
    // The recommendation, per quantity: the coarsest level from which on every level agrees with the next
    // finer within the deviation threshold (a series that wanders back out is not converged), and whose
    // error band against the extrapolated value is below the GCI threshold. Overall: the finest of those,
    // named by the quantity that decides it (none where a quantity has none).
    const std::size_t first = out.studies.size() - plan.quantities.size();
    FamilyRecommendation overall;
    overall.family = family;
    bool all = true;
    for (std::size_t q = 0; q < plan.quantities.size(); ++q) {
      auto& st = out.studies[first + q];
      auto pair_ok = [&](std::size_t i) {
        return fam[i]->job->ok && fam[i + 1]->job->ok && fam[i]->deviation[q] < plan.deviation_threshold;
      };
      std::optional<std::size_t> rec;
      for (std::size_t i = 0; i + 1 < fam.size() && !rec; ++i) {
        bool good = true;
        for (std::size_t j = i; j + 1 < fam.size(); ++j) good = good && pair_ok(j);
        if (good && st.gci) {
          const double ext = st.gci->extrapolated;
          good = 1.25 * std::abs(fam[i]->job->values[q] - ext) / std::abs(ext) < plan.gci_threshold;
        }
        if (good) rec = i;
      }
      st.recommended_level = rec ? std::optional<std::size_t>(fam[*rec]->job->job.level) : std::nullopt;
      if (!rec) {
        if (all) overall.decided_by = info(plan.quantities[q]).name;
        all = false;
      } else if (all && (!overall.level || fam[*rec]->job->job.level > *overall.level)) {
        overall.level = fam[*rec]->job->job.level;
        overall.decided_by = info(plan.quantities[q]).name;
      }
    }
    if (!all) overall.level.reset();
    out.overall.push_back(overall);
  }
  return out;
}

}  // namespace diaphragm::calib
