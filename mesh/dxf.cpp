#include "mesh/dxf.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <numbers>
#include <optional>
#include <sstream>

#include "common/error.hpp"
#include "common/format.hpp"

namespace diaphragm::mesh {

namespace {

struct Pair {
  int code = 0;
  std::string value;
  int line = 0;  // of the code
};

std::string trim(std::string s) {
  const auto a = s.find_first_not_of(" \t\r\n");
  if (a == std::string::npos) return "";
  return s.substr(a, s.find_last_not_of(" \t\r\n") - a + 1);
}

class Reader {
 public:
  Reader(std::istream& in, std::string source) : in_(in), source_(std::move(source)) {}
  // The next pair; false at the end of the input.
  bool next(Pair& p) {
    std::string code, value;
    if (!std::getline(in_, code)) return false;
    ++line_;
    p.line = line_;
    code = trim(code);
    char* end = nullptr;
    const long c = std::strtol(code.c_str(), &end, 10);
    if (code.empty() || *end != '\0' || c < 0 || c > 1071) fail(line_, "a group code must be an integer 0..1071, got '" + code + "'");
    if (!std::getline(in_, value)) fail(line_, "group code " + code + " has no value (the file ends)");
    ++line_;
    p.code = static_cast<int>(c);
    p.value = trim(value);
    return true;
  }
  [[noreturn]] void fail(int line, const std::string& problem) const {
    throw ConfigError(source_ + ":" + std::to_string(line) + ": " + problem);
  }
  double number(const Pair& p, const std::string& what) const {
    char* end = nullptr;
    const double v = std::strtod(p.value.c_str(), &end);
    if (p.value.empty() || *end != '\0' || !std::isfinite(v))
      fail(p.line + 1, what + ": group " + std::to_string(p.code) + " must be a finite number, got '" + p.value + "'");
    return v;
  }
  const std::string& source() const { return source_; }

 private:
  std::istream& in_;
  std::string source_;
  int line_ = 0;
};

// One entity's pairs, from its "0 / TYPE" to the next "0".
struct Entity {
  std::string type;
  int line = 0;
  std::vector<Pair> pairs;
  std::string name() const { return type + " at line " + std::to_string(line); }
};

Vec2 at_angle(const Vec2& c, double r, double deg) {
  const double a = deg * std::numbers::pi / 180;
  return c + r * Vec2(std::cos(a), std::sin(a));
}

// A NURBS curve point by de Boor (degree p, knots U, control points P, weights w).
Vec2 nurbs(int p, const std::vector<double>& U, const std::vector<Vec2>& P, const std::vector<double>& w, double u) {
  const int n = static_cast<int>(P.size()) - 1;
  int k = p;
  while (k < n && u >= U[static_cast<std::size_t>(k + 1)]) ++k;
  std::vector<Eigen::Vector3d> d(static_cast<std::size_t>(p + 1));
  for (int j = 0; j <= p; ++j) {
    const auto i = static_cast<std::size_t>(k - p + j);
    d[static_cast<std::size_t>(j)] = Eigen::Vector3d(P[i].x() * w[i], P[i].y() * w[i], w[i]);
  }
  for (int r = 1; r <= p; ++r)
    for (int j = p; j >= r; --j) {
      const auto i = static_cast<std::size_t>(k - p + j);
      const double den = U[i + static_cast<std::size_t>(p - r + 1)] - U[i];
      const double a = den > 0 ? (u - U[i]) / den : 0;
      d[static_cast<std::size_t>(j)] = (1 - a) * d[static_cast<std::size_t>(j - 1)] + a * d[static_cast<std::size_t>(j)];
    }
  const Eigen::Vector3d& q = d[static_cast<std::size_t>(p)];
  return Vec2(q.x() / q.z(), q.y() / q.z());
}

// The drawing's entities (each with its pairs) and, from the HEADER, $INSUNITS into d; the other sections'
// pairs are skipped.
std::vector<Entity> read_entities(Reader& rd, DxfDrawing& d) {
  std::vector<Entity> entities;
  std::string section;
  bool in_entities = false, saw_entities = false;
  Pair p, prev;
  std::string header_var;
  Entity* cur = nullptr;
  while (rd.next(p)) {
    if (p.code == 0) {
      cur = nullptr;
      if (p.value == "SECTION") {
        section = "";
        in_entities = false;
      } else if (p.value == "ENDSEC") {
        in_entities = false;
        section = "";
      } else if (p.value == "EOF") {
        break;
      } else if (in_entities) {
        entities.push_back({p.value, p.line, {}});
        cur = &entities.back();
      }
      continue;
    }
    if (p.code == 2 && section.empty() && !cur) {
      section = p.value;
      in_entities = section == "ENTITIES";
      saw_entities = saw_entities || in_entities;
      continue;
    }
    if (section == "HEADER") {
      if (p.code == 9) header_var = p.value;
      else if (header_var == "$INSUNITS" && p.code == 70) d.insunits = static_cast<int>(rd.number(p, "$INSUNITS"));
      continue;
    }
    if (cur) cur->pairs.push_back(p);
  }
  if (!saw_entities) rd.fail(1, "no ENTITIES section (is this an ASCII DXF?)");
  return entities;
}

// The entity's number of group `code` (its first), else `def`; an error when missing without a default.
double group(const Reader& rd, const Entity& e, int code, std::optional<double> def = std::nullopt) {
  for (const Pair& q : e.pairs)
    if (q.code == code) return rd.number(q, e.name());
  if (def) return *def;
  rd.fail(e.line, e.name() + ": group " + std::to_string(code) + " missing");
}

// The entity's layer and colour, after checking that it is drawn in plan.
struct Style {
  std::string layer = "0";
  int colour = 256;
};
Style entity_style(const Reader& rd, const Entity& e) {
  Style s;
  for (const Pair& q : e.pairs) {
    if (q.code == 8) s.layer = q.value;
    if (q.code == 62) s.colour = static_cast<int>(rd.number(q, e.name()));
    // Drawn in plan: z = 0 everywhere and the default extrusion (0, 0, 1).
    if ((q.code == 30 || q.code == 31) && rd.number(q, e.name()) != 0)
      rd.fail(q.line, e.name() + ": a point off the z = 0 plane; draw the section in plan");
    if (q.code == 230 && rd.number(q, e.name()) != 1)
      rd.fail(q.line, e.name() + ": extrusion direction not (0, 0, 1); draw the section in plan");
  }
  return s;
}

// A LINE's segment.
Edge line_edge(const Reader& rd, const Entity& e) {
  auto num = [&](int code) { return group(rd, e, code); };
  Edge g;
  g.start = Vec2(num(10), num(20));
  g.end = Vec2(num(11), num(21));
  if ((g.end - g.start).norm() == 0) rd.fail(e.line, e.name() + ": zero length");
  return g;
}

// An ARC's edge, counter-clockwise from its start angle to its end angle.
Edge arc_edge(const Reader& rd, const Entity& e) {
  auto num = [&](int code) { return group(rd, e, code); };
  const Vec2 c(num(10), num(20));
  const double r = num(40), a0 = num(50), a1 = num(51);
  if (!(r > 0)) rd.fail(e.line, e.name() + ": radius must be > 0");
  double sweep = std::fmod(a1 - a0, 360.0);
  if (sweep <= 0) sweep += 360;
  if (sweep >= 360 - 1e-9) rd.fail(e.line, e.name() + ": a full circle is not an edge of a section");
  Edge g;
  g.start = at_angle(c, r, a0);
  g.end = at_angle(c, r, a0 + sweep);
  g.radius = r;
  g.centre = c;
  g.large_arc = sweep > 180;
  return g;
}

// An LWPOLYLINE's segments, each straight or (with a bulge) an arc; the closing one when flagged closed.
std::vector<Edge> lwpolyline_edges(const Reader& rd, const Entity& e) {
  std::vector<Vec2> v;
  std::vector<double> bulge;
  int flags = 0;
  for (std::size_t i = 0; i < e.pairs.size(); ++i) {
    const Pair& q = e.pairs[i];
    if (q.code == 70) flags = static_cast<int>(rd.number(q, e.name()));
    if (q.code == 10) {
      v.emplace_back(rd.number(q, e.name()), 0.0);
      bulge.push_back(0);
    }
    if (q.code == 20) {
      if (v.empty()) rd.fail(q.line, e.name() + ": a y coordinate (20) before its x (10)");
      v.back().y() = rd.number(q, e.name());
    }
    if (q.code == 42) {
      if (v.empty()) rd.fail(q.line, e.name() + ": a bulge (42) before any vertex");
      bulge.back() = rd.number(q, e.name());
    }
  }
  if (v.size() < 2) rd.fail(e.line, e.name() + ": needs at least two vertices");
  const bool closed = flags & 1;
  const std::size_t n = closed ? v.size() : v.size() - 1;
  std::vector<Edge> edges;
  for (std::size_t i = 0; i < n; ++i) {
    Edge g;
    g.start = v[i];
    g.end = v[(i + 1) % v.size()];
    if ((g.end - g.start).norm() == 0)
      rd.fail(e.line, e.name() + ": vertices " + std::to_string(i) + " and " + std::to_string(i + 1) + " coincide");
    const double b = bulge[i];
    if (b != 0) {
      // Bulge = tan(theta / 4), theta the included angle, > 0 counter-clockwise: radius = chord / (2 sin(theta / 2)).
      const double theta = 4 * std::atan(std::abs(b));
      const double chord = (g.end - g.start).norm();
      const double r = chord / (2 * std::sin(theta / 2));
      const Vec2 mid = 0.5 * (g.start + g.end), dir = (g.end - g.start) / chord;
      const Vec2 left(-dir.y(), dir.x());
      // The centre's signed distance from the chord, to the left of a counter-clockwise arc (b > 0) while
      // it is minor; cos(theta / 2) < 0 puts a major arc's centre on the other side.
      const double h = r * std::cos(theta / 2);
      g.centre = mid + (b > 0 ? 1.0 : -1.0) * h * left;
      g.radius = b > 0 ? r : -r;
      g.large_arc = theta > std::numbers::pi;
    }
    edges.push_back(g);
  }
  return edges;
}

// A SPLINE's definition by control points, checked.
struct Spline {
  int deg = 0;
  std::vector<double> knots, weights;
  std::vector<Vec2> ctrl;
};
Spline read_spline(const Reader& rd, const Entity& e) {
  const int deg = static_cast<int>(group(rd, e, 71));
  std::vector<double> knots, weights;
  std::vector<Vec2> ctrl;
  for (const Pair& q : e.pairs) {
    if (q.code == 40) knots.push_back(rd.number(q, e.name()));
    if (q.code == 41) weights.push_back(rd.number(q, e.name()));
    if (q.code == 10) ctrl.emplace_back(rd.number(q, e.name()), 0.0);
    if (q.code == 20) {
      if (ctrl.empty()) rd.fail(q.line, e.name() + ": a y coordinate (20) before its x (10)");
      ctrl.back().y() = rd.number(q, e.name());
    }
  }
  if (deg < 1 || deg > 10) rd.fail(e.line, e.name() + ": degree (71) must be 1..10");
  if (ctrl.size() < static_cast<std::size_t>(deg + 1))
    rd.fail(e.line, e.name() + ": needs at least degree + 1 control points (fit-point splines are not read)");
  if (knots.size() != ctrl.size() + static_cast<std::size_t>(deg) + 1)
    rd.fail(e.line, e.name() + ": needs control points + degree + 1 knots, got " + std::to_string(knots.size()));
  for (std::size_t i = 1; i < knots.size(); ++i)
    if (knots[i] < knots[i - 1]) rd.fail(e.line, e.name() + ": knots must not decrease");
  if (weights.empty()) weights.assign(ctrl.size(), 1.0);
  if (weights.size() != ctrl.size()) rd.fail(e.line, e.name() + ": one weight (41) per control point");
  for (double w : weights)
    if (!(w > 0)) rd.fail(e.line, e.name() + ": weights must be > 0");
  return {deg, std::move(knots), std::move(weights), std::move(ctrl)};
}

// A SPLINE flattened into chords, each within spline_tolerance of the curve.
std::vector<Edge> spline_edges(const Reader& rd, const Entity& e, double spline_tolerance) {
  const Spline s = read_spline(rd, e);
  const int deg = s.deg;
  const std::vector<double>& knots = s.knots;
  const std::vector<double>& weights = s.weights;
  const std::vector<Vec2>& ctrl = s.ctrl;
  const double u0 = knots[static_cast<std::size_t>(deg)], u1 = knots[ctrl.size()];
  if (!(u1 > u0)) rd.fail(e.line, e.name() + ": empty parameter range");
  // Chords by recursive halving until the curve's midpoint lies within the tolerance of each chord.
  std::vector<Vec2> pts = {nurbs(deg, knots, ctrl, weights, u0)};
  const std::function<void(double, double, const Vec2&, const Vec2&, int)> refine =
      [&](double a, double b, const Vec2& pa, const Vec2& pb, int depth) {
        const double m = 0.5 * (a + b);
        const Vec2 pm = nurbs(deg, knots, ctrl, weights, m);
        const Vec2 ch = pb - pa;
        const double dev = ch.norm() > 0 ? std::abs(ch.x() * (pm - pa).y() - ch.y() * (pm - pa).x()) / ch.norm()
                                         : (pm - pa).norm();
        if (depth < 20 && (dev > spline_tolerance || depth < 3)) {
          refine(a, m, pa, pm, depth + 1);
          refine(m, b, pm, pb, depth + 1);
        } else {
          pts.push_back(pb);
        }
      };
  // Each knot span on its own, so that a span's interior is smooth.
  double a = u0;
  Vec2 pa = pts.front();
  for (std::size_t i = static_cast<std::size_t>(deg) + 1; i <= ctrl.size(); ++i) {
    const double b = knots[i];
    if (b <= a) continue;
    const Vec2 pb = nurbs(deg, knots, ctrl, weights, i == ctrl.size() ? b - 1e-12 * (u1 - u0) : b);
    refine(a, b, pa, pb, 0);
    a = b, pa = pb;
  }
  std::vector<Edge> edges;
  for (std::size_t i = 1; i < pts.size(); ++i) {
    if ((pts[i] - pts[i - 1]).norm() == 0) continue;
    Edge g;
    g.start = pts[i - 1];
    g.end = pts[i];
    edges.push_back(g);
  }
  return edges;
}

}  // namespace

DxfDrawing read_dxf(std::istream& in, const std::string& source, double spline_tolerance) {
  Reader rd(in, source);
  DxfDrawing d;
  const std::vector<Entity> entities = read_entities(rd, d);
  for (const Entity& e : entities) {
    const Style s = entity_style(rd, e);
    auto add = [&](Edge edge) { d.edges.push_back({edge, s.layer, s.colour, e.name()}); };
    if (e.type == "LINE") {
      add(line_edge(rd, e));
    } else if (e.type == "ARC") {
      add(arc_edge(rd, e));
    } else if (e.type == "LWPOLYLINE") {
      for (const Edge& g : lwpolyline_edges(rd, e)) add(g);
    } else if (e.type == "SPLINE") {
      for (const Edge& g : spline_edges(rd, e, spline_tolerance)) add(g);
    }
    // Other entities (TEXT, DIMENSION, POINT, ...) carry no section geometry: skipped.
  }
  if (d.edges.empty()) rd.fail(1, "no LINE, ARC, LWPOLYLINE or SPLINE entities in the ENTITIES section");
  return d;
}

Profile profile_from_dxf(const DxfDrawing& d, const DxfProfileOptions& o, const std::string& source) {
  auto fail = [&](const std::string& what, const std::string& problem) {
    throw ConfigError(source + ": " + what + ": " + problem);
  };
  std::vector<DxfEdge> sel;
  for (const DxfEdge& e : d.edges)
    if (o.layer.empty() || e.layer == o.layer) sel.push_back(e);
  if (sel.empty()) fail("layer '" + o.layer + "'", "no LINE, ARC, LWPOLYLINE or SPLINE on it");
  // Scale and tags.
  double span = 0;
  for (DxfEdge& e : sel) {
    Edge& g = e.edge;
    g.start *= o.scale, g.end *= o.scale, g.radius *= o.scale;
    if (g.centre) *g.centre *= o.scale;
    span = std::max({span, g.start.norm(), g.end.norm()});
    RoleSet tags = 0;
    if (auto it = o.tags_by_colour.find(e.colour); it != o.tags_by_colour.end()) tags = it->second;
    else if (auto jt = o.tags_by_layer.find(e.layer); jt != o.tags_by_layer.end()) tags = jt->second;
    else {
      std::stringstream names(e.layer);
      for (std::string n; std::getline(names, n, '+');) {
        const auto r = role_from_name(n);
        if (!r) {
          tags = 0;
          break;
        }
        tags |= bit(*r);
      }
    }
    if (!tags)
      fail(e.entity, "layer '" + e.layer + "' (colour " + std::to_string(e.colour) +
                         ") names no boundary roles: name the layer by its roles (\"wetted+contact\") or map it in "
                         "tags_by_layer / tags_by_colour");
    g.tags = tags;
  }
  // Chain: from the first edge, the one edge that starts or ends where the chain ends (reversed if it ends
  // there), to 1e-9 of the drawing's size.
  const double tol = 1e-9 * std::max(span, 1.0);
  Profile p;
  std::vector<char> used(sel.size(), 0);
  p.edges.push_back(sel[0].edge);
  used[0] = 1;
  for (std::size_t k = 1; k < sel.size(); ++k) {
    const Vec2 end = p.edges.back().end;
    std::optional<std::size_t> found;
    bool flip = false;
    for (std::size_t i = 0; i < sel.size(); ++i) {
      if (used[i]) continue;
      const bool s = (sel[i].edge.start - end).norm() <= tol, t = (sel[i].edge.end - end).norm() <= tol;
      if (!s && !t) continue;
      if (found) fail(sel[i].entity, "a third edge meets the chain's end at (" + num(end.x()) + ", " + num(end.y()) + ")");
      found = i;
      flip = !s;
    }
    if (!found) {
      if ((end - p.edges.front().start).norm() <= tol) {
        for (std::size_t i = 0; i < sel.size(); ++i)
          if (!used[i]) fail(sel[i].entity, "not part of the closed section (a second loop or a stray edge)");
      }
      fail("the section", "is not closed: nothing continues from (" + num(end.x()) + ", " + num(end.y()) + ") after " +
                              std::to_string(k) + " edges");
    }
    used[*found] = 1;
    Edge g = flip ? reversed(sel[*found].edge) : sel[*found].edge;
    g.start = end;  // exactly continuous
    p.edges.push_back(g);
  }
  if ((p.edges.back().end - p.edges.front().start).norm() > tol)
    fail("the section", "is not closed: it ends at (" + num(p.edges.back().end.x()) + ", " +
                            num(p.edges.back().end.y()) + "), not where it starts");
  p.edges.back().end = p.edges.front().start;
  return p;
}

std::string write_dxf(const Profile& p) {
  std::ostringstream o;
  o << "0\nSECTION\n2\nHEADER\n9\n$INSUNITS\n70\n4\n0\nENDSEC\n0\nSECTION\n2\nENTITIES\n";
  auto pt = [&](int code, const Vec2& v) { o << code << "\n" << format("%.17g", v.x()) << "\n" << code + 10 << "\n" << format("%.17g", v.y()) << "\n"; };
  for (const Edge& e : p.edges) {
    const std::string layer = role_names(e.tags);
    if (!e.is_arc()) {
      o << "0\nLINE\n8\n" << layer << "\n";
      pt(10, e.start);
      pt(11, e.end);
      continue;
    }
    // DXF arcs run counter-clockwise from 50 to 51: a clockwise edge is written from its end.
    const ArcGeometry a = arc_geometry(e);
    double from = a.start_angle, to = a.start_angle + a.sweep;
    if (a.sweep < 0) std::swap(from, to);
    o << "0\nARC\n8\n" << layer << "\n";
    pt(10, a.centre);
    o << "40\n" << format("%.17g", a.radius) << "\n50\n" << format("%.17g", from * 180 / std::numbers::pi) << "\n51\n"
      << format("%.17g", to * 180 / std::numbers::pi) << "\n";
  }
  o << "0\nENDSEC\n0\nEOF\n";
  return o.str();
}

}  // namespace diaphragm::mesh
