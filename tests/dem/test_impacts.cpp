// Single-impact verification of the DEM (the whole solver, one or two grains): Hertz normal
// impacts and restitution (Chung & Ooi 2011 tests 1-3), oblique impact (test 4), spinning
// impacts (tests 6-7), rolling on a plane under CDT.
#include <gtest/gtest.h>

#include <cmath>

#include "tests/dem/dem_test_util.hpp"

namespace hdz {
namespace dem {
namespace {
using test::make_grains;
using test::Sphere;
using test::two_material_params;

double hertz_tc(double meff, double reff, double Eeff, double v) {
  return 2.8683 * std::pow(meff * meff / (reff * Eeff * Eeff * v), 0.2);
}
double hertz_dmax(double meff, double reff, double Eeff, double v) {
  return std::pow(15 * meff * v * v / (16 * Eeff * std::sqrt(reff)), 0.4);
}

// Tolerance 1 % (issue 3): the step is t_c / 400 so that the step-counted duration (error
// <= dt = 0.25 %) and the sampled maximum (error O((dt/t_c)^2)) are well inside it.
TEST(HertzImpact, GrainGrainTest1) {
  // Chung & Ooi test 1 (glass): E = 48 GPa, nu = 0.2, rho = 2800, R = 0.01 m, each sphere at 10 m/s.
  const double E = 4.8e10, nu = 0.2, rho = 2800, R = 0.01, v = 10;
  const double m = rho * 4.0 / 3.0 * M_PI * R * R * R;
  const double Ee = mixed_E(E, nu, E, nu), me = m / 2, re = R / 2, vrel = 2 * v;
  const double tc = hertz_tc(me, re, Ee, vrel);
  auto p = two_material_params(E, nu, rho, E, nu, 1.0, 0.0, 0.0, tc / 400);
  DemSolver s(p, make_grains({Sphere{{-R - 1e-6, 0, 0}, {v, 0, 0}, {}, R, rho},
                              Sphere{{R + 1e-6, 0, 0}, {-v, 0, 0}, {}, R, rho}}));
  const auto r = test::run_impact(s, false, 20000);
  EXPECT_NEAR(r.duration / tc, 1.0, 0.01);
  EXPECT_NEAR(r.max_overlap * R / hertz_dmax(me, re, Ee, vrel), 1.0, 0.01);
  const auto h = test::host_state(s);
  // Elastic: the spheres leave with their impact speeds (to the 1 % of the test).
  EXPECT_NEAR(h.v[1].x / v, 1.0, 0.01);
}

TEST(HertzImpact, GrainWallTest2) {
  // Chung & Ooi test 2: aluminium alloy (E = 70 GPa, nu = 0.33, rho = 2699) and magnesium alloy
  // (E = 40 GPa, nu = 0.35, rho = 1800) spheres, R = 0.1 m, 0.2 m/s onto a plane of the same material.
  struct M {
    double E, nu, rho;
  };
  for (M mat : {M{7e10, 0.33, 2699}, M{4e10, 0.35, 1800}}) {
    const double R = 0.1, v = 0.2;
    const double m = mat.rho * 4.0 / 3.0 * M_PI * R * R * R;
    const double Ee = mixed_E(mat.E, mat.nu, mat.E, mat.nu);
    const double tc = hertz_tc(m, R, Ee, v);
    auto p = two_material_params(mat.E, mat.nu, mat.rho, mat.E, mat.nu, 1.0, 0.0, 0.0, tc / 400);
    p.walls = {WallSpec::plane("bed", Vec3{0, 0, 0}, Vec3{0, 0, 1})};
    DemSolver s(p, make_grains({Sphere{{0, 0, R + 1e-7}, {0, 0, -v}, {}, R, mat.rho}}));
    const auto r = test::run_impact(s, true, 20000);
    EXPECT_NEAR(r.duration / tc, 1.0, 0.01);
    EXPECT_NEAR(r.max_overlap * R / hertz_dmax(m, R, Ee, v), 1.0, 0.01);
  }
}

// Chung & Ooi test 3: restitution of a sphere on a plane and of two spheres; the damping of SPEC
// §2 (LIGGGHTS form, with the sqrt(5/6) factor) gives the target e for the Hertzian spring.
// Tolerance 1 % (issue 3).
TEST(HertzImpact, RestitutionTest3) {
  const double E = 4.8e10, nu = 0.2, rho = 2800, R = 0.01, v = 3.0;
  const double m = rho * 4.0 / 3.0 * M_PI * R * R * R;
  for (double e : {0.1, 0.3, 0.5, 0.7, 0.9}) {
    const double tc = hertz_tc(m, R, mixed_E(E, nu, E, nu), v);
    auto p = two_material_params(E, nu, rho, E, nu, e, 0.0, 0.0, tc / 400);
    p.walls = {WallSpec::plane("bed", Vec3{0, 0, 0}, Vec3{0, 0, 1})};
    DemSolver s(p, make_grains({Sphere{{0, 0, R + 1e-7}, {0, 0, -v}, {}, R, rho},
                                Sphere{{0.5, 0, 0.5}, {-v, 0, 0}, {}, R, rho},
                                Sphere{{0.5 - 2 * R - 1e-6, 0, 0.5}, {0, 0, 0}, {}, R, rho}}));
    s.run(1500);
    const auto h = test::host_state(s);
    EXPECT_NEAR(h.v[0].z / v, e, 0.01 * e) << "wall, e = " << e;
    // two spheres, one at rest: relative rebound speed / approach speed
    EXPECT_NEAR((h.v[2].x - h.v[1].x) / v, -e, 0.01 * e) << "pair, e = " << e;
  }
}

// Chung & Ooi test 4: alumina (E = 380 GPa, nu = 0.23, rho = 4000), R = 2.5 mm, |v| = 3.9 m/s,
// mu = 0.092, e = 0.98, onto a plane of the same material; incidence theta from the normal.
struct ObliqueOut {
  double et, omega, tan_rebound;
};
ObliqueOut oblique(double theta_deg, double vn_override, double omega0, double vt_override) {
  const double E = 3.8e11, nu = 0.23, rho = 4000, R = 0.0025, mu = 0.092, e = 0.98;
  const double th = theta_deg * M_PI / 180;
  double vt = 3.9 * std::sin(th), vn = 3.9 * std::cos(th);
  if (vn_override > 0) {
    vn = vn_override;
    vt = vt_override;
  }
  const double m = rho * 4.0 / 3.0 * M_PI * R * R * R;
  const double tc = hertz_tc(m, R, mixed_E(E, nu, E, nu), vn);
  auto p = two_material_params(E, nu, rho, E, nu, e, mu, 0.0, tc / 400);
  p.rolling = RollingModel::none;
  p.walls = {WallSpec::plane("bed", Vec3{0, 0, 0}, Vec3{0, 0, 1})};
  DemSolver s(p, make_grains({Sphere{{0, 0, R + 1e-8}, {vt, 0, -vn}, {0, omega0, 0}, R, rho}}));
  test::run_impact(s, true, 40000);
  const auto h = test::host_state(s);
  ObliqueOut o;
  o.et = vt != 0 ? h.v[0].x / vt : h.v[0].x;
  o.omega = h.w[0].y;
  o.tan_rebound = (h.v[0].x - R * h.w[0].y) / h.v[0].z;  // contact-point tangential / normal
  return o;
}

// Full sliding: rigid-body impulse theory (Chung & Ooi eqs. for test 4); 2 % (issue 3). The
// angles are those with tan(theta) above 1.5 x the rigid-body sliding bound 3.5 mu (1+e) (= 32.5°),
// where the contact slides from start to end despite the tangential compliance.
TEST(ObliqueImpact, Test4FullSliding) {
  const double mu = 0.092, e = 0.98, R = 0.0025;
  for (double th : {50.0, 60.0, 70.0, 80.0, 85.0}) {
    const double t = std::tan(th * M_PI / 180), vn = 3.9 * std::cos(th * M_PI / 180);
    const ObliqueOut o = oblique(th, -1, 0, 0);
    EXPECT_NEAR(o.et / (1 - mu * (1 + e) / t), 1.0, 0.02) << th;
    // Friction on the contact point (-R z) pointing -x spins the sphere with +w_y (topspin).
    EXPECT_NEAR(o.omega / (2.5 * mu * (1 + e) * vn / R), 1.0, 0.02) << th;
    EXPECT_NEAR(o.tan_rebound / ((t - 3.5 * mu * (1 + e)) / e), 1.0, 0.02) << th;
  }
}

// Sticking range (small incidence): with no slip, Mindlin's tangential compliance makes the
// tangential response linear in the incidence (Maw, Barber & Fawcett 1976: the straight part of
// the psi2-psi1 curve), so tan(theta')/tan(theta) is the same at every small angle (2 %, the
// accuracy of test 4); the tangential loss stays below the Coulomb bound mu (1+e) v_n. At 5°
// and above the contact already slips in part (the ratio departs from the line).
TEST(ObliqueImpact, Test4StickingRange) {
  const double mu = 0.092, e = 0.98;
  const double ref = oblique(0.5, -1, 0, 0).tan_rebound / std::tan(0.5 * M_PI / 180);
  for (double th : {1.0, 2.0}) {
    const double t = std::tan(th * M_PI / 180);
    const ObliqueOut o = oblique(th, -1, 0, 0);
    EXPECT_NEAR(o.tan_rebound / t / ref, 1.0, 0.02) << th;
    EXPECT_GT(o.et, 1 - mu * (1 + e) / t) << th;
  }
  const ObliqueOut o5 = oblique(5.0, -1, 0, 0);
  EXPECT_LT(o5.tan_rebound / std::tan(5.0 * M_PI / 180), 0.98 * ref);  // microslip
}

// Chung & Ooi tests 6-7 (spinning impacts, alumina as test 4): normal speed 0.2 m/s with
// back- or top-spin (test 6: v_t = 0; test 7: v_t = 1 m/s and spin). While the contact point
// slides throughout, rigid-body theory gives V'_ct = V_ct - 3.5 mu (1+e) V_n sgn(V_ct) and
// R dw = 2.5 mu (1+e) V_n; 2 % as test 4.
TEST(SpinningImpact, Tests6And7) {
  const double mu = 0.092, e = 0.98, R = 0.0025, vn = 0.2;
  struct Case {
    double vt, w0;
  };
  for (Case c : {Case{0, 400}, Case{0, -400}, Case{0, 1200}, Case{1.0, 100}, Case{1.0, -600}}) {
    const ObliqueOut o = oblique(0, vn, c.w0, c.vt);
    const double vct = c.vt - R * c.w0;  // contact-point slip velocity before impact
    const double sgn = vct > 0 ? 1 : -1;
    const double j = mu * (1 + e) * vn;
    const double vt_after = c.vt - sgn * j;
    const double w_after = c.w0 + sgn * 2.5 * j / R;
    const double vx_after = c.vt == 0 ? o.et : o.et * c.vt;
    EXPECT_NEAR(vx_after, vt_after, 0.02 * std::fabs(vt_after)) << c.vt << " " << c.w0;
    EXPECT_NEAR(o.omega, w_after, 0.02 * std::fabs(w_after)) << c.vt << " " << c.w0;
  }
}

// A sphere rolling on a level plane under CDT decelerates at a = 5/7 mu_r g (from
// m a = F, I dw/dt = -R F - mu_r R m g, a = R dw/dt), whatever the stiffness: grain and wall
// 100x softer than SPEC so that 3,000 steps cover 30 ms. Tolerance 1 %: the initial
// tangential spring transient is excluded by fitting from 5 ms on.
TEST(Rolling, CdtDecelerationOnPlane) {
  const double R = 0.004, rho = 2650, g = 9.81, mu_r = 0.15, v0 = 0.3;
  auto p = DemParams::reference();
  p.materials[0].E = 7e8;
  p.materials[1].E = 7e9;
  p.gravity = Vec3{0, 0, -g};
  p.dt = 1e-5;
  p.walls = {WallSpec::plane("bed", Vec3{0, 0, 0}, Vec3{0, 0, 1})};
  const double m = rho * 4.0 / 3.0 * M_PI * R * R * R;
  const double Ee = mixed_E(7e8, 0.3, 7e9, 0.3);
  const double d_eq = std::pow(m * g / (4.0 / 3.0 * Ee * std::sqrt(R)), 2.0 / 3.0);
  DemSolver s(p, make_grains({Sphere{{0, 0.05, R - d_eq}, {v0, 0, 0}, {0, v0 / R, 0}, R, rho}}));
  std::vector<double> ts, vs;
  for (int k = 0; k < 30; ++k) {
    s.run(100);
    if (s.time() >= 0.005) {
      ts.push_back(s.time());
      vs.push_back(test::host_state(s).v[0].x);
    }
  }
  double st = 0, sv = 0, stt = 0, stv = 0;
  const double n = static_cast<double>(ts.size());
  for (std::size_t k = 0; k < ts.size(); ++k) {
    st += ts[k];
    sv += vs[k];
    stt += ts[k] * ts[k];
    stv += ts[k] * vs[k];
  }
  const double slope = (n * stv - st * sv) / (n * stt - st * st);
  EXPECT_NEAR(-slope / (5.0 / 7.0 * mu_r * g), 1.0, 0.01);
}

}  // namespace
}  // namespace dem
}  // namespace hdz
