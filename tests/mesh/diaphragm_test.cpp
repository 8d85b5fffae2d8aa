// Rolling and corrugated diaphragm cross-sections against hand-computed and analytic values.
#include <cmath>
#include <functional>
#include <iostream>
#include <numbers>

#include "helpers.hpp"
#include "mesh/corrugated_diaphragm.hpp"
#include "mesh/rolling_diaphragm.hpp"

namespace diaphragm::mesh {
namespace {

using namespace test;
constexpr double kPi = std::numbers::pi;

// Composite 10-point Gauss-Legendre of f over [a, b] split at `breaks` and into n pieces each.
double integrate(const std::function<double(double)>& f, std::vector<double> breaks, int n = 64) {
  static const double x[5] = {0.1488743389816312, 0.4333953941292472, 0.6794095682990244, 0.8650633666889845,
                              0.9739065285171717};
  static const double w[5] = {0.2955242247147529, 0.2692667193099963, 0.2190863625159820, 0.1494513491505806,
                              0.0666713443086881};
  double s = 0;
  for (std::size_t k = 0; k + 1 < breaks.size(); ++k)
    for (int i = 0; i < n; ++i) {
      const double a = breaks[k] + (breaks[k + 1] - breaks[k]) * i / n,
                   b = breaks[k] + (breaks[k + 1] - breaks[k]) * (i + 1) / n;
      const double c = 0.5 * (a + b), h = 0.5 * (b - a);
      for (int j = 0; j < 5; ++j) s += h * w[j] * (f(c - h * x[j]) + f(c + h * x[j]));
    }
  return s;
}

// Area and volume of revolution of a band of thickness t about a mid-curve z(x), x in [0, X], given by its
// slope and curvature: dA = (1 - kappa eta) d eta ds, so A = t L and
// V / 2 pi = t int r ds - t^3 / 12 int kappa n_r ds, with n_r ds = -z' dx and kappa ds = z'' / (1 + z'^2) dx.
struct Band {
  double area, volume;
};
Band band(double t, const std::function<double(double)>& zp, const std::function<double(double)>& zpp,
          const std::vector<double>& breaks) {
  const double L = integrate([&](double x) { return std::sqrt(1 + zp(x) * zp(x)); }, breaks);
  const double Ir = integrate([&](double x) { return x * std::sqrt(1 + zp(x) * zp(x)); }, breaks);
  const double Ik = integrate([&](double x) { return -zp(x) * zpp(x) / std::pow(1 + zp(x) * zp(x), 1.5); }, breaks);
  return {t * L, 2 * kPi * (t * Ir - t * t * t / 12 * Ik)};
}

TEST(RollingDiaphragm, DefaultsMirrorTheReferenceDesign) {
  const RollingDiaphragm rd;
  EXPECT_NO_THROW(rd.validate());
  EXPECT_NEAR(rd.effective_area(), kPi / 4 * 13 * 13, 1e-12);
  EXPECT_NEAR(rd.effective_area(), 133.6, 1.5);  // kv1 = 0.1336 cm^3/mm
  const Profile p = rd.profile();
  EXPECT_GT(area(p), 0);
  // Every role but `axis` appears once or more; the crown reaches the axis.
  for (int i = 0; i < kRoleCount; ++i) EXPECT_GT(tag_length(p, static_cast<Role>(i)), 0) << kRoleNames[i];
  EXPECT_NEAR(tag_length(p, Role::axis), rd.wall_thickness, 1e-14);
  EXPECT_NEAR(tag_length(p, Role::shaft), rd.piston_diameter / 2 - rd.fillet_radius, 1e-14);
  EXPECT_NEAR(tag_length(p, Role::clamp), 2 * (rd.flange_diameter - rd.bore_diameter) / 2 - 2 * rd.fillet_radius,
              1e-13);
  EXPECT_EQ(rd.describe().size(), 11u);
}

TEST(RollingDiaphragm, UniformThicknessGivesTheBandArea) {
  // With flange thickness = wall thickness and concentric fillets the section is a band of constant
  // thickness t about its mid-line (whose length is L), except for the flange beyond the bore fillet and the
  // axis end: area = t L exactly for the band part.
  RollingDiaphragm rd;
  const double t = rd.wall_thickness, rf = rd.fillet_radius, rp = rd.piston_diameter / 2, rb = rd.bore_diameter / 2;
  const double L_mid = (rp - rf) + kPi / 2 * (rf + t / 2) + (rd.piston_offset - rf + rd.skirt_length) +
                       kPi * (rb - rp - t) / 2 + (rd.skirt_length - rf) + kPi / 2 * (rf + t / 2) +
                       (rd.flange_diameter / 2 - rb - rf);
  EXPECT_NEAR(area(rd.profile()), t * L_mid, 1e-12);
}

TEST(RollingDiaphragm, SharpCornersWhenFilletIsZero) {
  RollingDiaphragm rd;
  rd.fillet_radius = 0;
  const Profile p = rd.profile();
  int arcs = 0;
  for (const Edge& e : p.edges) arcs += e.is_arc();
  EXPECT_EQ(arcs, 2);  // only the convolution
  rd.skirt_bonded = true;
  EXPECT_GT(tag_length(rd.profile(), Role::shaft), rd.skirt_length);
}

TEST(CorrugatedDiaphragm, DefaultsMirrorTheReferenceDesign) {
  const CorrugatedDiaphragm cd;
  EXPECT_NO_THROW(cd.validate());
  EXPECT_NEAR(cd.effective_area(), 572.2, 2.0);  // kv2 = 0.5722 cm^3/mm
  const Profile p = cd.profile();
  for (int i = 0; i < kRoleCount; ++i) EXPECT_GT(tag_length(p, static_cast<Role>(i)), 0) << kRoleNames[i];
  EXPECT_NEAR(tag_length(p, Role::shaft), cd.centre_plate_diameter / 2 - cd.fillet_radius, 1e-13);
  EXPECT_NEAR(tag_length(p, Role::clamp), 2 * (cd.clamp_width - cd.fillet_radius), 1e-13);
}

TEST(CorrugatedDiaphragm, FlatDiscIsACylinder) {
  CorrugatedDiaphragm cd;
  cd.corrugations = 0;
  const double R = cd.clamp_diameter / 2 + cd.clamp_width, t = cd.thickness;
  const Profile p = cd.profile();
  EXPECT_NEAR(area(p), R * t, 1e-12);
  EXPECT_LT(rel(volume_of_revolution(p), kPi * R * R * t), 1e-14);
}

// The exact shapes' faces are exact offsets: area and volume match the band formulas to rounding.
TEST(CorrugatedDiaphragm, CircularArcSectionMatchesTheAnalyticBand) {
  for (double depth : {0.5, -0.6}) {
    CorrugatedDiaphragm cd;
    cd.shape = CorrugationShape::circular_arc;
    cd.corrugations = 3;
    cd.corrugation_depth = depth;
    const auto [ra, rb] = cd.corrugated_zone();
    const double lambda = (rb - ra) / cd.corrugations, a = std::abs(depth), s = depth > 0 ? 1 : -1;
    const double phi = 2 * std::atan(2 * a / lambda), rho = lambda / 4 / std::sin(phi);
    // Mid-surface graph: concave arc, convex crest arc, concave arc per wave.
    auto local = [&](double x) {
      const double u = std::fmod(x - ra, lambda);
      const double xc = u < lambda / 4 ? 0 : (u < 3 * lambda / 4 ? lambda / 2 : lambda);
      return std::pair{u - xc, u < lambda / 4 || u >= 3 * lambda / 4};  // offset from the arc centre, concave?
    };
    auto zp = [&](double x) {
      if (x <= ra || x >= rb) return 0.0;
      const auto [dx, concave] = local(x);
      const double root = std::sqrt(rho * rho - dx * dx);
      return s * (concave ? dx / root : -dx / root);
    };
    auto zpp = [&](double x) {
      if (x <= ra || x >= rb) return 0.0;
      const auto [dx, concave] = local(x);
      const double k = rho * rho / std::pow(rho * rho - dx * dx, 1.5);
      return s * (concave ? k : -k);
    };
    std::vector<double> breaks{0.0};
    for (int k = 0; k < cd.corrugations; ++k)
      for (double f : {0.0, 0.25, 0.75}) breaks.push_back(ra + (k + f) * lambda);
    breaks.push_back(rb);
    breaks.push_back(cd.clamp_diameter / 2 + cd.clamp_width);
    const Band b = band(cd.thickness, zp, zpp, breaks);
    const Profile p = cd.profile();
    // Limited by the quadrature of the reference near the steep quarter points.
    EXPECT_LT(rel(area(p), b.area), 1e-10) << depth;
    EXPECT_LT(rel(volume_of_revolution(p), b.volume), 1e-10) << depth;
    for (double x : {ra + 0.1, ra + lambda / 2, rb - 0.3}) {
      const auto [dx, concave] = local(x);
      const double z =
          concave ? s * (rho - std::sqrt(rho * rho - dx * dx)) : depth - s * (rho - std::sqrt(rho * rho - dx * dx));
      EXPECT_NEAR(cd.mid_surface(x), z, 1e-12);
    }
  }
}

// Sinusoidal faces are arc splines through points of the exact offsets: close to the analytic band.
TEST(CorrugatedDiaphragm, SinusoidalSectionConvergesToTheAnalyticBand) {
  CorrugatedDiaphragm cd;
  const auto [ra, rb] = cd.corrugated_zone();
  const double lambda = (rb - ra) / cd.corrugations, d = cd.corrugation_depth, k = 2 * kPi / lambda;
  auto zp = [&](double x) { return x <= ra || x >= rb ? 0.0 : 0.5 * d * k * std::sin(k * (x - ra)); };
  auto zpp = [&](double x) { return x <= ra || x >= rb ? 0.0 : 0.5 * d * k * k * std::cos(k * (x - ra)); };
  const Band b = band(cd.thickness, zp, zpp, {0.0, ra, rb, cd.clamp_diameter / 2 + cd.clamp_width});
  double prev = 1;
  for (int pieces : {8, 16, 32}) {
    cd.pieces_per_wave = pieces;
    const Profile p = cd.profile();
    const double err = rel(area(p), b.area);
    std::cout << pieces << " arcs per wave: area error " << err << ", volume error "
              << rel(volume_of_revolution(p), b.volume) << "\n";
    EXPECT_LT(err, 1e-4 * std::pow(8.0 / pieces, 4)) << pieces;
    EXPECT_LT(rel(volume_of_revolution(p), b.volume), 1.5e-4 * std::pow(8.0 / pieces, 4)) << pieces;
    EXPECT_LT(err, prev / 8) << pieces;  // 3-point arcs: O(h^4) per unit length
    prev = err;
  }
  EXPECT_NEAR(cd.mid_surface(ra + lambda / 2), d, 1e-14);
}

TEST(CorrugatedDiaphragm, TrapezoidalSectionIsValidAndHasTheBandArea) {
  CorrugatedDiaphragm cd;
  cd.shape = CorrugationShape::trapezoidal;
  const Profile p = cd.profile();
  // Mid-curve length: flats and flanks less the fillets' tangent lengths plus their arcs.
  const auto [ra, rb] = cd.corrugated_zone();
  const double th = cd.flank_angle * kPi / 180, a = cd.corrugation_depth, rho = cd.corrugation_fillet;
  const int kinks = 4 * cd.corrugations;
  const double straight = (rb - ra) - 2 * cd.corrugations * a / std::tan(th) + 2 * cd.corrugations * a / std::sin(th);
  const double L =
      cd.clamp_diameter / 2 + cd.clamp_width - (rb - ra) + straight + kinks * (rho * th - 2 * rho * std::tan(th / 2));
  EXPECT_NEAR(area(p), cd.thickness * L, 1e-12);
  EXPECT_NEAR(cd.mid_surface(ra + (rb - ra) / cd.corrugations / 2), a, 1e-12);
}

TEST(CorrugatedDiaphragm, RigidParts) {
  const CorrugatedDiaphragm cd;
  const auto parts = cd.rigid_parts();
  ASSERT_EQ(parts.size(), 3u);
  EXPECT_EQ(parts[0].name, "centre_plate");
  EXPECT_EQ(parts[0].role, RigidRole::centre_plate);
  EXPECT_TRUE(parts[0].moves_with_shaft);
  // The membrane rests on the plate and the lower ring and touches the upper ring.
  EXPECT_NEAR(parts[0].closest_point(Vec2(5, 0)).distance, 0, 1e-15);
  EXPECT_NEAR(parts[1].closest_point(Vec2(17, 0)).distance, 0, 1e-15);
  EXPECT_NEAR(parts[2].closest_point(Vec2(17, cd.thickness)).distance, 0, 1e-15);
  EXPECT_NEAR(parts[2].closest_point(Vec2(17, 0)).distance, cd.thickness, 1e-15);  // below the upper ring: a gap
  EXPECT_NEAR(parts[1].closest_point(Vec2(17, 0.2)).distance, 0.2, 1e-15);
  EXPECT_NEAR(parts[0].closest_point(Vec2(5, -0.1)).distance, -0.1, 1e-15);  // inside the plate
}

}  // namespace
}  // namespace diaphragm::mesh
