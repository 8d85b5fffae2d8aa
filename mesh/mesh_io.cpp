#include "mesh/mesh_io.hpp"

// GCC 12 warns falsely about std::string concatenation (GCC bug 105329).
#pragma GCC diagnostic ignored "-Wrestrict"

#include <cairo-svg.h>
#include <cairo.h>

#include <zlib.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "common/atomic_file.hpp"

namespace diaphragm::mesh {

namespace {

constexpr int kQuadraticTriangle = 22;  // VTK_QUADRATIC_TRIANGLE
constexpr int kQuadraticEdge = 21;      // VTK_QUADRATIC_EDGE
constexpr int kBiquadraticQuad = 28;    // VTK_BIQUADRATIC_QUAD: corners, mid-sides, centre (Mesh::quads' order)

// Shortest text that reads back to the same double (deterministic, lossless).
void put(std::string& out, double x) {
  char buf[32];
  auto r = std::to_chars(buf, buf + sizeof buf, x);
  out.append(buf, r.ptr);
}
void put(std::string& out, long long x) {
  char buf[24];
  auto r = std::to_chars(buf, buf + sizeof buf, x);
  out.append(buf, r.ptr);
}

std::string xml_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '<':
        o += "&lt;";
        break;
      case '>':
        o += "&gt;";
        break;
      case '&':
        o += "&amp;";
        break;
      case '"':
        o += "&quot;";
        break;
      default:
        o += c;
    }
  }
  return o;
}

}  // namespace

// --- VTU ------------------------------------------------------------------------------------------------------

VtuWriter::VtuWriter(const Mesh& mesh) : mesh_(mesh) {}

VtuWriter& VtuWriter::set_points(std::vector<Eigen::Vector2d> points) {
  if (points.size() != mesh_.nodes.size())
    throw std::invalid_argument("VtuWriter::set_points: " + std::to_string(points.size()) + " points for " +
                                std::to_string(mesh_.nodes.size()) + " nodes");
  points_ = std::move(points);
  return *this;
}

VtuWriter& VtuWriter::write_edges(bool on) {
  edges_ = on;
  return *this;
}

void VtuWriter::check_name(const std::string& name, const std::vector<Array>& arrays) const {
  if (name.empty()) throw std::invalid_argument("VtuWriter: empty array name");
  for (const Array& a : arrays)
    if (a.name == name) throw std::invalid_argument("VtuWriter: duplicate array name '" + name + "'");
}

VtuWriter& VtuWriter::add_point_array(std::string name, int components, std::vector<double> values) {
  check_name(name, point_arrays_);
  if (components < 1 || values.size() != mesh_.nodes.size() * static_cast<std::size_t>(components))
    throw std::invalid_argument("VtuWriter: point array '" + name + "' has " + std::to_string(values.size()) +
                                " values, expected " + std::to_string(components) + " per node for " +
                                std::to_string(mesh_.nodes.size()) + " nodes");
  point_arrays_.push_back({std::move(name), components, std::move(values)});
  return *this;
}

VtuWriter& VtuWriter::add_point_scalar(std::string name, std::vector<double> values) {
  return add_point_array(std::move(name), 1, std::move(values));
}

VtuWriter& VtuWriter::add_point_vector(std::string name, const std::vector<Eigen::Vector2d>& values) {
  std::vector<double> v;
  v.reserve(3 * values.size());
  for (const auto& x : values) v.insert(v.end(), {x.x(), x.y(), 0.0});
  return add_point_array(std::move(name), 3, std::move(v));
}

VtuWriter& VtuWriter::add_cell_array(std::string name, int components, std::vector<double> values) {
  check_name(name, cell_arrays_);
  if (name == "cell_kind" || name == "tags" || name.rfind("tag_", 0) == 0)
    throw std::invalid_argument("VtuWriter: cell array name '" + name + "' is reserved");
  if (components < 1 || values.size() != mesh_.element_count() * static_cast<std::size_t>(components))
    throw std::invalid_argument("VtuWriter: cell array '" + name + "' has " + std::to_string(values.size()) +
                                " values, expected " + std::to_string(components) + " per element for " +
                                std::to_string(mesh_.element_count()) + " elements");
  cell_arrays_.push_back({std::move(name), components, std::move(values)});
  return *this;
}

VtuWriter& VtuWriter::add_cell_scalar(std::string name, std::vector<double> values) {
  return add_cell_array(std::move(name), 1, std::move(values));
}

// The VTU document (long: the XML of one file in its schema's order, every array compressed and appended).
std::string VtuWriter::to_string() const {
  if (encoding_ == Encoding::zlib) return to_zlib_string();
  const Mesh& m = mesh_;
  const auto& pts = points_.empty() ? m.nodes : points_;
  // Cells: triangles, quadrilaterals, then the boundary edges; nt counts the domain elements of both kinds.
  const std::size_t n3 = m.triangles.size(), nt = m.element_count(), ne = edges_ ? m.edges.size() : 0, ncell = nt + ne;
  std::string o;
  o.reserve(64 * (pts.size() + ncell));
  o += "<?xml version=\"1.0\"?>\n<!-- diaphragm mesh: ";
  o += m.quads.empty()       ? "6-node triangles"
       : m.triangles.empty() ? "9-node quadrilaterals"
                             : "6-node triangles and 9-node quadrilaterals";
  o += " (r, z, 0) in mm; tags = bit set over";
  for (std::size_t i = 0; i < m.tag_names.size(); ++i) o += " " + std::to_string(i) + ":" + xml_escape(m.tag_names[i]);
  o += " -->\n";
  o += "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n";
  o += "<UnstructuredGrid>\n<Piece NumberOfPoints=\"" + std::to_string(pts.size()) + "\" NumberOfCells=\"" +
       std::to_string(ncell) + "\">\n";

  auto array_open = [&](const char* type, const std::string& name, int comps) {
    o += "<DataArray type=\"";
    o += type;
    o += "\" Name=\"" + xml_escape(name) + "\"";
    if (comps > 1) o += " NumberOfComponents=\"" + std::to_string(comps) + "\"";
    o += " format=\"ascii\">\n";
  };
  auto ints = [&](const char* type, const std::string& name, const auto& get, std::size_t n) {
    array_open(type, name, 1);
    for (std::size_t i = 0; i < n; ++i) {
      put(o, static_cast<long long>(get(i)));
      o += (i + 1) % 16 == 0 || i + 1 == n ? '\n' : ' ';
    }
    o += "</DataArray>\n";
  };
  auto doubles = [&](const std::string& name, int comps, const auto& get, std::size_t n) {
    array_open("Float64", name, comps);
    for (std::size_t i = 0; i < n; ++i) {
      for (int c = 0; c < comps; ++c) {
        if (c) o += ' ';
        put(o, get(i, c));
      }
      o += '\n';
    }
    o += "</DataArray>\n";
  };

  if (!point_arrays_.empty()) {
    o += "<PointData>\n";
    for (const Array& a : point_arrays_)
      doubles(
          a.name, a.components, [&](std::size_t i, int c) { return a.values[i * a.components + c]; }, pts.size());
    o += "</PointData>\n";
  }
  o += "<CellData>\n";
  ints(
      "Int32", "cell_kind", [&](std::size_t i) { return i < n3   ? 0
                                                        : i < nt ? 2
                                                                 : 1; }, ncell);
  ints(
      "Int32", "tags", [&](std::size_t i) { return i < nt ? 0LL : static_cast<long long>(m.edges[i - nt].tags); },
      ncell);
  for (std::size_t k = 0; k < m.tag_names.size(); ++k)
    ints(
        "Int32", "tag_" + m.tag_names[k],
        [&](std::size_t i) { return i < nt ? 0 : static_cast<int>((m.edges[i - nt].tags >> k) & 1u); }, ncell);
  for (const Array& a : cell_arrays_)
    doubles(
        a.name, a.components, [&](std::size_t i, int c) { return i < nt ? a.values[i * a.components + c] : 0.0; },
        ncell);
  o += "</CellData>\n";

  o += "<Points>\n";
  doubles(
      "Points", 3, [&](std::size_t i, int c) { return c < 2 ? pts[i][c] : 0.0; }, pts.size());
  o += "</Points>\n<Cells>\n";
  array_open("Int64", "connectivity", 1);
  for (const auto& t : m.triangles) {
    for (int k = 0; k < 6; ++k) {
      if (k) o += ' ';
      put(o, static_cast<long long>(t[k]));
    }
    o += '\n';
  }
  for (const auto& q : m.quads) {
    for (int k = 0; k < 9; ++k) {
      if (k) o += ' ';
      put(o, static_cast<long long>(q[k]));
    }
    o += '\n';
  }
  for (std::size_t i = 0; i < ne; ++i) {
    const auto& e = m.edges[i].nodes;  // a, b, mid: VTK's order for a quadratic edge
    put(o, static_cast<long long>(e[0]));
    o += ' ';
    put(o, static_cast<long long>(e[1]));
    o += ' ';
    put(o, static_cast<long long>(e[2]));
    o += '\n';
  }
  o += "</DataArray>\n";
  ints(
      "Int64", "offsets",
      [&](std::size_t i) {
        return i < n3 ? 6 * (i + 1) : i < nt ? 6 * n3 + 9 * (i - n3 + 1) : 6 * n3 + 9 * (nt - n3) + 3 * (i - nt + 1);
      },
      ncell);
  ints(
      "UInt8", "types",
      [&](std::size_t i) { return i < n3   ? kQuadraticTriangle
                                  : i < nt ? kBiquadraticQuad
                                           : kQuadraticEdge; }, ncell);
  o += "</Cells>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n";
  return o;
}


namespace {

// One array of the appended section: its bytes as VTK's zlib compressor writes them (header of UInt64: block
// count, block size, last block's size, each block's compressed size; then the blocks).
void append_compressed(std::string& data, const void* bytes, std::size_t n) {
  constexpr std::size_t kBlock = 32768;
  const std::size_t blocks = n == 0 ? 0 : (n + kBlock - 1) / kBlock;
  std::vector<std::uint64_t> header{blocks, kBlock, blocks == 0 ? 0 : n - (blocks - 1) * kBlock};
  std::string body;
  const auto* in = static_cast<const Bytef*>(bytes);
  for (std::size_t b = 0; b < blocks; ++b) {
    const std::size_t len = std::min(kBlock, n - b * kBlock);
    uLongf out_len = compressBound(static_cast<uLong>(len));
    std::string buf(out_len, '\0');
    if (compress2(reinterpret_cast<Bytef*>(buf.data()), &out_len, in + b * kBlock, static_cast<uLong>(len), 6) != Z_OK)
      throw std::runtime_error("VtuWriter: zlib compression failed");
    buf.resize(out_len);
    header.push_back(out_len);
    body += buf;
  }
  data.append(reinterpret_cast<const char*>(header.data()), header.size() * sizeof(std::uint64_t));
  data += body;
}

}  // namespace

std::string VtuWriter::to_zlib_string() const {
  const Mesh& m = mesh_;
  const auto& pts = points_.empty() ? m.nodes : points_;
  const std::size_t n3 = m.triangles.size(), nt = m.element_count(), ne = edges_ ? m.edges.size() : 0, ncell = nt + ne;
  std::string head, data;
  head += "<?xml version=\"1.0\"?>\n<!-- diaphragm mesh: ";
  head += m.quads.empty() ? "6-node triangles" : m.triangles.empty() ? "9-node quadrilaterals"
                                                                     : "6-node triangles and 9-node quadrilaterals";
  head += " (r, z, 0) in mm; tags = bit set over";
  for (std::size_t i = 0; i < m.tag_names.size(); ++i) head += " " + std::to_string(i) + ":" + xml_escape(m.tag_names[i]);
  head += " -->\n";
  head += "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\" "
          "compressor=\"vtkZLibDataCompressor\">\n";
  head += "<UnstructuredGrid>\n<Piece NumberOfPoints=\"" + std::to_string(pts.size()) + "\" NumberOfCells=\"" +
          std::to_string(ncell) + "\">\n";
  auto array = [&](const char* type, const std::string& name, int comps, const void* bytes, std::size_t n) {
    head += "<DataArray type=\"";
    head += type;
    head += "\" Name=\"" + xml_escape(name) + "\"";
    if (comps > 1) head += " NumberOfComponents=\"" + std::to_string(comps) + "\"";
    head += " format=\"appended\" offset=\"" + std::to_string(data.size()) + "\"/>\n";
    append_compressed(data, bytes, n);
  };
  // Fields and points in single precision (7 digits, 1e-6 mm on these sections: what a picture or a probe
  // needs; the CSVs carry the results), connectivity in 32 bits: a field file is a fifth smaller.
  auto floats = [&](const std::string& name, int comps, const std::vector<double>& v) {
    std::vector<float> f(v.begin(), v.end());
    array("Float32", name, comps, f.data(), f.size() * sizeof(float));
  };
  auto int32s = [&](const std::string& name, const std::vector<std::int32_t>& v) {
    array("Int32", name, 1, v.data(), v.size() * sizeof(std::int32_t));
  };
  if (!point_arrays_.empty()) {
    head += "<PointData>\n";
    for (const Array& a : point_arrays_) floats(a.name, a.components, a.values);
    head += "</PointData>\n";
  }
  head += "<CellData>\n";
  std::vector<std::int32_t> kind(ncell), tags(ncell);
  for (std::size_t i = 0; i < ncell; ++i) {
    kind[i] = i < n3 ? 0 : i < nt ? 2 : 1;
    tags[i] = i < nt ? 0 : static_cast<std::int32_t>(m.edges[i - nt].tags);
  }
  int32s("cell_kind", kind);
  int32s("tags", tags);
  for (std::size_t k = 0; k < m.tag_names.size(); ++k) {
    std::vector<std::int32_t> v(ncell);
    for (std::size_t i = nt; i < ncell; ++i) v[i] = static_cast<std::int32_t>((m.edges[i - nt].tags >> k) & 1u);
    int32s("tag_" + m.tag_names[k], v);
  }
  for (const Array& a : cell_arrays_) {
    std::vector<double> v(ncell * a.components, 0.0);
    std::copy(a.values.begin(), a.values.end(), v.begin());
    floats(a.name, a.components, v);
  }
  head += "</CellData>\n<Points>\n";
  std::vector<double> xyz(3 * pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) xyz[3 * i] = pts[i].x(), xyz[3 * i + 1] = pts[i].y(), xyz[3 * i + 2] = 0;
  floats("Points", 3, xyz);
  head += "</Points>\n<Cells>\n";
  std::vector<std::int32_t> conn, offsets;
  std::vector<std::uint8_t> types;
  for (const auto& t : m.triangles) {
    conn.insert(conn.end(), t.begin(), t.begin() + 6);
    offsets.push_back(static_cast<std::int32_t>(conn.size()));
    types.push_back(kQuadraticTriangle);
  }
  for (const auto& q : m.quads) {
    conn.insert(conn.end(), q.begin(), q.begin() + 9);
    offsets.push_back(static_cast<std::int32_t>(conn.size()));
    types.push_back(kBiquadraticQuad);
  }
  for (std::size_t i = 0; i < ne; ++i) {
    const auto& e = m.edges[i].nodes;
    conn.insert(conn.end(), {e[0], e[1], e[2]});
    offsets.push_back(static_cast<std::int32_t>(conn.size()));
    types.push_back(kQuadraticEdge);
  }
  array("Int32", "connectivity", 1, conn.data(), conn.size() * sizeof(std::int32_t));
  array("Int32", "offsets", 1, offsets.data(), offsets.size() * sizeof(std::int32_t));
  array("UInt8", "types", 1, types.data(), types.size());
  head += "</Cells>\n</Piece>\n</UnstructuredGrid>\n<AppendedData encoding=\"raw\">\n_";
  head += data;
  head += "\n</AppendedData>\n</VTKFile>\n";
  return head;
}

namespace {

std::string attribute(const std::string& tag, const std::string& name) {
  const std::string key = " " + name + "=\"";
  const auto a = tag.find(key);
  if (a == std::string::npos) return {};
  const auto b = tag.find('"', a + key.size());
  return tag.substr(a + key.size(), b - a - key.size());
}

template <class T>
void convert(const std::string& bytes, std::vector<double>& out) {
  const std::size_t n = bytes.size() / sizeof(T);
  for (std::size_t i = 0; i < n; ++i) {
    T v;
    std::memcpy(&v, bytes.data() + i * sizeof(T), sizeof(T));
    out.push_back(static_cast<double>(v));
  }
}

}  // namespace

std::map<std::string, std::vector<double>> read_vtu_arrays(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path.string() + ": cannot be read");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string s = ss.str();
  auto fail = [&](const std::string& why) { throw std::runtime_error(path.string() + ": " + why); };
  const auto app = s.find("<AppendedData");
  const std::size_t data0 = app == std::string::npos ? std::string::npos : s.find('_', app) + 1;
  std::map<std::string, std::vector<double>> out;
  for (std::size_t at = s.find("<DataArray"); at != std::string::npos && at < app; at = s.find("<DataArray", at + 1)) {
    const std::size_t close = s.find('>', at);
    const std::string tag = s.substr(at, close - at + 1);
    const std::string name = attribute(tag, "Name"), type = attribute(tag, "type"), format = attribute(tag, "format");
    std::vector<double>& v = out[name];
    if (format == "ascii") {
      std::istringstream nums(s.substr(close + 1, s.find("</DataArray>", close) - close - 1));
      double x;
      while (nums >> x) v.push_back(x);
      continue;
    }
    if (format != "appended" || data0 == std::string::npos) fail("array '" + name + "' is neither ascii nor appended");
    std::size_t p = data0 + std::stoull(attribute(tag, "offset"));
    auto u64 = [&](std::size_t at64) {
      std::uint64_t x;
      if (at64 + 8 > s.size()) fail("array '" + name + "' runs past the end of the file");
      std::memcpy(&x, s.data() + at64, 8);
      return x;
    };
    const std::uint64_t blocks = u64(p), block = u64(p + 8), last = u64(p + 16);
    std::size_t q = p + 24 + 8 * blocks;
    std::string raw;
    for (std::uint64_t b = 0; b < blocks; ++b) {
      const std::uint64_t clen = u64(p + 24 + 8 * b);
      uLongf len = static_cast<uLongf>(b + 1 == blocks ? last : block);
      std::string buf(len, '\0');
      if (q + clen > s.size() ||
          uncompress(reinterpret_cast<Bytef*>(buf.data()), &len, reinterpret_cast<const Bytef*>(s.data() + q), clen) != Z_OK)
        fail("array '" + name + "': a block does not decompress");
      raw.append(buf.data(), len);
      q += clen;
    }
    if (type == "Float64") convert<double>(raw, v);
    else if (type == "Float32") convert<float>(raw, v);
    else if (type == "Int32") convert<std::int32_t>(raw, v);
    else if (type == "Int64") convert<std::int64_t>(raw, v);
    else if (type == "UInt8") convert<std::uint8_t>(raw, v);
    else fail("array '" + name + "' has type " + type);
  }
  return out;
}

void VtuWriter::write(const std::filesystem::path& path) const { write_text_atomically(path, to_string()); }

// --- picture --------------------------------------------------------------------------------------------------

namespace {

struct Rgb {
  double r, g, b;
};

Rgb tag_colour(const std::string& name, std::size_t index) {
  if (name == "axis") return {0.45, 0.45, 0.45};
  if (name == "clamp") return {0.12, 0.31, 0.85};
  if (name == "shaft") return {0.84, 0.15, 0.16};
  if (name == "wetted") return {0.09, 0.66, 0.78};
  if (name == "contact") return {1.0, 0.5, 0.05};
  if (name == "free") return {0.17, 0.63, 0.17};
  static const Rgb extra[] = {{0.58, 0.40, 0.74}, {0.55, 0.34, 0.29}, {0.89, 0.47, 0.76}, {0.74, 0.74, 0.13}};
  return extra[index % 4];
}

struct View {
  double scale, r0, z1, left, top;
  double X(double r) const { return left + (r - r0) * scale; }
  double Y(double z) const { return top + (z1 - z) * scale; }
};

// A quadratic curve through a, m (at t = 1/2), b as one cubic Bezier.
void curve_to(cairo_t* cr, const View& v, const Eigen::Vector2d& a, const Eigen::Vector2d& m,
              const Eigen::Vector2d& b) {
  const Eigen::Vector2d q = 2 * m - 0.5 * (a + b);  // quadratic control point
  const Eigen::Vector2d c1 = a + 2.0 / 3 * (q - a), c2 = b + 2.0 / 3 * (q - b);
  cairo_curve_to(cr, v.X(c1.x()), v.Y(c1.y()), v.X(c2.x()), v.Y(c2.y()), v.X(b.x()), v.Y(b.y()));
}

void trace_edge(cairo_t* cr, const View& v, const Edge& e) {
  const std::vector<Vec2> pts = polygonize(e, 0.25 / v.scale);
  cairo_move_to(cr, v.X(pts[0].x()), v.Y(pts[0].y()));
  for (std::size_t i = 1; i < pts.size(); ++i) cairo_line_to(cr, v.X(pts[i].x()), v.Y(pts[i].y()));
}

// Every "surfaceN" (N digits) becomes "surface1".
std::string renumber_surfaces(const std::string& svg) {
  std::string out;
  out.reserve(svg.size());
  std::size_t i = 0;
  for (std::size_t at; (at = svg.find("surface", i)) != std::string::npos;) {
    std::size_t end = at + 7;
    while (end < svg.size() && std::isdigit(static_cast<unsigned char>(svg[end]))) ++end;
    out.append(svg, i, at + 7 - i);
    if (end > at + 7) out += '1';
    i = end;
  }
  out.append(svg, i, std::string::npos);
  return out;
}

double nice_length(double span) {
  const double raw = span / 6;
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  for (double f : {5.0, 2.0, 1.0})
    if (f * p <= raw) return f * p;
  return p;
}

// The section drawn into a cairo context (long: one picture's layers in painting order: cells coloured by
// the field, edges, rigid parts, the colour bar).
void draw(cairo_t* cr, const Mesh& m, const std::vector<RigidPart>& rigid, const PictureOptions& opt, const View& v,
          double width, double height, double legend_top) {
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);

  // Elements.
  for (const auto& t : m.triangles) {
    const auto& x = m.nodes;
    cairo_move_to(cr, v.X(x[t[0]].x()), v.Y(x[t[0]].y()));
    curve_to(cr, v, x[t[0]], x[t[3]], x[t[1]]);
    curve_to(cr, v, x[t[1]], x[t[4]], x[t[2]]);
    curve_to(cr, v, x[t[2]], x[t[5]], x[t[0]]);
    cairo_close_path(cr);
  }
  for (const auto& q : m.quads) {
    const auto& x = m.nodes;
    cairo_move_to(cr, v.X(x[q[0]].x()), v.Y(x[q[0]].y()));
    for (int k = 0; k < 4; ++k) curve_to(cr, v, x[q[k]], x[q[4 + k]], x[q[(k + 1) % 4]]);
    cairo_close_path(cr);
  }
  cairo_set_source_rgb(cr, 0.90, 0.93, 0.96);
  if (opt.draw_elements) {
    cairo_fill_preserve(cr);
    cairo_set_source_rgb(cr, 0.55, 0.58, 0.62);
    cairo_set_line_width(cr, 0.3);
    cairo_stroke(cr);
  } else {
    cairo_fill(cr);
  }

  // Rigid parts.
  const double dash[] = {6.0, 4.0};
  cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
  cairo_set_line_width(cr, 1.2);
  cairo_set_dash(cr, dash, 2, 0);
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, 12);
  for (const RigidPart& p : rigid) {
    for (const Edge& e : p.surface) trace_edge(cr, v, e);
    cairo_stroke(cr);
    // Label just outside the body at the middle edge.
    const Edge& e = p.surface[p.surface.size() / 2];
    const Vec2 q = point_at(e, 0.5), n = Vec2(-tangent_at(e, 0.5).y(), tangent_at(e, 0.5).x());
    cairo_move_to(cr, v.X(q.x()) - 14 * n.x() - 16, v.Y(q.y()) + 14 * n.y());
    cairo_show_text(cr, p.name.c_str());
    cairo_new_path(cr);
  }
  cairo_set_dash(cr, nullptr, 0, 0);

  // Boundary edges by tag: the first tag solid, a second one dashed on top.
  std::vector<double> tag_len(m.tag_names.size(), 0.0);
  for (const BoundaryEdge& e : m.edges) {
    std::vector<int> tags;
    for (std::size_t k = 0; k < m.tag_names.size(); ++k)
      if ((e.tags >> k) & 1u) {
        tags.push_back(static_cast<int>(k));
        tag_len[k] += (m.nodes[e.nodes[0]] - m.nodes[e.nodes[1]]).norm();
      }
    for (std::size_t j = 0; j < tags.size() && j < 2; ++j) {
      const Rgb c = tag_colour(m.tag_names[tags[j]], tags[j]);
      cairo_set_source_rgb(cr, c.r, c.g, c.b);
      cairo_set_line_width(cr, 2.6);
      const double d2[] = {4.0, 4.0};
      cairo_set_dash(cr, j ? d2 : nullptr, j ? 2 : 0, 0);
      const auto& x = m.nodes;
      cairo_move_to(cr, v.X(x[e.nodes[0]].x()), v.Y(x[e.nodes[0]].y()));
      curve_to(cr, v, x[e.nodes[0]], x[e.nodes[2]], x[e.nodes[1]]);
      cairo_stroke(cr);
    }
  }
  cairo_set_dash(cr, nullptr, 0, 0);

  // Title, legend, scale bar.
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_font_size(cr, 16);
  if (!opt.title.empty()) {
    cairo_move_to(cr, 20, 24);
    cairo_show_text(cr, opt.title.c_str());
  }
  cairo_set_font_size(cr, 13);
  double x = 20;
  const double y = legend_top + 18;
  for (std::size_t k = 0; k < m.tag_names.size(); ++k) {
    if (tag_len[k] == 0) continue;
    const Rgb c = tag_colour(m.tag_names[k], k);
    cairo_set_source_rgb(cr, c.r, c.g, c.b);
    cairo_set_line_width(cr, 4);
    cairo_move_to(cr, x, y - 4);
    cairo_line_to(cr, x + 24, y - 4);
    cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_move_to(cr, x + 30, y);
    cairo_show_text(cr, m.tag_names[k].c_str());
    cairo_text_extents_t ext;
    cairo_text_extents(cr, m.tag_names[k].c_str(), &ext);
    x += 30 + ext.x_advance + 22;
  }
  if (!rigid.empty()) {
    cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
    cairo_set_line_width(cr, 1.2);
    cairo_set_dash(cr, dash, 2, 0);
    cairo_move_to(cr, x, y - 4);
    cairo_line_to(cr, x + 24, y - 4);
    cairo_stroke(cr);
    cairo_set_dash(cr, nullptr, 0, 0);
    cairo_move_to(cr, x + 30, y);
    cairo_show_text(cr, "rigid part");
  }
  const double span = (width - 40) / v.scale, bar = nice_length(span);
  const double bx = width - 20 - bar * v.scale, by = legend_top + 14;
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_line_width(cr, 2);
  cairo_move_to(cr, bx, by);
  cairo_line_to(cr, bx + bar * v.scale, by);
  cairo_stroke(cr);
  std::ostringstream lbl;
  lbl << bar << " mm";
  cairo_move_to(cr, bx, by - 6);
  cairo_show_text(cr, lbl.str().c_str());
  (void)height;
}

}  // namespace

void write_picture(const std::filesystem::path& path, const Mesh& m, const std::vector<RigidPart>& rigid,
                   const PictureOptions& opt) {
  const std::string ext = path.extension().string();
  if (ext != ".svg" && ext != ".png")
    throw std::invalid_argument("write_picture: " + path.string() + ": the extension must be .svg or .png");
  if (opt.width < 100) throw std::invalid_argument("write_picture: width must be >= 100");
  Eigen::Vector2d lo(std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()), hi = -lo;
  for (const auto& x : m.nodes) {
    lo = lo.cwiseMin(x);
    hi = hi.cwiseMax(x);
  }
  for (const RigidPart& p : rigid)
    for (const Edge& e : p.surface)
      for (const Vec2& x : polygonize(e, 1e-3)) {
        lo = lo.cwiseMin(x);
        hi = hi.cwiseMax(x);
      }
  if (!(hi.x() > lo.x()) || !(hi.y() >= lo.y())) throw std::invalid_argument("write_picture: empty mesh");
  const double margin = 30, title_h = opt.title.empty() ? 0 : 30, legend_h = 40;
  const double W = opt.width;
  double scale = (W - 2 * margin) / (hi.x() - lo.x());
  scale = std::min(scale, 2.0 * W / std::max(hi.y() - lo.y(), 1e-12));  // at most twice as tall as wide
  const double draw_h = (hi.y() - lo.y()) * scale;
  const double H = std::ceil(title_h + margin + draw_h + margin + legend_h);
  const View v{scale, lo.x(), hi.y(), margin + 0.5 * ((W - 2 * margin) - (hi.x() - lo.x()) * scale), title_h + margin};
  const double legend_top = title_h + margin + draw_h + margin * 0.5;

  // Render into memory, then write atomically.
  std::string bytes;
  const cairo_write_func_t sink = [](void* closure, const unsigned char* data, unsigned int length) {
    static_cast<std::string*>(closure)->append(reinterpret_cast<const char*>(data), length);
    return CAIRO_STATUS_SUCCESS;
  };
  cairo_surface_t* surface =
      ext == ".svg" ? cairo_svg_surface_create_for_stream(sink, &bytes, W, H)
                    : cairo_image_surface_create(CAIRO_FORMAT_RGB24, static_cast<int>(W), static_cast<int>(H));
  cairo_t* cr = cairo_create(surface);
  draw(cr, m, rigid, opt, v, W, H, legend_top);
  cairo_status_t st = cairo_status(cr);
  cairo_destroy(cr);
  if (ext == ".png" && st == CAIRO_STATUS_SUCCESS) st = cairo_surface_write_to_png_stream(surface, sink, &bytes);
  cairo_surface_finish(surface);
  if (st == CAIRO_STATUS_SUCCESS) st = cairo_surface_status(surface);
  cairo_surface_destroy(surface);
  if (st != CAIRO_STATUS_SUCCESS)
    throw std::runtime_error(path.string() + ": cannot draw picture (" + cairo_status_to_string(st) + ")");
  // cairo numbers SVG surfaces with a process-wide counter ("surface17"): make the file independent of how many
  // pictures were drawn before it.
  if (ext == ".svg") bytes = renumber_surfaces(bytes);
  write_text_atomically(path, bytes);
}

std::vector<std::filesystem::path> write_mesh_outputs(const std::filesystem::path& dir, std::string_view stem,
                                                      const Mesh& mesh, const QualityReport& quality,
                                                      const std::vector<RigidPart>& rigid,
                                                      const PictureOptions& options) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error(dir.string() + ": cannot create directory (" + ec.message() + ")");
  const std::string s(stem);
  const std::vector<std::filesystem::path> paths{dir / (s + ".vtu"), dir / (s + ".svg"), dir / (s + ".png"),
                                                 dir / (s + "_quality.txt")};
  VtuWriter(mesh).write(paths[0]);
  write_picture(paths[1], mesh, rigid, options);
  write_picture(paths[2], mesh, rigid, options);
  write_text_atomically(paths[3], format_quality(quality));
  return paths;
}

}  // namespace diaphragm::mesh
