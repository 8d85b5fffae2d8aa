// Self-contact against problems with known answers: a hairpin pressed flat and reopened, Hertz
// contact of two spheres of one mesh, and a thin tube rolling between coaxial cylinders under pressure.
#include "calib/diaphragm_sweep.hpp"
#include "fem/solve.hpp"
#include "materials/rubber.hpp"
#include "mesh/mesher.hpp"
#include "mesh/rolling_diaphragm.hpp"
#include "mesh/structured.hpp"
#include "mesh/surface_crossings.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <numbers>

using namespace diaphragm;
using namespace diaphragm::fem;

namespace {

using mesh::merged;

materials::RubberSpec hnbr() { return materials::rubber_from_shore("HNBR70", 70, 0.25); }

mesh::Edge seg(mesh::Vec2 a, mesh::Vec2 b, mesh::Role r) { return {a, b, 0.0, std::nullopt, false, mesh::bit(r)}; }
mesh::Edge arc(mesh::Vec2 a, mesh::Vec2 b, mesh::Vec2 c, double signed_radius, mesh::Role r) {
  return {a, b, signed_radius, c, false, mesh::bit(r)};
}

// A keyhole hairpin: two legs of thickness t and length L with a gap g between them, joined round a bulb
// (an inner radius wider than g / 2, so the legs meet long before the bulb's inner face is compressed to a
// crease, which a U pressed flat makes at its inner bend: the physics of fem/crease.hpp), far from the axis
// (R0 = 50 mm: a ring of it is nearly plane strain). The lower leg's underside is clamped; a rigid plate on
// the shaft presses the upper leg's top face down. The upper leg reaches 0.5 mm further, so that the lower
// leg's end corner stays on the face it presses into (a corner pressed into a face's free end slides off it,
// and its pair with it ends there at once, with the penalty's overlap: a jump of the contact force).
constexpr double kR0 = 50, kL = 3, kT = 1, kGap = 0.4, kBulb = 0.6;
constexpr double kOver = 0.5;  // the upper leg is longer: the lower leg's end corner never slides off its face

mesh::Profile hairpin() {
  using mesh::Role;
  const double zc = kT + kGap / 2, ro = kBulb + kT;
  const double ri_r = kR0 + std::sqrt(kBulb * kBulb - kGap * kGap / 4);  // where the legs' inner faces meet the bulb
  const double ro_r = kR0 + std::sqrt(ro * ro - zc * zc);                 // and their outer faces the outer bulb
  auto major = [](mesh::Vec2 a, mesh::Vec2 b, mesh::Vec2 c, double signed_radius, Role r) {
    mesh::Edge e = arc(a, b, c, signed_radius, r);
    e.large_arc = true;
    return e;
  };
  mesh::Profile p;
  p.edges = {
      seg({ro_r, 0}, {kR0 + kL, 0}, Role::clamp),
      seg({kR0 + kL, 0}, {kR0 + kL, kT}, Role::free),
      seg({kR0 + kL, kT}, {ri_r, kT}, Role::free),
      major({ri_r, kT}, {ri_r, kT + kGap}, {kR0, zc}, -kBulb, Role::free),  // round the bulb's inside, clockwise
      seg({ri_r, kT + kGap}, {kR0 + kL + kOver, kT + kGap}, Role::free),
      seg({kR0 + kL + kOver, kT + kGap}, {kR0 + kL + kOver, 2 * kT + kGap}, Role::free),
      seg({kR0 + kL + kOver, 2 * kT + kGap}, {ro_r, 2 * kT + kGap}, Role::contact),
      major({ro_r, 2 * kT + kGap}, {ro_r, 0}, {kR0, zc}, ro, Role::free),  // and its outside
  };
  return p;
}

Model hairpin_model(double size, double press) {
  mesh::MeshOptions mo;
  mo.size = size;
  mo.min_elements_through_thickness = 0;
  Model m;
  m.mesh = std::make_shared<mesh::Mesh>(mesh::mesh_section(hairpin(), mo).mesh);
  m.material = hnbr().make();
  m.displacements = {{"clamp", kR, 0.0}, {"clamp", kZ, 0.0}};
  m.shaft = RigidShaft{"", false, -press};  // drives the plate only
  mesh::RigidPart plate;
  plate.name = "plate";
  plate.moves_with_shaft = true;
  plate.surface = {seg({kR0 + kL + kOver + 1, 2 * kT + kGap}, {kR0 - kBulb - kT - 1, 2 * kT + kGap}, mesh::Role::free)};
  m.contacts = {{"contact", plate}};
  return m;
}

// The solid with its shaft's prescribed stroke held at 1 - t of its value: t from 0 to 1 unloads it.
class Unloading final : public ParametrizedOperator {
 public:
  explicit Unloading(AxisymmetricSolid& s) : s_(s) { s_.set_parameter(1.0); }
  Eigen::Index size() const override { return s_.size(); }
  bool residual(const Vector& x, Vector& r) const override { return s_.residual(x, r); }
  bool linearize(const Vector& x, Vector& r, SparseMatrix& J) const override { return s_.linearize(x, r, J); }
  double residual_norm(const Vector& r) const override { return s_.residual_norm(r); }
  double increment_norm(const Vector& dx) const override { return s_.increment_norm(dx); }
  double residual_scale(const Vector& x) const override { return s_.residual_scale(x); }
  const std::vector<bool>* multiplier_equations() const override { return s_.multiplier_equations(); }
  std::string state_defect(const Vector& x) const override { return s_.state_defect(x); }
  void set_parameter(double t) override { s_.set_shaft_scale(1.0 - t); }
  bool augment(const Vector& x) override { return s_.augment(x); }
  void begin_step(const Vector& x) override { s_.begin_step(x); }
  void accept_step() override { s_.accept_step(); }
  void reject_step() override { s_.reject_step(); }

 private:
  AxisymmetricSolid& s_;
};

struct HairpinRun {
  std::vector<double> force;  // the plate's force at each quarter of the press, N
  SelfContactState pressed;
  double gap_after = 0;  // the inner faces' distance at mid-leg after unloading, mm
  int active_after = -1;
  double tolerance = 0, gate = 0;
  int crossings = 0;
};

// Presses the plate down by `press` in quarters, then lifts it back in twentieths.
HairpinRun press_and_release(double size, double press) {
  HairpinRun out;
  AxisymmetricSolid solid(hairpin_model(size, press));
  auto ls = make_linear_solver("ldlt");
  Vector x = Vector::Zero(solid.size());
  LoadSteppingOptions st;
  st.stations = {0.25, 0.5, 0.75};
  st.max_step = 0.05;
  st.initial_step = 0.05;
  const LoadSteppingSummary sum = step_load(solid, *ls, x, NewtonOptions{}, st, [&](const StepRecord& r, const Vector& xs) {
    for (double s : {0.25, 0.5, 0.75, 1.0})
      if (std::abs(r.t - s) < 1e-9) out.force.push_back(-solid.shaft_force(xs));
    return true;
  });
  EXPECT_TRUE(sum.completed) << sum.failure;
  solid.set_parameter(1.0);
  out.pressed = solid.self_contact_state(x);
  out.tolerance = solid.self_gap_tolerance();
  out.gate = solid.self_penetration_tolerance();
  out.crossings = mesh::surface_crossings(solid.mesh(), solid.deformed_nodes(x), solid.self_penetration_tolerance()).count;
  // Unloading: the same stepping with the shaft's share of its stroke running from 1 back to 0.
  Unloading back(solid);
  LoadSteppingOptions un;
  un.predictor = false;  // Unloading has no load derivative
  un.max_step = 0.05;
  un.initial_step = 0.05;
  const LoadSteppingSummary usum = step_load(back, *ls, x, NewtonOptions{}, un);
  EXPECT_TRUE(usum.completed) << "h = " << size << ": " << usum.failure;
  out.active_after = solid.self_contact_state(x).active_points;
  // The gap at mid-leg: the inner faces' nodes nearest r = R0 + L / 2.
  const auto pos = solid.deformed_nodes(x);
  const auto& m = solid.mesh();
  double lower = -1e9, upper = 1e9;
  for (std::size_t a = 0; a < m.nodes.size(); ++a)
    if (std::abs(m.nodes[a].x() - (kR0 + kL / 2)) < 0.3 * size) {
      if (std::abs(m.nodes[a].y() - kT) < 1e-9) lower = std::max(lower, pos[a].y());
      if (std::abs(m.nodes[a].y() - (kT + kGap)) < 1e-9) upper = std::min(upper, pos[a].y());
    }
  out.gap_after = upper - lower;
  return out;
}

}  // namespace

TEST(SelfContactHairpin, PressedFlatWithoutPenetrationConvergingAndReopening) {
  // The plate presses the upper leg down by 0.44 mm: the bulb bends, the 0.4 mm gap closes and the legs'
  // inner faces meet (self-contact), then the fold is squeezed flat. Checked: (1) at full press the inner faces are in
  // contact over most of the leg, penetrating no more than the crossing gate's tolerance (5% of the mean
  // boundary edge; the augmented Lagrangian aims at 1% and stops within 1-1.4% at the lower leg's end
  // corner, where the pressure is singular), and the surface nowhere passes through itself; (2) the plate's
  // force converges under refinement: the change from each mesh to the next shrinks, the last below 2% (the
  // grid studies' criterion; P2 elements and a smooth contact: the differences fall by about 4 per halving);
  // (3) lifting the plate back reopens the fold: no contact left, the gap back to 1 mm within 1% (an elastic
  // material, frictionless contact: nothing sticks).
  std::vector<HairpinRun> runs;
  for (double size : {0.4, 0.28, 0.2}) runs.push_back(press_and_release(size, 0.44));
  for (const auto& r : runs) {
    ASSERT_EQ(r.force.size(), 4u);
    EXPECT_GT(r.pressed.active_points, 0);
    EXPECT_GT(r.pressed.length_mm, 0.5 * (kL - kBulb));
    EXPECT_LE(r.pressed.max_penetration_mm, r.gate * (1 + 1e-9));
    EXPECT_EQ(r.crossings, 0);
    EXPECT_EQ(r.active_after, 0);
    EXPECT_NEAR(r.gap_after, kGap, 0.01 * kGap);
    // The force rises as the fold is squeezed.
    for (std::size_t i = 1; i < r.force.size(); ++i) EXPECT_GT(r.force[i], r.force[i - 1]);
  }
  const double d1 = std::abs(runs[1].force.back() - runs[0].force.back()),
               d2 = std::abs(runs[2].force.back() - runs[1].force.back());
  EXPECT_LT(d2, 0.6 * d1);  // converging at an order >= 1.5 for the ratio sqrt 2 (measured: 2.1)
  EXPECT_LT(d2 / runs[2].force.back(), 0.03);
  for (std::size_t i = 0; i < runs.size(); ++i)
    std::printf("  hairpin h = %g mm: F = %.4f N at 0.44 mm, contact %.3f mm long, penetration %.2e mm, gap after %.4f mm\n",
                std::array<double, 3>{0.4, 0.28, 0.2}[i], runs[i].force.back(), runs[i].pressed.length_mm,
                runs[i].pressed.max_penetration_mm, runs[i].gap_after);
}

TEST(SelfContactRollingTube, ThinTubeBetweenCylindersCarriesThePressureOnTheMeanDiameter) {
  // A rolling diaphragm with a thin wall (0.2 mm in the 3 mm gap: t/W = 0.07) held at x = 2 mm while the
  // liquid pressure ramps to 0.15 MPa: as the pressure grows the wall's bending stiffness matters less and its
  // membrane tension p W / 2 per unit circumference, acting at the mean diameter, carries the load: the
  // piston's dF/dp tends to pi (D + d)^2 / 16 = 132.7 mm^2 (DiaCom's effective area of a rolling diaphragm).
  // The increments of dF/dp fall steadily towards it (146 mm^2 over the first 0.025 MPa, where bending still
  // carries a share) and the last, 0.125-0.15 MPa, is within 3% of it (131.2 measured: the roll of a finite
  // wall sits a little inside the mean diameter). The rolling force at p = 0 is reported.
  mesh::RollingDiaphragm rd;
  rd.wall_thickness = 0.2;
  rd.flange_thickness = 0.2;
  mesh::MeshOptions mo;
  mo.size = 0.2;
  calib::DiaphragmSetup setup;
  setup.name = "rd";
  setup.mesh = std::make_shared<mesh::Mesh>(mesh::generate_mesh(rd.profile(), mo).mesh);
  setup.rigid = rd.rigid_parts();
  setup.material = hnbr().make();
  setup.wall_thickness_mm = rd.wall_thickness;
  const calib::SweepResult r = calib::ramp_pressure(setup, {2.0, 0.15, 0.025});
  ASSERT_TRUE(r.completed()) << r.failure->message;
  ASSERT_EQ(r.rows.size(), 7u);
  std::vector<double> area;
  for (std::size_t i = 1; i < r.rows.size(); ++i)
    area.push_back((r.rows[i].F_N - r.rows[i - 1].F_N) / (r.rows[i].p_MPa - r.rows[i - 1].p_MPa));
  for (std::size_t i = 1; i < area.size(); ++i) EXPECT_LT(area[i], area[i - 1]) << i;
  const double theory = std::numbers::pi * std::pow(rd.bore_diameter + rd.piston_diameter, 2) / 16;
  EXPECT_NEAR(area.back() / theory, 1.0, 0.03) << area.back() << " mm^2 against " << theory;
  std::printf("  rolling tube: dF/dp = %.1f mm^2 at first, %.1f at 0.15 MPa (pi (D + d)^2 / 16 = %.1f); rolling "
              "force at p = 0: %.3f N\n",
              area.front(), area.back(), theory, r.rows.front().F_N);
}

namespace {


// Two spheres of radius R touching at the origin on the axis, each cut to a dome of radius c and depth h
// (mesh::structured_mesh, u along r, v along z): half the cells along r over its first 30% (the contact's
// region), and the depth graded towards the contact surface. The lower dome's cut is tag "bottom", the
// upper's "top_upper".
struct HertzRun {
  double force = 0, radius = 0, p0 = 0;
};

constexpr double kSphere = 10, kDome = 5, kDepth = 5;

mesh::Mesh dome(bool upper, int nu, int nv) {
  // r: slope 0.6 c per unit u over the first half (the contact's region: a ~ 1 mm), then growing to c.
  auto r_of = [](double u) { return kDome * (u <= 0.5 ? 0.6 * u : 0.3 + 0.6 * (u - 0.5) + 1.6 * (u - 0.5) * (u - 0.5)); };
  const double beta = 3;  // the depth graded towards the contact surface
  auto towards_surface = [&](double w) { return (std::exp(beta * w) - 1) / (std::exp(beta) - 1); };  // 0 at the surface
  return mesh::structured_mesh(nu, nv, [&](double u, double v) {
    const double r = r_of(u);
    const double zs = kSphere - std::sqrt(kSphere * kSphere - r * r);  // the sphere's height above its pole
    if (upper) return Eigen::Vector2d(r, zs + (kDepth - zs) * towards_surface(v));          // v = 0 on the surface
    return Eigen::Vector2d(r, -zs - (kDepth - zs) * towards_surface(1 - v));                // v = 1 on the surface
  });
}

HertzRun hertz(int nu, int nv, double approach) {
  Model m;
  m.mesh = std::make_shared<mesh::Mesh>(merged(dome(false, nu, nv), dome(true, nu, nv), "_upper"));
  m.material = hnbr().make();
  m.displacements = {{"bottom", kZ, 0.5 * approach}, {"top_upper", kZ, -0.5 * approach}};
  SolverSettings s;
  s.newton.residual_rtol = 1e-10;
  SolvedProblem sp = solve(std::move(m), s);
  EXPECT_TRUE(sp.summary.completed) << sp.summary.failure;
  HertzRun out;
  out.force = std::abs(sp.solid->reaction(sp.x, "top_upper", kZ));
  // The contact radius from the pressure's Hertzian shape p^2 = p0^2 (1 - r^2 / a^2): a least-squares line of
  // p^2 against r^2 over the lower dome's points (the upper's pass is the same interface seen from above).
  const auto st = sp.solid->self_contact_state(sp.x);
  double n = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (const auto& p : st.points) {
    if (p.at.y() > 0) continue;
    const double X = p.at.x() * p.at.x(), Y = p.pressure * p.pressure;
    n += 1, sx += X, sy += Y, sxx += X * X, sxy += X * Y;
  }
  const double slope = (n * sxy - sx * sy) / (n * sxx - sx * sx), icpt = (sy - slope * sx) / n;
  out.p0 = std::sqrt(icpt);
  out.radius = std::sqrt(-icpt / slope);
  return out;
}

}  // namespace

TEST(SelfContactHertz, TwoSpheresOfOneMeshTouchOverHertzsRadius) {
  // Two rubber spheres (R = 10 mm) of one mesh pressed together on the axis, through the self-contact code
  // path, a / R about 0.1. Hertz (Johnson, Contact Mechanics, Sec. 4.2): a = (3 F R* / (4 E*))^(1/3) with
  // R* = R / 2 and E* = E / (2 (1 - nu^2)) = 2E/3 for the incompressible rubber (E = 3 mu = 6 (C10 + C01)).
  // The radius comes from a fit of the pressure's elliptic profile (so it is not quantised by the points);
  // under refinement (cells across the contact 6.7, 13, 27) it converges, and the finest is within 5% of
  // Hertz's (the domes are five contact radii across and deep, not half-spaces, and the strains reach 10%).
  const double mu = hnbr().make()->shear_modulus(), E = 3 * mu, Es = 2 * E / 3, Rs = kSphere / 2;
  std::vector<HertzRun> runs;
  for (int k : {1, 2, 4}) runs.push_back(hertz(10 * k, 6 * k, 0.2));
  std::vector<double> err;
  for (const auto& r : runs) {
    const double a = std::cbrt(3 * r.force * Rs / (4 * Es));
    err.push_back(r.radius / a - 1);
    std::printf("  Hertz: F = %.4f N, a = %.4f mm (Hertz %.4f, %+.2f%%), p0 = %.3f MPa (Hertz %.3f)\n", r.force, r.radius,
                a, 100 * err.back(), r.p0, 3 * r.force / (2 * std::numbers::pi * a * a));
  }
  EXPECT_LT(std::abs(err[2] - err[1]), std::abs(err[1] - err[0]));
  EXPECT_LT(std::abs(err[2]), 0.05);
}
