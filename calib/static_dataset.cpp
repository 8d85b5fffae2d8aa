#include "calib/static_dataset.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "common/atomic_file.hpp"
#include "common/config.hpp"
#include "common/error.hpp"
#include "common/format.hpp"

namespace diaphragm::calib {

namespace {

namespace fs = std::filesystem;

std::string slurp(const fs::path& p, const std::string& who) {
  std::string t;
  if (!read_text(p, t)) throw ConfigError(who + ": cannot read " + p.string());
  return t;
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, ',')) {
    const auto a = cell.find_first_not_of(" \t\r"), b = cell.find_last_not_of(" \t\r");
    out.push_back(a == std::string::npos ? "" : cell.substr(a, b - a + 1));
  }
  return out;
}

// Records: one observation of F1 and one of F2 per row.
void read_records(const fs::path& path, const std::string& id, double sigma, const std::string& source,
                  std::vector<StaticObservation>& out, std::string& hashed) {
  const std::string text = slurp(path, "experiment " + id);
  hashed += text;
  std::istringstream in(text);
  std::string line;
  int n = 0;
  std::vector<std::string> head;
  while (std::getline(in, line)) {
    ++n;
    if (line.empty() || line[0] == '#') continue;
    head = split(line);
    break;
  }
  auto col = [&](const std::string& name, bool required) {
    const auto it = std::find(head.begin(), head.end(), name);
    if (it == head.end() && required)
      throw ConfigError(path.string() + ":" + std::to_string(n) + ": column '" + name +
                        "' missing (a static record has x1_mm, x2_set_mm, F1_N, F2_N; optionally direction, angle_deg)");
    return it == head.end() ? -1 : static_cast<int>(it - head.begin());
  };
  const int cx1 = col("x1_mm", true), cx2 = col("x2_set_mm", true), cF1 = col("F1_N", true), cF2 = col("F2_N", true);
  const int cd = col("direction", false), ca = col("angle_deg", false);
  int row = 0;
  while (std::getline(in, line)) {
    ++n;
    if (line.empty() || line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const std::vector<std::string> cells = split(line);
    auto number = [&](int c) {
      const std::string where = path.string() + ":" + std::to_string(n) + ": column '" + head[static_cast<std::size_t>(c)] + "'";
      if (c >= static_cast<int>(cells.size())) throw ConfigError(where + ": missing");
      char* end = nullptr;
      const double v = std::strtod(cells[static_cast<std::size_t>(c)].c_str(), &end);
      if (cells[static_cast<std::size_t>(c)].empty() || *end != '\0' || !std::isfinite(v))
        throw ConfigError(where + ": not a finite number: '" + cells[static_cast<std::size_t>(c)] + "'");
      return v;
    };
    StaticObservation o;
    o.experiment = id;
    o.x1_mm = {number(cx1)};
    o.x2_set_mm = {number(cx2)};
    o.angle_deg = {ca >= 0 ? number(ca) : 0.0};
    o.direction = cd >= 0 ? number(cd) : 0.0;
    if (o.direction != 0 && o.direction != 1 && o.direction != -1)
      throw ConfigError(path.string() + ":" + std::to_string(n) + ": column 'direction': must be 1, -1 or 0");
    o.sigma = sigma;
    o.source = source;
    for (const char* q : {"F1_N", "F2_N"}) {
      StaticObservation r = o;
      r.quantity = q;
      r.value = number(std::string(q) == "F1_N" ? cF1 : cF2);
      r.id = id + "[" + std::to_string(row) + "]." + q;
      out.push_back(r);
    }
    ++row;
  }
  if (row == 0) throw ConfigError(path.string() + ": no records");
}

}  // namespace

std::string StaticObservation::unit() const {
  if (quantity == "FAR") return "-";
  if (quantity == "critical_x2_mm") return "mm";
  if (quantity == "slope") return against == "x1_mm" ? "N/mm" : "N/mm (per mm of x2)";
  return "N";
}

bool is_static_dataset(const std::string& dir) {
  const fs::path p = fs::path(dir) / "dataset.toml";
  if (!fs::exists(p)) return false;
  ConfigTable t = ConfigTable::parse_file(p.string());
  bool any_static = false, any_dynamic = false;
  for (ConfigTable& e : t.array_of_tables("experiment")) {
    const std::string kind = e.get_string("kind", "dynamic", "dynamic or static");
    (kind == "static" ? any_static : any_dynamic) = true;
  }
  if (any_static && any_dynamic)
    throw ConfigError(p.string() + ": key 'experiment': mixes kind = \"static\" and dynamic experiments; diagnose "
                                   "one kind per dataset");
  return any_static;
}

StaticDataset read_static_dataset(const std::string& dir) {
  StaticDataset d;
  d.dir = dir;
  const fs::path file = fs::path(dir) / "dataset.toml";
  d.file = file.string();
  ConfigTable t = ConfigTable::parse_file(d.file);
  std::string hashed = t.source_text();
  d.name = t.get_string("name", fs::path(dir).filename().string(), "the dataset's name");
  t.get_string("kind", "static", "static", {"static"});
  t.get_string("source", "", "where the numbers come from");
  t.get_strings("not_modelled", {}, "what the measurements hold that no model here has");
  ConfigTable m = t.require_subtable("model");
  auto path_of = [&](const char* key) {
    const std::string rel = m.require_string(key, "a response CSV (diaphragm amplifier output), relative to dataset.toml");
    const fs::path p = fs::path(dir) / rel;
    if (!fs::exists(p)) m.fail(key, "no such file: " + p.string() + " (regenerate it: see [model] regenerate)");
    return p.string();
  };
  d.driver_response = path_of("driver_response");
  d.driven_response = path_of("driven_response");
  hashed += slurp(d.driver_response, "driver_response") + slurp(d.driven_response, "driven_response");
  d.extrapolate_mm = m.get_number("extrapolate_mm", 0.5, "continue a sweep stopped by a crease this far (mm)",
                                  Range::closed(0, 2));
  d.thread_pitch_mm = m.get_number("thread_pitch_mm", 1.0, "replenishment shaft's thread pitch (mm)", Range::positive());
  d.shaft_diameter_mm =
      m.get_number("shaft_diameter_mm", 10.0, "replenishment shaft's diameter (mm)", Range::positive());
  d.regenerate = m.get_string("regenerate", "", "the command that rebuilds the response files");
  m.finish();
  if (auto u = t.subtable("uncertainty")) {
    for (const std::string& k : u->keys()) {
      if (!find_static_parameter(k) || find_static_parameter(k)->uncertainty.kind == dynamics::Uncertainty::Kind::none)
        u->fail(k, "not a nominal parameter of the static model (modulus_scale, V_per_deg)");
      d.uncertainty.emplace_back(k, u->require_string(k, "\"5%\" or \"x3\""));
    }
    u->finish();
  }
  const std::vector<std::string> quantities = {"F1_N",  "F2_N",      "FAR",          "hysteresis",
                                               "slope", "increment", "critical_x2_mm"};
  for (ConfigTable& e : t.array_of_tables("experiment")) {
    const std::string id = e.require_string("id", "a name for it");
    e.get_string("kind", "static", "static", {"static"});
    const std::string source = e.get_string("source", "", "where the value comes from (section, figure, sentence)");
    e.get_string("note", "", "a remark for the report");
    for (const auto& o : d.observations)
      if (o.experiment == id) e.fail("id", "'" + id + "' is used twice");
    if (e.has("file")) {
      const fs::path p = fs::path(dir) / e.require_string("file", "a CSV of records beside dataset.toml");
      const double sigma = e.require_number("sigma_N", "the force sensors' noise (N, one standard deviation)",
                                            Range::positive());
      read_records(p, id, sigma, source, d.observations, hashed);
      e.finish();
      continue;
    }
    StaticObservation o;
    o.experiment = o.id = id;
    o.source = source;
    o.quantity = e.require_string("quantity", "what was measured", quantities);
    const bool point = o.quantity == "F1_N" || o.quantity == "F2_N" || o.quantity == "FAR" ||
                       o.quantity == "hysteresis" || o.quantity == "critical_x2_mm";
    if (o.quantity == "hysteresis" || o.quantity == "slope" || o.quantity == "increment")
      o.of = e.require_string("of", "the force it is of", {"F1_N", "F2_N"});
    if (o.quantity == "slope") {
      o.against = e.require_string("against", "the variable", {"x1_mm", "x2_set_mm"});
      o.x1_mm = e.get_numbers("x1_mm", {}, "strokes of shaft 1 (mm)");
      o.x2_set_mm = e.get_numbers("x2_set_mm", {0}, "stop settings (mm)");
      o.angle_deg = e.get_numbers("angle_deg", {0}, "replenishment angles (deg)");
      const auto& along = o.against == "x1_mm" ? o.x1_mm : o.x2_set_mm;
      if (along.size() < 2) e.fail(o.against, "a slope needs at least two stations");
      if (o.x1_mm.empty()) e.fail("x1_mm", "missing");
    } else if (o.quantity == "increment") {
      o.x1_mm = {e.require_number("x1_mm", "stroke of shaft 1 (mm)")};
      o.x2_set_mm = {e.get_number("x2_set_mm", 0, "stop setting (mm)")};
      o.angle_deg = e.get_numbers("angle_deg", {}, "[from, to] replenishment angles (deg)");
      if (o.angle_deg.size() != 2) e.fail("angle_deg", "an increment needs [from, to]");
    } else if (point) {
      o.x1_mm = {e.require_number("x1_mm", "stroke of shaft 1 (mm)")};
      o.x2_set_mm = {e.get_number("x2_set_mm", 0, "stop setting (mm)")};
      o.angle_deg = {e.get_number("angle_deg", 0, "replenishment angle (deg)")};
      if (o.quantity == "critical_x2_mm") o.level = e.require_number("FAR", "the FAR level", Range::positive());
    }
    o.value = e.require_number("value", "the measured value (unit of the quantity)");
    o.sigma = e.require_number("sigma", "its uncertainty, one standard deviation", Range::positive());
    o.fitted = e.get_bool("fit", true, "false: reported, not fitted");
    o.why_not_fitted = e.get_string("why", "", "why it is not fitted");
    if (!o.fitted && o.why_not_fitted.empty()) e.fail("why", "fit = false needs a reason");
    e.finish();
    d.observations.push_back(o);
  }
  t.finish();
  if (d.observations.empty()) t.fail("experiment", "no static experiments");
  d.input_hash = "fnv1a64:" + hash_hex(hashed);
  return d;
}

namespace {

// Least-squares slope of y(x).
std::optional<double> slope(const std::vector<double>& x, const std::vector<double>& y) {
  if (x.size() < 2) return std::nullopt;
  double mx = 0, my = 0;
  for (std::size_t i = 0; i < x.size(); ++i) mx += x[i], my += y[i];
  mx /= static_cast<double>(x.size()), my /= static_cast<double>(x.size());
  double sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < x.size(); ++i) sxx += (x[i] - mx) * (x[i] - mx), sxy += (x[i] - mx) * (y[i] - my);
  if (!(sxx > 0)) return std::nullopt;
  return sxy / sxx;
}

StaticPrediction fail(std::string why) { return {false, 0, std::move(why), 0}; }
StaticPrediction made(double v, long branch) { return {true, v, "", branch}; }

std::optional<double> far_at(const StaticModel& m, const StaticPoint& p) {
  const auto F1 = m.force("F1_N", p), F2 = m.force("F2_N", p);
  if (!F1 || !F2 || *F1 == 0) return std::nullopt;
  return *F2 / *F1;
}

// The observation's point at stations (i, j, k) of its strokes, stop settings and angles.
StaticPoint point_of(const StaticObservation& o, std::size_t i = 0, std::size_t j = 0, std::size_t k = 0) {
  StaticPoint p;
  p.x1_mm = o.x1_mm.at(i), p.x2_set_mm = o.x2_set_mm.at(j), p.angle_deg = o.angle_deg.at(k);
  p.direction = o.direction;
  return p;
}

// No prediction: the model has no state at p (its why).
StaticPrediction no_state(const StaticModel& m, const StaticPoint& p) {
  const AmplifierState& s = m.state(p);
  return fail("no state at x1 = " + num(p.x1_mm) + " mm, stop " + num(p.x2_set_mm) + " mm: " + s.why);
}

// The branch of a point: 1 with the CD on its stop, else 0.
long on_stop(const StaticModel& m, const StaticPoint& p) { return m.state(p).on_stop ? 1L : 0L; }

// One slope per value of the other variables, over the stations with the CD on its stop; their mean.
StaticPrediction predict_slope(const StaticModel& m, const StaticObservation& o) {
  std::vector<double> slopes;
  long used = 0;  // the stations on the stop, as a count: which stations enter is the branch
  const bool along_x1 = o.against == "x1_mm";
  const std::size_t n_outer = along_x1 ? o.x2_set_mm.size() : o.x1_mm.size();
  for (std::size_t k = 0; k < o.angle_deg.size(); ++k)
    for (std::size_t u = 0; u < n_outer; ++u) {
      std::vector<double> x, y;
      const std::size_t n_inner = along_x1 ? o.x1_mm.size() : o.x2_set_mm.size();
      for (std::size_t v = 0; v < n_inner; ++v) {
        const StaticPoint p = along_x1 ? point_of(o, v, u, k) : point_of(o, u, v, k);
        const AmplifierState& s = m.state(p);
        if (!s.ok) return no_state(m, p);
        if (!s.on_stop) continue;
        ++used;
        x.push_back(along_x1 ? p.x1_mm : p.x2_set_mm);
        y.push_back(*m.force(o.of, p));
      }
      if (const auto s = slope(x, y)) slopes.push_back(*s);
    }
  if (slopes.empty()) return fail("the CD reaches its stop at fewer than two stations of every setting");
  double mean = 0;
  for (double s : slopes) mean += s;
  return made(mean / static_cast<double>(slopes.size()), used);
}

// FAR falls as the stop is set further out: the first crossing of the level on a 0.1 mm scan, then the
// Illinois variant of regula falsi to 1e-6 mm (FAR is smooth in the setting while the CD is on its stop).
StaticPrediction predict_critical_x2(const StaticModel& m, const StaticObservation& o) {
  StaticPoint p = point_of(o);
  auto g = [&](double x2, bool& ok) {
    p.x2_set_mm = x2;
    const auto a = far_at(m, p);
    ok = a.has_value();
    return ok ? *a - o.level : 0.0;
  };
  bool ok = false;
  double lo = 0, glo = g(lo, ok);
  if (!ok) return no_state(m, p);
  if (glo < 0) return fail("FAR is below " + num(o.level) + " even with the stop at 0");
  long bracket = 0;
  for (double hi = 0.1; hi <= 2.0 + 1e-9; hi += 0.1, ++bracket) {
    double ghi = g(hi, ok);
    if (!ok) return no_state(m, p);
    if (ghi > 0) {
      lo = hi, glo = ghi;
      continue;
    }
    int side = 0;
    for (int it = 0; it < 60 && hi - lo > 1e-6; ++it) {
      const double x = (lo * ghi - hi * glo) / (ghi - glo), gx = g(x, ok);
      if (!ok) return no_state(m, p);
      if (gx > 0) {
        lo = x, glo = gx;
        if (side == -1) ghi *= 0.5;
        side = -1;
      } else {
        hi = x, ghi = gx;
        if (side == 1) glo *= 0.5;
        side = 1;
      }
      if (gx == 0) return made(x, bracket);
    }
    return made(0.5 * (lo + hi), bracket);
  }
  return fail("FAR stays above " + num(o.level) + " up to a stop at 2 mm");
}

}  // namespace

StaticPrediction predict(const StaticModel& m, const StaticObservation& o) {
  auto point = [&] { return point_of(o); };
  auto on = [&](const StaticPoint& p) { return on_stop(m, p); };
  if (o.quantity == "F1_N" || o.quantity == "F2_N") {
    const auto F = m.force(o.quantity, point());
    return F ? made(*F, on(point())) : no_state(m, point());
  }
  if (o.quantity == "FAR") {
    const auto a = far_at(m, point());
    return a ? made(*a, on(point())) : no_state(m, point());
  }
  if (o.quantity == "hysteresis") {
    const auto w = m.hysteresis(o.of, point());
    return w ? made(*w, on(point())) : no_state(m, point());
  }
  if (o.quantity == "increment") {
    StaticPoint a = point(), b = point();
    a.angle_deg = o.angle_deg[0], b.angle_deg = o.angle_deg[1];
    const auto Fa = m.force(o.of, a), Fb = m.force(o.of, b);
    if (!Fa) return no_state(m, a);
    if (!Fb) return no_state(m, b);
    return made(*Fb - *Fa, on(a) + 2 * on(b));
  }
  if (o.quantity == "slope") return predict_slope(m, o);
  if (o.quantity == "critical_x2_mm") return predict_critical_x2(m, o);
  return fail("unknown quantity " + o.quantity);
}

}  // namespace diaphragm::calib
