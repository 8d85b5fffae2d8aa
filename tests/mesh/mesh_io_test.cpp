// VTU and picture output.
#include "mesh/mesh_io.hpp"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include "helpers.hpp"
#include "mesh/corrugated_diaphragm.hpp"
#include "mesh/mesher.hpp"
#include "mesh/rolling_diaphragm.hpp"

namespace diaphragm::mesh {
namespace {

using namespace test;
namespace fs = std::filesystem;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

int count(const std::string& text, const std::string& what) {
  int n = 0;
  for (auto pos = text.find(what); pos != std::string::npos; pos = text.find(what, pos + 1)) ++n;
  return n;
}

// The numbers between <DataArray ... Name="name" ...> and </DataArray>.
std::vector<double> data_array(const std::string& vtu, const std::string& name) {
  const auto at = vtu.find("Name=\"" + name + "\"");
  if (at == std::string::npos) return {};
  const auto begin = vtu.find('>', at) + 1, end = vtu.find("</DataArray>", begin);
  std::istringstream in(vtu.substr(begin, end - begin));
  std::vector<double> v;
  for (double x; in >> x;) v.push_back(x);
  return v;
}

struct TempDir {
  fs::path path = fs::temp_directory_path() / ("diaphragm_mesh_io_" + std::to_string(::getpid()));
  TempDir() { fs::create_directories(path); }
  ~TempDir() { fs::remove_all(path); }
};

TEST(Vtu, CellsPointsAndTags) {
  const MeshResult r = generate_mesh(RollingDiaphragm{}.profile(), MeshOptions{});
  const Mesh& m = r.mesh;
  const std::string vtu = VtuWriter(m).to_string();
  const std::size_t nt = m.triangles.size(), ne = m.edges.size();
  EXPECT_NE(vtu.find("NumberOfPoints=\"" + std::to_string(m.nodes.size()) + "\""), std::string::npos);
  EXPECT_NE(vtu.find("NumberOfCells=\"" + std::to_string(nt + ne) + "\""), std::string::npos);
  const auto types = data_array(vtu, "types");
  ASSERT_EQ(types.size(), nt + ne);
  EXPECT_EQ(std::count(types.begin(), types.end(), 22.0), static_cast<long>(nt));
  EXPECT_EQ(std::count(types.begin(), types.end(), 21.0), static_cast<long>(ne));
  const auto conn = data_array(vtu, "connectivity");
  EXPECT_EQ(conn.size(), 6 * nt + 3 * ne);
  EXPECT_EQ(conn[0], m.triangles[0][0]);
  EXPECT_EQ(conn[6 * nt + 2], m.edges[0].nodes[2]);
  const auto tags = data_array(vtu, "tags");
  ASSERT_EQ(tags.size(), nt + ne);
  EXPECT_EQ(tags[nt], m.edges[0].tags);
  const auto wet = data_array(vtu, "tag_wetted");
  double n_wet = 0;
  for (double x : wet) n_wet += x;
  int expected = 0;
  for (const auto& e : m.edges) expected += m.edge_has(e, m.tag_index("wetted"));
  EXPECT_EQ(n_wet, expected);
  // Points read back exactly (shortest round-trip formatting).
  const auto pts = data_array(vtu, "Points");
  ASSERT_EQ(pts.size(), 3 * m.nodes.size());
  for (std::size_t i = 0; i < m.nodes.size(); ++i) {
    EXPECT_EQ(pts[3 * i], m.nodes[i].x());
    EXPECT_EQ(pts[3 * i + 1], m.nodes[i].y());
  }
  EXPECT_EQ(count(vtu, "<DataArray"), count(vtu, "</DataArray>"));
}

TEST(Vtu, FieldsAndDeformedPoints) {
  const MeshResult r = generate_mesh(normalized(ring(1, 2, 0, 1)), MeshOptions{});
  const Mesh& m = r.mesh;
  std::vector<Eigen::Vector2d> u(m.nodes.size(), Eigen::Vector2d(0.1, -0.2)), x = m.nodes;
  for (auto& p : x) p += Eigen::Vector2d(0.1, -0.2);
  VtuWriter w(m);
  w.set_points(x).add_point_vector("displacement", u).add_point_scalar("p", std::vector<double>(m.nodes.size(), 3.5));
  w.add_cell_scalar("von_mises", std::vector<double>(m.triangles.size(), 1.25));
  const std::string vtu = w.to_string();
  EXPECT_EQ(data_array(vtu, "displacement").size(), 3 * m.nodes.size());
  EXPECT_EQ(data_array(vtu, "p")[0], 3.5);
  const auto vm = data_array(vtu, "von_mises");
  ASSERT_EQ(vm.size(), m.triangles.size() + m.edges.size());
  EXPECT_EQ(vm.front(), 1.25);
  EXPECT_EQ(vm.back(), 0.0);
  EXPECT_EQ(data_array(vtu, "Points")[0], x[0].x());
  EXPECT_THROW(w.add_point_scalar("q", {1.0}), std::invalid_argument);
  EXPECT_THROW(w.add_point_scalar("p", std::vector<double>(m.nodes.size())), std::invalid_argument);
  EXPECT_THROW(w.add_cell_scalar("tags", std::vector<double>(m.triangles.size())), std::invalid_argument);
  EXPECT_THROW(w.set_points({}), std::invalid_argument);
  w.write_edges(false);
  EXPECT_EQ(data_array(w.to_string(), "types").size(), m.triangles.size());
}

TEST(Output, FilesForTheMeshCommand) {
  TempDir tmp;
  const RollingDiaphragm rd;
  const MeshResult r = generate_mesh(rd.profile(), MeshOptions{});
  const QualityReport q = assess_quality(r.mesh);
  PictureOptions opt;
  opt.title = "rolling diaphragm";
  const auto files = write_mesh_outputs(tmp.path / "out", "rd", r.mesh, q, rd.rigid_parts(), opt);
  ASSERT_EQ(files.size(), 4u);
  for (const auto& f : files) EXPECT_TRUE(fs::exists(f)) << f;
  EXPECT_EQ(slurp(files[0]), VtuWriter(r.mesh).to_string());
  const std::string svg = slurp(files[1]);
  EXPECT_NE(svg.find("<svg"), std::string::npos);
  const std::string png = slurp(files[2]);
  ASSERT_GT(png.size(), 8u);
  EXPECT_EQ(png.substr(1, 3), "PNG");
  EXPECT_EQ(slurp(files[3]), format_quality(q));
  // Nothing but the four files (no temporaries left behind).
  int n = 0;
  for (const auto& e : fs::directory_iterator(tmp.path / "out")) n += e.is_regular_file();
  EXPECT_EQ(n, 4);
  // Same input, same bytes.
  const auto again = write_mesh_outputs(tmp.path / "again", "rd", r.mesh, q, rd.rigid_parts(), opt);
  for (std::size_t i = 0; i < files.size(); ++i) EXPECT_EQ(slurp(files[i]), slurp(again[i])) << files[i];
  EXPECT_THROW(write_picture(tmp.path / "x.jpg", r.mesh, {}), std::invalid_argument);
  // Keep a copy of the corrugated picture for eyeballing when asked to.
  if (const char* keep = std::getenv("DIAPHRAGM_MESH_PICTURES")) {
    CorrugatedDiaphragm cd;
    const MeshResult c = generate_mesh(cd.profile(), MeshOptions{});
    write_mesh_outputs(keep, "cd", c.mesh, assess_quality(c.mesh), cd.rigid_parts(),
                       {1600, true, "corrugated diaphragm"});
    write_mesh_outputs(keep, "rd", r.mesh, q, rd.rigid_parts(), opt);
  }
}

}  // namespace
}  // namespace diaphragm::mesh

namespace diaphragm::mesh {
namespace {

// The compressed binary encoding round-trips through our reader: every array of the ascii file, the same
// numbers (fields and points in single precision: relative 1e-7, 6e-8 being float's half ulp; connectivity
// and types exactly), at a third of
// the size or less (a mesh with a noisy field; smooth fields compress better).
TEST(Vtu, CompressedBinaryRoundTripsThroughTheReader) {
  const MeshResult r = generate_mesh(RollingDiaphragm{}.profile(), MeshOptions{});
  const Mesh& m = r.mesh;
  std::vector<double> s(m.nodes.size()), c(m.element_count());
  for (std::size_t a = 0; a < s.size(); ++a) s[a] = std::sin(0.37 * a) * 3.14159 + m.nodes[a].x();
  for (std::size_t e = 0; e < c.size(); ++e) c[e] = 1.0 / (1.0 + e);
  TempDir t;
  VtuWriter w(m);
  w.add_point_scalar("field_MPa", s).add_cell_scalar("cell_MPa", c);
  w.write(t.path / "a.vtu");
  w.set_encoding(VtuWriter::Encoding::zlib).write(t.path / "z.vtu");
  const auto A = read_vtu_arrays(t.path / "a.vtu"), Z = read_vtu_arrays(t.path / "z.vtu");
  ASSERT_EQ(A.size(), Z.size());
  for (const auto& [name, va] : A) {
    ASSERT_TRUE(Z.count(name)) << name;
    const auto& vz = Z.at(name);
    ASSERT_EQ(va.size(), vz.size()) << name;
    const bool single = name == "field_MPa" || name == "cell_MPa" || name == "Points";
    for (std::size_t i = 0; i < va.size(); ++i)
      EXPECT_NEAR(vz[i], va[i], single ? 1e-7 * std::max(1.0, std::abs(va[i])) : 1e-12 * std::max(1.0, std::abs(va[i])))
          << name << "[" << i << "]";
  }
  EXPECT_LT(fs::file_size(t.path / "z.vtu") * 3, fs::file_size(t.path / "a.vtu"));  // (the main job's: 4.7x)
  const std::string z = slurp(t.path / "z.vtu");
  EXPECT_NE(z.find("compressor=\"vtkZLibDataCompressor\""), std::string::npos);
  EXPECT_NE(z.find("<AppendedData encoding=\"raw\">"), std::string::npos);
  // A file cut short says so.
  std::ofstream(t.path / "cut.vtu", std::ios::binary) << z.substr(0, z.size() / 2);
  EXPECT_THROW(read_vtu_arrays(t.path / "cut.vtu"), std::runtime_error);
}

}  // namespace
}  // namespace diaphragm::mesh
