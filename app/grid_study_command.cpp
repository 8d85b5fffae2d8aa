// `diaphragm grid-study CONFIG.toml --out DIR [--jobs N] [--set KEY=VALUE ...]`: one load case of one
// diaphragm on a series of meshes (calib/grid_study.hpp). Every level is a job of its own: run here as a
// child process (`--job ID`, up to --jobs at once), or elsewhere (a Slurm array running `--job ID --out D`
// per task) and collected with `--from-jobs D`. A job's result file depends only on its input.
#include "app/command.hpp"
#include "app/progress.hpp"
#include "calib/case_config.hpp"
#include "calib/grid_study.hpp"
#include "common/atomic_file.hpp"
#include "common/error.hpp"
#include "common/format.hpp"
#include "common/json_file.hpp"
#include "common/output_folder.hpp"
#include "common/parallel_for.hpp"
#include "common/plot.hpp"
#include "common/provenance.hpp"

#include <nlohmann/json.hpp>

#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>

extern char** environ;

namespace diaphragm::app {

namespace fs = std::filesystem;

namespace {

struct Args {
  std::string config, out, job, from_jobs;
  std::vector<std::string> set;
  int jobs = 0;
  bool quiet = false;
};

nlohmann::ordered_json job_json(const calib::GridStudyPlan& plan, const calib::JobResult& r) {
  nlohmann::ordered_json j;
  j["job"] = r.job.id();
  j["family"] = r.job.family;
  j["level"] = plan.levels[r.job.level].name;
  j["ok"] = r.ok;
  if (!r.ok) j["failure"] = r.failure;
  j["domain_elements"] = r.domain_elements;
  j["boundary_elements"] = r.boundary_elements;
  j["unknowns"] = r.unknowns;
  j["h_mm"] = r.h_mm;
  nlohmann::ordered_json v;
  for (std::size_t q = 0; q < plan.quantities.size() && q < r.values.size(); ++q)
    v[calib::info(plan.quantities[q]).column] = r.values[q];
  j["values"] = v;
  j["newton_iterations"] = r.newton_iterations;
  j["load_steps"] = r.load_steps;
  if (!r.path_note.empty()) j["path_note"] = r.path_note;
  return j;
}

calib::JobResult job_from_json(const calib::GridStudyPlan& plan, const calib::GridJob& job, const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw ConfigError(file.string() + ": missing: the job " + job.id() + " has not run");
  std::stringstream ss;
  ss << in.rdbuf();
  const nlohmann::json j = parse_json_strict(ss.str(), file.string());
  calib::JobResult r;
  r.job = job;
  try {
    if (j.at("job").get<std::string>() != job.id())
      throw ConfigError(file.string() + ": holds job " + j.at("job").get<std::string>() + ", not " + job.id());
    r.ok = j.at("ok").get<bool>();
    if (!r.ok) r.failure = j.at("failure").get<std::string>();
    r.domain_elements = j.at("domain_elements").get<long>();
    r.boundary_elements = j.at("boundary_elements").get<long>();
    r.unknowns = j.at("unknowns").get<long>();
    r.h_mm = j.at("h_mm").get<double>();
    r.newton_iterations = j.at("newton_iterations").get<int>();
    r.load_steps = j.at("load_steps").get<int>();
    r.path_note = j.value("path_note", std::string());
    if (r.ok)
      for (auto q : plan.quantities) r.values.push_back(j.at("values").at(calib::info(q).column).get<double>());
  } catch (const nlohmann::json::exception& e) {
    throw ConfigError(file.string() + ": not a job result of this study (" + std::string(e.what()) + ")");
  }
  return r;
}

std::vector<std::string> child_args(const Args& a, const std::string& id, const fs::path& out) {
  std::vector<std::string> v{"/proc/self/exe", "grid-study", a.config, "--job", id, "--out", out.string(), "-q"};
  for (const auto& s : a.set) v.insert(v.end(), {"--set", s});
  return v;
}

struct Running {
  pid_t pid;
  std::size_t index;
  std::chrono::steady_clock::time_point start;
};

struct Timing {
  double wall_s = 0, peak_mb = 0;
};

// The order the jobs start in: the finest levels first (longest processing time first), so that the study
// takes about as long as its largest job rather than that job plus whatever ran before it; the coarse jobs
// fill the other cores meanwhile. Within a level, the plan's family order. Only the start order changes:
// each job's result is its own.
std::vector<std::size_t> launch_order(const std::vector<calib::GridJob>& jobs) {
  std::vector<std::size_t> order(jobs.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t x, std::size_t y) { return jobs[x].level > jobs[y].level; });
  return order;
}

// At most `parallel` children at once, in launch_order; each writes its result into its own folder.
std::vector<Timing> run_children(const Args& a, const std::vector<calib::GridJob>& jobs, const fs::path& dir,
                                 int parallel, const std::function<void(std::size_t, const Timing&, int)>& done) {
  std::vector<Timing> t(jobs.size());
  std::vector<Running> running;
  const std::vector<std::size_t> order = launch_order(jobs);
  std::size_t started = 0;
  while (started < jobs.size() || !running.empty()) {
    while (started < jobs.size() && static_cast<int>(running.size()) < parallel) {
      const std::size_t next = order[started++];
      const auto args = child_args(a, jobs[next].id(), dir / jobs[next].id());
      std::vector<char*> argv;
      for (const auto& s : args) argv.push_back(const_cast<char*>(s.c_str()));
      argv.push_back(nullptr);
      pid_t pid = -1;
      if (posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ) != 0)
        throw std::runtime_error("cannot start the job " + jobs[next].id());
      running.push_back({pid, next, std::chrono::steady_clock::now()});
    }
    int status = 0;
    rusage ru{};
    const pid_t pid = wait4(-1, &status, 0, &ru);
    if (pid < 0) break;
    for (auto it = running.begin(); it != running.end(); ++it)
      if (it->pid == pid) {
        Timing& tm = t[it->index];
        tm.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - it->start).count();
        tm.peak_mb = ru.ru_maxrss / 1024.0;  // the child's own peak resident set (kB on Linux)
        done(it->index, tm, WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status));
        running.erase(it);
        break;
      }
  }
  return t;
}

// Jobs at once: the cores, as memory allows (a job's peak grows with its unknowns; ~0.9 kB per element of
// the finest level is what the RD study measured, with room for the rest).
int parallel_jobs(const Args& a, long finest_elements) {
  int n = resolve_threads(a.jobs);
  const long pages = sysconf(_SC_AVPHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
  if (pages > 0 && page > 0) {
    const double avail_mb = static_cast<double>(pages) * page / 1048576.0;
    const double per_job_mb = 150 + 0.002 * finest_elements * 1.0;
    n = std::max(1, std::min(n, static_cast<int>(avail_mb / per_job_mb)));
  }
  return n;
}

std::string csv(const calib::GridStudyPlan& plan, const calib::GridStudyResult& s, const std::vector<Timing>& t) {
  std::ostringstream o;
  o << "family,level,number,domain_elements,boundary_elements,h_mm,unknowns";
  for (auto q : plan.quantities) o << "," << calib::info(q).column;
  for (auto q : plan.quantities) o << "," << calib::info(q).name << "_deviation_percent";
  o << ",newton_iterations,wall_s,peak_memory_MB,ok\n";
  for (std::size_t i = 0; i < s.rows.size(); ++i) {
    const auto& r = *s.rows[i].job;
    o << r.job.family << "," << plan.levels[r.job.level].name << "," << r.job.level + 1 << "," << r.domain_elements
      << "," << r.boundary_elements << "," << format("%.6g", r.h_mm) << "," << r.unknowns;
    for (std::size_t q = 0; q < plan.quantities.size(); ++q) o << "," << (r.ok ? format("%.9g", r.values[q]) : "");
    for (std::size_t q = 0; q < plan.quantities.size(); ++q) {
      const double d = s.rows[i].deviation[q];
      o << "," << (std::isnan(d) ? "" : format("%.4f", 100 * d));
    }
    o << "," << r.newton_iterations << "," << format("%.2f", t[i].wall_s) << "," << format("%.1f", t[i].peak_mb) << ","
      << (r.ok ? 1 : 0) << "\n";
  }
  return o.str();
}

nlohmann::ordered_json gci_json(const calib::GridStudyPlan& plan, const calib::GridStudyResult& s) {
  nlohmann::ordered_json studies = nlohmann::ordered_json::array();
  for (const auto& st : s.studies) {
    nlohmann::ordered_json j;
    j["quantity"] = calib::info(st.quantity).name;
    j["unit"] = calib::info(st.quantity).unit;
    j["family"] = st.family;
    nlohmann::ordered_json levels = nlohmann::ordered_json::array();
    std::size_t qi = 0;
    while (plan.quantities[qi] != st.quantity) ++qi;
    for (const auto& row : s.rows) {
      if (row.job->job.family != st.family) continue;
      nlohmann::ordered_json l;
      l["level"] = plan.levels[row.job->job.level].name;
      l["h_mm"] = row.job->h_mm;
      l["elements"] = row.job->domain_elements;
      if (row.job->ok) l["value"] = row.job->values[qi];
      else l["failure"] = row.job->failure;
      if (!std::isnan(row.deviation[qi])) l["deviation_percent"] = 100 * row.deviation[qi];
      levels.push_back(l);
    }
    j["levels"] = levels;
    if (st.gci) {
      j["refinement_ratios"] = {st.gci->r21, st.gci->r32};
      j["apparent_order"] = st.gci->apparent_order;
      j["convergence"] = st.gci->convergence == calib::Convergence::monotonic ? "monotonic"
                         : st.gci->convergence == calib::Convergence::oscillatory ? "oscillatory" : "none";
      j["extrapolated"] = st.gci->extrapolated;
      j["approximate_relative_error_percent"] = 100 * st.gci->approx_rel_error;
      j["extrapolated_relative_error_percent"] = 100 * st.gci->extrap_rel_error;
      j["gci_fine_percent"] = 100 * st.gci->gci_fine;
    } else {
      j["apparent_order"] = nullptr;
      j["extrapolated"] = nullptr;
      j["gci_fine_percent"] = nullptr;
    }
    if (st.recommended_level) j["recommended_level"] = plan.levels[*st.recommended_level].name;
    else j["recommended_level"] = nullptr;
    j["warnings"] = st.warnings;
    studies.push_back(j);
  }
  nlohmann::ordered_json overall = nlohmann::ordered_json::array();
  for (const auto& o : s.overall)
    overall.push_back({{"family", o.family},
                       {"recommended_level", o.level ? nlohmann::ordered_json(plan.levels[*o.level].name) : nlohmann::ordered_json()},
                       {"decided_by", o.decided_by}});
  nlohmann::ordered_json root;
  root["diaphragm"] = plan.diaphragm;
  root["recommendation"] = overall;
  root["deviation_threshold_percent"] = 100 * plan.deviation_threshold;
  root["gci_threshold_percent"] = 100 * plan.gci_threshold;
  root["expected_order"] = plan.expected_order;
  root["studies"] = studies;
  return root;
}

void plot_convergence(const OutputFolder& out, const calib::GridStudyPlan& plan, const calib::GridStudyResult& s) {
  plot::Figure fig;
  fig.title = plan.diaphragm + " grid study: quantity against representative element size h";
  fig.columns = 1;
  for (std::size_t q = 0; q < plan.quantities.size(); ++q) {
    plot::Panel p;
    p.x.label = "representative element size h (mm)";
    p.x.log = true;
    p.y.label = std::string(calib::info(plan.quantities[q]).name) + " (" + calib::info(plan.quantities[q]).unit + ")";
    p.legend = plot::LegendPosition::top_left;
    int colour = 0;
    for (const auto& st : s.studies) {
      if (st.quantity != plan.quantities[q]) continue;
      plot::Series ser;
      ser.label = st.family;
      ser.style = plot::Style::line_markers;
      ser.color = colour;
      double hmin = 1e300, hmax = 0;
      for (const auto& row : s.rows)
        if (row.job->job.family == st.family && row.job->ok) {
          ser.x.push_back(row.job->h_mm), ser.y.push_back(row.job->values[q]);
          hmin = std::min(hmin, row.job->h_mm), hmax = std::max(hmax, row.job->h_mm);
        }
      p.series.push_back(ser);
      if (st.gci && hmax > 0) {
        // The band is GCI_fine around the finest level's value (the rows run coarse to fine).
        const double fine = ser.y[static_cast<std::size_t>(
            std::min_element(ser.x.begin(), ser.x.end()) - ser.x.begin())];
        const double ext = st.gci->extrapolated, band = st.gci->gci_fine * std::abs(fine);
        plot::Series e{"extrapolated (Richardson) " + format("%.5g", ext), {hmin * 0.7, hmax}, {ext, ext},
                       plot::Style::line, colour + 1};
        e.dash = plot::Dash::dashed;
        p.series.push_back(e);
        plot::Series lo{"GCI band of the finest level", {hmin * 0.7, hmax}, {fine - band, fine - band},
                        plot::Style::line, colour + 2};
        lo.dash = plot::Dash::dotted;
        plot::Series hi{"", {hmin * 0.7, hmax}, {fine + band, fine + band}, plot::Style::line, colour + 2};
        hi.dash = plot::Dash::dotted;
        p.series.push_back(lo);
        p.series.push_back(hi);
      }
      colour += 3;
    }
    fig.panels.push_back(p);
  }
  plot::write_png(fig, out.path("grid_study.png"));
  plot::write_svg(fig, out.path("grid_study.svg"));
}

std::string report(const calib::GridStudyPlan& plan, const calib::GridStudyResult& s, const std::vector<Timing>& t,
                   const Provenance& prov) {
  std::ostringstream r;
  r << "# Grid study: " << plan.diaphragm << "\n\n" << prov.tool << ", case " << prov.case_hash
    << " (provenance.json). Load: ";
  switch (plan.load) {
    case calib::GridLoad::force: r << "shaft force " << num(plan.value) << " N (force control)"; break;
    case calib::GridLoad::stroke: r << "shaft stroke " << num(plan.value) << " mm"; break;
    case calib::GridLoad::pressure: r << "liquid pressure " << num(plan.value) << " MPa at a held shaft"; break;
    case calib::GridLoad::sweep: r << "the diaphragm's characterisation sweep (fits)"; break;
  }
  r << ".\n\n| family | level | domain elements | boundary elements | h (mm) | unknowns |";
  for (auto q : plan.quantities) r << " " << calib::info(q).name << " (" << calib::info(q).unit << ") | deviation |";
  r << " Newton iterations | wall (s) | peak memory (MB) |\n|---|---|---|---|---|---|";
  for (std::size_t q = 0; q < plan.quantities.size(); ++q) r << "---|---|";
  r << "---|---|---|\n";
  for (std::size_t i = 0; i < s.rows.size(); ++i) {
    const auto& row = s.rows[i];
    const auto& j = *row.job;
    r << "| " << j.job.family << " | " << plan.levels[j.job.level].name << " | " << j.domain_elements << " | "
      << j.boundary_elements << " | " << format("%.4g", j.h_mm) << " | " << j.unknowns << " |";
    for (std::size_t q = 0; q < plan.quantities.size(); ++q)
      r << " " << (j.ok ? format("%.5g", j.values[q]) : "failed") << " | "
        << (std::isnan(row.deviation[q]) ? "-" : format("%.2f%%", 100 * row.deviation[q])) << " |";
    r << " " << j.newton_iterations << " | " << format("%.1f", t[i].wall_s) << " | " << format("%.0f", t[i].peak_mb)
      << " |\n";
  }
  r << "\nDeviation: |q - q_finer| / |q_finer| against the next finer level (Yang et al. 2025, Table 2).\n\n";
  r << "## Grid Convergence Index (Celik et al. 2008)\n\n| quantity | family | r21, r32 | apparent order | "
       "extrapolated | e_a | e_ext | GCI_fine | recommended level |\n|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& st : s.studies) {
    r << "| " << calib::info(st.quantity).name << " | " << st.family << " | ";
    if (st.gci)
      r << format("%.3g", st.gci->r21) << ", " << format("%.3g", st.gci->r32) << " | "
        << format("%.3g", st.gci->apparent_order) << " | " << format("%.6g", st.gci->extrapolated) << " | "
        << format("%.3g%%", 100 * st.gci->approx_rel_error) << " | " << format("%.3g%%", 100 * st.gci->extrap_rel_error)
        << " | " << format("%.3g%%", 100 * st.gci->gci_fine) << " | ";
    else
      r << "- | - | - | - | - | - | ";
    r << (st.recommended_level ? plan.levels[*st.recommended_level].name : std::string("none")) << " |\n";
  }
  r << "\n";
  for (const auto& o : s.overall)
    r << "**Recommended for every quantity (" << o.family << "): "
      << (o.level ? "level " + plan.levels[*o.level].name : std::string("none")) << "**, decided by " << o.decided_by
      << (o.level ? " (the quantity that needs the finest level)" : " (which no level converges)") << ".\n";
  r << "\nA quantity's recommended level is the coarsest from which on every level deviates from the next finer by "
    << "less than " << format("%g%%", 100 * plan.deviation_threshold) << ", and whose error band "
    << "1.25 |q - q_ext| / |q_ext| is below " << format("%g%%", 100 * plan.gci_threshold) << ". A stress maximum "
       "next to a singular corner grows without bound under refinement and recommends none: read the other "
       "quantities' levels. ";
  if (plan.expected_order > 0)
    r << "Expected order " << num(plan.expected_order) << "; ";
  const bool quads = std::count(plan.families.begin(), plan.families.end(), "quadrilateral") > 0;
  r << (quads ? "P2 (triangle) and Q2 (quadrilateral) displacements converge" : "P2 displacements converge")
    << " at order 3 in L2 where the solution is smooth; the bonded and clamped corners of "
       "a diaphragm are stress singularities, which lower the observed order of global quantities to about 1-2 "
       "and make stress maxima near them grow without bound.\n";
  bool any = false;
  for (const auto& st : s.studies)
    for (const auto& w : st.warnings) {
      if (!any) r << "\n## Warnings\n\n";
      any = true;
      r << "- " << calib::info(st.quantity).name << " (" << st.family << "): " << w << "\n";
    }
  for (const auto& f : s.failures) r << "- failed: " << f << "\n";
  r << "\n![convergence](grid_study.png)\n";
  return r.str();
}

int grid_study(const Args& a) {
  const std::vector<Override> overrides = overrides_of(a.set);
  const calib::GridStudyPlan plan = calib::load_grid_study(a.config, overrides);
  const auto all = calib::jobs(plan);
  Progress progress(a.quiet);

  if (!a.job.empty()) {
    // One job: its result file only (a task of a job array).
    const auto it = std::find_if(all.begin(), all.end(), [&](const calib::GridJob& j) { return j.id() == a.job; });
    if (it == all.end()) {
      std::string ids;
      for (const auto& j : all) ids += (ids.empty() ? "" : ", ") + j.id();
      throw ConfigError("command line: --job " + a.job + ": no such job; this study's jobs are " + ids);
    }
    OutputFolder out(a.out);
    const calib::JobResult r = calib::run_job(plan, *it);
    write_text_atomically(out.path(it->id() + ".json"), job_json(plan, r).dump(2) + "\n");
    out.commit();
    return r.ok ? 0 : 1;
  }

  OutputFolder out(a.out);
  ConfigTable root = ConfigTable::parse_file(a.config, overrides);
  (void)calib::read_grid_study(root, a.config, overrides);
  (void)calib::read_case(root);
  Provenance prov = make_provenance(root);
  std::vector<calib::JobResult> results(all.size());
  std::vector<Timing> timing(all.size());
  if (!a.from_jobs.empty()) {
    for (std::size_t i = 0; i < all.size(); ++i)
      results[i] = job_from_json(plan, all[i], fs::path(a.from_jobs) / all[i].id() / (all[i].id() + ".json"));
  } else {
    const fs::path jobs_dir = out.path("jobs/.keep").parent_path();
    fs::remove(jobs_dir / ".keep");
    const int parallel = parallel_jobs(a, 0);
    progress.say("grid study of " + plan.diaphragm + ": " + std::to_string(all.size()) + " jobs, " +
                 std::to_string(parallel) + " at once");
    std::size_t finished = 0;
    timing = run_children(a, all, jobs_dir, parallel, [&](std::size_t i, const Timing& t, int code) {
      ++finished;
      const fs::path file = jobs_dir / all[i].id() / (all[i].id() + ".json");
      if (!fs::exists(file)) {
        results[i].job = all[i];
        results[i].failure = "the job exited with " + std::to_string(code) + " and wrote no result";
      } else {
        results[i] = job_from_json(plan, all[i], file);
      }
      const auto& r = results[i];
      std::string line = "level " + plan.levels[all[i].level].name + " (" + all[i].family + ", " +
                         std::to_string(finished) + " of " + std::to_string(all.size()) + " done): " +
                         std::to_string(r.domain_elements) + " elements, ";
      if (r.ok)
        for (std::size_t q = 0; q < plan.quantities.size(); ++q)
          line += std::string(calib::info(plan.quantities[q]).name) + " " + format("%.6g", r.values[q]) + " " +
                  calib::info(plan.quantities[q]).unit + ", ";
      else
        line += "FAILED, ";
      line += std::to_string(r.newton_iterations) + " Newton iterations, " + format("%.1f s", t.wall_s) + ", " +
              format("%.0f MB", t.peak_mb);
      progress.say(line);
    });
  }
  const calib::GridStudyResult s = calib::analyse(plan, results);
  prov.note("study", "diaphragm " + plan.diaphragm + ", " + std::to_string(all.size()) + " jobs");
  write_text_atomically(out.path("grid_study.csv"), csv(plan, s, timing));
  write_text_atomically(out.path("gci.json"), gci_json(plan, s).dump(2) + "\n");
  write_text_atomically(out.path("report.md"), report(plan, s, timing, prov));
  write_text_atomically(out.path("provenance.json"), prov.to_json().dump(2) + "\n");
  plot_convergence(out, plan, s);
  out.commit();
  std::fputs(report(plan, s, timing, prov).c_str(), stdout);
  if (!s.failures.empty()) {
    for (const auto& f : s.failures) std::fprintf(stderr, "diaphragm: %s\n", f.c_str());
    return 1;
  }
  return 0;
}

}  // namespace

Command add_grid_study_command(CLI::App& app) {
  auto a = std::make_shared<Args>();
  Command c;
  c.sub = app.add_subcommand("grid-study", "Grid-independence study of one load case on a series of meshes: Table 2 "
                                           "of the paper, deviations, the Grid Convergence Index, the recommended level");
  c.sub->add_option("config", a->config, "TOML file with the diaphragm and a [grid_study] table")
      ->required()
      ->check(CLI::ExistingFile);
  c.sub->add_option("--out", a->out, "output directory")->required();
  c.sub->add_option("--jobs", a->jobs, "levels solved at once (default: the cores, as memory allows)")
      ->check(CLI::Range(1, 256));
  c.sub->add_option("--job", a->job, "run one job (FAMILY_LEVEL, e.g. triangle_3) and write its result only");
  c.sub->add_option("--from-jobs", a->from_jobs, "collect the results of jobs run elsewhere (DIR/ID/ID.json)")
      ->check(CLI::ExistingDirectory);
  add_set_option(c.sub, a->set);
  add_quiet_flag(c.sub, a->quiet);
  c.run = [a] { return grid_study(*a); };
  return c;
}

}  // namespace diaphragm::app
