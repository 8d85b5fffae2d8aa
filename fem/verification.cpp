#include "fem/loads.hpp"
#include "fem/verification.hpp"

#include "mesh/structured.hpp"
#include "common/format.hpp"

#include <cmath>
#include <numbers>
#include <sstream>

namespace diaphragm::fem {

double VerificationRow::relative_error() const {
  return std::abs(computed - reference) / std::max(std::abs(reference), 1e-300);
}

static void fill_stats(VerificationCase& c, std::shared_ptr<SolvedProblem> p, std::string name) {
  const SolvedProblem& sp = *p;
  c.solutions.push_back(std::move(p));
  c.solution_names.push_back(std::move(name));
  c.equations = static_cast<int>(sp.solid->num_equations());
  c.elements = static_cast<int>(sp.solid->mesh().element_count());
  c.load_steps += static_cast<int>(sp.summary.steps.size());
  c.newton_iterations += sp.summary.total_iterations();
  c.solved = sp.summary.completed;
  if (!sp.summary.completed) c.failure = sp.summary.failure;
}


VerificationCase uniaxial_tension_case(const materials::RubberSpec& rubber, const std::vector<double>& stretches,
                                       int nr, int nz, const SolverSettings& s, mesh::CellShape shape) {
  VerificationCase c;
  c.name = "uniaxial tension of a solid cylinder (R = 5, H = 10 mm)";
  const double R0 = 5, H = 10;
  auto mesh = std::make_shared<mesh::Mesh>(mesh::rectangle_mesh(0, R0, 0, H, nr, nz, shape));
  auto mat = rubber.make();
  for (double lambda : stretches) {
    Model m;
    m.mesh = mesh;
    m.material = mat;
    m.element = s.element;
    m.displacements = {{"bottom", kZ, 0.0}, {"top", kZ, (lambda - 1) * H}};
    auto ptr = std::make_shared<SolvedProblem>(solve(m, s));
    const SolvedProblem& sp = *ptr;
    fill_stats(c, ptr, "uniaxial_" + format("%.2f", lambda));
    if (!sp.summary.completed) return c;
    const double force = sp.solid->reaction(sp.x, "top", kZ);
    // Exact homogeneous solution of the same energy: F = diag(lr, lambda, lr) with P_rR(lr) = 0 (traction-free
    // lateral surface). Solve for lr by Newton on the material's own P and A.
    double lr = 1.0 / std::sqrt(lambda);
    materials::PointResponse resp;
    for (int it = 0; it < 50; ++it) {
      Mat3 F = Mat3::Zero();
      F(0, 0) = F(2, 2) = lr;
      F(1, 1) = lambda;
      mat->evaluate(F, resp, true);
      const double f = resp.P(0, 0) + resp.P(2, 2);  // symmetric in r and theta: both vanish together
      const double df = resp.A(0, 0) + resp.A(0, 8) + resp.A(8, 0) + resp.A(8, 8);
      const double step = f / df;
      lr -= step;
      if (std::abs(step) < 1e-15 * lr) break;
    }
    Mat3 F = Mat3::Zero();
    F(0, 0) = F(2, 2) = lr;
    F(1, 1) = lambda;
    mat->evaluate(F, resp, false);
    const double exact = std::numbers::pi * R0 * R0 * resp.P(1, 1);
    const double inc = std::numbers::pi * R0 * R0 * 2 * (lambda - 1 / (lambda * lambda)) *
                       (rubber.C10 + rubber.C01 / lambda);
    const std::string q = "axial force at stretch " + format("%.2f", lambda);
    // 1e-6: the discrete solution of a homogeneous deformation is exact up to the Newton tolerance (1e-9).
    c.rows.push_back({q, "N", force, exact, 1e-6, "exact, same compressible energy"});
    // 1e-3: the compressibility error at K/mu = 1000 is about 5e-4.
    c.rows.push_back({q, "N", force, inc, 1e-3, "incompressible closed form"});
  }
  return c;
}

double thick_cylinder_pressure(double mu, double A, double B, double la) {
  const double lb = std::sqrt(1 + (la * la - 1) * A * A / (B * B));
  return mu * (std::log(la / lb) + 1 / (2 * lb * lb) - 1 / (2 * la * la));
}

double thick_cylinder_stretch(double mu, double A, double B, double p) {
  double lo = 1, hi = 2;
  while (thick_cylinder_pressure(mu, A, B, hi) < p) hi *= 2;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (thick_cylinder_pressure(mu, A, B, mid) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

VerificationCase thick_cylinder_case(const materials::RubberSpec& rubber, double la, int nr, const SolverSettings& s,
                                     mesh::CellShape shape) {
  VerificationCase c;
  c.name = "thick-walled cylinder (A = 5, B = 10 mm, plane strain) under internal follower pressure";
  const double A = 5, B = 10, H = 1;
  Model m;
  m.mesh = std::make_shared<mesh::Mesh>(mesh::rectangle_mesh(A, B, 0, H, nr, 1, shape));
  m.material = rubber.make();
  m.element = s.element;
  m.displacements = {{"bottom", kZ, 0.0}, {"top", kZ, 0.0}};
  const double p = thick_cylinder_pressure(rubber.mu(), A, B, la);
  m.loads.push_back(follower_pressure("left", p));
  auto ptr = std::make_shared<SolvedProblem>(solve(m, s));
  const SolvedProblem& sp = *ptr;
  fill_stats(c, ptr, "thick_cylinder");
  if (!sp.summary.completed) return c;
  // Inner radius at the node (A, 0).
  const double la_fe = (A + sp.solid->displacement(sp.x, 0).x()) / A;
  // 3e-3: the required bound; K/mu = 1000 contributes ~5e-4, the discretisation far less.
  c.rows.push_back({"inner stretch at p = " + format("%.5f", p) + " MPa", "-", la_fe, la, 3e-3, "incompressible closed form"});
  c.rows.push_back({"pressure at the computed inner stretch", "MPa", p, thick_cylinder_pressure(rubber.mu(), A, B, la_fe),
                    3e-3, "incompressible closed form"});
  return c;
}

double thick_sphere_pressure(double C10, double C01, double A, double B, double la) {
  const double lb = std::cbrt(1 + (la * la * la - 1) * A * A * A / (B * B * B));
  return C10 * (4 / lb + std::pow(lb, -4) - 4 / la - std::pow(la, -4)) +
         C01 * (4 * la - 2 / (la * la) - 4 * lb + 2 / (lb * lb));
}

VerificationCase thick_sphere_case(const materials::RubberSpec& rubber, double la, int nrho, int ntheta,
                                   const SolverSettings& s, mesh::CellShape shape) {
  VerificationCase c;
  c.name = "thick-walled sphere (A = 5, B = 10 mm, quarter annulus) under internal follower pressure";
  const double A = 5, B = 10;
  Model m;
  m.mesh = std::make_shared<mesh::Mesh>(mesh::annular_sector_mesh(A, B, 0, std::numbers::pi / 2, nrho, ntheta, shape));
  m.material = rubber.make();
  m.element = s.element;
  m.displacements = {{"start", kZ, 0.0}};  // symmetry plane Z = 0; u_r = 0 on the axis is automatic
  const double p = thick_sphere_pressure(rubber.C10, rubber.C01, A, B, la);
  m.loads.push_back(follower_pressure("inner", p));
  auto ptr = std::make_shared<SolvedProblem>(solve(m, s));
  const SolvedProblem& sp = *ptr;
  fill_stats(c, ptr, "thick_sphere");
  if (!sp.summary.completed) return c;
  // Mean deformed radius of the inner-surface nodes.
  double sum = 0;
  const auto nodes = sp.solid->tag_nodes("inner");
  for (int a : nodes) sum += (sp.solid->mesh().nodes[a] + sp.solid->displacement(sp.x, a)).norm();
  const double la_fe = sum / nodes.size() / A;
  c.rows.push_back({"inner stretch at p = " + format("%.5f", p) + " MPa", "-", la_fe, la, 3e-3, "incompressible closed form"});
  c.rows.push_back({"pressure at the computed inner stretch", "MPa", p,
                    thick_sphere_pressure(rubber.C10, rubber.C01, A, B, la_fe), 3e-3, "incompressible closed form"});
  return c;
}

}  // namespace diaphragm::fem
