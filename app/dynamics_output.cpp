// Report text, tables and figures of `diaphragm dynamics` (dynamics_output.hpp).
#include "app/dynamics_output.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "common/format.hpp"
#include "dynamics/effects.hpp"

namespace diaphragm::app {

namespace {
namespace fs = std::filesystem;
}  // namespace

std::string params_text(const dynamics::ParameterSet& p) {
  std::string s = "parameters (Table 6 units):";
  for (const auto& [name, value] : p.entries()) {
    const std::string& unit = dynamics::find_parameter(name)->unit;
    s += " " + name + "=" + format("%g", value) + (unit == "-" ? "" : " " + unit);
  }
  return s + "\n";
}

std::string model_text(const dynamics::DynamicModel& m) {
  std::string s = "model terms:\n";
  for (const auto& t : m.terms()) s += "  " + t->describe() + "\n";
  s += "  transmission: " + m.transmission().describe() + "\n";
  if (m.sensor_delay() > 0)
    s += "  sensor_delay: the displacement sensors lag by Td = " + format("%.6g", m.sensor_delay()) +
         " s (a property of the measurement: the results here are the true motion)\n";
  s += "  states:";
  for (int i = 0; i < m.dynamic_size(); ++i) s += " " + m.state_names()[i];
  return s + "\n";
}

std::string pole_text(std::complex<double> p) {
  char b[160];
  if (std::abs(p.imag()) < 1e-9 * std::abs(p))
    std::snprintf(b, sizeof b, "%.6g rad/s (%.4g Hz)", p.real(), std::abs(p) / (2 * std::numbers::pi));
  else
    std::snprintf(b, sizeof b, "%.6g %+.6gi rad/s (|p| %.4g Hz)", p.real(), p.imag(),
                  std::abs(p) / (2 * std::numbers::pi));
  return b;
}

std::string linear_text(const dynamics::LinearAnalysis& a, const dynamics::LinearAnalysis* check) {
  std::string s = a.description + "\n";
  if (!a.numerator.empty()) {
    s += "  G(s) = " + format("%.6g", a.numerator[0]) + " / (";
    const std::size_t n = a.denominator.size();
    for (std::size_t i = 0; i < n; ++i) {
      s += (i ? " + " : "") + format("%.6g", a.denominator[i]);
      if (n - 1 - i > 1) s += " s^" + std::to_string(n - 1 - i);
      if (n - 1 - i == 1) s += " s";
    }
    s += ") mm/V, s in 1/s\n";
  }
  s += "  poles:";
  for (std::size_t i = 0; i < a.poles.size(); ++i) s += (i ? ", " : " ") + pole_text(a.poles[i]);
  s += "\n  DC gain " + num(a.dc_gain_mm_per_v) + " mm/V, bandwidth (-3 dB) " + format("%.4g", a.bandwidth_hz) + " Hz\n";
  if (check) {
    double worst = 0;
    for (std::size_t i = 0; i < a.poles.size() && i < check->poles.size(); ++i)
      worst = std::max(worst, std::abs(a.poles[i] - check->poles[i]) / std::abs(a.poles[i]));
    s += "  check: the term-based model linearised numerically has the same poles within " + format("%.1e", worst) +
         " (relative)\n";
  }
  return s;
}

std::string bode_csv(const dynamics::BodeResult& r) {
  std::string s = "frequency_hz,magnitude_db,phase_deg,phase_crossing_deg,amplitude_x2_mm\n";
  for (const auto& p : r.points) {
    char b[200];
    std::snprintf(b, sizeof b, "%.6g,%.6f,%.6f,%.6f,%.9g\n", p.frequency_hz, p.magnitude_db, p.phase_deg,
                  p.phase_crossing_deg, p.amplitude_x2_mm);
    s += b;
  }
  return s;
}

std::string bode_table(const dynamics::BodeResult& r, const dynamics::LinearAnalysis& lin, double f_ref) {
  std::string s;
  char b[400];
  std::snprintf(b, sizeof b, "%9s %10s %9s %9s %9s %10s %10s %7s %9s  | %9s %9s\n", "f (Hz)", "|G| (mm/V)", "mag (dB)",
                "phase", "crossing", "x2 ampl", "x2 mean", "periods", "change", "lin (dB)", "lin phase");
  s += b;
  for (const auto& p : r.points) {
    std::snprintf(b, sizeof b, "%9.4g %10.6f %9.4f %9.3f %9.3f %10.6f %10.6f %7d %9.1e  | %9.4f %9.3f\n",
                  p.frequency_hz, p.gain_mm_per_v, p.magnitude_db, p.phase_deg, p.phase_crossing_deg, p.amplitude_x2_mm,
                  p.mean_x2_mm, p.periods, p.steady_change, lin.magnitude_db(p.frequency_hz, f_ref),
                  lin.phase_deg(p.frequency_hz));
    s += b;
  }
  s += "  phase and crossing in deg (fundamental of x2 vs U; mean-level crossing lag); x2 in mm; magnitude "
       "normalised to the simulated " +
       num(f_ref) + " Hz value (" + num(r.reference.gain_mm_per_v) + " mm/V); lin: friction off\n";
  return s;
}

plot::Figure bode_figure(const std::string& title,
                         const std::vector<std::pair<std::string, const dynamics::BodeResult*>>& runs,
                         const dynamics::LinearAnalysis* lin, double f_ref,
                         const std::vector<dynamics::BodePoints>& overlays, bool crossing) {
  plot::Panel mag, ph;
  mag.x = {"frequency (Hz)", true, {}};
  mag.y = {"magnitude (dB)", false, {}};
  mag.legend = plot::LegendPosition::bottom_left;
  ph.x = mag.x;
  ph.y = {"phase (deg)", false, {}};
  ph.legend = plot::LegendPosition::bottom_left;
  double fmin = 1e300, fmax = 0;
  int colour = 0;
  for (const auto& [label, r] : runs) {
    plot::Series m, p, c;
    for (const auto& q : r->points) {
      m.x.push_back(q.frequency_hz), m.y.push_back(q.magnitude_db);
      p.x.push_back(q.frequency_hz), p.y.push_back(q.phase_deg);
      c.x.push_back(q.frequency_hz), c.y.push_back(q.phase_crossing_deg);
      fmin = std::min(fmin, q.frequency_hz), fmax = std::max(fmax, q.frequency_hz);
    }
    m.label = p.label = label;
    m.style = p.style = plot::Style::line_markers;
    m.color = p.color = c.color = colour++;
    mag.series.push_back(m);
    ph.series.push_back(p);
    if (crossing) {
      c.label = label + ": mean-level crossing";
      c.style = plot::Style::line_markers;
      c.dash = plot::Dash::dashed;
      c.marker = plot::Marker::square;
      ph.series.push_back(c);
    }
  }
  if (lin) {
    plot::Series m, p;
    m.label = p.label = "linear, friction off";
    m.dash = p.dash = plot::Dash::dotted;
    m.color = p.color = 7;
    for (int i = 0; i <= 100; ++i) {
      const double f = fmin * std::pow(fmax / fmin, i / 100.0);
      m.x.push_back(f), m.y.push_back(lin->magnitude_db(f, f_ref));
      p.x.push_back(f), p.y.push_back(lin->phase_deg(f));
    }
    mag.series.push_back(m);
    ph.series.push_back(p);
  }
  const plot::Marker markers[] = {plot::Marker::diamond, plot::Marker::triangle, plot::Marker::cross,
                                  plot::Marker::plus};
  for (std::size_t i = 0; i < overlays.size(); ++i) {
    const auto& o = overlays[i];
    plot::Series m, p;
    m.label = p.label = o.label;
    m.style = p.style = plot::Style::markers;
    m.color = p.color = static_cast<int>((runs.size() + i) % 7);
    m.marker = p.marker = markers[i % 4];
    m.marker_size = p.marker_size = 1.3;
    m.x = o.frequency_hz, m.y = o.magnitude_db;
    mag.series.push_back(m);
    if (!o.phase_deg.empty()) {
      p.x = o.frequency_hz, p.y = o.phase_deg;
      ph.series.push_back(p);
    }
  }
  plot::Figure f;
  f.title = title;
  f.panels = {mag, ph};
  f.height_px = 760;
  return f;
}

void write_figure(const plot::Figure& f, const fs::path& dir, const std::string& stem) {
  plot::write_png(f, dir / (stem + ".png"));
  plot::write_svg(f, dir / (stem + ".svg"));
}

plot::Figure time_figure(const dynamics::TimeSeriesRecorder& r, const std::string& title) {
  auto panel = [&](const char* ylabel, std::vector<std::pair<const char*, const char*>> cols) {
    plot::Panel p;
    p.x = {"time (s)", false, {}};
    p.y = {ylabel, false, {}};
    const auto t = r.column("t_s");
    for (const auto& [c, label] : cols) {
      plot::Series s;
      s.label = label;
      s.x = t;
      s.y = r.column(c);
      if (s.y.empty()) continue;
      p.series.push_back(std::move(s));
    }
    if (p.series.size() < 2) p.legend = plot::LegendPosition::none;  // the axis label says it
    return p;
  };
  plot::Figure f;
  f.title = title;
  f.columns = 2;
  f.panels = {panel("voltage (V)", {{"U_V", "U"}}), panel("current (A)", {{"I_A", "I"}}),
              panel("displacement (mm)", {{"x2_mm", "x2 (CD)"}}),
              panel("friction force (N)", {{"Ff1_N", "Ff1 (RD)"}, {"Ff2_N", "Ff2 (CD)"}})};
  return f;
}

}  // namespace diaphragm::app
