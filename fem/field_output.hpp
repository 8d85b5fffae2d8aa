#pragma once
// Solution fields of an axisymmetric solid as a VTU file for ParaView: reference mesh with the displacement
// (3 components, for "Warp By Vector"), pressure, Cauchy stress components, von Mises and maximum principal
// stress recovered to the nodes, and per-element mean von Mises. Written atomically.
#include "fem/axisymmetric_solid.hpp"

#include <filesystem>
#include <string>

namespace diaphragm::fem {

void write_solution_vtu(const std::filesystem::path& path, const AxisymmetricSolid& solid, const Vector& x);
// The same file's text, for writers that keep fields until a run has finished.
std::string solution_vtu(const AxisymmetricSolid& solid, const Vector& x);
// The same with the nodal stresses already recovered (solid.nodal_stresses(x)), when the caller has them.
std::string solution_vtu(const AxisymmetricSolid& solid, const Vector& x, const std::vector<PointStress>& nodal);

// The stresses at the quadrature points themselves (no recovery), as a VTU point cloud at the points'
// reference positions with their displacement: for checking maxima and singular corners.
void write_quadrature_vtu(const std::filesystem::path& path, const AxisymmetricSolid& solid, const Vector& x);

}  // namespace diaphragm::fem
