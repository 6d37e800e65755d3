// Single-sphere settling from rest at eps = 1 (SPEC §6): one grain stepped by the DemSolver with the
// coupling's implicit drag (held beta, half kicks) in a quiescent unbounded fluid reaches the
// terminal velocity of the Dallavalle force balance. Newtonian (Re 0.007 ... 400), that speed is
// checked against the Stokes law and the standard drag curve (Schiller & Naumann); in the SPEC §3
// Herschel–Bulkley slurry the apparent-viscosity drag keeps a grain practically suspended above
// the model's yield criterion and lets it settle at a finite speed below it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "kernels/coupling/fluid_forces.hpp"
#include "src/coupling/drag_state.hpp"
#include "tests/dem/dem_test_util.hpp"

using namespace hdz;
using namespace hdz::coupling;

namespace {

constexpr double g0 = 9.81;
constexpr double rho_grain = 2650.0;  // SPEC §2

struct SettlingCase {
  double r = 1e-3;
  double rho_f = 1000.0;
  double mu = 1e-3;         // Newtonian viscosity (unused for the slurry)
  bool slurry = false;      // mu from the Herschel–Bulkley law at |u| / (2 r)
  cfd::HerschelBulkley hb;  // SPEC §3 values, capped regularization by default
};

double volume(double r) { return 4.0 / 3.0 * M_PI * r * r * r; }

/// Viscosity seen by the grain at slip speed u (host, through the fluid solver's law directly).
double host_mu(const SettlingCase& c, double u) {
  return c.slurry ? cfd::apparent_viscosity(c.hb, u / (2.0 * c.r)) : c.mu;
}

/// Dallavalle drag of SPEC §4 at eps = 1 written out independently of the kernel:
/// 1/2 C_d pi rho r^2 u^2, C_d = (0.63 + 4.8/sqrt(Re))^2, Re = 2 rho r u / mu.
double dallavalle_force(const SettlingCase& c, double u) {
  if (u <= 0.0) return 0.0;
  const double re = 2.0 * c.rho_f * c.r * u / host_mu(c, u);
  return 0.5 * std::pow(0.63 + 4.8 / std::sqrt(re), 2) * M_PI * c.rho_f * c.r * c.r * u * u;
}

/// Terminal velocity: bisection (in log u, 200 halvings: relative 1e-15) of drag = (rho_s - rho_f) V g.
double terminal_velocity(const SettlingCase& c) {
  const double W = (rho_grain - c.rho_f) * volume(c.r) * g0;
  double lo = 1e-14, hi = 1e3;
  for (int it = 0; it < 200; ++it) {
    const double mid = std::sqrt(lo * hi);
    (dallavalle_force(c, mid) > W ? hi : lo) = mid;
  }
  return std::sqrt(lo * hi);
}

/// Yield parameter Y = tau0 / (delta rho g 2 r) of a grain in the slurry.
double yield_parameter(const SettlingCase& c) { return c.hb.tau0 / ((rho_grain - c.rho_f) * g0 * 2.0 * c.r); }

/// The model's criterion: at u -> 0+ above the cap the drag tends to
/// 5.76 pi mu r u = 5.76 pi r (tau0 + kappa gdot^n) 2 r -> 11.52 pi r^2 tau0, which holds the net
/// weight 4/3 pi r^3 delta rho g when Y >= (4/3) / (2 * 11.52) = 1 / 17.28.
constexpr double yield_criterion_model = 1.0 / 17.28;

/// Shear rate below which the capped law is Newtonian with mu_max: (tau0 + kappa g^n) / g = mu_max.
double cap_shear_rate(const cfd::HerschelBulkley& hb) {
  double lo = 1e-12, hi = 1e6;
  for (int it = 0; it < 200; ++it) {
    const double mid = std::sqrt(lo * hi);
    ((hb.tau0 + hb.kappa * std::pow(mid, hb.n)) / mid > hb.mu_max ? lo : hi) = mid;
  }
  return std::sqrt(lo * hi);
}

/// One grain settling from rest through the DEM's own stepping with the coupling's drag path: the
/// buoyancy held in f_fluid, the Di Felice beta held over each exchange interval and taken
/// implicitly in every half kick (coupling::DragState::half_kick, through the DEM's HalfKick hook),
/// re-evaluated at every exchange from the grain's slip, as CoupledFluid::evaluate_grain_forces does; here
/// the fluid is quiescent and unbounded (u_f = 0, eps = 1, no partner mass: 1/m_f = 0). Step a twentieth of
/// the response time m / (dF/du) at u_t, an exchange every ten steps, 60 response times plus the free-fall
/// time m u_t / W. Returns the settling speed and the largest speed on the way.
struct Settled {
  double u = 0, u_max = 0;
  long steps = 0;
};
Settled settle_with_dem(const SettlingCase& c) {
  const double m = rho_grain * volume(c.r), ut = terminal_velocity(c);
  const double W = (rho_grain - c.rho_f) * volume(c.r) * g0;
  const double du = 1e-4 * ut;
  const double slope = (dallavalle_force(c, ut + du) - dallavalle_force(c, ut - du)) / (2.0 * du);
  const double dt = 0.05 * m / slope;
  const int interval = 10;
  const long exchanges = static_cast<long>(std::ceil((60.0 * m / slope + m * ut / W) / (interval * dt)));
  auto prm = dem::test::two_material_params(5e7, 0.3, rho_grain, 5e8, 0.3, 0.5, 0.5, 0.0, dt);
  prm.gravity = Vec3{0, 0, -g0};
  prm.track_dissipation = false;
  dem::DemSolver s(
      prm, dem::test::make_grains({dem::test::Sphere{{0, 0, 0}, {0, 0, 0}, {0, 0, 0}, c.r, rho_grain}}));
  auto drag = std::make_shared<coupling::DragState>(1);
  s.set_half_kick(drag);
  {
    auto ff = Kokkos::create_mirror_view_and_copy(HostSpace(), s.grains().f_fluid);
    store3(ff, 0, buoyancy(c.rho_f, volume(c.r), Vec3{0, 0, -g0}));
    Kokkos::deep_copy(s.grains().f_fluid, ff);
  }
  Settled out;
  for (long e = 0; e < exchanges; ++e) {
    auto v = Kokkos::create_mirror_view_and_copy(HostSpace(), s.grains().v);
    const double slip = norm(load3(v, 0));
    out.u_max = std::max(out.u_max, slip);
    auto S = Kokkos::create_mirror_view_and_copy(HostSpace(), drag->view());
    const double mu = c.slurry ? slurry_viscosity(c.hb, grain_shear_rate(slip, c.r)) : c.mu;
    S(0, coupling::DragState::beta) = di_felice_beta(1.0, c.rho_f, mu, c.r, slip);
    Kokkos::deep_copy(drag->view(), S);
    s.run(interval);
    out.steps += interval;
  }
  auto v = Kokkos::create_mirror_view_and_copy(HostSpace(), s.grains().v);
  out.u = -v(0, 2);
  return out;
}

/// Schiller & Naumann (1933): C_d = 24/Re (1 + 0.15 Re^0.687), Re < 800, within about 5 % of the
/// standard drag curve there (Clift, Grace & Weber 1978, ch. 5).
double schiller_naumann_cd(double re) { return 24.0 / re * (1.0 + 0.15 * std::pow(re, 0.687)); }

}  // namespace

TEST(CouplingSettling, TerminalVelocityNewtonianFromStokesToRe400) {
  // 1 mm quartz-density sphere in a water-density fluid; the viscosity sets Re_t.
  double re_min = 1e300, re_max = 0.0;
  for (double mu : {1.0, 0.1, 0.03, 0.01, 3e-3, 1.2e-3}) {
    SettlingCase c;
    c.mu = mu;
    const Settled st = settle_with_dem(c);
    const double ut = terminal_velocity(c);
    const double re = 2.0 * c.rho_f * c.r * st.u / mu;
    re_min = std::min(re_min, re);
    re_max = std::max(re_max, re);
    // 1. The solver's stepping ends on the model's force balance: the held-beta iteration has the
    // balance as its fixed point and 60 response times leave e^-60 of the transient, so only
    // round-off remains (measured below 1e-12); 1e-9. The grain never overshoots u_t (the drag
    // grows with the speed and the implicit kick cannot overshoot).
    EXPECT_NEAR(st.u / ut, 1.0, 1e-9) << "mu " << mu << " Re_t " << re;
    EXPECT_LE(st.u_max, ut * (1 + 1e-9)) << mu;
    // 2. The drag coefficient of that terminal state, C_d = W / (pi r^2 rho_f u^2 / 2), against
    // the independent references.
    const double W = (rho_grain - c.rho_f) * volume(c.r) * g0;
    const double cd = W / (0.5 * M_PI * c.r * c.r * c.rho_f * st.u * st.u);
    const double u_stokes = 2.0 * (rho_grain - c.rho_f) * g0 * c.r * c.r / (9.0 * mu);
    const double sn = schiller_naumann_cd(re);
    std::printf(
        "settling mu %.1e Pa s: Re_t %.4g, u_t %.6g m/s (%ld steps, %.1e from the balance), C_d %.4g, Stokes "
        "u %.6g m/s (ratio "
        "%.4f), "
        "Schiller-Naumann C_d %.4g (ratio %.4f)\n",
        mu, re, st.u, st.steps, st.u / ut - 1, cd, u_stokes, st.u / u_stokes, sn, cd / sn);
    if (re < 0.025) {
      // Creeping flow: Dallavalle's C_d Re = (4.8 + 0.63 sqrt(Re))^2 lies between 4.8^2 = 23.04 and
      // Stokes' 24 for Re < 0.025, so the speed lies between Stokes' and 24/23.04 of it (4.2 %
      // faster: the known creeping-flow constant of the Dallavalle form); at Re 0.007 measured
      // 1.0186.
      EXPECT_GT(st.u / u_stokes, 1.0) << mu;
      EXPECT_LT(st.u / u_stokes, 24.0 / 23.04) << mu;
    } else {
      // The standard curve: Dallavalle's form lies above Schiller-Naumann by 5-11 % for
      // 0.5 < Re < 30 and by 14-24 % for 100 < Re < 400 (the formulas compared; measured here
      // 5.5-11.2 % and 14.1-23.6 %), and SN is itself within about 5 % of the standard curve:
      // bands [0.95, 1.15] and [1.05, 1.30].
      const bool low = re < 50.0;
      EXPECT_GT(cd / sn, low ? 0.95 : 1.05) << mu;
      EXPECT_LT(cd / sn, low ? 1.15 : 1.30) << mu;
    }
  }
  EXPECT_LE(re_min, 0.01);
  EXPECT_GE(re_max, 300.0);
}

TEST(CouplingSettling, SlurryGrainsOfTheScenesStaySuspended) {
  // SPEC §3 slurry (tau0 = 180 Pa, kappa = 90 Pa s^n, n = 0.34, rho = 1600, capped at
  // mu_max = 1.6e4 Pa s): every grain of SPEC §2 (r = 2 ... 12 mm) has Y >> 0.048 (Beris et al.
  // 1985) and >> the model's 1/17.28.
  std::vector<SettlingCase> cases;
  for (double r : {2e-3, 4e-3, 6e-3, 12e-3}) {
    SettlingCase c;
    c.r = r;
    c.rho_f = 1600.0;
    c.slurry = true;
    cases.push_back(c);
  }
  std::vector<double> u;
  for (const SettlingCase& c : cases) u.push_back(settle_with_dem(c).u);
  const double gc = cap_shear_rate(cases[0].hb);
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const SettlingCase& c = cases[i];
    EXPECT_GT(yield_parameter(c), 10.0 * yield_criterion_model);
    // Below the criterion the regularized grain creeps at the Newtonian settling speed of a
    // fluid of viscosity mu_max, bounded by 2 r gdot_cap (it never shears the fluid past the
    // cap: at 2 r gdot_cap the drag 11.52 pi r^2 (tau0 + kappa gdot_cap^n) already exceeds the net
    // weight). For r = 4 mm that bound is 1.0e-4 m/s: 1 mm over the 10 s of a run.
    EXPECT_LT(u[i], 2.0 * c.r * gc) << c.r;
    const double u_cap = terminal_velocity(c);
    EXPECT_NEAR(u[i] / u_cap, 1.0, 1e-9) << c.r;  // as in the Newtonian test
    std::printf("slurry r %.0f mm: Y %.3f, u %.3e m/s, bound 2 r gdot_cap %.3e m/s\n", c.r * 1e3,
                yield_parameter(c), u[i], 2.0 * c.r * gc);
  }
}

TEST(CouplingSettling, SlurryYieldCriterionOfTheApparentViscosityDrag) {
  // Radii at Y = 1.05 Y_c and Y = 0.7 Y_c of the model's criterion Y_c = 1/17.28 = 0.0579
  // (Beris et al. 1985: 0.048 for a Bingham sphere in creeping flow; the Newtonian drag law with
  // the apparent viscosity at |u|/(2r) cannot see the yielded envelope's shape and comes out 21%
  // higher). Above the criterion the grain creeps below 2 r gdot_cap; below it, it settles at a
  // speed that shears the fluid at least ten times past the cap.
  SettlingCase base;
  base.rho_f = 1600.0;
  base.slurry = true;
  const double gc = cap_shear_rate(base.hb);
  std::vector<SettlingCase> cases;
  for (double Y : {1.05 * yield_criterion_model, 0.7 * yield_criterion_model}) {
    SettlingCase c = base;
    c.r = base.hb.tau0 / (Y * (rho_grain - c.rho_f) * g0 * 2.0);
    cases.push_back(c);
  }
  std::vector<double> u;
  for (const SettlingCase& c : cases) u.push_back(settle_with_dem(c).u);
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const double ut = terminal_velocity(cases[i]);
    // Where the drag is nearly plastic (F ~ u^0.34 at Y = 0.7 Y_c) the held beta converges by only
    // 1 - d ln F / d ln u per exchange: 2.7e-8 left (measured); 1e-6.
    EXPECT_NEAR(u[i] / ut, 1.0, 1e-6);
    std::printf("slurry Y %.4f (r %.3f m): u %.4e m/s, 2 r gdot_cap %.4e m/s\n", yield_parameter(cases[i]),
                cases[i].r, u[i], 2.0 * cases[i].r * gc);
  }
  EXPECT_LT(u[0], 2.0 * cases[0].r * gc);
  EXPECT_GT(u[1], 10.0 * 2.0 * cases[1].r * gc);
}
