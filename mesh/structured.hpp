#pragma once
// Structured quadratic meshes of mapped rectangles, for verification problems with known solutions. Each
// parameter cell is one 9-node quadrilateral or is split into two 6-node triangles; every node, mid-side (and
// centre) nodes included, is placed by the map, so mid-side nodes lie on curved boundaries exactly.
#include "mesh/mesh.hpp"

#include <functional>

#include <string>

namespace diaphragm::mesh {

// Map from parameter (u, v) in [0, 1]^2 to (R, Z); must preserve orientation.
using ParamMap = std::function<Eigen::Vector2d(double u, double v)>;

// nu x nv cells; boundary edges tagged "bottom" (v = 0), "right" (u = 1), "top" (v = 1), "left" (u = 0).
Mesh structured_mesh(int nu, int nv, const ParamMap& map, CellShape shape = CellShape::triangle);

// Rectangle [r0, r1] x [z0, z1].
Mesh rectangle_mesh(double r0, double r1, double z0, double z1, int nr, int nz, CellShape shape = CellShape::triangle);

// Annular sector a <= rho <= b, theta0 <= theta <= theta1 (theta measured from the R axis towards Z).
// Tags: "inner" (rho = a), "outer" (rho = b), "start" (theta0), "end" (theta1).
Mesh annular_sector_mesh(double a, double b, double theta0, double theta1, int nrho, int ntheta,
                         CellShape shape = CellShape::triangle);

// Two meshes as one section (disconnected bodies, e.g. two blocks pressed together); b's tags get `suffix`.
Mesh merged(const Mesh& a, const Mesh& b, const std::string& suffix);

}  // namespace diaphragm::mesh
