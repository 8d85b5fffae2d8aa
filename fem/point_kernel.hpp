#pragma once
// The quadrature-point kernel of the axisymmetric solid, shared by assembly (internal force and tangent)
// and stress recovery: the reference data of a point, F there from the element's dof values, and the
// point's contributions to the element vector and matrix. Pure functions of their arguments (no state),
// so elements may be evaluated from several threads at once.
#include "fem/kinematics.hpp"
#include "fem/prestrain.hpp"
#include "materials/hyperelastic.hpp"

#include <Eigen/Core>

namespace diaphragm::fem {

// 18 displacement + 4 pressure dofs (Taylor-Hood Q2/Q1), the largest element.
inline constexpr int kMaxElementDofs = 22;
inline constexpr int kMaxElementNodes = 9, kMaxPressureNodes = 4;
using ElementVector = Eigen::Matrix<double, kMaxElementDofs, 1>;
using ElementMatrix = Eigen::Matrix<double, kMaxElementDofs, kMaxElementDofs>;

// One quadrature point of one element, in the reference configuration.
struct QuadraturePoint {
  double N[kMaxElementNodes], dNdR[kMaxElementNodes], dNdZ[kMaxElementNodes];  // displacement functions and
                                                                               // their reference gradients
  double M[kMaxPressureNodes];    // pressure shape functions (corner nodes)
  double R, w;                    // radius (mm), weight 2 pi R det(J) w_q (mm^3)
  Prestrain pre;                  // the natural state's stretch (inactive: the reference is stress-free)
};

// P0^a of the point (identity when inactive or a = 0), as a full 3x3.
Mat3 prestrain_of(const Prestrain& p, double a);
// F_e = F P0^a: what the material sees.
Mat3 elastic_F(const QuadraturePoint& Q, const Mat3& F, double a);

// The element's local dof values: (u_r, u_z) of node a at 2a, 2a + 1 (nn nodes), then the np nodal
// pressures at 2 nn (mixed element).
struct ElementLayout {
  int nn = 6;         // displacement nodes: 6 (P2), 3 (P1), 9 (Q2) or 4 (Q1)
  bool mixed = true;  // Taylor-Hood: a pressure field
  int np = 3;         // pressure nodes of the mixed element: 3 (P1 on triangles) or 4 (Q1 on quadrilaterals)
  int size() const { return 2 * nn + (mixed ? np : 0); }
};

// F at the point (kinematics.hpp) and, for the mixed element, the interpolated pressure.
Mat3 point_F(const QuadraturePoint& Q, const ElementLayout& L, const double* ue);
double point_pressure(const QuadraturePoint& Q, const ElementLayout& L, const double* ue);

// Adds the element's internal force vector (and, when ke is given, its tangent) integrated over nq points:
//   displacement rows  int P : dF dV0,
//   pressure rows      int (J - J(p)) M dV0  (mixed; the weak volumetric law, axisymmetric_solid.hpp),
// re and ke must be zeroed by the caller. Returns false if J <= 0 (or not finite) at some point.
// prestrain: the scale a of the points' natural-state stretch (Prestrain), 0 for none.
bool add_element_response(const materials::Hyperelastic& material, const ElementLayout& L, const QuadraturePoint* Q,
                          int nq, const double* ue, ElementVector& re, ElementMatrix* ke, double prestrain = 0);

}  // namespace diaphragm::fem
