#include "mesh/structured.hpp"

#include <cmath>
#include <cstdint>
#include <stdexcept>

namespace diaphragm::mesh {

Mesh structured_mesh(int nu, int nv, const ParamMap& map, CellShape shape) {
  if (nu < 1 || nv < 1) throw std::invalid_argument("structured_mesh: need at least one cell each way");
  Mesh m;
  const int NU = 2 * nu + 1, NV = 2 * nv + 1;
  auto id = [NU](int I, int J) { return J * NU + I; };
  m.nodes.resize(static_cast<std::size_t>(NU) * NV);
  for (int J = 0; J < NV; ++J)
    for (int I = 0; I < NU; ++I) m.nodes[id(I, J)] = map(double(I) / (NU - 1), double(J) / (NV - 1));
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      const int I = 2 * i, J = 2 * j;
      if (shape == CellShape::quadrilateral) {
        m.quads.push_back({id(I, J), id(I + 2, J), id(I + 2, J + 2), id(I, J + 2), id(I + 1, J), id(I + 2, J + 1),
                           id(I + 1, J + 2), id(I, J + 1), id(I + 1, J + 1)});
        continue;
      }
      m.triangles.push_back({id(I, J), id(I + 2, J), id(I + 2, J + 2), id(I + 1, J), id(I + 2, J + 1), id(I + 1, J + 1)});
      m.triangles.push_back({id(I, J), id(I + 2, J + 2), id(I, J + 2), id(I + 1, J + 1), id(I + 1, J + 2), id(I, J + 1)});
    }
  const int bottom = m.add_tag("bottom"), right = m.add_tag("right"), top = m.add_tag("top"), left = m.add_tag("left");
  // Counter-clockwise: domain on the left of a -> b.
  for (int i = 0; i < nu; ++i) m.edges.push_back({{id(2 * i, 0), id(2 * i + 2, 0), id(2 * i + 1, 0)}, 1u << bottom});
  for (int j = 0; j < nv; ++j)
    m.edges.push_back({{id(NU - 1, 2 * j), id(NU - 1, 2 * j + 2), id(NU - 1, 2 * j + 1)}, 1u << right});
  for (int i = nu - 1; i >= 0; --i)
    m.edges.push_back({{id(2 * i + 2, NV - 1), id(2 * i, NV - 1), id(2 * i + 1, NV - 1)}, 1u << top});
  for (int j = nv - 1; j >= 0; --j) m.edges.push_back({{id(0, 2 * j + 2), id(0, 2 * j), id(0, 2 * j + 1)}, 1u << left});
  return m;
}

Mesh rectangle_mesh(double r0, double r1, double z0, double z1, int nr, int nz, CellShape shape) {
  return structured_mesh(
      nr, nz, [=](double u, double v) { return Eigen::Vector2d(r0 + (r1 - r0) * u, z0 + (z1 - z0) * v); }, shape);
}

Mesh annular_sector_mesh(double a, double b, double theta0, double theta1, int nrho, int ntheta, CellShape shape) {
  Mesh m = structured_mesh(
      nrho, ntheta,
      [=](double u, double v) {
        const double rho = a + (b - a) * u, th = theta0 + (theta1 - theta0) * v;
        // Snap to exact zeros so nodes on the axis have R = 0 exactly.
        double R = rho * std::cos(th), Z = rho * std::sin(th);
        if (std::abs(R) < 1e-14 * b) R = 0.0;
        if (std::abs(Z) < 1e-14 * b) Z = 0.0;
        return Eigen::Vector2d(R, Z);
      },
      shape);
  m.tag_names = {"start", "outer", "end", "inner"};  // bottom, right, top, left in parameter space
  return m;
}

Mesh merged(const Mesh& a, const Mesh& b, const std::string& suffix) {
  Mesh m = a;
  const int off = static_cast<int>(a.nodes.size());
  m.nodes.insert(m.nodes.end(), b.nodes.begin(), b.nodes.end());
  for (auto t : b.triangles) {
    for (int& n : t) n += off;
    m.triangles.push_back(t);
  }
  for (auto q : b.quads) {
    for (int& n : q) n += off;
    m.quads.push_back(q);
  }
  for (auto e : b.edges) {
    for (int& n : e.nodes) n += off;
    std::uint32_t tags = 0;
    for (std::size_t k = 0; k < b.tag_names.size(); ++k)
      if ((e.tags >> k) & 1u) tags |= 1u << m.add_tag(b.tag_names[k] + suffix);
    e.tags = tags;
    m.edges.push_back(e);
  }
  return m;
}

}  // namespace diaphragm::mesh
