#include "fem/field_output.hpp"

#include "common/atomic_file.hpp"
#include "mesh/mesh_io.hpp"

#include <cstdio>
#include <sstream>
#include <ostream>
#include <vector>

namespace diaphragm::fem {

namespace {

void data_array(std::ostream& o, const char* type, const std::string& name, int components,
                const std::vector<double>& v) {
  o << "        <DataArray type=\"" << type << "\" Name=\"" << name << "\" NumberOfComponents=\"" << components
    << "\" format=\"ascii\">\n";
  char b[32];
  for (std::size_t i = 0; i < v.size(); ++i) {
    std::snprintf(b, sizeof b, "%.9g", v[i]);
    o << (i % 6 == 0 ? "          " : " ") << b << ((i % 6 == 5 || i + 1 == v.size()) ? "\n" : "");
  }
  o << "        </DataArray>\n";
}

}  // namespace

void write_solution_vtu(const std::filesystem::path& path, const AxisymmetricSolid& solid, const Vector& x) {
  write_text_atomically(path, solution_vtu(solid, x));
}

std::string solution_vtu(const AxisymmetricSolid& solid, const Vector& x) {
  return solution_vtu(solid, x, solid.nodal_stresses(x));
}

std::string solution_vtu(const AxisymmetricSolid& solid, const Vector& x, const std::vector<PointStress>& ns) {
  const auto& m = solid.mesh();
  const bool linear = solid.model().element == ElementType::DisplacementP1;
  std::vector<Eigen::Vector2d> disp(m.nodes.size());
  for (std::size_t a = 0; a < m.nodes.size(); ++a) disp[a] = solid.displacement(x, static_cast<int>(a));
  if (linear) {  // the linear element leaves mid-side nodes out: place them between their corners for warping
    for (const auto& t : m.triangles)
      for (int k = 0; k < 3; ++k) disp[t[3 + k]] = 0.5 * (disp[t[k]] + disp[t[(k + 1) % 3]]);
    for (const auto& q : m.quads) {
      for (int k = 0; k < 4; ++k) disp[q[4 + k]] = 0.5 * (disp[q[k]] + disp[q[(k + 1) % 4]]);
      disp[q[8]] = 0.25 * (disp[q[0]] + disp[q[1]] + disp[q[2]] + disp[q[3]]);
    }
  }
  auto field = [&](auto get) {
    std::vector<double> v(ns.size());
    for (std::size_t a = 0; a < ns.size(); ++a) v[a] = get(ns[a]);
    return v;
  };
  mesh::VtuWriter w(m);
  w.set_encoding(mesh::VtuWriter::Encoding::zlib);  // a fifth of ascii's size, and ParaView reads it fastest
  w.add_point_vector("displacement_mm", disp);
  w.add_point_scalar("pressure_MPa", field([](const PointStress& p) { return p.pressure; }));
  w.add_point_scalar("cauchy_rr_MPa", field([](const PointStress& p) { return p.srr; }));
  w.add_point_scalar("cauchy_zz_MPa", field([](const PointStress& p) { return p.szz; }));
  w.add_point_scalar("cauchy_thth_MPa", field([](const PointStress& p) { return p.stt; }));
  w.add_point_scalar("cauchy_rz_MPa", field([](const PointStress& p) { return p.srz; }));
  w.add_point_scalar("von_mises_MPa", field([](const PointStress& p) { return p.von_mises; }));
  w.add_point_scalar("max_principal_MPa", field([](const PointStress& p) { return p.max_principal; }));
  // (The elements' integration-point values are not repeated here: the nodal field is what a picture shows,
  // and every state of every pressure has to fit a quarter of the ascii files' size.)
  return w.to_string();
}

void write_quadrature_vtu(const std::filesystem::path& path, const AxisymmetricSolid& solid, const Vector& x) {
  const auto qs = solid.quadrature_stresses(x);
  const auto X = solid.quadrature_points();
  const auto& m = solid.mesh();
  const int nq = solid.points_per_element();
  // Displacement at the points, for warping the point cloud: the element's interpolation on quadrilaterals;
  // on triangles the linear interpolation of the corners, which is enough for that (and keeps these files
  // as they were before the quadrilaterals).
  const bool quad = solid.cell_shape() == mesh::CellShape::quadrilateral;
  const auto U = quad ? solid.quadrature_displacements(x) : std::vector<Eigen::Vector2d>{};
  const Vector u = quad ? Vector() : solid.full_state(x);
  std::vector<double> pts, disp, srr, szz, stt, srz, vm, mp, pr, J, elem;
  for (std::size_t i = 0; i < qs.size(); ++i) {
    pts.insert(pts.end(), {X[i].x(), X[i].y(), 0.0});
    Eigen::Vector2d ui = Eigen::Vector2d::Zero();
    if (quad) {
      ui = U[i];
    } else {
      // Barycentric coordinates of X in the straight triangle of the corners.
      const auto& tri = m.triangles[i / nq];
      const Eigen::Vector2d a = m.nodes[tri[0]], b = m.nodes[tri[1]], c = m.nodes[tri[2]];
      Eigen::Matrix2d T;
      T << b - a, c - a;
      const Eigen::Vector2d l = T.inverse() * (X[i] - a);
      const double w[3] = {1 - l[0] - l[1], l[0], l[1]};
      for (int k = 0; k < 3; ++k) ui += w[k] * Eigen::Vector2d(u[2 * tri[k]], u[2 * tri[k] + 1]);
    }
    disp.insert(disp.end(), {ui.x(), ui.y(), 0.0});
    srr.push_back(qs[i].srr), szz.push_back(qs[i].szz), stt.push_back(qs[i].stt), srz.push_back(qs[i].srz);
    vm.push_back(qs[i].von_mises), mp.push_back(qs[i].max_principal), pr.push_back(qs[i].pressure);
    J.push_back(qs[i].J), elem.push_back(static_cast<double>(i / nq));
  }
  write_file_atomically(path, [&](std::ostream& o) {
    const std::size_t n = qs.size();
    o << "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
      << "  <UnstructuredGrid>\n    <Piece NumberOfPoints=\"" << n << "\" NumberOfCells=\"" << n << "\">\n      <Points>\n";
    data_array(o, "Float64", "reference_position_mm", 3, pts);
    o << "      </Points>\n      <Cells>\n        <DataArray type=\"Int32\" Name=\"connectivity\" format=\"ascii\">\n";
    for (std::size_t i = 0; i < n; ++i) o << (i % 20 == 0 ? "         " : "") << " " << i << (i % 20 == 19 || i + 1 == n ? "\n" : "");
    o << "        </DataArray>\n        <DataArray type=\"Int32\" Name=\"offsets\" format=\"ascii\">\n";
    for (std::size_t i = 0; i < n; ++i) o << (i % 20 == 0 ? "         " : "") << " " << i + 1 << (i % 20 == 19 || i + 1 == n ? "\n" : "");
    o << "        </DataArray>\n        <DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n";
    for (std::size_t i = 0; i < n; ++i) o << (i % 20 == 0 ? "         " : "") << " 1" << (i % 20 == 19 || i + 1 == n ? "\n" : "");
    o << "        </DataArray>\n      </Cells>\n      <PointData Vectors=\"displacement_mm\">\n";
    data_array(o, "Float64", "displacement_mm", 3, disp);
    data_array(o, "Float64", "pressure_MPa", 1, pr);
    data_array(o, "Float64", "cauchy_rr_MPa", 1, srr);
    data_array(o, "Float64", "cauchy_zz_MPa", 1, szz);
    data_array(o, "Float64", "cauchy_thth_MPa", 1, stt);
    data_array(o, "Float64", "cauchy_rz_MPa", 1, srz);
    data_array(o, "Float64", "von_mises_MPa", 1, vm);
    data_array(o, "Float64", "max_principal_MPa", 1, mp);
    data_array(o, "Float64", "J", 1, J);
    data_array(o, "Float64", "element", 1, elem);
    o << "      </PointData>\n    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n";
  });
}

}  // namespace diaphragm::fem
