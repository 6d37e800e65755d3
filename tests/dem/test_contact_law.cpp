// Unit tests of the contact law alone (kernels/dem/hertz_mindlin.hpp) and of the wall geometry
// (kernels/dem/wall_geometry.hpp) against their closed forms.
#include <gtest/gtest.h>

#include <cmath>

#include "kernels/dem/hertz_mindlin.hpp"
#include "kernels/dem/wall_geometry.hpp"

namespace hdz {
namespace dem {
namespace {

PairCoeff coeff(double e, double mu, double mu_r) {
  PairCoeff c;
  c.E_eff = mixed_E(70e9, 0.3, 70e9, 0.3);
  c.G_eff = mixed_G(70e9, 0.3, 70e9, 0.3);
  c.beta = restitution_beta(e);
  c.mu = mu;
  c.mu_r = mu_r;
  return c;
}

ContactState state(double delta) {
  ContactState s;
  s.en = Vec3{0, 0, 1};
  s.delta = delta;
  s.ri = s.rj = 0.004;
  s.reff = 0.002;
  s.meff = 0.5 * 2650 * 4.0 / 3.0 * M_PI * std::pow(0.004, 3);
  return s;
}

// The kernel runs on the host here: it is a plain inline function of the pair's state.
TEST(ContactLaw, MixingRulesAndBeta) {
  // 1/E* = 2(1-nu^2)/E for equal materials; 1/G* = 4(2-nu)(1+nu)/E.
  EXPECT_NEAR(mixed_E(70e9, 0.3, 70e9, 0.3), 70e9 / (2 * 0.91), 1e-6 * 70e9);
  EXPECT_NEAR(mixed_G(70e9, 0.3, 70e9, 0.3), 70e9 / (4 * 1.7 * 1.3), 1e-6 * 70e9);
  // grain-wall pair of SPEC (70 / 700 GPa)
  EXPECT_NEAR(mixed_E(70e9, 0.3, 700e9, 0.3), 1.0 / (0.91 / 70e9 + 0.91 / 700e9), 1.0);
  EXPECT_DOUBLE_EQ(restitution_beta(1.0), 0.0);
  const double le = std::log(0.4);
  EXPECT_NEAR(restitution_beta(0.4), le / std::sqrt(le * le + M_PI * M_PI), 1e-15);
}

TEST(ContactLaw, HertzNormalForceAndDamping) {
  const PairCoeff c = coeff(0.4, 0.7, 0.0);
  for (double delta : {1e-7, 1e-6, 1e-5}) {
    ContactState s = state(delta);
    Vec3 sh{}, ro{};
    ContactResult r = hertz_mindlin(c, s, 1e-7, RollingModel::none, sh, ro);
    const double fn = 4.0 / 3.0 * c.E_eff * std::sqrt(s.reff) * std::pow(delta, 1.5);
    EXPECT_NEAR(r.F.z, fn, 1e-12 * fn);
    EXPECT_NEAR(r.fn_elastic, fn, 1e-12 * fn);
    EXPECT_DOUBLE_EQ(r.F.x, 0.0);
    // Approaching at 1 m/s (v_n = -1): damping adds gamma_n.
    s.vi = Vec3{0, 0, -1};
    r = hertz_mindlin(c, s, 1e-7, RollingModel::none, sh, ro);
    const double Sn = 2 * c.E_eff * std::sqrt(s.reff * delta);
    const double gn = -2 * std::sqrt(5.0 / 6.0) * c.beta * std::sqrt(Sn * s.meff);
    EXPECT_NEAR(r.F.z, fn + gn, 1e-12 * (fn + gn));
    EXPECT_NEAR(r.diss.normal, gn * 1e-7, 1e-12 * gn * 1e-7);
  }
}

TEST(ContactLaw, TangentialSpringAndCoulombLimit) {
  const PairCoeff c = coeff(0.4, 0.7, 0.0);
  ContactState s = state(1e-6);
  const double kt = 8 * c.G_eff * std::sqrt(s.reff * s.delta);
  const double fn = 4.0 / 3.0 * c.E_eff * std::sqrt(s.reff) * std::pow(s.delta, 1.5);
  // Small spring, at rest: elastic F_t = -k_t xi; a normal component of xi is projected out.
  Vec3 sh{1e-9, 0, 3e-9}, ro{};
  ContactResult r = hertz_mindlin(c, s, 1e-7, RollingModel::none, sh, ro);
  EXPECT_NEAR(r.F.x, -kt * 1e-9, 1e-12 * kt * 1e-9);
  EXPECT_DOUBLE_EQ(sh.z, 0.0);
  // Torques -r en x F_t on both grains.
  EXPECT_NEAR(r.Ti.y, -s.ri * (-kt * 1e-9), 1e-20);
  EXPECT_NEAR(r.Tj.y, -s.rj * (-kt * 1e-9), 1e-20);
  // Large spring: on the cone, |F_t| = mu F_n, and the spring carries exactly that force.
  sh = Vec3{1e-5, 2e-5, 0};
  r = hertz_mindlin(c, s, 1e-7, RollingModel::none, sh, ro);
  const double ft = std::sqrt(r.F.x * r.F.x + r.F.y * r.F.y);
  EXPECT_NEAR(ft, 0.7 * fn, 1e-12 * fn);
  EXPECT_NEAR(kt * norm(sh), 0.7 * fn, 1e-12 * fn);
  EXPECT_LT(r.F.x, 0.0);  // opposes the spring's direction
  EXPECT_GT(r.diss.sliding, 0.0);
}

TEST(ContactLaw, RollingCdtAndEpsd2) {
  // Frictionless, so that the spin's slip at the contact point adds no tangential torque.
  const PairCoeff c = coeff(0.4, 0.0, 0.15);
  ContactState s = state(1e-6);
  const double fn = 4.0 / 3.0 * c.E_eff * std::sqrt(s.reff) * std::pow(s.delta, 1.5);
  // CDT: |M| = mu_r R* k_n delta along -w_rel (tangential part), torsion removed.
  s.wi = Vec3{3, 0, 4};  // torsion part along en = z is removed after normalising by |w_rel|
  Vec3 sh{}, ro{};
  ContactResult r = hertz_mindlin(c, s, 1e-7, RollingModel::cdt, sh, ro);
  const double M = 0.15 * s.reff * fn;
  EXPECT_NEAR(r.Ti.x, -M * 3.0 / 5.0, 1e-12 * M);
  EXPECT_NEAR(r.Ti.z, 0.0, 1e-20);
  EXPECT_NEAR(r.Tj.x, M * 3.0 / 5.0, 1e-12 * M);
  // EPSD2: spring k_r = k_t R*^2 accumulates -k_r w dt, capped at mu_r R* k_n delta.
  s.wi = Vec3{1e-3, 0, 0};
  const double kt = 8 * c.G_eff * std::sqrt(s.reff * s.delta);
  const double kr = kt * s.reff * s.reff;
  ro = Vec3{};
  r = hertz_mindlin(c, s, 1e-7, RollingModel::epsd2, sh, ro);
  EXPECT_NEAR(ro.x, -kr * 1e-3 * 1e-7, 1e-12 * kr * 1e-10);
  EXPECT_DOUBLE_EQ(r.Ti.x, ro.x);
  s.wi = Vec3{1e6, 0, 0};
  r = hertz_mindlin(c, s, 1e-7, RollingModel::epsd2, sh, ro);
  EXPECT_NEAR(norm(ro), M, 1e-12 * M);
  EXPECT_GT(r.diss.rolling, 0.0);
}

TEST(WallGeometry, PlaneAndBoxFacesEdgesCorners) {
  WallGeom p;
  p.kind = WallKind::plane;
  p.p = Vec3{0, 0, 0};
  p.n = Vec3{0, 0, 1};
  Vec3 en;
  EXPECT_NEAR(wall_overlap(p, Vec3{0.3, 0.2, 0.003}, 0.004, en), 0.001, 1e-15);
  EXPECT_EQ(en.z, 1.0);
  WallGeom b;
  b.kind = WallKind::box;
  b.lo = Vec3{1, 0, 0};
  b.hi = Vec3{1.045, 0.1, 0.12};
  // face
  EXPECT_NEAR(wall_overlap(b, Vec3{0.997, 0.05, 0.05}, 0.004, en), 0.001, 1e-12);
  EXPECT_NEAR(en.x, -1.0, 1e-15);
  // edge (crest, upstream): distance sqrt(2) * 0.002
  const double d = 0.002;
  EXPECT_NEAR(wall_overlap(b, Vec3{1 - d, 0.05, 0.12 + d}, 0.004, en), 0.004 - std::sqrt(2.0) * d, 1e-12);
  EXPECT_NEAR(en.x, -1 / std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(en.z, 1 / std::sqrt(2.0), 1e-12);
  // corner
  EXPECT_NEAR(wall_overlap(b, Vec3{1 - d, -d, 0.12 + d}, 0.004, en), 0.004 - std::sqrt(3.0) * d, 1e-12);
  // centre inside (deep): pushed out through the nearest face (the crest)
  EXPECT_NEAR(wall_overlap(b, Vec3{1.02, 0.05, 0.119}, 0.004, en), 0.005, 1e-12);
  EXPECT_NEAR(en.z, 1.0, 1e-15);
}

}  // namespace
}  // namespace dem
}  // namespace hdz
