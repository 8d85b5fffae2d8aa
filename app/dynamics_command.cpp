// `diaphragm dynamics`: reads the configuration and the parameter file, runs the lumped model (calib/), writes
// results and plots. Nothing physical here.
#include "app/dynamics_command.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <optional>
#include <sstream>

#include "app/command.hpp"
#include <nlohmann/json.hpp>
#include "app/dynamics_output.hpp"
#include "app/valid_stroke.hpp"
#include "common/output_folder.hpp"
#include "common/provenance.hpp"
#include "app/progress.hpp"
#include "dynamics/amplifier_model.hpp"
#include "dynamics/bode_points.hpp"
#include "dynamics/parameter_file.hpp"
#include "dynamics/effects.hpp"
#include "dynamics/excitation.hpp"
#include "dynamics/frequency_response.hpp"
#include "dynamics/linear_model.hpp"
#include "dynamics/liquid_transmission.hpp"
#include "dynamics/ode_integrator.hpp"
#include "dynamics/time_response.hpp"
#include "dynamics/time_series.hpp"
#include "common/atomic_file.hpp"
#include "common/config.hpp"
#include "common/plot.hpp"
#include "common/format.hpp"

namespace diaphragm::app {

namespace {

// A voice-coil driver's voltages: beyond a kilovolt the model's states are absurd (the CSV input has the
// same bound, dynamics/excitation.cpp).
const Range kVolts = Range::closed(-1000, 1000);


namespace fs = std::filesystem;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct Settings {
  std::string params_path;
  dynamics::AmplifierOptions model;
  std::string kind = "sweep";  // sweep | sine | step | csv
  dynamics::FrequencySweepOptions sweep;
  bool time_series = true;                             // sweep: time_<f>Hz.csv per frequency
  double frequency = kNaN;                             // sine, Hz
  double initial_level = 0, level = 1, step_time = 0;  // step, V, V, s
  double duration = kNaN;     // s; sine: NaN = to periodic steady state; step: 1 s; csv: the series' span
  double sample_rate = 1000;  // Hz, rows of step and csv time series
  std::string csv_path;
  std::vector<dynamics::BodePoints> overlays;
  dynamics::IntegratorOptions integrator;
  std::vector<double> ks_values;  // N s/m; sensitivity sweeps
};


std::string list(const std::vector<double>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + num(v[i]);
  return s + "]";
}


std::string relative_to(const std::string& config, const std::string& p) {
  if (config.empty() || p.empty() || fs::path(p).is_absolute()) return p;
  return (fs::path(config).parent_path() / p).lexically_normal().string();
}

// A command-line value outside its range: one line naming the option.
void check_flag(const char* flag, double v, Range r, const char* unit) {
  if (std::isnan(v)) return;
  if (!r.contains(v))
    throw ConfigError(std::string("command line: option '") + flag + "': must be " + r.describe() + " " + unit +
                      ", got " + format("%.12g", v));
}

void read_model(ConfigTable& m, Settings& s) {
  s.model.friction = m.get_bool("friction", true, "smoothed static friction Ff1, Ff2 (Eq. 11)");
  s.model.back_emf =
      m.get_number("back_emf", 0.0, "back-EMF constant (V s/m); 0: none, as in the paper", Range::non_negative());
  m.finish();
}

void read_input(ConfigTable& t, Settings& s, const DynamicsArgs& a) {
  s.kind = t.get_string("kind", "sweep", "sweep, sine, step or csv", {"sweep", "sine", "step", "csv"});
  s.sweep.offset_v = t.get_number("offset", s.sweep.offset_v, "sine offset (V)", kVolts);
  s.sweep.amplitude_v = t.get_number("amplitude", s.sweep.amplitude_v, "sine amplitude (V)", {0, 1000, true, false});
  s.sweep.frequencies = t.get_numbers("frequencies", s.sweep.frequencies, "sweep frequencies (Hz)", Range::positive());
  {
    auto f = s.sweep.frequencies;
    std::sort(f.begin(), f.end());
    if (f.empty()) t.fail("frequencies", "needs at least one frequency");
    if (std::adjacent_find(f.begin(), f.end()) != f.end()) t.fail("frequencies", "must be distinct");
  }
  if (t.has("frequency")) s.frequency = t.get_number("frequency", 1.0, "sine frequency (Hz)", Range::positive());
  s.initial_level = t.get_number("initial_level", s.initial_level, "step: voltage before the step (V)", kVolts);
  s.level = t.get_number("level", s.level, "step: voltage after the step (V)", kVolts);
  s.step_time = t.get_number("step_time", s.step_time, "step: time of the step (s)", Range::non_negative());
  if (t.has("file")) {
    s.csv_path = relative_to(a.config, t.get_string("file", "", "voltage series t_s,U_V (CSV)"));
    if (!std::filesystem::is_regular_file(s.csv_path))
      t.fail("file", s.csv_path + " is not a readable file (paths are relative to this file)");
  }
  if (t.has("duration")) s.duration = t.get_number("duration", 1.0, "simulated time (s)", Range::positive());
  s.sample_rate =
      t.get_number("sample_rate", s.sample_rate, "time-series rows per second (step, csv)", Range::positive());
  t.finish();
}

dynamics::BodePoints read_overlay(ConfigTable& o) {
  dynamics::BodePoints b;
  b.label = o.require_string("label", "legend text");
  b.frequency_hz = o.get_numbers("frequency_hz", {}, "frequencies (Hz)", Range::positive());
  b.magnitude_db = o.get_numbers("magnitude_db", {}, "magnitudes (dB)");
  b.phase_deg = o.get_numbers("phase_deg", {}, "phases (deg)");
  if (b.frequency_hz.empty()) o.fail("frequency_hz", "needs at least one point");
  if (b.magnitude_db.size() != b.frequency_hz.size()) o.fail("magnitude_db", "needs one value per frequency");
  if (!b.phase_deg.empty() && b.phase_deg.size() != b.frequency_hz.size())
    o.fail("phase_deg", "needs one value per frequency (or none)");
  o.finish();
  return b;
}

void read_sweep(ConfigTable& t, Settings& s, const DynamicsArgs& a) {
  auto& st = s.sweep.steady;
  s.sweep.reference_frequency = t.get_number("reference_frequency", s.sweep.reference_frequency,
                                             "magnitude normalised to the simulated one here (Hz)", Range::positive());
  st.tolerance = t.get_number("steady_tolerance", st.tolerance, "periodic steady state: period-to-period change",
                              Range::open(0, 1));
  st.min_periods = static_cast<int>(t.get_int("min_periods", st.min_periods, "periods at least", Range::closed(2, 1e6)));
  st.max_periods = static_cast<int>(t.get_int("max_periods", st.max_periods, "periods at most", Range::closed(2, 1e6)));
  st.analysis_periods = static_cast<int>(t.get_int("analysis_periods", st.analysis_periods,
                                                   "whole periods the fundamental is fitted over", Range::closed(1, 1e4)));
  st.samples_per_period = static_cast<int>(
      t.get_int("samples_per_period", st.samples_per_period, "uniform samples per period", Range::closed(16, 1e6)));
  if (st.max_periods < st.min_periods) t.fail("max_periods", "must be >= min_periods");
  if (st.analysis_periods > st.max_periods) t.fail("analysis_periods", "must be <= max_periods");
  s.time_series = t.get_bool("time_series", s.time_series, "write time_<f>Hz.csv per frequency");
  if (t.has("measured"))
    s.overlays.push_back(dynamics::read_bode_csv(
        relative_to(a.config, t.get_string("measured", "", "Bode points to overlay (CSV)")), "measured"));
  for (auto& o : t.array_of_tables("overlay")) s.overlays.push_back(read_overlay(o));
  t.finish();
}

void read_integrator(ConfigTable& t, dynamics::IntegratorOptions& o) {
  o.rtol = t.get_number("rtol", o.rtol, "relative tolerance", Range::open(0, 1));
  o.atol = t.get_number("atol", o.atol, "absolute tolerance (times 1 A, 1 mm, 10 mm/s)", Range::positive());
  o.max_step = t.get_number("max_step", o.max_step, "largest step (s); 0: no limit", Range::non_negative());
  o.max_order = static_cast<int>(t.get_int("max_order", o.max_order, "BDF order limit", Range::closed(1, 5)));
  o.max_steps = t.get_int("max_steps", o.max_steps, "steps between two outputs", Range::closed(1, 1e12));
  o.kink_roots = t.get_bool("kink_roots", o.kink_roots, "stop and restart CVODE at friction kinks");
  t.finish();
}

// The command line overrides the file; kind_given: the file named the input's kind (else the options imply it).
void apply_command_line(Settings& s, const DynamicsArgs& a, bool kind_given) {
  check_flag("--frequency", a.frequency, Range::positive(), "Hz");
  check_flag("--amplitude", a.amplitude, {0, 1000, true, false}, "V");
  check_flag("--offset", a.offset, kVolts, "V");
  check_flag("--level", a.level, kVolts, "V");
  check_flag("--step-time", a.step_time, Range::non_negative(), "s");
  check_flag("--duration", a.duration, Range::positive(), "s");
  check_flag("--reference-frequency", a.reference_frequency, Range::positive(), "Hz");
  check_flag("--rtol", a.rtol, Range::open(0, 1), "");
  check_flag("--atol", a.atol, Range::positive(), "");
  for (double f : a.frequencies) check_flag("--frequencies", f, Range::positive(), "Hz");
  if (!a.params.empty()) s.params_path = a.params;
  if (!a.csv.empty()) s.csv_path = a.csv;
  if (!a.measured.empty()) s.overlays.push_back(dynamics::read_bode_csv(a.measured, "measured"));
  if (!a.frequencies.empty()) {
    auto f = a.frequencies;
    std::sort(f.begin(), f.end());
    if (std::adjacent_find(f.begin(), f.end()) != f.end())
      throw ConfigError("command line: option '--frequencies': must be distinct");
    s.sweep.frequencies = a.frequencies;
  }
  if (!std::isnan(a.frequency)) s.frequency = a.frequency;
  if (!std::isnan(a.offset)) s.sweep.offset_v = a.offset;
  if (!std::isnan(a.amplitude)) s.sweep.amplitude_v = a.amplitude;
  if (!std::isnan(a.level)) s.level = a.level;
  if (!std::isnan(a.step_time)) s.step_time = a.step_time;
  if (!std::isnan(a.duration)) s.duration = a.duration;
  if (!std::isnan(a.reference_frequency)) s.sweep.reference_frequency = a.reference_frequency;
  if (!std::isnan(a.rtol)) s.integrator.rtol = a.rtol;
  if (!std::isnan(a.atol)) s.integrator.atol = a.atol;
  if (a.no_friction) s.model.friction = false;
  if (!a.input.empty())
    s.kind = a.input;
  else if (!kind_given) {
    if (!a.csv.empty())
      s.kind = "csv";
    else if (!std::isnan(a.frequency))
      s.kind = "sine";
    else if (!std::isnan(a.level))
      s.kind = "step";
  }
}

Settings read_settings(ConfigTable& root, const DynamicsArgs& a) {
  Settings s;
  if (root.has("params")) {
    s.params_path =
        relative_to(a.config, root.get_string("params", "", "parameter file (JSON), relative to this file"));
    if (!std::filesystem::is_regular_file(s.params_path))
      root.fail("params", s.params_path + " is not a readable file (paths are relative to this file)");
  }
  if (auto m = root.subtable("model")) read_model(*m, s);
  bool kind_given = false;
  if (auto t = root.subtable("input")) {
    kind_given = t->has("kind");
    read_input(*t, s, a);
  }
  if (auto t = root.subtable("sweep")) read_sweep(*t, s, a);
  if (auto t = root.subtable("integrator")) read_integrator(*t, s.integrator);
  if (auto t = root.subtable("sensitivity")) {
    s.ks_values = t->get_numbers("ks", {}, "friction slopes to sweep (N s/m)", Range::positive());
    t->finish();
  }
  root.finish();
  apply_command_line(s, a, kind_given);

  if (s.params_path.empty())
    throw ConfigError((a.config.empty() ? std::string("command line") : a.config) +
                      ": no parameter file: give --params PARAMS.json or params = \"PARAMS.json\" in the config");
  if (s.kind == "sine" && std::isnan(s.frequency))
    throw ConfigError((a.config.empty() ? std::string("command line") : a.config) +
                      ": key 'input.frequency': missing: a sine needs a frequency (Hz): --frequency F");
  if (s.kind == "csv" && s.csv_path.empty())
    throw ConfigError((a.config.empty() ? std::string("command line") : a.config) +
                      ": key 'input.file': missing: a csv input needs a file t_s,U_V: --csv FILE");
  return s;
}

std::string describe_settings(const Settings& s) {
  std::string d = "input=" + s.kind;
  if (s.kind == "sweep" || s.kind == "sine")
    d += " offset=" + num(s.sweep.offset_v) + "V amplitude=" + num(s.sweep.amplitude_v) + "V";
  if (s.kind == "sweep")
    d += " frequencies=" + list(s.sweep.frequencies) + "Hz reference=" + num(s.sweep.reference_frequency) + "Hz";
  if (s.kind == "sine") d += " frequency=" + num(s.frequency) + "Hz";
  if (s.kind == "step")
    d += " initial_level=" + num(s.initial_level) + "V level=" + num(s.level) + "V step_time=" + num(s.step_time) + "s";
  if (s.kind == "csv") d += " file=" + s.csv_path;
  if (!std::isnan(s.duration)) d += " duration=" + num(s.duration) + "s";
  if (s.kind == "step" || s.kind == "csv") d += " sample_rate=" + num(s.sample_rate) + "Hz";
  const auto& st = s.sweep.steady;
  if (s.kind == "sweep" || (s.kind == "sine" && std::isnan(s.duration)))
    d += " steady(tolerance=" + num(st.tolerance) + " min_periods=" + std::to_string(st.min_periods) +
         " max_periods=" + std::to_string(st.max_periods) + " analysis_periods=" + std::to_string(st.analysis_periods) +
         " samples_per_period=" + std::to_string(st.samples_per_period) + ")";
  d += std::string(" friction=") + (s.model.friction ? "on" : "off") + " back_emf=" + num(s.model.back_emf) + "V*s/m";
  if (!s.ks_values.empty()) d += " sensitivity_ks=" + list(s.ks_values) + "N*s/m";
  return d;
}

std::string freq_name(double f) { return format("%g", f); }

void require_steady(const dynamics::SinePoint& p, const dynamics::SteadyStateOptions& st) {
  if (!p.steady)
    throw std::runtime_error(freq_name(p.frequency_hz) + " Hz: no periodic steady state after " +
                             std::to_string(p.periods) + " periods (last change " + format("%.2e", p.steady_change) +
                             ", tolerance " + format("%.1e", st.tolerance) +
                             "); raise sweep.max_periods or sweep.steady_tolerance");
}

constexpr double kMaxSimulatedTime = 3600;  // s
constexpr double kMaxSamples = 1e7;         // rows of a time series

}  // namespace

namespace {

// A lumped model holds well below its fastest pole; far beyond it the steady-state search only runs out of
// periods. Refused up front, naming the bound.
void check_within_validity(const dynamics::LinearAnalysis& lin, const Settings& s, const DynamicsArgs& args) {
  double fastest = 0;
  for (const auto& pole : lin.poles) fastest = std::max(fastest, std::abs(pole) / (2 * std::numbers::pi));
  const double f_max = 10 * fastest;
  std::vector<std::pair<std::string, double>> asked;
  if (s.kind == "sweep")
    for (double f : s.sweep.frequencies) asked.push_back({"frequencies", f});
  if (s.kind == "sine") asked.push_back({"frequency", s.frequency});
  for (const auto& [key, f] : asked)
    if (fastest > 0 && f > f_max)
      throw ConfigError((args.config.empty() ? "command line: --" + key + ": "
                                             : args.config + ": key 'input." + key + "': ") +
                        num(f) + " Hz is beyond the lumped model's validity: its fastest pole is at " +
                        format("%.4g", fastest) + " Hz (ten times that at most: " + format("%.4g", f_max) + " Hz)");
}

// The report's head: the settings, the parameters, the model, the linearised model (friction off) and the
// small-signal model with friction sticking.
std::string linear_report(const dynamics::ParameterSet& params, const dynamics::DynamicModel& model,
                          const Settings& s, const dynamics::LinearAnalysis& lin) {
  dynamics::AmplifierOptions off = s.model;
  off.friction = false;
  off.energy_meters = false;
  const dynamics::LinearAnalysis lin_check =
      dynamics::analyse(dynamics::linearise(dynamics::make_amplifier_model(params, off)), "numerical");
  std::string report = "diaphragm dynamics: " + describe_settings(s) + "\n" + params_text(params) + model_text(model) +
                       "\n" + linear_text(lin, s.model.back_emf > 0 ? nullptr : &lin_check);
  if (s.model.back_emf > 0)
    report += "  (with back-EMF, see the numerical linearisation below)\n" + linear_text(lin_check, nullptr);
  if (s.model.friction) {
    dynamics::AmplifierOptions on = s.model;
    on.energy_meters = false;
    const auto stick = dynamics::analyse(dynamics::linearise(dynamics::make_amplifier_model(params, on)),
                                         "small-signal model inside the friction's sticking zone (Ff = ks v)");
    report += linear_text(stick, nullptr);
  }
  return report + "\n";
}

void warn(std::string& report, const std::vector<std::string>& warnings) {
  for (const auto& w : warnings) {
    std::fprintf(stderr, "diaphragm: warning: %s\n", w.c_str());
    report += "warning: " + w + "\n";
  }
}

// What the command writes besides its own files, and how it reports.
struct Run {
  const DynamicsArgs& args;
  const Settings& s;
  const dynamics::ParameterSet& params;
  const dynamics::DynamicModel& model;
  const dynamics::LinearAnalysis& lin;
  Progress& progress;
  Provenance& prov;
  std::optional<OutputFolder>& out;
  std::string report;
};

// ks sensitivity: the same sweep for each ks; the table goes to the report, the rows to ks_csv.
std::vector<dynamics::BodeResult> ks_sensitivity(Run& run, std::string& ks_csv) {
  const Settings& s = run.s;
  std::vector<dynamics::BodeResult> ks_runs;
  ks_csv = "ks_N_s_per_m,frequency_hz,magnitude_db,phase_deg,phase_crossing_deg,amplitude_x2_mm\n";
  if (s.ks_values.empty()) return ks_runs;
  run.report += "\nks sensitivity (endpoints of the sweep; phase / crossing phase in deg):\n";
  char b[300];
  std::snprintf(b, sizeof b, "%12s %12s %12s %12s %12s %12s\n", "ks (N s/m)", "phase f_min", "crossing", "mag f_max",
                "phase f_max", "crossing");
  run.report += b;
  for (std::size_t i = 0; i < s.ks_values.size(); ++i) {
    dynamics::ParameterSet q = run.params;
    q.set("ks", s.ks_values[i]);
    const auto m = dynamics::make_amplifier_model(q, s.model);
    ks_runs.push_back(dynamics::frequency_sweep(m, s.sweep, s.integrator));
    const auto& r = ks_runs.back();
    for (const auto& p : r.points) require_steady(p, s.sweep.steady);
    run.progress.say("ks " + std::to_string(i + 1) + " of " + std::to_string(s.ks_values.size()) + ": " +
                     num(q.get("ks")) + " N s/m: " + r.stats.brief());
    for (const auto& p : r.points) {
      std::snprintf(b, sizeof b, "%.6g,%.6g,%.6f,%.6f,%.6f,%.9g\n", q.get("ks"), p.frequency_hz, p.magnitude_db,
                    p.phase_deg, p.phase_crossing_deg, p.amplitude_x2_mm);
      ks_csv += b;
    }
    std::snprintf(b, sizeof b, "%12.6g %12.3f %12.3f %12.4f %12.3f %12.3f\n", q.get("ks"), r.points.front().phase_deg,
                  r.points.front().phase_crossing_deg, r.points.back().magnitude_db, r.points.back().phase_deg,
                  r.points.back().phase_crossing_deg);
    run.report += b;
  }
  return ks_runs;
}

void write_sweep_files(Run& run, const dynamics::BodeResult& bode, const std::vector<double>& freqs,
                       const std::vector<dynamics::TimeSeriesRecorder>& records,
                       const std::vector<dynamics::BodeResult>& ks_runs, const std::string& ks_csv) {
  const Settings& s = run.s;
  auto& out = *run.out;
  write_text_atomically(out.path("bode.csv"), bode_csv(bode));
  write_figure(bode_figure("x2 / U: simulated (" + std::string(s.model.friction ? "friction on" : "friction off") +
                               ", ks = " + num(run.params.get("ks")) + " N s/m)",
                           {{"simulated", &bode}}, &run.lin, s.sweep.reference_frequency, s.overlays, true),
               out.dir(), "bode");
  if (s.time_series)
    for (std::size_t k = 0; k < records.size(); ++k)
      write_text_atomically(out.path("time_" + freq_name(freqs[k]) + "Hz.csv"), records[k].csv());
  if (!ks_runs.empty()) {
    write_text_atomically(out.path("ks_sensitivity.csv"), ks_csv);
    std::vector<std::pair<std::string, const dynamics::BodeResult*>> runs;
    for (std::size_t i = 0; i < ks_runs.size(); ++i)
      runs.emplace_back("ks = " + num(s.ks_values[i]) + " N s/m", &ks_runs[i]);
    auto fig = bode_figure("ks sensitivity (phase: fundamental)", runs, nullptr, s.sweep.reference_frequency,
                           s.overlays, false);
    fig.panels[1].legend = plot::LegendPosition::none;  // the same series as above
    write_figure(fig, out.dir(), "ks_sensitivity");
  }
  write_text_atomically(out.path("dynamics.txt"), run.prov.text_header() + run.report);
  write_text_atomically(out.path("provenance.json"), run.prov.to_json().dump(2) + "\n");
  out.commit();
  run.progress.say("wrote " + run.args.out + "/bode.csv, bode.png, bode.svg, dynamics.txt, provenance.json" +
                   (!s.time_series || records.empty() ? "" : ", time_<f>Hz.csv") +
                   (ks_runs.empty() ? "" : ", ks_sensitivity.*"));
}

// The frequency sweep: the Bode points at periodic steady state, the strokes checked, the ks sensitivity.
int frequency_sweep(Run& run) {
  const Settings& s = run.s;
  std::vector<dynamics::TimeSeriesRecorder> records;
  std::vector<double> freqs = s.sweep.frequencies;
  std::sort(freqs.begin(), freqs.end());
  const std::vector<ValidStroke> valid = valid_strokes(s.params_path);
  const bool record = (s.time_series && run.out) || !valid.empty();  // the strokes are checked against valid
  if (record)
    for (std::size_t k = 0; k < freqs.size(); ++k) records.emplace_back(run.model);
  const auto t0 = std::chrono::steady_clock::now();
  const dynamics::BodeResult bode = dynamics::frequency_sweep(
      run.model, s.sweep, s.integrator,
      [&](std::size_t k, std::size_t n, const dynamics::SinePoint& p) {
        char b[300];
        std::snprintf(b, sizeof b,
                      "frequency %zu of %zu: %g Hz: %d periods (steady-state change %.1e), x2 amplitude %.4f mm, "
                      "phase %.2f deg (crossing %.2f), %ld steps",
                      k + 1, n, p.frequency_hz, p.periods, p.steady_change, p.amplitude_x2_mm, p.phase_deg,
                      p.phase_crossing_deg, p.stats.steps);
        run.progress.say(b);
      },
      [&](std::size_t k) -> dynamics::SampleSink {
        if (!record) return {};
        return [&records, k](double t, double U, const double* y) { records[k].record(t, U, y); };
      });
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  run.progress.say("sweep: " + std::to_string(bode.points.size()) + " frequencies in " + format("%.3f", wall) + " s (" +
                   bode.stats.brief() + ")");
  for (const auto& p : bode.points) require_steady(p, s.sweep.steady);
  require_steady(bode.reference, s.sweep.steady);
  run.report += "frequency response (x2 / U, fundamental over " + std::to_string(s.sweep.steady.analysis_periods) +
                " period(s) at periodic steady state):\n" + bode_table(bode, run.lin, s.sweep.reference_frequency);
  run.report += "integrator: " + bode.stats.brief() + "\n";
  for (std::size_t k = 0; k < records.size(); ++k)
    warn(run.report, stroke_warnings(valid, records[k], "at " + num(freqs[k]) + " Hz"));
  std::string ks_csv;
  const std::vector<dynamics::BodeResult> ks_runs = ks_sensitivity(run, ks_csv);
  std::fputs(run.report.c_str(), stdout);
  if (run.out) write_sweep_files(run, bode, freqs, records, ks_runs, ks_csv);
  return 0;
}

// A sine to its periodic steady state (the sine's own report; the series recorded into rec).
void sine_to_steady_state(Run& run, const dynamics::SineInput& sine, dynamics::TimeSeriesRecorder& rec) {
  const Settings& s = run.s;
  const dynamics::SinePoint p = dynamics::sine_steady_state(
      run.model, sine, s.integrator, s.sweep.steady, [&rec](double t, double U, const double* y) { rec.record(t, U, y); });
  run.progress.say(freq_name(p.frequency_hz) + " Hz: " + std::to_string(p.periods) + " periods, steady-state change " +
                   format("%.1e", p.steady_change) + ", " + p.stats.brief());
  require_steady(p, s.sweep.steady);
  char b[400];
  std::snprintf(b, sizeof b,
                "%s: periodic steady state after %d periods (change %.1e)\n  x2: mean %.6f mm, fundamental "
                "amplitude %.6f mm, gain %.6f mm/V, phase %.3f deg, mean-level crossing phase %.3f deg\n"
                "  linear model (friction off): gain %.6f mm/V, phase %.3f deg\n",
                sine.describe().c_str(), p.periods, p.steady_change, p.mean_x2_mm, p.amplitude_x2_mm, p.gain_mm_per_v,
                p.phase_deg, p.phase_crossing_deg, std::abs(run.lin.response(s.frequency)),
                run.lin.phase_deg(s.frequency));
  run.report += b;
  run.report += "integrator: " + p.stats.brief() + "\n";
}

// The input of a time response and its span [t_start, t_end] and sample rate; t_end < 0 when the response
// was already simulated (a sine to its steady state).
std::unique_ptr<dynamics::Excitation> time_input(Run& run, dynamics::TimeSeriesRecorder& rec, double& t_start,
                                                 double& t_end, double& rate) {
  const Settings& s = run.s;
  t_start = 0, t_end = 0, rate = s.sample_rate;
  if (s.kind == "sine") {
    auto sine = std::make_unique<dynamics::SineInput>(s.sweep.offset_v, s.sweep.amplitude_v, s.frequency);
    if (std::isnan(s.duration)) {
      sine_to_steady_state(run, *sine, rec);
      t_end = -1;  // already simulated
    } else {
      t_end = s.duration;
      rate = s.frequency * s.sweep.steady.samples_per_period;
    }
    return sine;
  }
  if (s.kind == "step") {
    t_end = std::isnan(s.duration) ? s.step_time + 1.0 : s.duration;
    return std::make_unique<dynamics::StepInput>(s.initial_level, s.level, s.step_time);
  }
  auto series = std::make_unique<dynamics::SeriesInput>(dynamics::read_voltage_csv(s.csv_path));
  t_start = series->start();
  t_end = std::isnan(s.duration) ? series->end() : t_start + s.duration;
  return series;
}

// The simulation of a time response over [t_start, t_end], bounded before any work: the samples kept and the
// simulated time (an hour of a millimetre-scale amplifier is already 1e5 of its slowest time constants).
void simulate_span(Run& run, const dynamics::Excitation& input, dynamics::TimeSeriesRecorder& rec, double t_start,
                   double t_end, double rate) {
  const Settings& s = run.s;
  if (!(t_end > t_start)) throw ConfigError(s.csv_path + ": the series spans no time; give --duration");
  const std::string what = s.kind == "csv" && std::isnan(s.duration) ? s.csv_path + ": the voltage series"
                                                                    : std::string("command line: --duration");
  if (t_end - t_start > kMaxSimulatedTime)
    throw ConfigError(what + " spans " + num(t_end - t_start) + " s; at most " + num(kMaxSimulatedTime) +
                      " s can be simulated");
  if ((t_end - t_start) * rate > kMaxSamples)
    throw ConfigError(what + ": " + num(t_end - t_start) + " s at " + num(rate) + " samples/s gives " +
                      num((t_end - t_start) * rate) + " samples; at most " + num(kMaxSamples) +
                      " (shorten it or lower sample_rate)");
  dynamics::TimeResponse response = dynamics::simulate(run.model, input, s.integrator, {t_start, t_end, rate});
  rec = std::move(response.series);
  const auto x2 = rec.column("x2_mm");
  char b[400];
  std::snprintf(b, sizeof b, "%s: t = %.6g .. %.6g s, %zu samples; x2 at the end %.6f mm, min %.6f, max %.6f mm\n",
                input.describe().c_str(), t_start, t_end, rec.rows(), x2.back(),
                *std::min_element(x2.begin(), x2.end()), *std::max_element(x2.begin(), x2.end()));
  run.report += b;
  if (s.kind == "step") {
    const double static_x2 = run.lin.dc_gain_mm_per_v * s.level;
    std::snprintf(b, sizeof b,
                  "  static limit, friction off: x2 = (Kf U/R)/kp2 / (k2 + k1 kp1/kp2) = %.6f mm at U = %g V%s\n",
                  static_x2, s.level,
                  s.model.friction ? "\n  (the smoothed friction of Eq. 11 does not hold x2 short of it: below Ff'/ks it "
                                     "is a damper ks, so x2 creeps on with the sticking-zone pole above)"
                                   : "");
    run.report += b;
  }
  run.report += "integrator: " + response.stats.brief() + "\n";
}

// Time responses: sine, step, csv.
int time_response(Run& run) {
  dynamics::TimeSeriesRecorder rec(run.model);
  double t_start = 0, t_end = 0, rate = 0;
  const std::unique_ptr<dynamics::Excitation> input = time_input(run, rec, t_start, t_end, rate);
  if (t_end >= 0) simulate_span(run, *input, rec, t_start, t_end, rate);
  warn(run.report, stroke_warnings(valid_strokes(run.s.params_path), rec, input->describe()));
  std::fputs(run.report.c_str(), stdout);
  if (run.out) {
    auto& out = *run.out;
    write_text_atomically(out.path("time.csv"), rec.csv());
    write_figure(time_figure(rec, input->describe()), out.dir(), "time");
    write_text_atomically(out.path("dynamics.txt"), run.prov.text_header() + run.report);
    write_text_atomically(out.path("provenance.json"), run.prov.to_json().dump(2) + "\n");
    out.commit();
    run.progress.say("wrote " + run.args.out + "/time.csv, time.png, time.svg, dynamics.txt, provenance.json");
  }
  return 0;
}

}  // namespace

void read_dynamics_config(ConfigTable& root, const std::string& config_path) {
  DynamicsArgs args;
  args.config = config_path;
  (void)read_settings(root, args);
}

int dynamics_command(const DynamicsArgs& args) {
  ConfigTable root =
      args.config.empty() ? ConfigTable::parse_string("", "(defaults)") : ConfigTable::parse_file(args.config);
  const Settings s = read_settings(root, args);
  const dynamics::ParameterSet params = dynamics::read_parameter_file(s.params_path);
  const dynamics::DynamicModel model = dynamics::make_amplifier_model(params, s.model);
  Progress progress(args.quiet);

  Provenance prov = make_provenance(root);
  prov.note("integrator", s.integrator.describe());
  prov.note("params", s.params_path + " (fnv1a64:" + hash_hex(file_text(s.params_path)) + ")");
  if (!s.csv_path.empty() && s.kind == "csv")
    prov.note("voltage series", s.csv_path + " (fnv1a64:" + hash_hex(file_text(s.csv_path)) + ")");
  prov.note("settings", describe_settings(s));
  // Staged: a failure later (a bad voltage series, no steady state) leaves --out as it was.
  std::optional<OutputFolder> out;
  if (!args.out.empty()) out.emplace(args.out);

  const dynamics::LinearAnalysis lin = dynamics::reduced_transfer_function(params);
  check_within_validity(lin, s, args);
  Run run{args, s, params, model, lin, progress, prov, out, linear_report(params, model, s, lin)};
  return s.kind == "sweep" ? frequency_sweep(run) : time_response(run);
}

Command add_dynamics_command(CLI::App& app) {
  auto a = std::make_shared<DynamicsArgs>();
  Command c;
  c.sub = app.add_subcommand("dynamics",
                             "Run the lumped dynamic model of the amplifier (Yang et al. 2025, Eqs. 1-15): a "
                             "frequency sweep (default: the paper's test), a sine, a step or a voltage series");
  c.sub->add_option("config", a->config, "TOML file ([input], [sweep], [model], [integrator], [sensitivity])")
      ->check(CLI::ExistingFile);
  c.sub->add_option("--params", a->params, "parameter file (JSON with a dynamic_model object)")
      ->check(CLI::ExistingFile);
  c.sub->add_option("--out", a->out, "directory for bode.csv/.png/.svg, time series and dynamics.txt");
  c.sub->add_option("--input", a->input, "sweep (default), sine, step or csv")
      ->check(CLI::IsMember({"sweep", "sine", "step", "csv"}));
  c.sub->add_option("--frequencies", a->frequencies, "sweep frequencies, Hz (comma-separated)")->delimiter(',')->check(finite_number());
  c.sub->add_option("--frequency", a->frequency, "sine frequency, Hz")->check(finite_number());
  c.sub->add_option("--offset", a->offset, "sine offset, V (default 1)")->check(finite_number());
  c.sub->add_option("--amplitude", a->amplitude, "sine amplitude, V (default 2)")->check(finite_number());
  c.sub->add_option("--level", a->level, "step voltage, V (default 1)")->check(finite_number());
  c.sub->add_option("--step-time", a->step_time, "time of the step, s (default 0)")->check(finite_number());
  c.sub->add_option("--csv", a->csv, "voltage series, CSV with columns t_s,U_V")->check(CLI::ExistingFile);
  c.sub->add_option("--duration", a->duration, "simulated time, s (sine: default to periodic steady state)")->check(finite_number());
  c.sub->add_option("--reference-frequency", a->reference_frequency, "magnitude reference, Hz (default 0.1)")->check(finite_number());
  c.sub->add_option("--measured", a->measured, "Bode points to overlay (CSV: frequency_hz,magnitude_db[,phase_deg])")
      ->check(CLI::ExistingFile);
  c.sub->add_option("--rtol", a->rtol, "integrator relative tolerance (default 1e-8)")->check(finite_number());
  c.sub->add_option("--atol", a->atol, "integrator absolute tolerance (default 1e-10)")->check(finite_number());
  c.sub->add_flag("--no-friction", a->no_friction, "switch the static friction terms off");
  add_quiet_flag(c.sub, a->quiet);
  c.run = [a] { return dynamics_command(*a); };
  return c;
}

}  // namespace diaphragm::app
