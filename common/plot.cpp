#include "common/plot.hpp"

#include <plplot/plplot.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string_view>
#include <system_error>

#include "common/atomic_file.hpp"

namespace diaphragm::plot {

namespace {

// cmap0 indices: 0 background, 1..8 the series palette (colour-blind safe, Okabe-Ito + grey), 9 black, 10 grid.
constexpr int kPalette = 8, kBlack = 9, kGrid = 10;
constexpr double kTextScale = 0.72, kMarkerScale = 0.6;  // relative to PLplot's default character height
constexpr unsigned char kColours[kPalette][3] = {
    {0, 114, 178}, {213, 94, 0},   {0, 158, 115}, {204, 121, 167},
    {230, 159, 0}, {86, 180, 233}, {0, 0, 0},     {120, 120, 120},
};

std::string escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '#') out += '#';
    out += c;
  }
  return out;
}

const char* marker_glyph(Marker m) {
  switch (m) {
    case Marker::circle:
      return "●";
    case Marker::square:
      return "■";
    case Marker::triangle:
      return "▲";
    case Marker::diamond:
      return "◆";
    case Marker::cross:
      return "×";
    case Marker::plus:
      return "+";
  }
  return "●";
}

PLINT line_style(Dash d) {
  switch (d) {
    case Dash::solid:
      return 1;
    case Dash::dashed:
      return 3;  // PLplot's long dash, long gap
    case Dash::dotted:
      return 2;  // short dash, short gap
  }
  return 1;
}

// PLplot reports recoverable errors through plabort; keep the message and fail after the stream is closed.
std::string g_abort_message;
void on_abort(PLCHAR_VECTOR msg) {
  if (g_abort_message.empty()) g_abort_message = msg ? msg : "unknown PLplot error";
}
// plexit ends the process unless the handler leaves by other means: throw instead.
int on_exit(PLCHAR_VECTOR msg) { throw std::runtime_error(std::string("PLplot: ") + (msg ? msg : "fatal error")); }

bool have_device(const char* name) {
  // plgFileDevs fills caller-owned arrays of n entries and sets n to the number of devices.
  static const char* menus[128];
  static const char* devices[128];
  const char** m = menus;
  const char** d = devices;
  int n = 128;
  plgFileDevs(&m, &d, &n);
  for (int i = 0; i < n; ++i)
    if (std::string_view(devices[i]) == name) return true;
  return false;
}

double transform(double v, bool log) {
  return log ? (v > 0 ? std::log10(v) : std::numeric_limits<double>::quiet_NaN()) : v;
}

// The axis range in plotting coordinates (log10 for log axes).
std::pair<double, double> axis_range(const Panel& p, bool is_x) {
  const Axis& a = is_x ? p.x : p.y;
  if (a.range) return {transform(a.range->first, a.log), transform(a.range->second, a.log)};
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  if (p.field)
    for (const auto& t : p.field->triangles)
      for (int k = 0; k < 3; ++k) {
        const double v = transform(t[2 * k + (is_x ? 0 : 1)], a.log);
        if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
      }
  for (const Series& s : p.series) {
    const auto& v = is_x ? s.x : s.y;
    const auto& w = is_x ? s.y : s.x;
    for (std::size_t i = 0; i < v.size() && i < w.size(); ++i) {
      const double t = transform(v[i], a.log);
      const double u = transform(w[i], is_x ? p.y.log : p.x.log);
      if (!std::isfinite(t) || !std::isfinite(u)) continue;
      lo = std::min(lo, t);
      hi = std::max(hi, t);
    }
  }
  if (!std::isfinite(lo)) return {0.0, 1.0};
  if (a.log) {
    // Within one decade a log axis would carry no labelled tick: widen it to the decades around the data.
    if (hi - lo < 1) {
      const double L = std::floor(lo), H = std::max(std::ceil(hi), L + 1);
      return {L - 0.03, H + 0.03};
    }
    const double m = 0.03 * (hi - lo);  // the data's decades plus 3 % so that markers at the ends are not cut
    return {lo - m, hi + m};
  }
  if (hi - lo <= 1e-12 * std::max(1.0, std::abs(hi))) {
    const double d = std::max(1e-3, 0.1 * std::abs(hi));
    return {lo - d, hi + d};
  }
  const double m = 0.05 * (hi - lo);
  return {lo - m, hi + m};
}

// The colour level of a value: [lo, hi] cut into kFieldLevels equal bins.
int field_level(double v, double lo, double hi) {
  const double t = std::clamp((v - lo) / (hi - lo), 0.0, 1.0);
  return std::min(kFieldLevels - 1, static_cast<int>(t * kFieldLevels));
}

std::pair<double, double> field_range(const FieldLayer& f) {
  double lo = f.range ? f.range->first : *std::min_element(f.values.begin(), f.values.end());
  double hi = f.range ? f.range->second : *std::max_element(f.values.begin(), f.values.end());
  if (!(hi > lo)) hi = lo + 1.0;
  return {lo, hi};
}

// Filled triangles coloured by value (cmap1), and the colour bar in [bx0, bx1] x [y0, y1].
void draw_field(const FieldLayer& f, double bx0, double bx1, double y0, double y1) {
  if (f.values.empty()) return;
  const auto [lo, hi] = field_range(f);
  // Blue -> cyan -> green -> yellow -> red in HLS hue, constant lightness and saturation.
  PLFLT pos[2] = {0.0, 1.0}, h[2] = {240.0, 0.0}, l[2] = {0.5, 0.5}, sat[2] = {1.0, 1.0};
  plscmap1n(kFieldLevels);
  plscmap1l(0, 2, pos, h, l, sat, nullptr);
  std::vector<PLFLT> X, Y;
  for (const FieldFill& fill : field_fills(f)) {
    X.clear(), Y.clear();
    for (std::size_t k = 0; k + 1 < fill.polygon.size(); k += 2) X.push_back(fill.polygon[k]), Y.push_back(fill.polygon[k + 1]);
    plcol1((fill.level + 0.5) / kFieldLevels);  // the middle of its level, as the colour bar
    plfill(static_cast<PLINT>(X.size()), X.data(), Y.data());
  }
  // Colour bar.
  plvpor(bx0, bx1, y0, y1);
  plwind(0, 1, lo, hi);
  const int n = kFieldLevels;
  for (int k = 0; k < n; ++k) {
    const double a = lo + (hi - lo) * k / n, b = lo + (hi - lo) * (k + 1) / n;
    PLFLT X[4] = {0, 1, 1, 0}, Y[4] = {a, a, b, b};
    plcol1((k + 0.5) / n);
    plfill(4, X, Y);
  }
  plcol0(kBlack);
  plwidth(1.0);
  plschr(0, kTextScale);
  plbox("bc", 0, 0, "bcmstv", 0, 0);
  plmtex("r", 5.0, 0.5, 0.5, escape(f.label).c_str());
}

// Keeps a legend off the data: the legend's box from PLplot's own metrics (character height in mm, the
// viewport's size; its sample width of a tenth of the viewport), and where series points fall under it, the
// y range's end on the legend's side moved out until they clear it (at most four times the range: beyond
// that the legend is better where it is). The automatic range only; call with the viewport set.
void legend_headroom(const Panel& p, double xa, double xb, double& ya, double& yb) {
  if (p.y.range || p.legend == LegendPosition::none) return;
  const bool top = p.legend == LegendPosition::top_left || p.legend == LegendPosition::top_right;
  const bool right = p.legend == LegendPosition::top_right || p.legend == LegendPosition::bottom_right;
  plschr(0, kTextScale);
  PLFLT def = 0, ht = 0;
  plgchr(&def, &ht);  // mm
  PLFLT sx0, sx1, sy0, sy1, vx0, vx1, vy0, vy1;
  plgspa(&sx0, &sx1, &sy0, &sy1);  // the subpage, mm
  plgvpd(&vx0, &vx1, &vy0, &vy1);  // the viewport, normalised in the subpage
  const double w_mm = (vx1 - vx0) * (sx1 - sx0), h_mm = (vy1 - vy0) * (sy1 - sy0);
  int rows = 0;
  double longest = 0;
  for (const Series& s : p.series)
    if (!s.label.empty()) {
      ++rows;
      // PLplot does not give a string's length: an average glyph of the sans font is ~0.7 of its height (generously).
      std::size_t chars = 0;
      for (unsigned char c : s.label) chars += (c & 0xC0) != 0x80;  // UTF-8 code points
      longest = std::max(longest, 0.7 * ht * static_cast<double>(chars));
    }
  if (rows == 0 || w_mm <= 0 || h_mm <= 0 || !(yb > ya) || !(xb > xa)) return;
  // Rows two character heights apart (pllegend's text_spacing, as drawn below) and the box's margins.
  const double h = (2.0 * rows + 0.8) * ht / h_mm + 0.02, w = 0.1 + (longest + 4 * ht) / w_mm + 0.04;
  if (h >= 0.8) return;
  // The extreme of the points under the legend's band, towards the legend.
  double edge = top ? -std::numeric_limits<double>::infinity() : std::numeric_limits<double>::infinity();
  for (const Series& s : p.series)
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      const double X = (transform(s.x[i], p.x.log) - xa) / (xb - xa), Y = transform(s.y[i], p.y.log);
      if (!std::isfinite(X) || !std::isfinite(Y)) continue;
      if (right ? X >= 1 - w : X <= w) edge = top ? std::max(edge, Y) : std::min(edge, Y);
    }
  if (!std::isfinite(edge)) return;
  if (top && (edge - ya) / (yb - ya) > 1 - h) {
    const double raised = ya + (edge - ya) / (1 - h);
    if (raised - ya <= 4 * (yb - ya)) yb = raised;
  } else if (!top && (edge - ya) / (yb - ya) < h) {
    const double lowered = yb - (yb - edge) / (1 - h);
    if (yb - lowered <= 4 * (yb - ya)) ya = lowered;
  }
}

// x0..y1 in normalised device coordinates; px is one pixel's width in them.
// (long: one panel's layers in painting order: frame, axes and grid, fills, series, labels, legend.)
void draw_panel(const Panel& p, double x0, double x1, double y0, double y1, double px) {
  // Room for the colour bar, its numbers and its label (about 125 px at the text size used), so that a wide
  // panel's bar stays clear of the panel to its right.
  const double bar = p.field ? std::min(0.4 * (x1 - x0), 125 * px) : 0.0;
  const auto [xa, xb] = axis_range(p, true);
  auto [ya, yb] = axis_range(p, false);
  if (p.equal_aspect && xb > xa)
    plvpas(x0, x1 - bar, y0, y1, (yb - ya) / (xb - xa));
  else
    plvpor(x0, x1 - bar, y0, y1);
  legend_headroom(p, xa, xb, ya, yb);
  plwind(xa, xb, ya, yb);
  if (p.field) {
    PLFLT vx0, vx1, vy0, vy1;
    plgvpd(&vx0, &vx1, &vy0, &vy1);
    draw_field(*p.field, vx1 + 0.012, vx1 + 0.012 + 0.02, vy0, vy1);
    plvpor(vx0, vx1, vy0, vy1);
    plwind(xa, xb, ya, yb);
  }
  const std::string xl = p.x.log ? "l" : "", yl = p.y.log ? "l" : "";
  if (p.grid) {
    plcol0(kGrid);
    plwidth(0.5);
    pllsty(1);
    plbox(("g" + xl + (p.x.log ? "h" : "")).c_str(), 0, 0, ("g" + yl).c_str(), 0, 0);
  }
  plcol0(kBlack);
  plwidth(1.0);
  plschr(0, kTextScale);
  plbox(("bcnst" + xl).c_str(), 0, 0, ("bcnstv" + yl).c_str(), 0, 0);
  pllab(escape(p.x.label).c_str(), escape(p.y.label).c_str(), escape(p.title).c_str());

  std::vector<PLINT> opts, text_colours, line_colours, line_styles, symbol_colours, symbol_numbers;
  std::vector<PLFLT> line_widths, symbol_scales;
  std::vector<std::string> texts, symbols;
  int next_colour = 0;
  for (const Series& s : p.series) {
    const int colour = 1 + (s.color >= 0 ? s.color % kPalette : next_colour++ % kPalette);
    std::vector<PLFLT> X, Y;
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      X.push_back(transform(s.x[i], p.x.log));
      Y.push_back(transform(s.y[i], p.y.log));
    }
    plcol0(colour);
    if (s.style != Style::markers) {
      plwidth(s.width);
      pllsty(line_style(s.dash));
      // Lines break at points that cannot be drawn (NaN, or <= 0 on a log axis).
      std::size_t a = 0;
      while (a < X.size()) {
        while (a < X.size() && !(std::isfinite(X[a]) && std::isfinite(Y[a]))) ++a;
        std::size_t b = a;
        while (b < X.size() && std::isfinite(X[b]) && std::isfinite(Y[b])) ++b;
        if (b - a >= 2) plline(static_cast<PLINT>(b - a), X.data() + a, Y.data() + a);
        a = b;
      }
      pllsty(1);
    }
    if (s.style != Style::line) {
      plschr(0, kMarkerScale * s.marker_size);
      std::vector<PLFLT> xs, ys;
      for (std::size_t i = 0; i < X.size(); ++i)
        if (std::isfinite(X[i]) && std::isfinite(Y[i])) xs.push_back(X[i]), ys.push_back(Y[i]);
      if (!xs.empty()) plstring(static_cast<PLINT>(xs.size()), xs.data(), ys.data(), marker_glyph(s.marker));
      plschr(0, kTextScale);
    }
    if (!s.label.empty()) {
      PLINT o = 0;
      if (s.style != Style::markers) o |= PL_LEGEND_LINE;
      if (s.style != Style::line) o |= PL_LEGEND_SYMBOL;
      opts.push_back(o);
      texts.push_back(escape(s.label));
      text_colours.push_back(kBlack);
      line_colours.push_back(colour);
      line_styles.push_back(line_style(s.dash));
      line_widths.push_back(s.width);
      symbol_colours.push_back(colour);
      symbol_scales.push_back(kMarkerScale * s.marker_size);
      symbol_numbers.push_back(1);
      symbols.push_back(marker_glyph(s.marker));
    }
  }
  plcol0(kBlack);
  plwidth(1.0);
  if (opts.empty() || p.legend == LegendPosition::none) return;
  PLINT position = PL_POSITION_INSIDE;
  switch (p.legend) {
    case LegendPosition::top_right:
      position |= PL_POSITION_TOP | PL_POSITION_RIGHT;
      break;
    case LegendPosition::top_left:
      position |= PL_POSITION_TOP | PL_POSITION_LEFT;
      break;
    case LegendPosition::bottom_right:
      position |= PL_POSITION_BOTTOM | PL_POSITION_RIGHT;
      break;
    case LegendPosition::bottom_left:
      position |= PL_POSITION_BOTTOM | PL_POSITION_LEFT;
      break;
    case LegendPosition::none:
      break;
  }
  std::vector<const char*> text_ptrs, symbol_ptrs;
  for (const auto& t : texts) text_ptrs.push_back(t.c_str());
  for (const auto& s : symbols) symbol_ptrs.push_back(s.c_str());
  const PLINT n = static_cast<PLINT>(opts.size());
  PLFLT w = 0, h = 0;
  plscol0a(0, 255, 255, 255, 1.0);
  pllegend(&w, &h, PL_LEGEND_BACKGROUND | PL_LEGEND_BOUNDING_BOX, position, 0.01, 0.01, 0.1, 0, kBlack, 1, 0, 0, n,
           opts.data(), 1.0, kTextScale, 2.0, 0.0, text_colours.data(), text_ptrs.data(), nullptr, nullptr, nullptr,
           nullptr, line_colours.data(), line_styles.data(), line_widths.data(), symbol_colours.data(),
           symbol_scales.data(), symbol_numbers.data(), symbol_ptrs.data());
}

// cairo numbers its surfaces per process (<g id="surface146">): the same figure written twice in one run would
// differ. The id is never referenced; make it constant.
void normalise_svg(const std::filesystem::path& file) {
  std::string text;
  {
    std::ifstream in(file, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    text = ss.str();
  }
  const std::string key = "id=\"surface";
  std::string out;
  out.reserve(text.size());
  std::size_t pos = 0;
  while (true) {
    const std::size_t at = text.find(key, pos);
    if (at == std::string::npos) break;
    std::size_t end = at + key.size();
    while (end < text.size() && std::isdigit(static_cast<unsigned char>(text[end]))) ++end;
    out.append(text, pos, at - pos).append(key).append("1");
    pos = end;
  }
  out.append(text, pos, std::string::npos);
  std::ofstream o(file, std::ios::binary | std::ios::trunc);
  o << out;
  if (!o) throw std::runtime_error(file.string() + ": cannot rewrite the SVG");
}

void write(const Figure& f, const std::filesystem::path& path, const char* device) {
  if (f.panels.empty()) throw std::runtime_error(path.string() + ": a figure needs at least one panel");
  if (!have_device(device))
    throw std::runtime_error(std::string("PLplot has no '") + device +
                             "' device: install plplot-driver-cairo (scripts/install-deps.sh)");
  const auto parent = path.parent_path().empty() ? std::filesystem::path(".") : path.parent_path();
  if (!std::filesystem::is_directory(parent)) throw std::runtime_error(path.string() + ": no such directory");
  const auto tmp = temporary_path(path);
  const int columns = std::max(1, f.columns);
  const int rows = static_cast<int>((f.panels.size() + columns - 1) / columns);
  const int W = f.width_px, H = f.height_px > 0 ? f.height_px : 340 * rows + (f.title.empty() ? 0 : 44);

  PLINT stream = 0;
  plmkstrm(&stream);
  g_abort_message.clear();
  plsabort(&on_abort);
  plsexit(&on_exit);
  plsdev(device);
  plsfnam(tmp.string().c_str());
  plspage(0, 0, W, H, 0, 0);
  plscmap0n(16);
  plscol0(0, 255, 255, 255);
  for (int i = 0; i < kPalette; ++i) plscol0(1 + i, kColours[i][0], kColours[i][1], kColours[i][2]);
  plscol0(kBlack, 0, 0, 0);
  plscol0(kGrid, 215, 215, 215);
  plinit();
  pladv(0);
  // Layout in normalised device coordinates; margins in pixels.
  const double title_h = f.title.empty() ? 0.0 : 44.0 / H;  // clear of the first row's panel titles
  if (!f.title.empty()) {
    plvpor(0, 1, 1 - title_h, 1);
    plwind(0, 1, 0, 1);
    plcol0(kBlack);
    plschr(0, 0.9);
    plptex(0.5, 0.55, 1, 0, 0.5, escape(f.title).c_str());
  }
  const double cell_w = 1.0 / columns, cell_h = (1.0 - title_h) / rows;
  const double left = 80.0 / W, right = 20.0 / W, top = 50.0 / H, bottom = 78.0 / H;  // title and x label clear
  for (std::size_t i = 0; i < f.panels.size(); ++i) {
    const int r = static_cast<int>(i) / columns, c = static_cast<int>(i) % columns;
    const double x0 = c * cell_w, y1 = 1.0 - title_h - r * cell_h;
    draw_panel(f.panels[i], x0 + left, x0 + cell_w - right, y1 - cell_h + bottom, y1 - top, 1.0 / W);
  }
  plend1();
  plsstrm(0);
  if (!g_abort_message.empty()) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw std::runtime_error(path.string() + ": PLplot: " + g_abort_message);
  }
  if (!std::filesystem::exists(tmp)) throw std::runtime_error(path.string() + ": PLplot wrote nothing");
  if (std::string_view(device) == "svgcairo") normalise_svg(tmp);
  commit_temporary(tmp, path);
}

}  // namespace

std::vector<FieldFill> field_fills(const FieldLayer& f) {
  const std::size_t n = std::min(f.triangles.size(), f.values.size());
  std::vector<FieldFill> fills;
  if (n == 0) return fills;
  const auto [lo, hi] = field_range(f);
  std::vector<int> level(n);
  for (std::size_t i = 0; i < n; ++i) level[i] = field_level(f.values[i], lo, hi);
  auto triangle = [&](std::size_t i) {
    const auto& t = f.triangles[i];
    return FieldFill{{t[0], t[1], t[2], t[3], t[4], t[5]}, level[i]};
  };
  if (f.vertex_ids.size() != f.triangles.size()) {
    for (std::size_t i = 0; i < n; ++i) fills.push_back(triangle(i));
    return fills;
  }
  // Regions: triangles joined across an edge whose two sides have one level (union-find).
  std::vector<std::size_t> parent(n);
  for (std::size_t i = 0; i < n; ++i) parent[i] = i;
  auto root = [&](std::size_t i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  struct Side {
    int a, b;  // directed as the triangle lists it
    std::size_t tri;
    int corner;  // the side from corner to corner + 1
  };
  std::vector<Side> sides;
  sides.reserve(3 * n);
  for (std::size_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) sides.push_back({f.vertex_ids[i][k], f.vertex_ids[i][(k + 1) % 3], i, k});
  auto key = [](const Side& s) { return std::make_pair(std::min(s.a, s.b), std::max(s.a, s.b)); };
  std::vector<std::size_t> by_edge(sides.size());
  for (std::size_t k = 0; k < sides.size(); ++k) by_edge[k] = k;
  std::sort(by_edge.begin(), by_edge.end(), [&](std::size_t x, std::size_t y) {
    return std::make_pair(key(sides[x]), x) < std::make_pair(key(sides[y]), y);
  });
  for (std::size_t k = 0; k + 1 < by_edge.size(); ++k) {
    const Side &s = sides[by_edge[k]], &t = sides[by_edge[k + 1]];
    if (key(s) == key(t) && level[s.tri] == level[t.tri]) parent[root(s.tri)] = root(t.tri);
  }
  // Each region's boundary: its sides whose reverse is not in the region. A simple polygon when every
  // boundary vertex has one outgoing side and they form one loop.
  std::vector<std::vector<std::size_t>> region_sides(n);
  for (std::size_t k = 0; k < sides.size(); ++k) region_sides[root(sides[k].tri)].push_back(k);  // 3 per triangle
  std::vector<char> drawn(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t r = root(i);
    if (drawn[r]) continue;
    drawn[r] = 1;
    const auto& rs = region_sides[r];
    if (rs.size() == 3) {
      fills.push_back(triangle(i));
      continue;
    }
    std::vector<std::pair<int, int>> directed;
    directed.reserve(rs.size());
    for (std::size_t k : rs) directed.push_back({sides[k].a, sides[k].b});
    std::vector<std::pair<int, int>> sorted = directed;
    std::sort(sorted.begin(), sorted.end());
    // next vertex along the boundary, and where each boundary vertex sits in its triangle
    std::vector<std::pair<int, std::size_t>> next;  // (from, side index)
    for (std::size_t k : rs)
      if (!std::binary_search(sorted.begin(), sorted.end(), std::make_pair(sides[k].b, sides[k].a)))
        next.push_back({sides[k].a, k});
    std::sort(next.begin(), next.end());
    bool simple = !next.empty();
    for (std::size_t k = 0; simple && k + 1 < next.size(); ++k) simple = next[k].first != next[k + 1].first;
    std::vector<double> polygon;
    if (simple) {
      auto find = [&](int v) -> const std::pair<int, std::size_t>* {
        auto it = std::lower_bound(next.begin(), next.end(), std::make_pair(v, std::size_t{0}));
        return it != next.end() && it->first == v ? &*it : nullptr;
      };
      const int start = next.front().first;
      int v = start;
      std::size_t steps = 0;
      do {
        const auto* e = find(v);
        if (!e) {
          simple = false;
          break;
        }
        const Side& s = sides[e->second];
        const auto& t = f.triangles[s.tri];
        polygon.push_back(t[2 * s.corner]), polygon.push_back(t[2 * s.corner + 1]);
        v = s.b;
      } while (v != start && ++steps <= next.size());
      simple = simple && v == start && polygon.size() == 2 * next.size();
    }
    if (simple) {
      fills.push_back({std::move(polygon), level[i]});
    } else {
      for (std::size_t k = 0; k < rs.size(); k += 3) fills.push_back(triangle(sides[rs[k]].tri));
    }
  }
  return fills;
}

void write_png(const Figure& figure, const std::filesystem::path& path) { write(figure, path, "pngcairo"); }
void write_svg(const Figure& figure, const std::filesystem::path& path) { write(figure, path, "svgcairo"); }

}  // namespace diaphragm::plot
