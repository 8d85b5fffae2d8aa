// common/plot.hpp: PNG and SVG through PLplot, headless, deterministic, atomic.
#include "common/plot.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace fs = std::filesystem;
using namespace diaphragm;

namespace {

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("diaphragm_plot_test_" + std::to_string(::getpid())) / name;
  fs::create_directories(d);
  return d;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

plot::Figure sample() {
  plot::Panel a;
  a.title = "log x";
  a.x = {"frequency (Hz)", true, {}};
  a.y = {"magnitude (dB)", false, {}};
  plot::Series s{"line #1", {}, {}};
  for (int i = 0; i <= 50; ++i) {
    s.x.push_back(std::pow(10.0, -1 + 2 * i / 50.0));
    s.y.push_back(-8 * i / 50.0);
  }
  plot::Series m = s;
  m.label = "markers";
  m.style = plot::Style::markers;
  m.marker = plot::Marker::square;
  m.x.push_back(-1);  // not drawable on a log axis: dropped
  m.y.push_back(0);
  a.series = {s, m};
  plot::Panel b;
  b.x = {"time (s)", false, {}};
  b.y = {"x2 (mm)", false, {{-1, 1}}};
  b.legend = plot::LegendPosition::none;
  b.series = {plot::Series{"", {0, 1, 2}, {0.5, std::nan(""), -0.5}, plot::Style::line_markers, 2, plot::Dash::dashed}};
  plot::Figure f;
  f.title = "test figure";
  f.panels = {a, b};
  f.columns = 2;
  f.width_px = 800;
  return f;
}

}  // namespace

TEST(Plot, WritesPngAndSvgDeterministically) {
  const fs::path d1 = scratch("a"), d2 = scratch("b");
  plot::write_png(sample(), d1 / "f.png");
  plot::write_svg(sample(), d1 / "f.svg");
  plot::write_png(sample(), d2 / "f.png");
  plot::write_svg(sample(), d2 / "f.svg");
  const std::string png = slurp(d1 / "f.png"), svg = slurp(d1 / "f.svg");
  ASSERT_GT(png.size(), 1000u);
  EXPECT_EQ(png.substr(1, 3), "PNG");
  EXPECT_NE(svg.find("<svg"), std::string::npos);
  EXPECT_EQ(png, slurp(d2 / "f.png"));
  EXPECT_EQ(svg, slurp(d2 / "f.svg"));
  for (const auto& e : fs::directory_iterator(d1)) EXPECT_NE(e.path().extension(), ".tmp");
}

TEST(Plot, ErrorsAreExceptions) {
  EXPECT_THROW(plot::write_png(plot::Figure{}, scratch("c") / "empty.png"), std::runtime_error);
  EXPECT_THROW(plot::write_png(sample(), fs::path("/nonexistent/dir/f.png")), std::runtime_error);
  // The library still works after a failure.
  EXPECT_NO_THROW(plot::write_png(sample(), scratch("c") / "ok.png"));
}

namespace {

// A structured n x n grid of unit squares, each cut into two triangles (counter-clockwise), numbered
// vertices; value(i, j) gives each square's value (both its triangles).
plot::FieldLayer grid_field(int n, double (*value)(int, int), bool with_ids = true) {
  plot::FieldLayer f;
  auto id = [n](int i, int j) { return j * (n + 1) + i; };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const double v = value(i, j);
      f.triangles.push_back({double(i), double(j), i + 1.0, double(j), i + 1.0, j + 1.0});
      f.vertex_ids.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      f.values.push_back(v);
      f.triangles.push_back({double(i), double(j), i + 1.0, j + 1.0, double(i), j + 1.0});
      f.vertex_ids.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
      f.values.push_back(v);
    }
  if (!with_ids) f.vertex_ids.clear();
  f.range = std::make_pair(0.0, 1.0);
  return f;
}

double area(const std::vector<double>& p) {  // shoelace, counter-clockwise positive
  double a = 0;
  const std::size_t n = p.size() / 2;
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t l = (k + 1) % n;
    a += p[2 * k] * p[2 * l + 1] - p[2 * l] * p[2 * k + 1];
  }
  return a / 2;
}

// Whatever the merging, the fills cover exactly the triangles, each area with its own level.
void expect_same_coverage(const plot::FieldLayer& f, const std::vector<plot::FieldFill>& fills) {
  std::vector<double> per_level(plot::kFieldLevels, 0.0), want(plot::kFieldLevels, 0.0);
  for (std::size_t i = 0; i < f.triangles.size(); ++i) {
    const auto& t = f.triangles[i];
    const int level = std::min(plot::kFieldLevels - 1, static_cast<int>(f.values[i] * plot::kFieldLevels));
    want[level] += area({t[0], t[1], t[2], t[3], t[4], t[5]});
  }
  for (const auto& fill : fills) {
    EXPECT_GT(area(fill.polygon), 0) << "a fill is clockwise or degenerate";
    per_level[fill.level] += area(fill.polygon);
  }
  for (int l = 0; l < plot::kFieldLevels; ++l) EXPECT_NEAR(per_level[l], want[l], 1e-12) << "level " << l;
}

}  // namespace

// plot::field_fills: triangles of one colour level joined across edges are drawn as one polygon.
TEST(Plot, FieldFillsMergeEqualLevelsIntoSimplePolygons) {
  // One level everywhere: the 4 x 4 grid's 32 triangles become its outline, 16 boundary vertices.
  const auto uniform = grid_field(4, [](int, int) { return 0.3; });
  const auto one = plot::field_fills(uniform);
  ASSERT_EQ(one.size(), 1u);
  EXPECT_EQ(one[0].polygon.size(), 2u * 16);
  EXPECT_EQ(one[0].level, static_cast<int>(0.3 * plot::kFieldLevels));
  expect_same_coverage(uniform, one);
  // Two halves of different levels: two rectangles.
  const auto halves = grid_field(4, [](int i, int) { return i < 2 ? 0.1 : 0.9; });
  const auto two = plot::field_fills(halves);
  ASSERT_EQ(two.size(), 2u);
  EXPECT_NEAR(area(two[0].polygon), 8.0, 1e-12);
  EXPECT_NEAR(area(two[1].polygon), 8.0, 1e-12);
  expect_same_coverage(halves, two);
  // A ring around a centre of another level: the ring has a hole (two boundary loops), so it keeps its
  // 16 triangles; the centre is one polygon.
  const auto ring = grid_field(3, [](int i, int j) { return i == 1 && j == 1 ? 0.9 : 0.1; });
  const auto fills = plot::field_fills(ring);
  EXPECT_EQ(fills.size(), 16u + 1u);
  expect_same_coverage(ring, fills);
  // A region touching itself at a vertex only (a checkerboard's diagonal squares): no shared edge, so
  // separate regions, and never one polygon through the pinch.
  const auto checker = grid_field(2, [](int i, int j) { return (i + j) % 2 ? 0.9 : 0.1; });
  const auto four = plot::field_fills(checker);
  EXPECT_EQ(four.size(), 4u);
  expect_same_coverage(checker, four);
  // One region (edge-connected round the right) touching itself at the vertex (2, 2), where its squares
  // (1, 1) and (2, 2) meet corner to corner: two boundary loops share that vertex, so its 14 triangles stay.
  const auto pinch = grid_field(4, [](int i, int j) {
    const bool in = (i == 1 && j == 1) || (j == 0 && i >= 1) || (i == 3 && j <= 2) || (i == 2 && j == 2);
    return in ? 0.9 : 0.1;
  });
  const auto pinched = plot::field_fills(pinch);
  int high = 0;
  for (const auto& fill : pinched) high += fill.level == plot::kFieldLevels * 9 / 10 ? 1 : 0;
  EXPECT_EQ(high, 14);
  expect_same_coverage(pinch, pinched);
  // Without vertex numbers nothing is merged.
  const auto plain = grid_field(4, [](int, int) { return 0.3; }, false);
  EXPECT_EQ(plot::field_fills(plain).size(), 32u);
  expect_same_coverage(plain, plot::field_fills(plain));
}
