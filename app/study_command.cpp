// `diaphragm study`: design studies as a manifest of independent jobs (calib/study.hpp).
//   study CONFIG --out DIR [--jobs N]       plan, run every job here, merge
//   study plan CONFIG --out DIR             DIR/manifest.json: each job's id and overrides
//   study run DIR --job I | --jobs N        one job (what an array task runs), or all here in child processes;
//                                           a job whose result exists with its id is skipped
//   mpirun -n K diaphragm study run DIR --mpi   the jobs over the ranks, rank 0 merges (built with MPI only)
//   study merge DIR                         DIR/results.csv, summary.json, report.md and pictures
//   study slurm DIR [--partition P --time T --mem M --max-running K]
//                                           DIR/slurm/array.sbatch and merge.sbatch; prints how to submit
// A job's result (DIR/jobs/ID.json) depends only on the base file and its overrides; the merged files only on
// the results, so the study gives the same bytes however and wherever its jobs ran.
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <sstream>

#include "app/command.hpp"
#include "app/progress.hpp"
#include "calib/study.hpp"
#include "common/atomic_file.hpp"
#include "common/error.hpp"
#include "common/format.hpp"
#include "common/parallel_for.hpp"
#include "common/plot.hpp"
#include "version.hpp"

#ifdef DIAPHRAGM_HAVE_MPI
#include <mpi.h>
#endif

extern char** environ;

namespace diaphragm::app {

namespace {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

struct StudyArgs {
  std::string config, dir, partition, time, mem;
  long job = -1;
  int jobs = 0, max_running = 0;
  bool quiet = false, mpi = false;
};

// ---- the manifest -------------------------------------------------------------------------------------

json manifest_json(const calib::StudyPlan& plan, const std::vector<calib::StudyJob>& jobs) {
  json m;
  m["tool"] = std::string("diaphragm ") + kVersion;
  m["study"] = plan.name;
  m["study_file"] = plan.study_file;
  m["base_file"] = plan.base_file;
  m["input_hash"] = plan.input_hash;
  m["design"] = plan.design;
  m["samples"] = plan.samples;
  m["seed"] = plan.seed;
  json ps = json::array();
  for (const auto& p : plan.parameters) ps.push_back(p.key);
  m["parameters"] = ps;
  json js = json::array();
  for (const auto& j : jobs) {
    json o = json::array();
    for (const auto& ov : j.overrides) o.push_back(ov.text());
    js.push_back({{"index", j.index}, {"id", j.id}, {"varied", j.varied}, {"overrides", o}});
  }
  m["jobs"] = js;
  return m;
}

// The study of a manifest: its files read again and checked against what was planned (a shared file system
// holds them for every node; a changed file would give other jobs).
struct Study {
  calib::StudyPlan plan;
  std::vector<calib::StudyJob> jobs;
  fs::path dir;
};

Study open_study(const std::string& dir) {
  const fs::path m = fs::path(dir) / "manifest.json";
  if (!fs::exists(m)) throw ConfigError(m.string() + ": missing: plan the study first (diaphragm study plan CONFIG --out " + dir + ")");
  json j;
  try {
    j = json::parse(file_text(m));
  } catch (const std::exception& e) {
    throw ConfigError(m.string() + ": not a study manifest: " + e.what());
  }
  Study s;
  s.dir = dir;
  s.plan = calib::read_study(j.at("study_file").get<std::string>());
  if (s.plan.input_hash != j.at("input_hash").get<std::string>())
    throw ConfigError(m.string() + ": key 'input_hash': the study or base file changed since it was planned; plan again");
  s.jobs = calib::study_jobs(s.plan);
  if (s.jobs.size() != j.at("jobs").size())
    throw ConfigError(m.string() + ": key 'jobs': holds " + std::to_string(j.at("jobs").size()) + " jobs, the plan " +
                      std::to_string(s.jobs.size()));
  for (std::size_t i = 0; i < s.jobs.size(); ++i)
    if (j["jobs"][i].at("id").get<std::string>() != s.jobs[i].id)
      throw ConfigError(m.string() + ": key 'jobs[" + std::to_string(i) + "].id': not the plan's job; plan again");
  return s;
}

fs::path job_file(const Study& s, const calib::StudyJob& j) { return s.dir / "jobs" / (j.id + ".json"); }

// A job's result file, when it exists and is this job's (a stale or foreign file is not).
std::optional<json> existing_result(const Study& s, const calib::StudyJob& j) {
  const fs::path f = job_file(s, j);
  if (!fs::exists(f)) return std::nullopt;
  try {
    json r = json::parse(file_text(f));
    if (r.at("id").get<std::string>() != j.id || r.at("tool").get<std::string>() != std::string("diaphragm ") + kVersion)
      return std::nullopt;
    return r;
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

void run_one(const Study& s, std::size_t index, bool quiet) {
  const calib::StudyJob& j = s.jobs.at(index);
  if (existing_result(s, j)) return;
  Progress progress(quiet);
  progress.say("study " + s.plan.name + ": job " + std::to_string(index) + " of " + std::to_string(s.jobs.size()) +
               " (" + j.id + ")");
  const calib::StudyResult r = calib::run_study_job(s.plan, j);
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  json o;
  o["tool"] = std::string("diaphragm ") + kVersion;
  o["id"] = j.id;
  o["index"] = j.index;
  o["ok"] = r.ok;
  o["failure"] = r.failure;
  o["case_hash"] = r.case_hash;
  json v = json::object();
  for (const auto& [name, x] : r.values) v[name] = x;
  o["values"] = v;
  o["seconds"] = round_to(r.seconds, 3);  // not merged: the merged files stay the same bytes
  o["peak_MB"] = round_to(ru.ru_maxrss / 1024.0, 4);
  fs::create_directories(s.dir / "jobs");
  write_text_atomically(job_file(s, j), o.dump(2) + "\n");
  progress.say("  " + std::string(r.ok ? "done" : "failed: " + r.failure) + " (" + format("%.1f", r.seconds) + " s)");
}

// Every job not yet done, at most `parallel` child processes at once.
void run_all(const Study& s, int parallel, bool quiet) {
  std::vector<std::size_t> todo;
  for (const auto& j : s.jobs)
    if (!existing_result(s, j)) todo.push_back(j.index);
  Progress progress(quiet);
  progress.say("study " + s.plan.name + ": " + std::to_string(todo.size()) + " of " + std::to_string(s.jobs.size()) +
               " jobs to run, " + std::to_string(parallel) + " at once");
  std::size_t next = 0, finished = 0;
  std::set<pid_t> running;
  // Each child's threads: the cores shared out (a characterisation runs its sweeps in threads; N children
  // each taking every core would fight over them). Results do not depend on it.
  const int cores = resolve_threads(0);
  setenv("DIAPHRAGM_THREADS", std::to_string(std::max(1, cores / std::max(1, parallel))).c_str(), 1);
  while (next < todo.size() || !running.empty()) {
    while (next < todo.size() && static_cast<int>(running.size()) < parallel) {
      std::vector<std::string> args{"/proc/self/exe", "study",  "run", s.dir.string(), "--job",
                                    std::to_string(todo[next++]), "-q"};
      std::vector<char*> argv;
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      pid_t pid = -1;
      if (posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ) != 0)
        throw std::runtime_error("cannot start a study job");
      running.insert(pid);
    }
    int status = 0;
    const pid_t pid = waitpid(-1, &status, 0);
    if (pid < 0) break;
    running.erase(pid);
    ++finished;
    progress.say("  " + std::to_string(finished) + " of " + std::to_string(todo.size()) + " jobs done");
  }
}

// Under mpirun: rank r runs the jobs r, r + K, r + 2K, ... not yet done, then every rank waits for the others
// and rank 0 merges. Each job's result is its own file as always, so the merge is the same bytes.
void run_mpi(const Study& s, bool quiet);

// ---- the merge ----------------------------------------------------------------------------------------

struct Row {
  const calib::StudyJob* job;
  bool ok = false, missing = false;
  std::string failure;
  std::map<std::string, double> values;
};

std::vector<Row> rows_of(const Study& s, std::vector<std::string>& columns) {
  std::vector<Row> rows;
  for (const auto& j : s.jobs) {
    Row r;
    r.job = &j;
    const auto res = existing_result(s, j);
    if (!res) {
      r.missing = true;
      r.failure = "not run";
    } else {
      r.ok = res->at("ok").get<bool>();
      r.failure = res->at("failure").get<std::string>();
      for (const auto& [name, v] : res->at("values").items()) {
        r.values[name] = v.get<double>();
        if (std::find(columns.begin(), columns.end(), name) == columns.end()) columns.push_back(name);
      }
    }
    rows.push_back(std::move(r));
  }
  return rows;
}

std::string csv_cell(const std::string& s) {
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

struct Stats {
  int n = 0;
  double mean = 0, sd = 0, min = 0, max = 0, p05 = 0, p50 = 0, p95 = 0;
};

Stats stats(std::vector<double> v) {
  Stats s;
  s.n = static_cast<int>(v.size());
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  for (double x : v) s.mean += x;
  s.mean /= s.n;
  for (double x : v) s.sd += (x - s.mean) * (x - s.mean);
  s.sd = s.n > 1 ? std::sqrt(s.sd / (s.n - 1)) : 0;
  auto pct = [&](double q) {  // linear between order statistics
    const double h = q * (s.n - 1);
    const auto lo = static_cast<std::size_t>(std::floor(h));
    const std::size_t hi = std::min(lo + 1, v.size() - 1);
    return v[lo] + (h - static_cast<double>(lo)) * (v[hi] - v[lo]);
  };
  s.min = v.front(), s.max = v.back(), s.p05 = pct(0.05), s.p50 = pct(0.5), s.p95 = pct(0.95);
  return s;
}

// A quantity's file names: "study_" and the quantity with its dots as underscores.
std::string picture_stem(const std::string& q) {
  std::string stem = "study_" + q;
  std::replace(stem.begin(), stem.end(), '.', '_');
  return stem;
}

// STEM.png: quantity q against each of the study's parameters, one panel per parameter.
void scatter_picture(const Study& s, const std::vector<Row>& rows, const std::string& q, const std::string& stem,
                     const fs::path& out, std::vector<std::string>& files) {
  plot::Figure f;
  f.title = q + " against the study's parameters";
  f.columns = std::min<int>(2, static_cast<int>(s.plan.parameters.size()));
  for (std::size_t i = 0; i < s.plan.parameters.size(); ++i) {
    plot::Panel p;
    p.x.label = s.plan.parameters[i].key;
    p.y.label = q;
    p.legend = plot::LegendPosition::none;
    plot::Series pts;
    pts.style = plot::Style::markers;
    for (const auto& r : rows)
      if (r.ok && r.values.count(q)) pts.x.push_back(r.job->values[i]), pts.y.push_back(r.values.at(q));
    p.series.push_back(pts);
    f.panels.push_back(std::move(p));
  }
  plot::write_png(f, out / (stem + ".png"));
  files.push_back(stem + ".png");
}

// Quantity q over a full factorial's two parameters: each grid cell with its four corners computed, interpolated
// bilinearly on 8 x 8 sub-cells (two triangles each, coloured by their corners' mean).
plot::FieldLayer interpolated_field(const Study& s, const std::vector<Row>& rows, const std::string& q) {
  const auto& A = s.plan.parameters[0].values;
  const auto& B = s.plan.parameters[1].values;
  auto at = [&](std::size_t i, std::size_t j) -> const Row& { return rows[i * B.size() + j]; };
  auto v = [&](const Row& r) { return r.ok && r.values.count(q) ? r.values.at(q) : NAN; };
  plot::FieldLayer field;
  field.label = q;
  constexpr int kSub = 8;
  for (std::size_t i = 0; i + 1 < A.size(); ++i)
    for (std::size_t j = 0; j + 1 < B.size(); ++j) {
      const double f00 = v(at(i, j)), f10 = v(at(i + 1, j)), f01 = v(at(i, j + 1)), f11 = v(at(i + 1, j + 1));
      if (!(std::isfinite(f00) && std::isfinite(f10) && std::isfinite(f01) && std::isfinite(f11))) continue;
      auto val = [&](double u, double w) {
        return (1 - u) * (1 - w) * f00 + u * (1 - w) * f10 + (1 - u) * w * f01 + u * w * f11;
      };
      auto X = [&](double u) { return A[i] + u * (A[i + 1] - A[i]); };
      auto Y = [&](double w) { return B[j] + w * (B[j + 1] - B[j]); };
      for (int a = 0; a < kSub; ++a)
        for (int b = 0; b < kSub; ++b) {
          const double u0 = double(a) / kSub, u1 = double(a + 1) / kSub, w0 = double(b) / kSub,
                       w1 = double(b + 1) / kSub;
          field.triangles.push_back({X(u0), Y(w0), X(u1), Y(w0), X(u1), Y(w1)});
          field.values.push_back((val(u0, w0) + val(u1, w0) + val(u1, w1)) / 3);
          field.triangles.push_back({X(u0), Y(w0), X(u1), Y(w1), X(u0), Y(w1)});
          field.values.push_back((val(u0, w0) + val(u1, w1) + val(u0, w1)) / 3);
        }
    }
  return field;
}

// STEM_map.png: quantity q as a map over a full factorial's two parameters, the computed designs marked.
void map_picture(const Study& s, const std::vector<Row>& rows, const std::string& q, const std::string& stem,
                 const fs::path& out, std::vector<std::string>& files) {
  const auto& A = s.plan.parameters[0].values;
  const auto& B = s.plan.parameters[1].values;
  auto at = [&](std::size_t i, std::size_t j) -> const Row& { return rows[i * B.size() + j]; };
  const plot::FieldLayer field = interpolated_field(s, rows, q);
  if (field.triangles.empty()) return;
  plot::Figure m;
  m.title = q + " over " + s.plan.parameters[0].key + " and " + s.plan.parameters[1].key;
  plot::Panel p;
  p.x.label = s.plan.parameters[0].key;
  p.y.label = s.plan.parameters[1].key;
  p.legend = plot::LegendPosition::none;
  p.field = field;
  plot::Series pts;
  pts.style = plot::Style::markers;
  pts.color = 0;
  for (std::size_t i = 0; i < A.size(); ++i)
    for (std::size_t j = 0; j < B.size(); ++j)
      if (at(i, j).ok) pts.x.push_back(A[i]), pts.y.push_back(B[j]);
  p.series.push_back(pts);
  m.panels.push_back(p);
  m.height_px = 520;
  plot::write_png(m, out / (stem + "_map.png"));
  files.push_back(stem + "_map.png");
}

// STEM_histogram.png: the distribution of quantity q over a sampled design's jobs (none below two values).
void histogram_picture(const std::vector<Row>& rows, const std::string& q, const std::string& stem,
                       const fs::path& out, std::vector<std::string>& files) {
  std::vector<double> v;
  for (const auto& r : rows)
    if (r.ok && r.values.count(q)) v.push_back(r.values.at(q));
  if (v.size() < 2) return;
  const Stats st = stats(v);
  const int bins = std::clamp(static_cast<int>(std::sqrt(static_cast<double>(v.size()))), 5, 30);
  const double w = st.max > st.min ? (st.max - st.min) / bins : 1;
  std::vector<int> count(static_cast<std::size_t>(bins), 0);
  for (double x : v) ++count[static_cast<std::size_t>(std::min(bins - 1, static_cast<int>((x - st.min) / w)))];
  plot::Figure h;
  h.title = q + ": mean " + num(st.mean, 4) + ", sd " + num(st.sd, 3) + ", 5-95 % [" + num(st.p05, 4) + ", " +
            num(st.p95, 4) + "]";
  plot::Panel p;
  p.x.label = q;
  p.y.label = "jobs";
  p.legend = plot::LegendPosition::none;
  plot::Series bars;
  for (int b = 0; b < bins; ++b) {
    const double x0 = st.min + b * w, x1 = x0 + w, c = count[static_cast<std::size_t>(b)];
    bars.x.insert(bars.x.end(), {x0, x0, x1, x1});
    bars.y.insert(bars.y.end(), {0, c, c, 0});
  }
  p.series.push_back(bars);
  h.panels.push_back(p);
  plot::write_png(h, out / (stem + "_histogram.png"));
  files.push_back(stem + "_histogram.png");
}

// Each quantity against each parameter (one figure per quantity), a map over a full factorial's two parameters,
// a histogram per quantity for sampled designs.
void pictures(const Study& s, const std::vector<Row>& rows, const std::vector<std::string>& columns,
              const fs::path& out, std::vector<std::string>& files) {
  std::vector<std::string> shown;
  for (const auto& c : columns)
    if (c.find("stress_pass") == std::string::npos && c.find("usable_lo") == std::string::npos) shown.push_back(c);
  const bool sampled = s.plan.design == "latin_hypercube" || s.plan.design == "monte_carlo";
  for (const auto& q : shown) {
    const std::string stem = picture_stem(q);
    scatter_picture(s, rows, q, stem, out, files);
    if (s.plan.design == "full_factorial" && s.plan.parameters.size() == 2) map_picture(s, rows, q, stem, out, files);
    if (sampled) histogram_picture(rows, q, stem, out, files);
  }
}

// One at a time: a tornado per quantity, each parameter's range of the quantity as a bar about the base
// value (the parameters in the plan's order from the top; the legend names them).
void tornado_picture(const Study& s, const std::vector<Row>& rows, const std::vector<std::string>& columns,
                     const fs::path& out, std::vector<std::string>& files) {
  const Row* base = nullptr;
  for (const auto& r : rows)
    if (r.job->varied.empty() && r.ok) base = &r;
  if (!base) return;
  plot::Figure f;
  f.title = "One at a time: each parameter's range of each quantity (base dashed)";
  f.columns = 2;
  for (const auto& q : columns) {
    if (!base->values.count(q) || q.find("stress_pass") != std::string::npos || q.find("usable_lo") != std::string::npos)
      continue;
    plot::Panel p;
    p.x.label = q;
    p.y.label = "parameter (legend)";
    const std::size_t n = s.plan.parameters.size();
    for (std::size_t i = 0; i < n; ++i) {
      double lo = base->values.at(q), hi = lo;
      for (const auto& r : rows)
        if (r.ok && r.job->varied == s.plan.parameters[i].key && r.values.count(q))
          lo = std::min(lo, r.values.at(q)), hi = std::max(hi, r.values.at(q));
      plot::Series bar;
      bar.label = s.plan.parameters[i].key;
      bar.x = {lo, hi};
      const double y = static_cast<double>(n - i);
      bar.y = {y, y};
      bar.width = 8;
      p.series.push_back(bar);
    }
    plot::Series mid;
    mid.x = {base->values.at(q), base->values.at(q)};
    mid.y = {0.5, static_cast<double>(n) + 0.5};
    mid.dash = plot::Dash::dashed;
    mid.color = 7;
    p.series.push_back(mid);
    // Room above the bars for the legend, in the first panel only (the others share its colours).
    p.legend = f.panels.empty() ? plot::LegendPosition::top_right : plot::LegendPosition::none;
    p.y.range = std::make_pair(0.0, f.panels.empty() ? 2.0 * static_cast<double>(n) + 1 : static_cast<double>(n) + 1);
    f.panels.push_back(std::move(p));
  }
  if (f.panels.empty()) return;
  plot::write_png(f, out / "study_tornado.png");
  files.push_back("study_tornado.png");
}

void merge(const Study& s, bool quiet) {
  std::vector<std::string> columns;
  const std::vector<Row> rows = rows_of(s, columns);
  std::ostringstream c;
  c << "job,id,status";
  for (const auto& p : s.plan.parameters) c << "," << p.key;
  for (const auto& q : columns) c << "," << q;
  c << ",failure\n";
  int ok = 0, failed = 0, missing = 0;
  for (const auto& r : rows) {
    c << r.job->index << "," << r.job->id << "," << (r.missing ? "missing" : r.ok ? "ok" : "failed");
    for (double v : r.job->values) c << "," << num(v, 10);
    for (const auto& q : columns) c << "," << (r.values.count(q) ? num(r.values.at(q), 9) : "");
    c << "," << (r.failure.empty() ? "" : csv_cell(r.failure)) << "\n";
    (r.missing ? missing : r.ok ? ok : failed) += 1;
  }
  write_text_atomically(s.dir / "results.csv", c.str());
  json sum;
  sum["study"] = s.plan.name;
  sum["design"] = s.plan.design;
  sum["jobs"] = rows.size();
  sum["ok"] = ok;
  sum["failed"] = failed;
  sum["missing"] = missing;
  json qs = json::object();
  std::ostringstream table;
  table << "| quantity | n | mean | sd | min | 5 % | median | 95 % | max |\n|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& q : columns) {
    std::vector<double> v;
    for (const auto& r : rows)
      if (r.ok && r.values.count(q)) v.push_back(r.values.at(q));
    const Stats st = stats(v);
    qs[q] = {{"n", st.n},          {"mean", round_to(st.mean, 8)}, {"sd", round_to(st.sd, 6)},
             {"min", round_to(st.min, 8)}, {"p05", round_to(st.p05, 8)}, {"p50", round_to(st.p50, 8)},
             {"p95", round_to(st.p95, 8)}, {"max", round_to(st.max, 8)}};
    table << "| " << q << " | " << st.n << " | " << num(st.mean, 5) << " | " << num(st.sd, 3) << " | " << num(st.min, 5)
          << " | " << num(st.p05, 5) << " | " << num(st.p50, 5) << " | " << num(st.p95, 5) << " | " << num(st.max, 5)
          << " |\n";
  }
  sum["quantities"] = qs;
  // One at a time: each parameter's swing of each quantity (max - min over its values, the base included).
  std::ostringstream tornado;
  if (s.plan.design == "one_at_a_time") {
    json sens = json::object();
    tornado << "\n## Sensitivities (one at a time: the swing of each quantity over each parameter's values)\n\n| "
               "parameter |";
    for (const auto& q : columns) tornado << " " << q << " |";
    tornado << "\n|---|";
    for (std::size_t k = 0; k < columns.size(); ++k) tornado << "---|";
    tornado << "\n";
    for (const auto& p : s.plan.parameters) {
      tornado << "| " << p.key << " |";
      json pj = json::object();
      for (const auto& q : columns) {
        double lo = INFINITY, hi = -INFINITY;
        for (const auto& r : rows)
          if (r.ok && r.values.count(q) && (r.job->varied == p.key || r.job->varied.empty()))
            lo = std::min(lo, r.values.at(q)), hi = std::max(hi, r.values.at(q));
        const double swing = hi >= lo ? hi - lo : 0;
        pj[q] = round_to(swing, 6);
        tornado << " " << num(swing, 3) << " |";
      }
      sens[p.key] = pj;
      tornado << "\n";
    }
    sum["swing"] = sens;
  }
  write_text_atomically(s.dir / "summary.json", sum.dump(2) + "\n");
  const fs::path pics = s.dir / "pictures";
  fs::create_directories(pics);
  std::vector<std::string> files;
  pictures(s, rows, columns, pics, files);
  if (s.plan.design == "one_at_a_time") tornado_picture(s, rows, columns, pics, files);
  std::ostringstream rep;
  rep << "# Study " << s.plan.name << "\n\n" << s.plan.design << " over ";
  for (std::size_t i = 0; i < s.plan.parameters.size(); ++i) rep << (i ? ", " : "") << "`" << s.plan.parameters[i].key << "`";
  rep << " of `" << fs::path(s.plan.base_file).filename().string() << "`: " << rows.size() << " jobs, " << ok << " ok, "
      << failed << " failed, " << missing << " not run. Every job's values are in `results.csv`; failed jobs keep "
      << "their failure there.\n\n" << table.str() << tornado.str() << "\n";
  for (const auto& f : files) rep << "![" << f << "](pictures/" << f << ")\n";
  bool any_failed = false;
  for (const auto& r : rows)
    if (!r.ok && !r.missing) {
      if (!any_failed) rep << "\n## Failed jobs\n\n";
      any_failed = true;
      rep << "- job " << r.job->index << " (";
      for (std::size_t i = 0; i < r.job->overrides.size(); ++i) rep << (i ? ", " : "") << r.job->overrides[i].text();
      rep << "): " << r.failure << "\n";
    }
  write_text_atomically(s.dir / "report.md", rep.str());
  Progress(quiet).say("study " + s.plan.name + ": merged " + std::to_string(ok) + " ok, " + std::to_string(failed) +
                      " failed, " + std::to_string(missing) + " not run into " + s.dir.string() +
                      "/results.csv, summary.json, report.md");
}

// ---- Slurm --------------------------------------------------------------------------------------------

void write_slurm(const Study& s, const StudyArgs& a) {
  const fs::path exe = fs::canonical("/proc/self/exe");
  const fs::path dir = fs::absolute(s.dir);
  // Resources from the jobs already run (the base case's measured time and memory, with room), else defaults
  // that the report says are guesses.
  double secs = 0, mb = 0;
  for (const auto& j : s.jobs)
    if (auto r = existing_result(s, j)) secs = std::max(secs, r->value("seconds", 0.0)), mb = std::max(mb, r->value("peak_MB", 0.0));
  const bool measured = secs > 0;
  const long minutes = measured ? std::max(5L, static_cast<long>(std::ceil(3 * secs / 60))) : 30;
  const std::string time = !a.time.empty() ? a.time : format("%02ld:%02ld:00", minutes / 60, minutes % 60);
  const std::string mem = !a.mem.empty() ? a.mem : (measured ? format("%.0fM", std::max(500.0, 2 * mb)) : "2G");
  const std::size_t n = s.jobs.size();
  fs::create_directories(dir / "slurm");
  std::ostringstream arr;
  arr << "#!/bin/bash\n# " << s.plan.name << ": one array task per job of " << (dir / "manifest.json").string() << "\n"
      << "# resources: " << (measured ? "3x the slowest job run so far, 2x its peak memory" : "defaults (no job run yet)")
      << "\n#SBATCH --job-name=" << s.plan.name << "\n#SBATCH --array=0-" << n - 1
      << (a.max_running > 0 ? "%" + std::to_string(a.max_running) : "") << "\n#SBATCH --time=" << time
      << "\n#SBATCH --mem=" << mem << "\n#SBATCH --cpus-per-task=1\n#SBATCH --output="
      << (dir / "slurm" / "job_%a.out").string() << "\n"
      << (a.partition.empty() ? "" : "#SBATCH --partition=" + a.partition + "\n") << "exec " << exe.string()
      << " study run " << dir.string() << " --job \"$SLURM_ARRAY_TASK_ID\" --quiet\n";
  std::ostringstream mer;
  mer << "#!/bin/bash\n# " << s.plan.name << ": merge once the array has ended (afterany: failed tasks are rows)\n"
      << "#SBATCH --job-name=" << s.plan.name << "-merge\n#SBATCH --time=00:10:00\n#SBATCH --mem=1G\n"
      << "#SBATCH --output=" << (dir / "slurm" / "merge.out").string() << "\n"
      << (a.partition.empty() ? "" : "#SBATCH --partition=" + a.partition + "\n") << "exec " << exe.string()
      << " study merge " << dir.string() << " --quiet\n";
  write_text_atomically(dir / "slurm" / "array.sbatch", arr.str());
  write_text_atomically(dir / "slurm" / "merge.sbatch", mer.str());
  std::printf("jid=$(sbatch --parsable %s)\nsbatch --dependency=afterany:$jid %s\n",
              (dir / "slurm" / "array.sbatch").c_str(), (dir / "slurm" / "merge.sbatch").c_str());
}

void run_mpi(const Study& s, bool quiet) {
#ifdef DIAPHRAGM_HAVE_MPI
  // The profiling names (PMPI_): the MUMPS that Debian's Ipopt links brings a sequential MPI stub whose
  // MPI_Init would otherwise shadow OpenMPI's, leaving the library uninitialised.
  int rank = 0, size = 1;
  PMPI_Init(nullptr, nullptr);
  PMPI_Comm_rank(MPI_COMM_WORLD, &rank);
  PMPI_Comm_size(MPI_COMM_WORLD, &size);
  for (std::size_t i = static_cast<std::size_t>(rank); i < s.jobs.size(); i += static_cast<std::size_t>(size))
    run_one(s, i, quiet);
  PMPI_Barrier(MPI_COMM_WORLD);
  if (rank == 0) merge(s, quiet);
  PMPI_Finalize();
#else
  (void)s, (void)quiet;
  throw ConfigError("command line: option '--mpi': this diaphragm was built without MPI (install libopenmpi-dev, "
                    "then rebuild)");
#endif
}

int parallel_of(int jobs) {
  if (jobs > 0) return jobs;
  const long n = sysconf(_SC_NPROCESSORS_ONLN);
  return n > 0 ? static_cast<int>(n) : 1;
}

void plan_into(const std::string& config, const std::string& dir, bool quiet) {
  const calib::StudyPlan plan = calib::read_study(config);
  const auto jobs = calib::study_jobs(plan);
  fs::create_directories(dir);
  const fs::path m = fs::path(dir) / "manifest.json";
  if (fs::exists(m)) {
    // A study folder is planned once: the same plan again is a no-op (its results stay), another is an error.
    const json old = json::parse(file_text(m));
    if (old.value("input_hash", "") != plan.input_hash || old.value("study_file", "") != plan.study_file)
      throw ConfigError(m.string() + ": holds another study's plan; use a new --out folder");
  }
  write_text_atomically(m, manifest_json(plan, jobs).dump(2) + "\n");
  Progress(quiet).say("study " + plan.name + ": " + std::to_string(jobs.size()) + " jobs planned in " + m.string());
}

}  // namespace

Command add_study_command(CLI::App& app) {
  auto a = std::make_shared<StudyArgs>();
  Command c;
  c.sub = app.add_subcommand("study", "Design studies: plan a manifest of independent characterisations, run them "
                                      "here, on a Slurm array or anywhere, merge the results");
  c.sub->require_subcommand(0, 1);
  c.sub->add_option("config", a->config, "study file with a [study] table (plan, run here and merge)");
  c.sub->add_option("--out", a->dir, "the study's folder");
  c.sub->add_option("--jobs", a->jobs, "jobs at once (default: the cores)")->check(CLI::Range(1, 256));
  add_quiet_flag(c.sub, a->quiet);
  auto* plan = c.sub->add_subcommand("plan", "write DIR/manifest.json");
  plan->add_option("config", a->config, "study file")->required()->check(CLI::ExistingFile);
  plan->add_option("--out", a->dir, "the study's folder")->required();
  add_quiet_flag(plan, a->quiet);
  auto* run = c.sub->add_subcommand("run", "run one job (--job I) or every job not done (--jobs N)");
  run->add_option("dir", a->dir, "the study's folder")->required();
  run->add_option("--job", a->job, "the job's index in the manifest")->check(CLI::Range(0L, 10000000L));
  run->add_option("--jobs", a->jobs, "jobs at once (default: the cores)")->check(CLI::Range(1, 256));
  run->add_flag("--mpi", a->mpi, "under mpirun: the jobs shared over the ranks, rank 0 merges");
  add_quiet_flag(run, a->quiet);
  auto* mer = c.sub->add_subcommand("merge", "gather the jobs' results into results.csv, summary.json, report.md");
  mer->add_option("dir", a->dir, "the study's folder")->required();
  add_quiet_flag(mer, a->quiet);
  auto* slurm = c.sub->add_subcommand("slurm", "write an sbatch job array and its dependent merge job");
  slurm->add_option("dir", a->dir, "the study's folder")->required();
  slurm->add_option("--partition", a->partition, "Slurm partition");
  slurm->add_option("--time", a->time, "time limit per job (HH:MM:SS; default from the jobs run so far)");
  slurm->add_option("--mem", a->mem, "memory per job (e.g. 2G; default from the jobs run so far)");
  slurm->add_option("--max-running", a->max_running, "array tasks at once (%K)")->check(CLI::Range(1, 100000));
  c.run = [a, plan, run, mer, slurm]() -> int {
    if (plan->parsed()) return plan_into(a->config, a->dir, a->quiet), 0;
    if (run->parsed()) {
      const Study s = open_study(a->dir);
      if (a->mpi) return run_mpi(s, a->quiet), 0;
      if (a->job >= 0) {
        if (static_cast<std::size_t>(a->job) >= s.jobs.size())
          throw ConfigError("command line: option '--job': " + std::to_string(a->job) + " is not a job of " + a->dir +
                            " (0 to " + std::to_string(s.jobs.size() - 1) + ")");
        run_one(s, static_cast<std::size_t>(a->job), a->quiet);
      } else {
        run_all(s, parallel_of(a->jobs), a->quiet);
      }
      return 0;
    }
    if (mer->parsed()) return merge(open_study(a->dir), a->quiet), 0;
    if (slurm->parsed()) return write_slurm(open_study(a->dir), *a), 0;
    if (a->config.empty() || a->dir.empty())
      throw ConfigError("command line: study: give CONFIG --out DIR, or one of plan, run, merge, slurm");
    plan_into(a->config, a->dir, a->quiet);
    const Study s = open_study(a->dir);
    run_all(s, parallel_of(a->jobs), a->quiet);
    merge(s, a->quiet);
    return 0;
  };
  return c;
}

}  // namespace diaphragm::app
