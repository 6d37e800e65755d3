// Single-impact verification of the DEM (the whole solver, one or two grains): Hertz normal
// impacts and restitution (Chung & Ooi 2011 tests 1-3), oblique impact on a rigid plane (test 4:
// the published curves, the rigid-body sliding theory, the no-slip solution at small incidence),
// spinning impacts on a plane in full sliding, rolling on a plane under CDT.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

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

// Tolerance 1 % (required): the step is t_c / 400 so that the step-counted duration (error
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
  // (E = 40 GPa, nu = 0.35, rho = 1800) spheres, R = 0.1 m, 0.2 m/s onto a rigid plane (a wall of
  // infinite modulus: E* = E / (1 - nu^2), the grain's compliance alone).
  struct M {
    double E, nu, rho;
  };
  const double rigid = std::numeric_limits<double>::infinity();
  for (M mat : {M{7e10, 0.33, 2699}, M{4e10, 0.35, 1800}}) {
    const double R = 0.1, v = 0.2;
    const double m = mat.rho * 4.0 / 3.0 * M_PI * R * R * R;
    const double Ee = mat.E / (1 - mat.nu * mat.nu);
    EXPECT_EQ(mixed_E(mat.E, mat.nu, rigid, mat.nu), Ee);
    const double tc = hertz_tc(m, R, Ee, v);
    auto p = two_material_params(mat.E, mat.nu, mat.rho, rigid, mat.nu, 1.0, 0.0, 0.0, tc / 400);
    p.walls = {WallSpec::plane("bed", Vec3{0, 0, 0}, Vec3{0, 0, 1})};
    DemSolver s(p, make_grains({Sphere{{0, 0, R + 1e-7}, {0, 0, -v}, {}, R, mat.rho}}));
    const auto r = test::run_impact(s, true, 20000);
    EXPECT_NEAR(r.duration / tc, 1.0, 0.01);
    EXPECT_NEAR(r.max_overlap * R / hertz_dmax(m, R, Ee, v), 1.0, 0.01);
  }
}

// Chung & Ooi test 3: restitution of a sphere on a plane and of two spheres; the damping of SPEC
// §2 (LIGGGHTS form, with the sqrt(5/6) factor) gives the target e for the Hertzian spring.
// Tolerance 1 % (required).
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

// Chung & Ooi test 4: a sphere, R = 2.5 mm, |v| = 3.9 m/s, mu = 0.092, e = 0.98, onto a rigid plane
// (a wall of infinite modulus) at incidence theta from the normal, of aluminium oxide (E = 380 GPa,
// nu = 0.23, rho = 4000) or aluminium alloy (E = 70 GPa, nu = 0.33, rho = 2700).
struct ImpactMaterial {
  double E, nu, rho;
};
constexpr ImpactMaterial alumina{3.8e11, 0.23, 4000};
constexpr ImpactMaterial al_alloy{7.0e10, 0.33, 2700};

struct ObliqueOut {
  double et, omega, tan_rebound;
};
ObliqueOut oblique(double theta_deg, double vn_override, double omega0, double vt_override,
                   const ImpactMaterial& mat = alumina) {
  const double R = 0.0025, mu = 0.092, e = 0.98;
  const double rigid = std::numeric_limits<double>::infinity();
  const double th = theta_deg * M_PI / 180;
  double vt = 3.9 * std::sin(th), vn = 3.9 * std::cos(th);
  if (vn_override > 0) {
    vn = vn_override;
    vt = vt_override;
  }
  const double m = mat.rho * 4.0 / 3.0 * M_PI * R * R * R;
  const double tc = hertz_tc(m, R, mixed_E(mat.E, mat.nu, rigid, mat.nu), vn);
  auto p = two_material_params(mat.E, mat.nu, mat.rho, rigid, mat.nu, e, mu, 0.0, tc / 400);
  p.rolling = RollingModel::none;
  p.walls = {WallSpec::plane("bed", Vec3{0, 0, 0}, Vec3{0, 0, 1})};
  DemSolver s(p, make_grains({Sphere{{0, 0, R + 1e-8}, {vt, 0, -vn}, {0, omega0, 0}, R, mat.rho}}));
  test::run_impact(s, true, 40000);
  const auto h = test::host_state(s);
  ObliqueOut o;
  o.et = vt != 0 ? h.v[0].x / vt : h.v[0].x;
  o.omega = h.w[0].y;
  o.tan_rebound = (h.v[0].x - R * h.w[0].y) / h.v[0].z;  // contact-point tangential / normal
  return o;
}

// Full sliding: rigid-body impulse theory (Chung & Ooi eqs. for test 4); 2 % (required). The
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

// Chung & Ooi (2011) test 4, their figures of the tangential restitution v'_t / v_t, the rebound
// spin and the contact-point rebound angle against the incidence (Hertz-Mindlin no-slip, both
// materials), as digitized in the DEM benchmark data of KratosMultiphysics
// (DEMApplication/tests/DEM3D_chung_ooi_tests/test4_data/paper_data). hdz is run at each point's
// digitized abscissa, so only the reading of the ordinate enters. Tolerances from that reading and
// the measured differences: in full sliding (>= 30°) hdz equals the rigid-body theory to 1e-4
// (Test4FullSliding) and the digitized points sit 0.0011-0.0037 below it in e_t, 0.2-3.6 rad/s
// off in spin (half a per cent of the plotted 700 rad/s) and within 0.34° in rebound angle: bounds
// 0.005, 5 rad/s and 0.5°. Below 30° (microslip, where the curves bend) hdz differs by up to
// 0.0115 in e_t, 8.9 rad/s and 1.17° (the published rebound angles are given once for both
// materials; only the alumina ones are used): bounds 0.015, 10 rad/s and 1.5°. A tangential
// stiffness 12.5 % low moves e_t by 0.083 at 5° and the spin by 25 rad/s (tried); a friction
// coefficient 15 % off moves e_t by 0.023 at 50° (the sliding formula).
TEST(ObliqueImpact, Test4AgainstPublishedCurves) {
  struct Point {
    double theta, value;
  };
  const Point et_alumina[] = {{5.1683, 0.94811},  {10.1584, 0.68699}, {14.9901, 0.62438}, {20.0594, 0.61614},
                              {25.0495, 0.63427}, {30.1188, 0.68369}, {35.0297, 0.73723}, {40.0198, 0.78089},
                              {50.0, 0.84514},    {59.9802, 0.89292}, {69.9604, 0.93163}, {80.0198, 0.96623},
                              {85.0099, 0.98270}};
  const Point et_alloy[] = {{5.0891, 0.89868},  {10.0, 0.67133},    {15.0693, 0.61285}, {20.0594, 0.60873},
                            {24.9703, 0.63344}, {30.0396, 0.68287}, {35.0297, 0.73641}, {40.0198, 0.78007},
                            {49.9208, 0.84432}, {59.9802, 0.89127}, {70.0396, 0.93245}, {80.0990, 0.96623},
                            {84.9307, 0.98270}};
  const Point w_alumina[] = {{4.9507, 19.27},   {10.0789, 213.00}, {14.9704, 377.83}, {19.9408, 510.55},
                             {24.9112, 599.39}, {29.9606, 616.51}, {34.9310, 582.26}, {39.9803, 544.80},
                             {50.0, 457.03},    {60.0197, 357.49}, {69.9606, 246.18}, {80.0592, 126.30},
                             {85.0296, 63.15}};
  const Point w_alloy[] = {{4.9507, 35.32},   {9.9211, 223.70},  {14.9704, 389.60}, {20.0197, 519.11},
                           {24.9112, 599.39}, {30.0394, 617.58}, {34.8521, 582.26}, {39.9803, 544.80},
                           {50.0, 458.10},    {60.0197, 358.56}, {69.9606, 245.11}, {80.0592, 125.23},
                           {85.0296, 64.22}};
  const Point rebound_alumina[] = {{4.9010, 3.761},   {9.9588, -1.556},  {14.9346, -5.544}, {19.9876, -7.538},
                                   {24.9575, -7.538}, {29.9217, -3.550}, {34.9616, 3.429},  {39.9197, 11.571},
                                   {49.8336, 29.350}, {59.9871, 47.795}, {69.7422, 64.577}, {79.8218, 78.701},
                                   {84.7833, 84.517}};
  const auto sliding = [](double theta) { return theta >= 30.0; };
  double worst_et = 0, worst_w = 0, worst_angle = 0;
  for (const auto* mat : {&alumina, &al_alloy}) {
    const Point* et = mat == &alumina ? et_alumina : et_alloy;
    const Point* w = mat == &alumina ? w_alumina : w_alloy;
    for (int k = 0; k < 13; ++k) {
      const ObliqueOut o = oblique(et[k].theta, -1, 0, 0, *mat);
      const double d = o.et - et[k].value;
      worst_et = std::max(worst_et, std::fabs(d));
      EXPECT_NEAR(d, 0.0, sliding(et[k].theta) ? 0.005 : 0.015)
          << "e_t at " << et[k].theta << "° E " << mat->E;
      // hdz spins the sphere with +w_y (topspin); the figure plots the magnitude with a minus sign.
      const ObliqueOut ow = oblique(w[k].theta, -1, 0, 0, *mat);
      worst_w = std::max(worst_w, std::fabs(ow.omega - w[k].value));
      EXPECT_NEAR(ow.omega, w[k].value, sliding(w[k].theta) ? 5.0 : 10.0)
          << "spin at " << w[k].theta << "° E " << mat->E;
    }
  }
  for (const Point& p : rebound_alumina) {
    const double angle = std::atan(oblique(p.theta, -1, 0, 0).tan_rebound) * 180 / M_PI;
    worst_angle = std::max(worst_angle, std::fabs(angle - p.value));
    EXPECT_NEAR(angle, p.value, sliding(p.theta) ? 0.5 : 1.5) << "rebound angle at " << p.theta << "°";
  }
  std::printf(
      "test 4 against Chung & Ooi: largest |difference| e_t %.4f, spin %.2f rad/s, rebound angle %.3f°\n",
      worst_et, worst_w, worst_angle);
}

// Sticking range (small incidence): the contact does not slip, so the tangential motion of the
// contact point is the linear oscillator of the no-slip Hertz-Mindlin spring of SPEC §2,
// (m / 3.5) du/dt = -k_t(delta) xi - gamma_t u, dxi/dt = u (3.5 = 1 + m R^2 / I), driven by the
// Hertz normal impact m d^2 delta/dt^2 = -(k_n delta + gamma_n d delta/dt) (Maw, Barber & Fawcett
// 1976 with this model's spring): u'/u is the same at every small angle, and follows from these
// equations integrated here by RK4 (2000 steps per contact; 20000 change it by 2e-9).
// Measured: hdz 0.985943 at 0.5-3°, the integration 0.985585 (the same at tc/1600); bound 1e-3 in
// e_t. The published 5° point (Test4AgainstPublishedCurves) is already in microslip.
double no_slip_tangential_ratio(const ImpactMaterial& mat) {
  const double R = 0.0025, vn0 = 3.9, e = 0.98;
  const double m = mat.rho * 4.0 / 3.0 * M_PI * R * R * R, I = 0.4 * m * R * R;
  const double Es = mat.E / (1 - mat.nu * mat.nu), Gs = mat.E / (2 * (2 - mat.nu) * (1 + mat.nu));
  const double beta = std::log(e) / std::sqrt(std::log(e) * std::log(e) + M_PI * M_PI);
  const double damp = -2 * std::sqrt(5.0 / 6.0) * beta;
  // y = (delta, d delta/dt, xi, u)
  const auto rhs = [&](const double* y, double* d) {
    const double s = std::sqrt(R * std::max(y[0], 0.0));
    const double kn = 4.0 / 3.0 * Es * s, Sn = 2 * Es * s, kt = 8 * Gs * s;
    d[0] = y[1];
    d[1] = -(kn * y[0] + damp * std::sqrt(Sn * m) * y[1]) / m;
    d[2] = y[3];
    d[3] = (-kt * y[2] - damp * std::sqrt(kt * m) * y[3]) * (1 / m + R * R / I);
  };
  const double tc = hertz_tc(m, R, Es, vn0);
  const int n = 2000;
  const double h = 1.5 * tc / n;
  double y[4] = {0, vn0, 0, 1.0};
  for (int k = 0; k < n; ++k) {
    double k1[4], k2[4], k3[4], k4[4], t[4];
    rhs(y, k1);
    for (int i = 0; i < 4; ++i) t[i] = y[i] + 0.5 * h * k1[i];
    rhs(t, k2);
    for (int i = 0; i < 4; ++i) t[i] = y[i] + 0.5 * h * k2[i];
    rhs(t, k3);
    for (int i = 0; i < 4; ++i) t[i] = y[i] + h * k3[i];
    rhs(t, k4);
    for (int i = 0; i < 4; ++i) y[i] += h / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
    if (y[0] <= 0 && k > 10) return y[3];
  }
  return std::nan("");
}

TEST(ObliqueImpact, Test4StickingRange) {
  const double r = no_slip_tangential_ratio(alumina);
  const double et_ref = 1 + (r - 1) / 3.5;  // v'_t = v_t + (u' - u) / 3.5
  for (double th : {0.5, 1.0, 2.0, 3.0}) {
    const ObliqueOut o = oblique(th, -1, 0, 0);
    EXPECT_NEAR(o.et, et_ref, 1e-3) << th;
    // rebound angle of the contact point: tan(theta') = (u'/u) tan(theta) / e
    EXPECT_NEAR(o.tan_rebound / std::tan(th * M_PI / 180), r / 0.98, 2e-3) << th;
  }
  std::printf("no-slip tangential ratio u'/u = %.6f, e_t = %.6f\n", r, et_ref);
}

// Spinning impacts on a rigid plane in full sliding (alumina as test 4, normal speed 0.2 m/s,
// back- or top-spin, with and without a tangential speed; the configurations of Chung & Ooi's
// tests 6 and 7 are not run here). While the contact point slides throughout, rigid-body theory
// gives V'_ct = V_ct - 3.5 mu (1+e) V_n sgn(V_ct) and R dw = 2.5 mu (1+e) V_n; 2 % as test 4.
TEST(SpinningImpact, SlidingSpinOnPlaneFollowsRigidBodyTheory) {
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
