// The moulded natural state (calib/moulded_state.hpp) against the moulded part itself: the example's RD with a
// 0.4 mm wall, installed once by the prestrain P0 on the mounted mesh and once as the moulded hat (the mounted
// mesh carried onto the moulded shape by calib::moulded_position, no prestrain) held on piston and bore with
// contact and self-contact, reached by continuation in its natural state (below). The material is elastic, so
// the installed state does not depend on the path the inversion takes if it lands on the same branch. The two
// differ by what P0 leaves out: the fillets' in-plane stretch (the crown's shear, the foot's bend turned the
// other way round) and the changes of thickness.
#include "tests/support/program.hpp"
#include "calib/case_config.hpp"
#include "calib/diaphragm_sweep.hpp"
#include "calib/moulded_state.hpp"
#include "fem/linear_solver.hpp"
#include "fem/load_stepping.hpp"
#include "fem/newton.hpp"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include <cmath>
#include <iostream>

using namespace diaphragm;


TEST(MouldedInversion, ThePrestrainAgainstTheMouldedHatOnPistonAndBore) {
  const std::string text = diaphragm::testing::slurp(std::string(DIAPHRAGM_SOURCE_DIR) + "/examples/hfam.toml");
  calib::Case c = calib::build_case_from_text(
      text, "hfam.toml",
      {{"rd.natural_state", "moulded"}, {"rd.wall_thickness", "0.4"}, {"rd.flange_thickness", "0.4"},
       {"characterise.rd.x_max", "0.5"},
       {"characterise.rd.x_min", "0"}, {"characterise.rd.fit", "[0, 0.5]"}});
  calib::mesh_case(c);
  const calib::DiaphragmCase* d = c.find("rd");
  ASSERT_NE(d, nullptr);
  mesh::RollingDiaphragm rd;  // hfam.toml's RD
  rd.bore_diameter = 16, rd.piston_diameter = 10, rd.wall_thickness = 0.4, rd.skirt_length = 6, rd.fillet_radius = 0.3;
  rd.flange_thickness = 0.4, rd.moulded = true;
  const calib::DiaphragmSetup& setup = d->setup;
  const mesh::Mesh& mounted = *setup.mesh;

  // 1. The prestrain on the mounted mesh, stepped on at x = 0 (calib/diaphragm_sweep.cpp's installation).
  fem::Model ma = calib::diaphragm_model(setup, 6.0, 0.0, false);  // the shaft held at 0 below
  fem::AxisymmetricSolid A(ma);
  auto lsa = fem::make_linear_solver(fem::auto_linear_solver(ma));
  A.set_shaft_scale(0), A.set_liquid_scale(0), A.set_prestrain_scale(-1), A.set_parameter(0);
  fem::LoadSteppingOptions st = setup.solver.stepping;
  st.stable_path = true;  // as the sweep reruns it: plain stepping stalls just short of the installed state
  st.predictor = false;
  st.stations.clear();
  fem::Vector xa = fem::Vector::Zero(A.size());
  const auto sa = fem::step_load(A, *lsa, xa, setup.solver.newton, st, {}, {});
  ASSERT_TRUE(sa.completed) << sa.failure;
  A.set_prestrain_scale(1.0);

  // 2. The moulded hat: the mounted mesh carried onto the moulded shape (calib::moulded_position), held on
  //    piston and bore (contact, self-contact) with the crown on the piston and the flange on its clamp.
  //    Reached by continuation in its natural state: with V the stretch that takes the hat's shape to the
  //    mounted one (the left stretch of the map's gradient, rotation left out), the hat carrying V^s is
  //    stress-free on the mounted shape at s = 1 and is the bare hat at s = 0; s steps from 1 to 0, each solve
  //    from the last one's state. The rubber is elastic, so the end does not depend on that path if it stays
  //    on one branch: it is the hat turned onto piston and bore, without following how it was turned.
  const int nn = static_cast<int>(mounted.nodes.size());
  auto hat = std::make_shared<mesh::Mesh>(mounted);
  for (auto& X : hat->nodes) X = calib::moulded_position(rd, X);
  for (const auto& t : hat->triangles) {
    const auto &p = hat->nodes[t[0]], &q = hat->nodes[t[1]], &r = hat->nodes[t[2]];
    ASSERT_GT((q - p).x() * (r - p).y() - (q - p).y() * (r - p).x(), 0) << "the moulded mesh folds";
  }
  auto psi = [&](const Eigen::Vector2d& X) { return calib::moulded_position(rd, X); };
  // The mounted point of a hat point: Newton on psi from the nearest node's, the Jacobian by differences.
  auto gradient = [&](const Eigen::Vector2d& X) {
    const double h = 1e-6;
    Eigen::Matrix2d G;
    G.col(0) = (psi(X + Eigen::Vector2d(h, 0)) - psi(X - Eigen::Vector2d(h, 0))) / (2 * h);
    G.col(1) = (psi(X + Eigen::Vector2d(0, h)) - psi(X - Eigen::Vector2d(0, h))) / (2 * h);
    return G;
  };
  int unresolved = 0;
  fem::NaturalState to_mounted_shape = [&](const Eigen::Vector2d& Y) {
    int best = 0;
    for (int i = 1; i < nn; ++i)
      if ((hat->nodes[i] - Y).squaredNorm() < (hat->nodes[best] - Y).squaredNorm()) best = i;
    Eigen::Vector2d X = mounted.nodes[best];
    for (int k = 0; k < 30 && (psi(X) - Y).norm() > 1e-11; ++k) X -= gradient(X).lu().solve(psi(X) - Y);
    if ((psi(X) - Y).norm() > 1e-8) ++unresolved;
    fem::Prestrain p;
    const Eigen::Matrix2d G = gradient(X);
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(G * G.transpose());
    p.active = true;
    p.along = std::sqrt(eig.eigenvalues()[1]), p.normal = std::sqrt(eig.eigenvalues()[0]);
    p.c = eig.eigenvectors()(0, 1), p.s = eig.eigenvectors()(1, 1);
    p.hoop = X.x() > 1e-9 ? Y.x() / X.x() : 1.0;
    return p;
  };
  calib::DiaphragmSetup sb = setup;
  sb.mesh = hat;
  sb.natural_state = to_mounted_shape;
  fem::Model mb = calib::diaphragm_model(sb, 0.0, 0.0, false);
  mb.liquid.reset();  // no liquid at the installation (its closed volume is the mounted shape's)
  const int clamp_node = A.tag_nodes("clamp").front();
  const Eigen::Vector2d back = mounted.nodes[clamp_node] - hat->nodes[clamp_node];  // the flange onto its clamp
  for (int n : A.tag_nodes("clamp")) ASSERT_LT((mounted.nodes[n] - hat->nodes[n] - back).norm(), 1e-9);
  mb.displacements = {{"clamp", fem::kR, back.x()}, {"clamp", fem::kZ, back.y()}};
  fem::AxisymmetricSolid B(mb);
  EXPECT_EQ(unresolved, 0);
  B.set_shaft_scale(0), B.set_liquid_scale(0), B.set_parameter(1.0);
  auto lsb = fem::make_linear_solver(fem::auto_linear_solver(mb));
  fem::Vector xb = fem::Vector::Zero(B.size());
  for (int dof = 0; dof < 2 * nn; ++dof)
    if (const int eq = B.equation(dof); eq >= 0) xb[eq] = mounted.nodes[dof / 2][dof % 2] - hat->nodes[dof / 2][dof % 2];
  fem::NewtonOptions newton = setup.solver.newton;
  double s_now = 1, ds = 0.1;
  int solves = 0;
  B.set_prestrain_scale(1.0);
  while (s_now > 0) {
    const double s1 = std::max(0.0, s_now - ds);
    B.set_prestrain_scale(s1);
    fem::Vector x = xb;
    B.begin_step(x);
    fem::NewtonSummary ns = fem::newton_solve(B, *lsb, x, newton);
    for (int k = 0; ns.converged && k < 20 && B.augment(x); ++k) ns = fem::newton_solve(B, *lsb, x, newton);
    ++solves;
    if (!ns.converged || !B.state_defect(x).empty()) {
      B.reject_step();
      ds *= 0.5;
      ASSERT_GT(ds, 1e-4) << "the moulded hat's installation stalls at s = " << s_now << ": " << ns.reason;
      continue;
    }
    B.accept_step();
    s_now = s1, xb = x;
    if (ns.iterations <= 4) ds = std::min(0.25, 1.5 * ds);
  }

  // 3. Compare the installed states. Both pull the walls off piston and bore towards the moulded radius (no
  //    liquid holds them there at p = 0) and crease the U's concave bottom. On the walls below the crown's
  //    fillet P0 is what it was built to be (the mid-surface inextensible, its normals kept; the change of
  //    thickness, t |r / R_m - 1| < 0.1 mm, left out), so there the walls' radii must agree within half a wall
  //    (0.2 mm). How far the rubber slid along them, the crown's side, the U's crease and the piston's preload
  //    need not agree: P0 leaves out the fillets' in-plane stretch; the numbers are reported
  //    (docs/rolling-diaphragm.md).
  const auto xa_nodes = A.deformed_nodes(xa), xb_nodes = B.deformed_nodes(xb);
  const auto sva = A.nodal_stresses(xa), svb = B.nodal_stresses(xb);
  double wall_gap = 0, wall_slip = 0, fillet_gap = 0, vm_a = 0, vm_b = 0, J_b = 1;
  for (int i = 0; i < nn; ++i) {
    const Eigen::Vector2d& X = mounted.nodes[i];
    const double gap = (xa_nodes[i] - xb_nodes[i]).norm();
    if (X.y() < -2.5 && X.y() > -rd.skirt_length) {  // the walls below the crown's fillet
      wall_gap = std::max(wall_gap, std::abs(xa_nodes[i].x() - xb_nodes[i].x()));
      wall_slip = std::max(wall_slip, std::abs(xa_nodes[i].y() - xb_nodes[i].y()));
    }
    if (X.y() > -2.5 && X.x() < 6.5) fillet_gap = std::max(fillet_gap, gap);                  // the crown's side
    if (X.y() < -rd.skirt_length) {
      vm_a = std::max(vm_a, sva[i].von_mises);
      if (svb[i].von_mises > vm_b) vm_b = svb[i].von_mises, J_b = svb[i].J;
    }
  }
  EXPECT_LT(wall_gap, 0.5 * rd.wall_thickness) << "the walls of the two installed states part radially by " << wall_gap << " mm";
  EXPECT_TRUE(B.state_defect(xb).empty()) << B.state_defect(xb);
  std::cout << "installed at x = 0, p = 0 (0.4 mm wall): the walls' radii within " << wall_gap
            << " mm of each other, the rubber along them within " << wall_slip << " mm; the crown's side within " << fillet_gap << " mm; force on the held piston "
            << A.shaft_force(xa) << " N (prestrain) and " << B.shaft_force(xb) << " N (moulded hat); largest von Mises in "
            << "the U " << vm_a << " and " << vm_b << " MPa (J " << J_b << " there: its concave bottom creased); "
            << solves << " solves of the hat's continuation\n";
}
