// Rigid shaft, liquid volume and pressure, frictionless contact on problems with known
// answers.
#include "fem/loads.hpp"
#include "fem/solve.hpp"
#include "fem/wetted_volume.hpp"
#include "materials/rubber.hpp"
#include "mesh/structured.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <numbers>
#include <random>

using namespace diaphragm;
using namespace diaphragm::fem;

namespace {

materials::RubberSpec hnbr() { return materials::rubber_from_shore("HNBR70", 70, 0.25); }

// Flat annulus R in [2, 10], thickness 1: inner edge bonded to the shaft, outer edge clamped, liquid below.
Model annulus(double x, double p, bool force_control = false, double force = 0) {
  Model m;
  m.mesh = std::make_shared<mesh::Mesh>(mesh::rectangle_mesh(2, 10, 0, 1, 16, 2));
  m.material = hnbr().make();
  m.displacements = {{"right", kR, 0.0}, {"right", kZ, 0.0}};
  m.shaft = RigidShaft{"left", force_control, force_control ? force : x};
  if (p != 0) m.liquid = LiquidPressure{"bottom", p};
  return m;
}

SolvedProblem solved(Model m) {
  SolverSettings s;
  s.newton.residual_rtol = 1e-11;
  SolvedProblem sp = solve(std::move(m), s);
  EXPECT_TRUE(sp.summary.completed) << sp.summary.failure;
  return sp;
}

mesh::RigidPart segment_part(std::string name, Eigen::Vector2d a, Eigen::Vector2d b, bool moving) {
  mesh::RigidPart part;
  part.name = std::move(name);
  part.moves_with_shaft = moving;
  mesh::Edge e;
  e.start = a;
  e.end = b;
  part.surface = {e};
  return part;
}

}  // namespace

TEST(WettedVolume, RigidTranslationOfAFlatDiscIsExact) {
  // Disc of radius 5 (bottom face wetted, liquid below) translated by dz: V = pi R^2 dz to round-off.
  const mesh::Mesh m = mesh::rectangle_mesh(0, 5, 0, 1, 7, 2);
  WettedVolume wv(m, "bottom", {}, [](int) { return true; });
  Eigen::VectorXd u = Eigen::VectorXd::Zero(2 * m.nodes.size());
  const double dz = 0.37;
  for (std::size_t a = 0; a < m.nodes.size(); ++a) u[2 * a + 1] = dz;
  EXPECT_NEAR(wv.volume(u) - wv.volume(0 * u), std::numbers::pi * 25 * dz, 1e-12 * 25 * dz);
}

TEST(WettedVolume, RigidCentreIsClosedToTheAxis) {
  // Annulus wetted from the shaft (R = 2) outwards: translating everything by dz must still sweep pi R^2 dz
  // of the full disc, the rigid centre's share pi 2^2 dz coming from the closure term.
  const mesh::Mesh m = mesh::rectangle_mesh(2, 5, 0, 1, 5, 2);
  std::vector<int> shaft;
  for (std::size_t a = 0; a < m.nodes.size(); ++a)
    if (m.nodes[a].x() == 2.0) shaft.push_back(static_cast<int>(a));
  WettedVolume wv(m, "bottom", shaft, [](int) { return true; });
  ASSERT_EQ(wv.closures().size(), 1u);
  Eigen::VectorXd u = Eigen::VectorXd::Zero(2 * m.nodes.size());
  for (std::size_t a = 0; a < m.nodes.size(); ++a) u[2 * a + 1] = 0.2;
  EXPECT_NEAR(wv.volume(u) - wv.volume(0 * u), std::numbers::pi * 25 * 0.2, 1e-12);
}

TEST(WettedVolume, GradientMatchesFiniteDifferences) {
  const mesh::Mesh m = mesh::annular_sector_mesh(2, 4, 0, 1.2, 2, 3);
  std::vector<int> none;
  WettedVolume wv(m, "inner", none, [](int) { return true; });
  std::mt19937 gen(3);
  std::uniform_real_distribution<double> d(-0.2, 0.2);
  Eigen::VectorXd u(2 * m.nodes.size());
  for (auto& v : u) v = d(gen);
  const Eigen::VectorXd g = wv.gradient(u);
  const double h = 1e-6;
  for (Eigen::Index i = 0; i < u.size(); ++i) {
    Eigen::VectorXd up = u, um = u;
    up[i] += h;
    um[i] -= h;
    // V is a polynomial of degree 3 in u: central differences are exact up to round-off (~1e-9 here).
    EXPECT_NEAR(g[i], (wv.volume(up) - wv.volume(um)) / (2 * h), 1e-7 * (1 + std::abs(g[i])));
  }
}

TEST(Shaft, ForceControlReproducesDisplacementControl) {
  // The same F-x curve either way: drive to x, read F; then apply F, read x (tolerance 0.5% required;
  // both solve the same equations to 1e-11, so the agreement is far closer).
  for (double x : {-0.8, 0.5, 1.5}) {
    SolvedProblem d = solved(annulus(x, 0));
    const double F = d.solid->shaft_force(d.x);
    SolvedProblem f = solved(annulus(0, 0, true, F));
    const double xf = f.solid->shaft_displacement(f.x);
    EXPECT_NEAR(xf, x, 1e-3 * std::abs(x)) << "F = " << F;
    EXPECT_NEAR(f.solid->shaft_force(f.x), F, 1e-6 * std::abs(F));
  }
}

TEST(Shaft, MaxwellReciprocityOfForceAndVolume) {
  // Conservative system with energy Pi(x, p) = W(x) - p V(x) (V the liquid volume, F = dPi/dx the shaft
  // force on the diaphragm): dF/dp at fixed x = -dV/dx at fixed p, both the effective area A.
  // Central differences with steps 5% of the state; 1% tolerance (the required bound) covers their O(h^2) error.
  const double x = 1.0, p = 0.05, dx = 0.05, dp = 0.0025;
  auto F = [&](double xx, double pp) {
    SolvedProblem s = solved(annulus(xx, pp));
    return s.solid->shaft_force(s.x);
  };
  auto V = [&](double xx, double pp) {
    SolvedProblem s = solved(annulus(xx, pp));
    return s.solid->liquid_volume_change(s.x);
  };
  const double dFdp = (F(x, p + dp) - F(x, p - dp)) / (2 * dp);
  const double dVdx = (V(x + dx, p) - V(x - dx, p)) / (2 * dx);
  std::printf("  dF/dp = %.6g mm^2, dV/dx = %.6g mm^2\n", dFdp, dVdx);
  EXPECT_NEAR(-dFdp / dVdx, 1.0, 0.01);
}

TEST(Shaft, AHeldLiquidPressureDoesNotFollowTheLoadFactor) {
  // set_liquid_scale(1) holds the whole liquid load (the wetted surface's follower pressure and the shaft
  // face's) at p whatever t: with the shaft held too, R(x; t) and dR/dt must not depend on t. Before the
  // fix the wetted surface's share followed t. At a bulged state, so that the pressure does work.
  AxisymmetricSolid solid(annulus(0.0, 0.05));
  solid.set_shaft_scale(0.0);
  auto ls = make_umfpack();
  Vector x = Vector::Zero(solid.size());
  SolverSettings s;
  ASSERT_TRUE(step_load(solid, *ls, x, s.newton, s.stepping).completed);  // pressurised, liquid following t
  solid.set_liquid_scale(1.0);
  Vector r1, r0, d1, d0;
  solid.set_parameter(1.0);
  ASSERT_TRUE(solid.residual(x, r1));
  ASSERT_TRUE(solid.parameter_derivative(x, d1));
  solid.set_parameter(0.25);
  ASSERT_TRUE(solid.residual(x, r0));
  ASSERT_TRUE(solid.parameter_derivative(x, d0));
  EXPECT_LT(solid.residual_norm(r1), 1e-6);  // in equilibrium at p
  EXPECT_EQ((r1 - r0).lpNorm<Eigen::Infinity>(), 0.0);
  EXPECT_EQ(d1.lpNorm<Eigen::Infinity>(), 0.0);  // nothing moves with t
  EXPECT_EQ(d0.lpNorm<Eigen::Infinity>(), 0.0);
}

TEST(Energy, ItsGradientIsTheResidualWithLiquidShaftAndContact) {
  // The total potential (solid_energy.cpp) against the residual it must be the gradient of: central
  // differences of Pi along random directions at a deformed state of the mixed annulus with liquid pressure,
  // a force-controlled shaft and a rigid platen it is pressed onto (contact active, multipliers updated once).
  // Step 1e-6 of the state: truncation O(h^2) and round-off (|Pi| / h ~ 1e-10 relative) both below 1e-6.
  // The liquid below (0.05 MPa) bulges the annulus up against a platen 0.05 mm above its top face.
  Model m = annulus(0.0, 0.05, true, 1.0);
  m.contacts = {{"top", segment_part("platen", {12, 1.05}, {-1, 1.05}, false)}};
  AxisymmetricSolid solid(m);
  auto ls = make_umfpack();
  Vector x = Vector::Zero(solid.size());
  SolverSettings s;
  ASSERT_TRUE(step_load(solid, *ls, x, s.newton, s.stepping).completed);
  ASSERT_GT(solid.contact_state(x).active_nodes, 0);
  solid.augment(x);  // nonzero multipliers: the energy's lambda part is exercised
  std::mt19937 rng(7);
  std::normal_distribution<double> n01;
  // Off equilibrium (R of the order of the forces): 1e-3 mm of noise on every unknown.
  for (Eigen::Index i = 0; i < x.size(); ++i) x[i] += 1e-3 * n01(rng);
  Vector r;
  ASSERT_TRUE(solid.residual(x, r));
  ASSERT_TRUE(solid.potential_energy(x));
  for (int k = 0; k < 3; ++k) {
    Vector d(solid.size());
    for (Eigen::Index i = 0; i < d.size(); ++i) d[i] = n01(rng);
    const double h = 1e-6 * x.norm() / d.norm();
    const double dE = (*solid.potential_energy(x + h * d) - *solid.potential_energy(x - h * d)) / (2 * h);
    EXPECT_NEAR(dE / r.dot(d), 1.0, 1e-6) << "direction " << k << ": dPi " << dE << ", R.d " << r.dot(d);
  }
  // A follower pressure on an open surface has no potential.
  Model open = annulus(0.0, 0.0);
  open.loads.push_back(follower_pressure("top", 0.01));
  EXPECT_FALSE(AxisymmetricSolid(open).potential_energy(Vector::Zero(AxisymmetricSolid(open).size())));
}

TEST(Contact, PlatenCompressionEqualsPrescribedDisplacement) {
  // Cylinder R 5, H 10 compressed to stretch 0.8 by a frictionless rigid platen on the shaft, against the
  // same compression prescribed on the top face with the radial motion free (what frictionless contact
  // must reproduce). The platen's penetration is held below 1e-6 mm, so the forces agree to ~1e-6.
  Model ref;
  ref.mesh = std::make_shared<mesh::Mesh>(mesh::rectangle_mesh(0, 5, 0, 10, 3, 6));
  ref.material = hnbr().make();
  ref.displacements = {{"bottom", kZ, 0.0}, {"top", kZ, -2.0}};
  SolvedProblem r = solved(ref);
  const double F_ref = r.solid->reaction(r.x, "top", kZ);

  Model c = ref;
  c.displacements = {{"bottom", kZ, 0.0}};
  c.shaft = RigidShaft{"", false, -2.0};
  // Platen body above z = 10; outward normal -z is the left normal of the direction -r.
  c.contacts = {{"top", segment_part("platen", {12, 10}, {-1, 10}, true)}};
  c.contact.gap_tolerance = 1e-6;
  SolverSettings s;
  s.newton.residual_rtol = 1e-11;
  AxisymmetricSolid* solid = nullptr;
  double worst = 0;
  auto sp = std::make_unique<AxisymmetricSolid>(c);
  solid = sp.get();
  auto ls = make_umfpack();
  Vector x = Vector::Zero(solid->size());
  auto sum = step_load(*solid, *ls, x, s.newton, s.stepping, [&](const StepRecord&, const Vector& xs) {
    worst = std::max(worst, solid->contact_state(xs).max_penetration);
    return true;
  });
  ASSERT_TRUE(sum.completed) << sum.failure;
  const double F = solid->shaft_force(x);
  EXPECT_LE(worst, 1e-6);  // no node penetrates more than the tolerance at any converged step
  EXPECT_NEAR(F, F_ref, 1e-5 * std::abs(F_ref)) << "contact " << F << " vs prescribed " << F_ref;
  // The shaft pushes the rubber through the platen: the platen's contact force is the shaft force.
  EXPECT_NEAR(solid->contact_state(x).force_z, F, 1e-6 * std::abs(F));
}

TEST(Contact, TangentWithMovingCurvedSurfaceAndForceControl) {
  // A rigid ball (arc, radius 4) on the shaft pressed into a block by a force: the assembled tangent with
  // the contact terms (curvature of the surface, coupling to the shaft unknown) against finite differences.
  // Both element families: 6-node triangles (P2/P1) and 9-node quadrilaterals (Q2/Q1).
  for (const auto shape : {mesh::CellShape::triangle, mesh::CellShape::quadrilateral}) {
    SCOPED_TRACE(std::string(mesh::cell_shape_name(shape)));
    Model m;
    m.mesh = std::make_shared<mesh::Mesh>(mesh::rectangle_mesh(0, 6, 0, 3, 6, 3, shape));
    m.material = hnbr().make();
    m.displacements = {{"bottom", kZ, 0.0}};
    m.shaft = RigidShaft{"", true, -20.0};
    mesh::RigidPart ball;
    ball.name = "ball";
    ball.moves_with_shaft = true;
    mesh::Edge arc;  // centre (0, 6.8), radius 4: overlaps the block's top (z = 3) by 0.2 mm near the axis
    arc.start = {0, 2.8};
    arc.end = {4, 6.8};
    arc.radius = 4;
    arc.centre = Eigen::Vector2d(0, 6.8);
    ball.surface = {arc};
    // Outward normal must point away from the ball (down at its bottom point): flip the arc if needed.
    if (ball.closest_point({0, 2}).distance < 0) {
      std::swap(ball.surface[0].start, ball.surface[0].end);
      ball.surface[0].radius = -ball.surface[0].radius;
    }
    ASSERT_GT(ball.closest_point({0, 2}).distance, 0);
    ASSERT_LT(ball.closest_point({1, 3}).distance, 0);
    m.contacts = {{"top", ball}};
    AxisymmetricSolid solid(m);
    solid.set_parameter(0.5);
    // An off-equilibrium state with several nodes inside the ball, none near the contact switch.
    std::mt19937 gen(11);
    std::uniform_real_distribution<double> dist(-1, 1);
    Vector x(solid.size());
    for (auto& v : x) v = 0.01 * dist(gen);
    ASSERT_GT(solid.contact_state(x).active_nodes, 1);
    Vector r, rp, rm;
    SparseMatrix J;
    ASSERT_TRUE(solid.linearize(x, r, J));
    const Eigen::MatrixXd Jd(J);
    double err = 0;
    const double h = std::cbrt(std::numeric_limits<double>::epsilon());
    for (Eigen::Index j = 0; j < x.size(); ++j) {
      const double hj = h * (solid.pressure_equations()[j] ? 1.0 : 0.1);
      Vector xp = x, xm = x;
      xp[j] += hj;
      xm[j] -= hj;
      ASSERT_TRUE(solid.residual(xp, rp));
      ASSERT_TRUE(solid.residual(xm, rm));
      err = std::max(err, ((rp - rm) / (2 * hj) - Jd.col(j)).cwiseAbs().maxCoeff());
    }
    // 1e-5 relative: the residual is smooth away from contact switching (no node sits within h of its
    // switch here), so only the O(h^2) truncation remains.
    EXPECT_LT(err / Jd.cwiseAbs().maxCoeff(), 1e-5);
  }
}
