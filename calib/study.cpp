#include "calib/study.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <sstream>

#include "calib/amplifier_study.hpp"
#include "calib/case_config.hpp"
#include "common/atomic_file.hpp"
#include "common/error.hpp"
#include "common/format.hpp"

namespace diaphragm::calib {

namespace {

namespace fs = std::filesystem;

// Uniform in [0, 1) from the generator's top 53 bits (the same numbers on every platform, unlike the
// standard distributions, whose algorithms the library chooses).
double uniform01(std::mt19937_64& g) { return static_cast<double>(g() >> 11) * 0x1.0p-53; }

// Standard normal by Box-Muller (one of the pair).
double normal01(std::mt19937_64& g) {
  double u = 0;
  while (u <= 0) u = uniform01(g);
  const double v = uniform01(g);
  return std::sqrt(-2 * std::log(u)) * std::cos(2 * std::numbers::pi * v);
}

double draw(const StudyParameter& p, std::mt19937_64& g) {
  if (p.distribution == "uniform") return p.lo + (p.hi - p.lo) * uniform01(g);
  if (p.distribution == "normal") return p.mean + p.sd * normal01(g);
  // Truncated normal by rejection (the bounds hold at least a few percent of the mass in any sensible
  // tolerance study; after 10,000 rejections the bound is taken).
  for (int i = 0; i < 10000; ++i) {
    const double x = p.mean + p.sd * normal01(g);
    if (x >= p.lo && x <= p.hi) return x;
  }
  return std::clamp(p.mean, p.lo, p.hi);
}

// The shortest text that reads back as the same double (0.7, not 0.69999999999999996).
std::string exact_text(double v) {
  for (int digits = 6; digits < 17; ++digits) {
    const std::string t = format("%.*g", digits, v);
    if (std::strtod(t.c_str(), nullptr) == v) return t;
  }
  return format("%.17g", v);
}

double base_of(const StudyParameter& p) {
  if (p.base_value) return *p.base_value;
  return p.values[(p.values.size() - 1) / 2];
}

// The amplifier of the job's case (calib/amplifier_study.hpp): its response sweeps, one at a time (the
// study's jobs are the parallelism), then the static state at each point, reached along x1 from 0 in 0.5 mm
// steps with the stop at its setting (the quasi-static path of the paper's rig).
void collect_far(const StudyPlan& plan, const StudyJob& job, const Case& c, StudyResult& r) {
  ConfigTable root = ConfigTable::parse_file(plan.base_file, job.overrides);
  AmplifierPlan ap = read_amplifier_plan(root, plan.base_file, false);
  ap.jobs = 1;
  const ResponseData data = run_response_sweeps(c, ap);
  const SampledResponse driver(response_samples(data.driver), ap.extrapolate_mm);
  const SampledResponse driven(response_samples(data.driven), ap.extrapolate_mm);
  for (const auto& [x1, x2] : plan.far_at) {
    MapOptions o = ap.map;
    o.x2_set_mm = {x2};
    o.angles_deg = {0};
    o.x1_mm.clear();
    for (double x = 0; x < x1 - 1e-9; x += 0.5) o.x1_mm.push_back(x);
    o.x1_mm.push_back(x1);
    const auto map = far_map(driver, driven, ap.chamber, o);
    const MapPoint* pt = find_point(map, x1, x2, 0);
    const std::string at = "_x1_" + num(x1) + "_set_" + num(x2);
    if (!pt || !pt->state.ok) continue;  // no state there: empty cells in the merged table
    r.values.emplace_back("FAR" + at, pt->state.FAR);
    r.values.emplace_back("F1" + at + "_N", pt->state.F1_N);
    r.values.emplace_back("F2" + at + "_N", pt->state.F2_N);
  }
}

}  // namespace

StudyPlan read_study(const std::string& path) {
  StudyPlan plan;
  plan.study_file = fs::absolute(path).lexically_normal().string();
  ConfigTable root = ConfigTable::parse_file(path);
  ConfigTable s = root.require_subtable("study");
  plan.name = s.get_string("name", fs::path(path).stem().string(), "the study's name");
  const std::string base = s.require_string("base", "the base case: a characterise file, relative to this file");
  plan.base_file = (fs::path(plan.study_file).parent_path() / base).lexically_normal().string();
  if (!fs::exists(plan.base_file)) s.fail("base", "no such file: " + plan.base_file);
  plan.design = s.get_string("design", "full_factorial", "how the jobs cover the parameters",
                             {"full_factorial", "one_at_a_time", "latin_hypercube", "monte_carlo"});
  const bool sampled = plan.design == "latin_hypercube" || plan.design == "monte_carlo";
  plan.samples = static_cast<int>(s.get_int("samples", sampled ? 0 : 1, "samples (latin hypercube, Monte Carlo)",
                                            Range::closed(0, 100000)));
  if (sampled && plan.samples < 1) s.fail("samples", "a " + plan.design + " design needs samples >= 1");
  plan.seed = static_cast<unsigned long>(
      s.get_int("seed", 1, "the random generator's seed (the same seed, the same samples)", Range::closed(0, 4e9)));
  for (const std::string& o : s.get_strings("set", {}, "overrides every job shares, KEY=VALUE as --set")) {
    try {
      plan.set.push_back(parse_override(o));
    } catch (const ConfigError& e) {
      s.fail("set", e.what());
    }
  }
  {
    const auto x1 = s.get_numbers("far_x1_mm", {}, "the amplifier's FAR at these strokes of shaft 1 (mm)");
    const auto x2 = s.get_numbers("far_x2_set_mm", {}, "... with the CD's stop at these settings (mm), one each");
    if (x1.size() != x2.size()) s.fail("far_x2_set_mm", "needs one setting per far_x1_mm value");
    for (std::size_t i = 0; i < x1.size(); ++i) plan.far_at.push_back({x1[i], x2[i]});
  }
  for (ConfigTable& t : s.array_of_tables("parameter")) {
    StudyParameter p;
    p.key = t.require_string("key", "a dotted key, as --set (rd.wall_thickness)");
    for (const auto& q : plan.parameters)
      if (q.key == p.key) t.fail("key", "'" + p.key + "' is varied twice");
    p.values = t.get_numbers("values", {}, "the values (full factorial, one at a time)");
    if (auto r = t.optional_pair("range", "[lo, hi]")) {
      if (!((*r)[1] > (*r)[0])) t.fail("range", "needs lo < hi");
      p.range = std::make_pair((*r)[0], (*r)[1]);
      const long count = t.get_int("count", 0, "values over the range, ends included (>= 2)", Range::closed(0, 10000));
      if (count == 1) t.fail("count", "must be >= 2 (the range's ends)");
      if (count >= 2) {
        if (!p.values.empty()) t.fail("count", "give values or range with count, not both");
        for (long i = 0; i < count; ++i)
          p.values.push_back((*r)[0] + ((*r)[1] - (*r)[0]) * static_cast<double>(i) / static_cast<double>(count - 1));
      }
    }
    p.distribution = t.get_string("distribution", "", "Monte Carlo: uniform, normal or truncated_normal",
                                  {"", "uniform", "normal", "truncated_normal"});
    if (p.distribution == "uniform" || p.distribution == "truncated_normal") {
      p.lo = t.require_number("lo", "the distribution's lower bound");
      p.hi = t.require_number("hi", "the distribution's upper bound");
      if (!(p.hi > p.lo)) t.fail("hi", "must exceed lo");
    }
    if (p.distribution == "normal" || p.distribution == "truncated_normal") {
      p.mean = t.require_number("mean", "the distribution's mean");
      p.sd = t.require_number("sd", "the distribution's standard deviation", Range::positive());
    }
    p.base_value = t.optional_number("base_value", "one at a time: the value held while the others move");
    if (plan.design == "full_factorial" || plan.design == "one_at_a_time") {
      if (p.values.empty()) t.fail("values", "a " + plan.design + " design needs values (or range with count)");
    } else if (plan.design == "latin_hypercube") {
      if (!p.range && p.distribution != "uniform")
        t.fail("range", "a latin_hypercube design needs range = [lo, hi] (or distribution = \"uniform\")");
      if (!p.range) p.range = std::make_pair(p.lo, p.hi);
    } else if (p.distribution.empty()) {
      t.fail("distribution", "a monte_carlo design needs a distribution");
    }
    t.finish();
    plan.parameters.push_back(p);
  }
  if (plan.parameters.empty()) s.fail("parameter", "no [[study.parameter]]: nothing to vary");
  s.finish();
  root.finish();
  plan.input_hash = "fnv1a64:" + hash_hex(file_text(plan.study_file) + file_text(plan.base_file));
  return plan;
}

std::vector<StudyJob> study_jobs(const StudyPlan& plan) {
  const std::size_t np = plan.parameters.size();
  std::vector<std::vector<double>> points;
  std::vector<std::string> varied;
  if (plan.design == "full_factorial") {
    std::vector<std::size_t> at(np, 0);
    while (true) {
      std::vector<double> v(np);
      for (std::size_t i = 0; i < np; ++i) v[i] = plan.parameters[i].values[at[i]];
      points.push_back(v);
      varied.emplace_back();
      std::size_t i = np;
      while (i > 0 && ++at[i - 1] == plan.parameters[i - 1].values.size()) at[--i] = 0;
      if (i == 0) break;
    }
  } else if (plan.design == "one_at_a_time") {
    std::vector<double> base(np);
    for (std::size_t i = 0; i < np; ++i) base[i] = base_of(plan.parameters[i]);
    points.push_back(base);
    varied.emplace_back();
    for (std::size_t i = 0; i < np; ++i)
      for (double v : plan.parameters[i].values) {
        if (v == base[i]) continue;
        std::vector<double> p = base;
        p[i] = v;
        points.push_back(p);
        varied.push_back(plan.parameters[i].key);
      }
  } else {
    std::mt19937_64 g(plan.seed);
    const std::size_t n = static_cast<std::size_t>(plan.samples);
    points.assign(n, std::vector<double>(np));
    varied.assign(n, "");
    for (std::size_t i = 0; i < np; ++i) {
      const StudyParameter& p = plan.parameters[i];
      if (plan.design == "latin_hypercube") {
        // One sample in each of n equal strata, the strata shuffled per parameter (Fisher-Yates on our own
        // uniform numbers: the same permutation everywhere).
        std::vector<std::size_t> perm(n);
        for (std::size_t k = 0; k < n; ++k) perm[k] = k;
        for (std::size_t k = n; k > 1; --k) std::swap(perm[k - 1], perm[static_cast<std::size_t>(uniform01(g) * k)]);
        for (std::size_t k = 0; k < n; ++k)
          points[k][i] = p.range->first + (p.range->second - p.range->first) *
                                              (static_cast<double>(perm[k]) + uniform01(g)) / static_cast<double>(n);
      } else {
        for (std::size_t k = 0; k < n; ++k) points[k][i] = draw(p, g);
      }
    }
  }
  const std::string base_bytes = file_text(plan.base_file);
  std::vector<StudyJob> jobs;
  for (std::size_t k = 0; k < points.size(); ++k) {
    StudyJob j;
    j.index = k;
    j.values = points[k];
    j.varied = varied[k];
    std::string key = base_bytes;
    for (const Override& o : plan.set) j.overrides.push_back(o), key += "\n" + o.text();
    for (std::size_t i = 0; i < np; ++i) {
      j.overrides.push_back({plan.parameters[i].key, exact_text(points[k][i])});
      key += "\n" + j.overrides.back().text();
    }
    j.id = hash_hex(key);
    jobs.push_back(std::move(j));
  }
  return jobs;
}

StudyResult run_study_job(const StudyPlan& plan, const StudyJob& job) {
  StudyResult r;
  const auto t0 = std::chrono::steady_clock::now();
  auto first_line = [](const std::string& s) { return s.substr(0, s.find('\n')); };
  try {
    Case c = build_case(plan.base_file, job.overrides);
    mesh_case(c);
    c.stop_on_failure = true;
    r.case_hash = c.provenance.case_hash;
    const Result res = characterise(c);
    for (const auto& d : res.diaphragms) {
      if (d.failure) {
        r.failure = d.name + ": " + d.failure->phase + ": " + first_line(d.failure->message);
        break;
      }
      const DiaphragmCoefficients& co = d.coefficients;
      const std::string n = d.name + ".";
      if (co.load_case == LoadCase::stroke) {
        r.values.emplace_back(n + "k_N_per_mm", co.force_fit.slope);
        r.values.emplace_back(n + "kv_mm3_per_mm", co.volume_fit.slope);
      }
      r.values.emplace_back(n + "area_mm2", co.area_from_pressure_mm2.value_or(co.area_from_volume_mm2));
      if (co.compliance_mm3_per_MPa) r.values.emplace_back(n + "compliance_mm3_per_MPa", *co.compliance_mm3_per_MPa);
      r.values.emplace_back(n + "max_stress_MPa", co.stress.max_excl_MPa);
      if (co.stress.allowable_MPa > 0) r.values.emplace_back(n + "stress_pass", co.stress.pass ? 1.0 : 0.0);
      r.values.emplace_back(n + "usable_lo_mm", co.stress.usable_lo_mm);
      r.values.emplace_back(n + "usable_hi_mm", co.stress.usable_hi_mm);
    }
    if (r.failure.empty() && res.amplifier) {
      r.values.emplace_back("kp1", res.amplifier->kp1);
      r.values.emplace_back("kp2", res.amplifier->kp2_fe);
    }
    if (r.failure.empty() && !plan.far_at.empty()) {
      if (!c.amplifier) throw ConfigError(plan.study_file + ": key 'study.far_x1_mm': the base case has no amplifier pair");
      collect_far(plan, job, c, r);
    }
    r.ok = r.failure.empty();
  } catch (const std::exception& e) {
    r.failure = first_line(e.what());
  }
  if (!r.ok) r.values.clear();
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace diaphragm::calib
