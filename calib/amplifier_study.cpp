#include "calib/amplifier_study.hpp"

#include "common/error.hpp"
#include "common/format.hpp"
#include "common/parallel_for.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <mutex>

namespace diaphragm::calib {

namespace fs = std::filesystem;

namespace {

std::vector<double> stations(double lo, double hi, double step) {
  std::vector<double> v;
  const int n = static_cast<int>(std::floor((hi - lo) / step + 1e-9));
  for (int i = 0; i <= n; ++i) v.push_back(lo + i * step);
  if (hi - v.back() > 1e-9 * std::max(1.0, std::abs(hi))) v.push_back(hi);
  return v;
}

// Three significant digits: the estimated grid reads as it is meant (0.0625 MPa, not 0.062493...).
double round3(double v) {
  if (v == 0) return 0;
  const double e = std::pow(10.0, std::floor(std::log10(std::abs(v))) - 2);
  return std::round(v / e) * e;
}

}  // namespace

StaticExperiments read_static_experiments(const std::string& path) {
  ConfigTable root = ConfigTable::parse_file(path);
  StaticExperiments x;
  x.path = path;
  x.source = root.get_string("source", "", "where the data come from (citation)");
  const std::string kind = root.get_string("kind", "static", "what the file holds", {"static"});
  (void)kind;
  for (auto& t : root.array_of_tables("point")) {
    StaticExperiments::Point p;
    p.x1_mm = t.require_number("x1_mm", "shaft 1's stroke (mm)");
    p.x2_set_mm = t.require_number("x2_set_mm", "the stop's set displacement of shaft 2 (mm)");
    p.angle_deg = t.get_number("angle_deg", 0, "the replenishment shaft's angle (degrees)");
    p.FAR = t.optional_number("FAR", "measured F2 / F1").value_or(ReferenceValues::none);
    p.F1_N = t.optional_number("F1_N", "measured force on shaft 1 (N)").value_or(ReferenceValues::none);
    p.F2_N = t.optional_number("F2_N", "measured force on shaft 2 (N)").value_or(ReferenceValues::none);
    p.note = t.get_string("note", "", "what the point is (text)");
    t.finish();
    x.points.push_back(p);
  }
  if (auto t = root.subtable("slopes")) {
    auto& s = x.slopes;
    s.F1_vs_x1 = t->optional_number("F1_vs_x1_N_per_mm", "average dF1/dx1, CD on its stop").value_or(ReferenceValues::none);
    s.F2_vs_x1 = t->optional_number("F2_vs_x1_N_per_mm", "average dF2/dx1, CD on its stop").value_or(ReferenceValues::none);
    if (auto r = t->optional_pair("x2_set_range", "the stop settings the x1 slopes average over (mm)")) s.x2_set_range = *r;
    s.F1_vs_x2 = t->optional_number("F1_vs_x2_N_per_mm", "average dF1/dx2_set at a set x1").value_or(ReferenceValues::none);
    s.F2_vs_x2 = t->optional_number("F2_vs_x2_N_per_mm", "average dF2/dx2_set at a set x1").value_or(ReferenceValues::none);
    if (auto r = t->optional_pair("x1_set_range", "the x1 settings the x2 slopes average over (mm)")) s.x1_set_range = *r;
    t->finish();
  }
  for (auto& t : root.array_of_tables("critical_curve")) {
    StaticExperiments::Curve c;
    c.level = t.require_number("FAR", "the FAR level", Range::positive());
    c.poly = t.get_numbers("poly", {}, "x2 = sum poly[k] x1^k, lowest power first (mm)");
    if (c.poly.empty()) t.fail("poly", "missing: the curve's coefficients, lowest power first");
    t.finish();
    x.curves.push_back(c);
  }
  if (auto t = root.subtable("initial_volume")) {
    StaticExperiments::InitialVolume v;
    v.x1_mm = t->get_number("x1_mm", 6, "shaft 1's stroke where the increments were read (mm)");
    v.x2_set_mm = t->get_number("x2_set_mm", 0, "the stop's setting (mm)");
    v.dF1_per_180_N = t->require_number("dF1_per_180deg_N", "F1's rise per 180 degrees of the shaft (N)");
    v.dF2_per_180_N = t->require_number("dF2_per_180deg_N", "F2's rise per 180 degrees of the shaft (N)");
    t->finish();
    x.initial_volume = v;
  }
  x.not_modelled = root.get_strings("not_modelled", {}, "what the measurements contain that the model leaves out");
  root.finish();
  return x;
}

AmplifierPlan read_amplifier_plan(ConfigTable& root, const std::string& config_path, bool load_experiments) {
  AmplifierPlan p;
  std::optional<ConfigTable> amp = root.subtable("amplifier");
  auto sub = [&](const char* name) -> std::optional<ConfigTable> {
    if (!amp) return std::nullopt;
    return amp->subtable(name);
  };
  if (auto t = sub("chamber")) {
    auto& c = p.chamber;
    c.extra_compliance_mm3_per_MPa = t->get_number(
        "extra_compliance", 0, "chamber compliance beside the diaphragms: air, housing, seals (mm^3/MPa)",
        Range::non_negative());
    c.bulk_modulus_MPa = t->get_number("bulk_modulus", 0, "the liquid's bulk modulus (MPa); 0: incompressible",
                                       Range::non_negative());
    c.liquid_volume_mm3 = t->get_number("liquid_volume", 0, "the chamber's liquid volume (mm^3), for bulk_modulus",
                                        Range::non_negative());
    if (c.bulk_modulus_MPa > 0 && c.liquid_volume_mm3 <= 0)
      t->fail("liquid_volume", "a compressible liquid (bulk_modulus > 0) needs the chamber's liquid volume (mm^3)");
    p.map.shaft.thread_pitch_mm = t->get_number(
        "thread_pitch", 1.0, "the replenishment shaft's thread pitch (mm; the paper gives none)", Range::positive());
    p.map.shaft.diameter_mm = t->get_number(
        "shaft_diameter", 10.0, "the replenishment shaft's sealed diameter (mm; the paper gives none)",
        Range::positive());
    t->finish();
  }
  double x1_lo = -1, x1_hi = 6, x1_step = 0.5, x2_lo = 0, x2_hi = 1.2, x2_step = 0.1;
  if (auto t = sub("map")) {
    x1_lo = t->get_number("x1_min", -1, "shaft 1's stroke, first (mm)");
    x1_hi = t->get_number("x1_max", 6, "shaft 1's stroke, last (mm)");
    x1_step = t->get_number("x1_step", 0.5, "between strokes of shaft 1 (mm)", Range::positive());
    if (!(x1_hi > x1_lo)) t->fail("x1_max", "must exceed x1_min (" + num(x1_lo) + " mm)");
    x2_lo = t->get_number("x2_set_min", 0, "the stop's set displacement, first (mm)");
    x2_hi = t->get_number("x2_set_max", 1.2, "the stop's set displacement, last (mm)");
    x2_step = t->get_number("x2_set_step", 0.1, "between stop settings (mm)", Range::positive());
    if (!(x2_hi >= x2_lo)) t->fail("x2_set_max", "must not be below x2_set_min (" + num(x2_lo) + " mm)");
    p.map.angles_deg = t->get_numbers("angles", {0, 180, 360}, "replenishment shaft angles (degrees)");
    p.map.load_N = t->get_number("load", 0, "force of the load on shaft 2 against the liquid (N)");
    p.far_levels = t->get_numbers("far_levels", {1, 1.5, 2}, "FAR levels of the critical curves", Range::positive());
    const std::vector<double> orders =
        t->get_numbers("curve_order", {4, 2, 3}, "polynomial order per FAR level (or one for all)", {0, 8});
    p.curve_orders.clear();
    for (std::size_t i = 0; i < p.far_levels.size(); ++i)
      p.curve_orders.push_back(static_cast<int>(orders.size() == 1 ? orders[0] : i < orders.size() ? orders[i] : 3));
    if (orders.size() != 1 && orders.size() != p.far_levels.size())
      t->fail("curve_order", "give one order, or one per FAR level (" + std::to_string(p.far_levels.size()) + ")");
    const std::vector<double> cx = t->get_numbers("check_x1", {3, 4, 5}, "the FE coupled check's strokes (mm)");
    const std::vector<double> cy = t->get_numbers("check_x2_set", {0.2, 0.4, 0.6}, "... and stop settings (mm)");
    if (cx.size() != cy.size()) t->fail("check_x2_set", "needs as many values as check_x1 (" + std::to_string(cx.size()) + ")");
    for (std::size_t i = 0; i < cx.size(); ++i) p.check_points.push_back({cx[i], cy[i]});
    const std::string ex = t->get_string("experiments", "", "a static dataset to compare with (TOML, relative to this file)");
    if (!ex.empty() && load_experiments) {
      fs::path f = ex;
      if (f.is_relative()) f = fs::path(config_path).parent_path() / f;
      if (!fs::exists(f)) t->fail("experiments", "no such file: " + f.string());
      p.experiments = read_static_experiments(f.string());
    }
    t->finish();
  }
  p.map.x1_mm = stations(x1_lo, x1_hi, x1_step);
  p.map.x2_set_mm = stations(x2_lo, x2_hi, x2_step);
  p.driver_stroke = {std::min(0.0, x1_lo), std::max(0.0, x1_hi)};
  p.driven_stroke = {std::min(-0.4, x2_lo - 0.4), x2_hi + 0.2};
  if (auto t = sub("response")) {
    p.pressures = t->get_numbers("pressures", {}, "the response grid's pressures (MPa); empty: estimated");
    std::sort(p.pressures.begin(), p.pressures.end());
    if (!p.pressures.empty() && p.pressures.size() < 3)
      t->fail("pressures", "give three pressures or more (or none, to have them estimated)");
    p.probe_pressure_MPa = t->get_number("probe_pressure", 0.01, "the probe sweeps' pressure for the estimate (MPa)",
                                         Range::positive());
    p.pressure_margin = t->get_number("pressure_margin", 1.3, "the estimated grid's top over the estimate",
                                      Range::closed(1, 10));
    p.extrapolate_mm = t->get_number("extrapolate", 0.5, "how far beyond its last station a sweep's response is "
                                     "continued along its end tangent (mm; flagged in the map)", Range::non_negative());
    p.driver_step_mm = t->get_number("driver_step", 0.25, "stations of the driver's sweeps (mm)", Range::positive());
    p.driven_step_mm = t->get_number("driven_step", 0.1, "stations of the driven's sweeps (mm)", Range::positive());
    if (auto r = t->optional_pair("driver_stroke", "the driver's swept x1 (mm)")) p.driver_stroke = *r;
    if (auto r = t->optional_pair("driven_stroke", "the driven's swept x2 (mm)")) p.driven_stroke = *r;
    for (const char* k : {"driver_stroke", "driven_stroke"}) {
      const auto& s = std::string(k) == "driver_stroke" ? p.driver_stroke : p.driven_stroke;
      if (!(s[0] <= 0 && s[1] >= 0 && s[1] > s[0])) t->fail(k, "must be [lo, hi] with lo <= 0 <= hi, lo < hi");
    }
    t->finish();
  }
  return p;
}

std::string ResponseJob::id() const { return diaphragm + "_p" + num(pressure_MPa) + "MPa"; }

std::vector<ResponseJob> response_jobs(const Case& c, const AmplifierPlan& plan, const std::vector<double>& pressures) {
  if (!c.amplifier) throw InputError("amplifier", "the amplifier needs a pair of diaphragms ([amplifier] driver, driven)");
  std::vector<ResponseJob> jobs;
  for (bool driver : {true, false})
    for (double p : pressures) {
      ResponseJob j;
      j.driver = driver;
      j.diaphragm = driver ? c.amplifier->driver : c.amplifier->driven;
      j.pressure_MPa = p;
      if (driver) j.x_min = plan.driver_stroke[0], j.x_max = plan.driver_stroke[1], j.step = plan.driver_step_mm;
      else j.x_min = -plan.driven_stroke[1], j.x_max = -plan.driven_stroke[0], j.step = plan.driven_step_mm;
      jobs.push_back(j);
    }
  return jobs;
}

SweepResult run_response_job(const Case& c, const ResponseJob& job) {
  const DiaphragmCase* d = c.find(job.diaphragm);
  if (!d) throw InputError("amplifier", "no diaphragm named '" + job.diaphragm + "'");
  StrokeSweepOptions so;
  so.x_min = job.x_min, so.x_max = job.x_max, so.step = job.step, so.pressure = job.pressure_MPa;
  DiaphragmSetup setup = d->setup;
  setup.solver.threads = 1;  // the jobs are the parallelism
  // A stall ends the sweep with its converged stations (the surface uses them and flags what lies beyond):
  // rerunning it on the stable path costs five times a sweep and moves the end by a station or two.
  setup.solver.stable_path_on_stall = false;
  return sweep_stroke(setup, so);
}

namespace {

const SweepRow* row_at(const SweepResult& s, double x) {
  for (const auto& r : s.rows)
    if (std::abs(r.x_mm - x) < 1e-9) return &r;
  return nullptr;
}

void run_jobs(const Case& c, const AmplifierPlan& plan, const std::vector<ResponseJob>& jobs,
              std::vector<SweepResult>& out, const std::function<void(const std::string&)>& progress,
              int& done, int total) {
  out.assign(jobs.size(), {});
  std::mutex m;
  parallel_for(jobs.size(), resolve_threads(plan.jobs), [&](std::size_t i) {
    out[i] = run_response_job(c, jobs[i]);
    std::lock_guard<std::mutex> lock(m);
    ++done;
    if (progress)
      progress("response sweep " + std::to_string(done) + " of " + std::to_string(total) + ": " + jobs[i].id() +
               (out[i].completed() ? "" : " (did not complete)") + ", " + num(out[i].stats.seconds, 3) + " s");
  });
}

}  // namespace

ResponseData run_response_sweeps(const Case& c, const AmplifierPlan& plan,
                                 const std::function<void(const std::string&)>& progress) {
  ResponseData data;
  std::vector<double> probe{0.0, plan.probe_pressure_MPa};
  std::vector<double> grid = plan.pressures;
  int done = 0;
  std::vector<SweepResult> first;
  const std::vector<ResponseJob> j0 = response_jobs(c, plan, grid.empty() ? probe : grid);
  const int total_guess = static_cast<int>(grid.empty() ? 2 * 8 : j0.size());
  run_jobs(c, plan, j0, first, progress, done, total_guess);
  std::vector<ResponseJob> jobs = j0;
  std::vector<SweepResult> results = first;
  PressureEstimate& e = data.estimate;
  if (grid.empty()) {
    // The estimate from the probes: kv1 x1_max + the largest initial volume over the compliances.
    const SweepResult& r0 = first[0];
    const SweepResult& r1 = first[1];
    const SweepResult& d0 = first[2];
    const SweepResult& d1 = first[3];
    const SweepRow *a0 = row_at(r0, 0), *a1 = row_at(r1, 0), *b0 = row_at(d0, 0), *b1 = row_at(d1, 0);
    const SweepRow& end = r0.rows.empty() ? SweepRow{} : r0.rows.back();
    if (!a0 || !a1 || !b0 || !b1 || !(end.x_mm > 0))
      throw InputError("amplifier.response.probe_pressure",
                       "the probe sweeps did not reach x = 0 or the stroke's end at both pressures; give "
                       "[amplifier.response] pressures explicitly");
    e.c1_mm3_per_MPa = -(a1->V_mm3 - a0->V_mm3) / plan.probe_pressure_MPa;
    e.c2_mm3_per_MPa = -(b1->V_mm3 - b0->V_mm3) / plan.probe_pressure_MPa;
    e.kv1_mm3_per_mm = end.V_mm3 / end.x_mm;
    e.chamber_mm3_per_MPa = plan.chamber.compliance();
    double angle = 0;
    for (double a : plan.map.angles_deg) angle = std::max(angle, a);
    const double x1_max = plan.map.x1_mm.empty() ? plan.driver_stroke[1] : plan.map.x1_mm.back();
    e.volume_mm3 = e.kv1_mm3_per_mm * x1_max + plan.map.shaft.volume_mm3(angle);
    const double C = e.c1_mm3_per_MPa + e.c2_mm3_per_MPa + e.chamber_mm3_per_MPa;
    e.p_max_MPa = e.volume_mm3 / C;
    const double top = round3(plan.pressure_margin * e.p_max_MPa);
    grid = {round3(-0.1 * top), 0.0, plan.probe_pressure_MPa};
    // Denser near the top, where the stiffening diaphragms need a little more than the linear estimate.
    for (double f : {0.25, 0.5, 0.75, 0.9, 1.0})
      if (round3(f * top) > plan.probe_pressure_MPa * 1.5) grid.push_back(round3(f * top));
    std::sort(grid.begin(), grid.end());
    grid.erase(std::unique(grid.begin(), grid.end()), grid.end());
    e.how = "kv1 " + num(e.kv1_mm3_per_mm, 4) + " mm^3/mm x " + num(x1_max) + " mm + " +
            num(plan.map.shaft.volume_mm3(angle), 4) + " mm^3 initial volume = " + num(e.volume_mm3, 4) +
            " mm^3 over the compliances " + num(e.c1_mm3_per_MPa, 4) + " (driver) + " + num(e.c2_mm3_per_MPa, 4) +
            " (driven, shaft held) + " + num(e.chamber_mm3_per_MPa, 4) + " (chamber) mm^3/MPa = " +
            num(e.p_max_MPa, 3) + " MPa; the grid reaches " + num(plan.pressure_margin) + " times that";
    std::vector<double> rest;
    for (double p : grid)
      if (p != 0.0 && p != plan.probe_pressure_MPa) rest.push_back(p);
    std::vector<SweepResult> more;
    const std::vector<ResponseJob> j1 = response_jobs(c, plan, rest);
    run_jobs(c, plan, j1, more, progress, done, static_cast<int>(j0.size() + j1.size()));
    jobs.insert(jobs.end(), j1.begin(), j1.end());
    results.insert(results.end(), more.begin(), more.end());
  } else {
    e.how = "the pressures given in [amplifier.response] pressures";
  }
  e.grid = grid;
  // By diaphragm, then pressure (the order does not depend on how the jobs ran).
  std::vector<std::size_t> order(jobs.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    if (jobs[a].driver != jobs[b].driver) return jobs[a].driver;
    return jobs[a].pressure_MPa < jobs[b].pressure_MPa;
  });
  for (std::size_t i : order) {
    if (!results[i].completed())
      data.failures.push_back(jobs[i].id() + ": " +
                              results[i].failure->message.substr(0, results[i].failure->message.find('\n')));
    (jobs[i].driver ? data.driver : data.driven).push_back(std::move(results[i]));
  }
  data.jobs_run = static_cast<int>(jobs.size());
  return data;
}

namespace {

// One diaphragm's FE state at (x, p): pressurised at x = 0, then stroked to x. F, V, or nothing.
std::optional<std::pair<double, double>> fe_point(const DiaphragmSetup& base, double x, double p, double step) {
  DiaphragmSetup setup = base;
  setup.solver.threads = 1;
  setup.solver.stable_path_on_stall = false;  // as the response sweeps (the same path)
  if (std::abs(x) < 1e-9) {
    if (std::abs(p) < 1e-12) return std::make_pair(0.0, 0.0);
    PressureRampOptions o;
    o.hold_x_mm = 0, o.p_max = p, o.p_step = std::abs(p);
    const SweepResult s = ramp_pressure(setup, o);
    if (!s.completed() || s.rows.empty()) return std::nullopt;
    return std::make_pair(s.rows.back().F_N, s.rows.back().V_mm3);
  }
  StrokeSweepOptions o;
  // The response sweeps' station spacing, so that the stepping follows the same path (past a bifurcation,
  // longer steps can land on another branch).
  o.x_min = std::min(0.0, x), o.x_max = std::max(0.0, x), o.step = std::min(std::abs(x), step), o.pressure = p;
  const SweepResult s = sweep_stroke(setup, o);
  if (!s.completed()) return std::nullopt;
  const SweepRow* r = row_at(s, x);
  if (!r) return std::nullopt;
  return std::make_pair(r->F_N, r->V_mm3);
}

}  // namespace

CoupledCheck coupled_fe_check(const Case& c, const AmplifierPlan& plan, const DiaphragmResponse& driver,
                              const DiaphragmResponse& driven, double x1, double x2) {
  CoupledCheck k;
  k.x1_mm = x1, k.x2_set_mm = x2;
  OperatingPoint op;
  op.x1_mm = x1, op.x2_stop_mm = x2, op.load_N = plan.map.load_N;
  k.surface = solve_static(driver, driven, plan.chamber, op);
  if (!k.surface.ok) {
    k.why = "the surface model has no state there: " + k.surface.why;
    return k;
  }
  if (!k.surface.on_stop) {
    k.why = "shaft 2 is short of its stop there (the check is on the stop)";
    return k;
  }
  const DiaphragmSetup& a = c.find(c.amplifier->driver)->setup;
  const DiaphragmSetup& b = c.find(c.amplifier->driven)->setup;
  const double C = plan.chamber.compliance();
  double F1 = 0, F2 = 0;
  auto g = [&](double p, double& out) {
    std::optional<std::pair<double, double>> ra, rb;
    // The two FE solves are independent: side by side.
    parallel_for(2, 2, [&](std::size_t i) { (i == 0 ? ra : rb) = i == 0 ? fe_point(a, x1, p, plan.driver_step_mm) : fe_point(b, -x2, p, plan.driven_step_mm);
    });
    k.fe_solves += 2;
    if (!ra || !rb) return false;
    F1 = ra->first, F2 = rb->first;
    out = ra->second + rb->second - C * p;
    return true;
  };
  // Secant from the surface model's pressure (the FE root is near it).
  double p0 = k.surface.p_MPa, p1 = p0 * 1.01 + 1e-4, g0 = 0, g1 = 0;
  if (!g(p0, g0) || !g(p1, g1)) {
    k.why = "an FE solve near the surface model's pressure did not converge";
    return k;
  }
  // 1e-4 of the displaced volume: the pressure to ~1e-4 relative, far inside the 2 % the check is read against.
  const auto at0 = driver.at(x1, p0);
  const double vtol = 1e-4 * std::max(1.0, std::abs(at0 ? at0->V : 1.0));
  for (int it = 0; it < 12 && std::abs(g1) > vtol; ++it) {
    if (g1 == g0) break;
    const double p2 = p1 - g1 * (p1 - p0) / (g1 - g0);
    p0 = p1, g0 = g1, p1 = p2;
    if (!g(p1, g1)) {
      k.why = "an FE solve at p = " + num(p1) + " MPa did not converge";
      return k;
    }
  }
  if (std::abs(g1) > vtol) {
    k.why = "the secant iteration did not balance the volume (" + num(g1) + " mm^3 left)";
    return k;
  }
  k.fe.ok = true;
  k.fe.x1_mm = x1, k.fe.x2_mm = x2, k.fe.p_MPa = p1, k.fe.F1_N = F1, k.fe.F2_N = F2, k.fe.on_stop = true;
  k.fe.FAR = F2 / F1;
  k.rel_F1 = std::abs(k.surface.F1_N - F1) / std::abs(F1);
  k.rel_F2 = std::abs(k.surface.F2_N - F2) / std::abs(F2);
  k.rel_p = std::abs(k.surface.p_MPa - p1) / std::abs(p1);
  k.ok = true;
  return k;
}

}  // namespace diaphragm::calib

namespace diaphragm::calib {

namespace {

// The average over stop settings (or strokes) of the least-squares slope of a force against the other
// stroke, over the map's points on the stop at angle 0: how the paper reads its Figs. 16-17.
double average_slope(const std::vector<MapPoint>& map, bool against_x1, std::array<double, 2> range, bool F1) {
  std::map<double, std::vector<std::pair<double, double>>> lines;
  for (const auto& m : map) {
    if (m.angle_deg != 0 || !m.state.ok || !m.state.on_stop) continue;
    const double fixed = against_x1 ? m.x2_set_mm : m.state.x1_mm;
    if (fixed < range[0] - 1e-9 || fixed > range[1] + 1e-9) continue;
    const double var = against_x1 ? m.state.x1_mm : m.x2_set_mm;
    lines[fixed].emplace_back(var, F1 ? m.state.F1_N : m.state.F2_N);
  }
  double sum = 0;
  int n = 0;
  for (const auto& [k, pts] : lines) {
    if (pts.size() < 2) continue;
    std::vector<double> x, y;
    for (const auto& [a, b] : pts) x.push_back(a), y.push_back(b);
    sum += polyfit(x, y, 1)[1];
    ++n;
  }
  return n > 0 ? sum / n : ReferenceValues::none;
}

// The amplifier's analysis in its parts: the map, its pressures and critical curves, the initial volume's
// increments; with static experiments, the chamber compliance fitted to them and the comparison with them
// (points, slopes, critical curves, initial volume), each with the configured and the fitted chamber.
class Analysis {
 public:
  Analysis(const AmplifierPlan& plan, const DiaphragmResponse& driver, const DiaphragmResponse& driven)
      : plan_(plan), driver_(driver), driven_(driven), ex_(plan.experiments ? &*plan.experiments : nullptr),
        x2_lo_(plan.map.x2_set_mm.front()), x2_hi_(plan.map.x2_set_mm.back()) {}

  AmplifierAnalysis run() {
    map_and_curves();
    initial_volume_increments();
    if (!ex_) return a_;
    fit_chamber();
    compare_points();
    compare_slopes();
    compare_curves();
    if (ex_->initial_volume) compare_initial_volume();
    return a_;
  }

 private:
  // The map, the range of its pressures (and how many points are unknown), the critical curves.
  void map_and_curves() {
    a_.map = far_map(driver_, driven_, plan_.chamber, plan_.map);
    a_.p_min_MPa = 1e300, a_.p_max_MPa = -1e300;
    for (const auto& m : a_.map) {
      if (!m.state.ok) {
        ++a_.unknown_points;
        continue;
      }
      a_.p_min_MPa = std::min(a_.p_min_MPa, m.state.p_MPa), a_.p_max_MPa = std::max(a_.p_max_MPa, m.state.p_MPa);
    }
    if (a_.p_min_MPa > a_.p_max_MPa) a_.p_min_MPa = a_.p_max_MPa = 0;
    for (std::size_t i = 0; i < plan_.far_levels.size(); ++i)
      a_.curves.push_back(critical_curve(driver_, driven_, plan_.chamber, plan_.far_levels[i], plan_.map.x1_mm, x2_lo_,
                                         x2_hi_, plan_.curve_orders[i], plan_.map.load_N));
  }

  // The initial volume: increments per 180 degrees at (x1, x2_set).
  void initial_volume_increments() {
    const double iv_x1 = ex_ && ex_->initial_volume ? ex_->initial_volume->x1_mm : plan_.map.x1_mm.back();
    const double iv_x2 = ex_ && ex_->initial_volume ? ex_->initial_volume->x2_set_mm : x2_lo_;
    OperatingPoint op;
    op.x1_mm = iv_x1, op.x2_stop_mm = iv_x2, op.load_N = plan_.map.load_N;
    const AmplifierState s0 = solve_static(driver_, driven_, plan_.chamber, op);
    op.dV0_mm3 = plan_.map.shaft.volume_mm3(180);
    const AmplifierState s1 = solve_static(driver_, driven_, plan_.chamber, op, &s0);
    if (s0.ok && s1.ok) a_.dF1_per_180_N = s1.F1_N - s0.F1_N, a_.dF2_per_180_N = s1.F2_N - s0.F2_N;
  }

  // The chamber compliance that explains the largest measured F2 at angle 0.
  void fit_chamber() {
    const StaticExperiments::Point* top = nullptr;
    for (const auto& p : ex_->points)
      if (p.angle_deg == 0 && std::isfinite(p.F2_N) && (!top || p.F2_N > top->F2_N)) top = &p;
    fitted_ = plan_.chamber;
    if (top) {
      a_.fitted_compliance_mm3_per_MPa =
          compliance_for_force(driver_, driven_, plan_.chamber, top->x1_mm, top->x2_set_mm, top->F2_N);
      a_.fitted_at =
          "x1 = " + num(top->x1_mm) + " mm, x2_set = " + num(top->x2_set_mm) + " mm, F2 = " + num(top->F2_N) + " N";
      if (a_.fitted_compliance_mm3_per_MPa) fitted_.extra_compliance_mm3_per_MPa = *a_.fitted_compliance_mm3_per_MPa;
    }
    have_fit_ = a_.fitted_compliance_mm3_per_MPa.has_value();
  }

  // The static state with chamber ch at stroke x1, the stop at x2 and the replenishment shaft at angle.
  AmplifierState state(const Chamber& ch, double x1, double x2, double angle) const {
    OperatingPoint op;
    op.x1_mm = x1, op.x2_stop_mm = x2, op.load_N = plan_.map.load_N, op.dV0_mm3 = plan_.map.shaft.volume_mm3(angle);
    return solve_static(driver_, driven_, ch, op);
  }
  // v where the state is known, else none.
  static double value(const AmplifierState& s, double v) { return s.ok ? v : ReferenceValues::none; }

  // The measured points: FAR, F1, F2 against the model's, with the configured and the fitted chamber.
  void compare_points() {
    for (const auto& p : ex_->points) {
      const AmplifierState m = state(plan_.chamber, p.x1_mm, p.x2_set_mm, p.angle_deg);
      const AmplifierState f = have_fit_ ? state(fitted_, p.x1_mm, p.x2_set_mm, p.angle_deg) : AmplifierState{};
      const std::string at = "x1 = " + num(p.x1_mm) + ", x2_set = " + num(p.x2_set_mm) + " mm" +
                             (p.angle_deg != 0 ? ", " + num(p.angle_deg) + " deg" : "");
      const std::string note =
          p.note +
          (m.ok && !m.on_stop ? (p.note.empty() ? "" : "; ") + std::string("the model's CD is short of its stop") : "");
      if (std::isfinite(p.FAR))
        a_.comparison.push_back({"FAR", "FAR at " + at, "", p.FAR, value(m, m.FAR), value(f, f.FAR), note});
      if (std::isfinite(p.F1_N))
        a_.comparison.push_back({"force", "F1 at " + at, "N", p.F1_N, value(m, m.F1_N), value(f, f.F1_N), ""});
      if (std::isfinite(p.F2_N))
        a_.comparison.push_back({"force", "F2 at " + at, "N", p.F2_N, value(m, m.F2_N), value(f, f.F2_N), ""});
    }
  }

  // Slopes, the map's and with the fitted chamber.
  void compare_slopes() {
    const auto& sl = ex_->slopes;
    std::vector<MapPoint>& fitted_map = a_.fitted_map;
    if (have_fit_) {
      MapOptions o = plan_.map;
      o.angles_deg = {0};
      fitted_map = far_map(driver_, driven_, fitted_, o);
    }
    auto slope_row = [&](const char* what, double measured, bool vs_x1, bool F1, std::array<double, 2> r) {
      if (!std::isfinite(measured)) return;
      const std::string over =
          vs_x1 ? "x2_set " + num(r[0]) + ".." + num(r[1]) + " mm" : "x1 " + num(r[0]) + ".." + num(r[1]) + " mm";
      a_.comparison.push_back({"slope", std::string(what) + " (average over " + over + ", CD on its stop)", "N/mm",
                               measured, average_slope(a_.map, vs_x1, r, F1),
                               have_fit_ ? average_slope(fitted_map, vs_x1, r, F1) : ReferenceValues::none, ""});
    };
    slope_row("dF1/dx1", sl.F1_vs_x1, true, true, sl.x2_set_range);
    slope_row("dF2/dx1", sl.F2_vs_x1, true, false, sl.x2_set_range);
    slope_row("dF1/dx2_set", sl.F1_vs_x2, false, true, sl.x1_set_range);
    slope_row("dF2/dx2_set", sl.F2_vs_x2, false, false, sl.x1_set_range);
  }

  // Critical curves: the measured polynomial against the model's points at x1 = 2, 4, 6 mm.
  void compare_curves() {
    for (const auto& c : ex_->curves) {
      const CriticalCurve* mine = nullptr;
      for (const auto& k : a_.curves)
        if (std::abs(k.level - c.level) < 1e-9) mine = &k;
      const CriticalCurve fc = have_fit_ ? critical_curve(driver_, driven_, fitted_, c.level, plan_.map.x1_mm, x2_lo_,
                                                          x2_hi_, 3, plan_.map.load_N)
                                         : CriticalCurve{};
      auto at = [](const CriticalCurve& k, double x1) {
        for (std::size_t i = 0; i < k.x1_mm.size(); ++i)
          if (std::abs(k.x1_mm[i] - x1) < 1e-9) return k.x2_mm[i];
        return ReferenceValues::none;
      };
      for (double x1 : {2.0, 4.0, 6.0})
        a_.comparison.push_back(
            {"critical curve", "x2 where FAR = " + num(c.level) + " at x1 = " + num(x1) + " mm", "mm",
             polyval(c.poly, x1), mine ? at(*mine, x1) : ReferenceValues::none,
             have_fit_ ? at(fc, x1) : ReferenceValues::none,
             mine && std::isnan(at(*mine, x1)) ? "the model's FAR does not reach the level there" : ""});
    }
  }

  // The initial volume's measured increments against the model's, and the volume they ask for.
  void compare_initial_volume() {
    const auto& iv = *ex_->initial_volume;
    double f1 = ReferenceValues::none, f2 = ReferenceValues::none;
    if (have_fit_) {
      const AmplifierState s0 = state(fitted_, iv.x1_mm, iv.x2_set_mm, 0),
                           s1 = state(fitted_, iv.x1_mm, iv.x2_set_mm, 180);
      if (s0.ok && s1.ok) f1 = s1.F1_N - s0.F1_N, f2 = s1.F2_N - s0.F2_N;
    }
    a_.comparison.push_back({"initial volume", "dF1 per 180 deg at x1 = " + num(iv.x1_mm) + " mm", "N",
                             iv.dF1_per_180_N, a_.dF1_per_180_N, f1,
                             "the shaft's pitch and diameter are assumed ([amplifier.chamber])"});
    a_.comparison.push_back({"initial volume", "dF2 per 180 deg at x1 = " + num(iv.x1_mm) + " mm", "N",
                             iv.dF2_per_180_N, a_.dF2_per_180_N, f2, ""});
    // The volume the increments ask for: with the fitted chamber where there is one (the rig's), else as configured.
    a_.inverse = volume_for_increments(driver_, driven_, have_fit_ ? fitted_ : plan_.chamber, iv.x1_mm, iv.x2_set_mm,
                                       iv.dF1_per_180_N, iv.dF2_per_180_N);
    a_.inverse_with_fitted_chamber = have_fit_;
  }

  const AmplifierPlan& plan_;
  const DiaphragmResponse& driver_;
  const DiaphragmResponse& driven_;
  const StaticExperiments* ex_;
  const double x2_lo_, x2_hi_;
  AmplifierAnalysis a_;
  Chamber fitted_;
  bool have_fit_ = false;
};

}  // namespace

AmplifierAnalysis analyse_amplifier(const AmplifierPlan& plan, const DiaphragmResponse& driver,
                                    const DiaphragmResponse& driven) {
  return Analysis(plan, driver, driven).run();
}

}  // namespace diaphragm::calib
