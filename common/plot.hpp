#pragma once
// Line and marker plots as PNG and SVG, drawn by PLplot (Debian libplplot-dev, its cairo driver: pngcairo,
// svgcairo; headless, no display needed). A thin description layer: a Figure holds panels (a grid, filled row
// by row), a panel holds series; the wrapper only translates to PLplot calls.
//
// Deterministic: the same Figure gives byte-identical files on the same machine (no timestamps; fonts come
// from the system's fontconfig, so another machine may render text differently). Files are written to a
// temporary name and renamed when complete (common/atomic_file.hpp).
// Labels are plain text (UTF-8); PLplot's escape character '#' is escaped for you. Put units in axis labels:
// "frequency (Hz)". Not thread-safe: PLplot keeps global state; call from one thread at a time.
#include <array>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace diaphragm::plot {

enum class Style { line, markers, line_markers };
enum class Marker { circle, square, triangle, diamond, cross, plus };
enum class Dash { solid, dashed, dotted };
enum class LegendPosition { top_right, top_left, bottom_right, bottom_left, none };

struct Series {
  std::string label;  // legend text; empty: not in the legend
  std::vector<double> x, y;
  Style style = Style::line;
  int color = -1;  // index into the palette (0..7); -1: the next one in the panel
  Dash dash = Dash::solid;
  double width = 1.5;  // line width (points)
  Marker marker = Marker::circle;
  double marker_size = 1.0;  // relative
};

struct Axis {
  std::string label;                               // with unit
  bool log = false;                                // log10 scale; values <= 0 are dropped
  std::optional<std::pair<double, double>> range;  // automatic (data range + 5 %) when empty
};

// A scalar field on triangles (e.g. von Mises stress on a deformed mesh), drawn under the series with a
// colour bar at the panel's right (blue = low, red = high).
struct FieldLayer {
  std::vector<std::array<double, 6>> triangles;  // (x0, y0, x1, y1, x2, y2) in data units
  std::vector<double> values;                    // one per triangle
  std::optional<std::pair<double, double>> range;  // colour range; the values' range when empty
  std::string label;                             // colour bar label, with unit
  // Optional: the triangles' vertex numbers (a vertex shared by triangles has one number; same length as
  // triangles). With them, neighbouring triangles of one colour level are filled as one polygon.
  std::vector<std::array<int, 3>> vertex_ids;
};

constexpr int kFieldLevels = 64;  // colour levels of a field (cmap1), as many as its colour bar shows

// One fill of a field: a simple polygon (x0, y0, x1, y1, ...) and its colour level in [0, kFieldLevels).
struct FieldFill {
  std::vector<double> polygon;
  int level = 0;
};

// The fills that draw a field: its triangles, each coloured by its value's level, where triangles of one
// level that share edges (by vertex_ids) are merged into one polygon whenever their union has a single
// boundary loop (a region with a hole or touching itself at a vertex keeps its triangles). Same picture, a
// fraction of the fills: a shape figure of 29,860 sub-triangles drew 9.9 MB of SVG. In the triangles' order
// of first appearance (deterministic).
std::vector<FieldFill> field_fills(const FieldLayer& f);

struct Panel {
  std::string title;
  Axis x, y;
  bool grid = true;
  LegendPosition legend = LegendPosition::top_right;
  std::vector<Series> series;
  std::optional<FieldLayer> field;
  bool equal_aspect = false;  // one data unit is as long on both axes (cross-sections)
};

struct Figure {
  std::string title;  // above the first row
  std::vector<Panel> panels;
  int columns = 1;                    // panels fill a grid of this many columns, row by row
  int width_px = 900, height_px = 0;  // 0: 340 px per row
};

// Throws std::runtime_error when PLplot or its cairo driver is missing, or the file cannot be written.
void write_png(const Figure& figure, const std::filesystem::path& path);
void write_svg(const Figure& figure, const std::filesystem::path& path);

}  // namespace diaphragm::plot
