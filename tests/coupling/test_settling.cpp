// Single-sphere settling from rest at eps = 1 (SPEC §6): the grain's motion under drag, buoyancy
// and gravity integrated on the device reaches the terminal velocity of the Dallavalle force
// balance (Newtonian fluid, Re 0.08 ... 1400), and in the SPEC §3 Herschel–Bulkley slurry the
// apparent-viscosity drag keeps a grain practically suspended above the model's yield criterion and
// lets it settle at a finite speed below it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "kernels/coupling/fluid_forces.hpp"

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
  double dt = 0.0;
  long steps = 0;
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

/// Step and duration of the explicit integration: dt a twentieth of the shortest response time
/// m / (dF/du) met on the way to u_t (explicit Euler is stable below 2), duration 30 response
/// times at u_t (transient e^-30) plus the free-fall time m u_t / W.
void choose_step(SettlingCase& c) {
  const double m = rho_grain * volume(c.r), ut = terminal_velocity(c);
  const double W = (rho_grain - c.rho_f) * volume(c.r) * g0;
  double slope_max = 0.0, slope_t = 0.0;
  for (int k = 0; k <= 400; ++k) {
    const double u = ut * std::pow(10.0, -8.0 + 8.2 * k / 400.0);
    const double du = 1e-4 * u;
    const double s = (dallavalle_force(c, u + du) - dallavalle_force(c, u - du)) / (2.0 * du);
    slope_max = std::max(slope_max, s);
  }
  {
    const double du = 1e-4 * ut;
    slope_t = (dallavalle_force(c, ut + du) - dallavalle_force(c, ut - du)) / (2.0 * du);
  }
  c.dt = 0.05 * m / slope_max;
  const double T = 30.0 * m / slope_t + m * ut / W;
  c.steps = static_cast<long>(std::ceil(T / c.dt));
}

/// Integrate every case on the device: m du/dt = F^d(eps = 1) + F^b + m g, from rest, explicit
/// Euler; returns the settling speeds at the end.
std::vector<double> settle(const std::vector<SettlingCase>& cases) {
  const int n = static_cast<int>(cases.size());
  Kokkos::View<SettlingCase*, HostSpace> hc("hdz::test::cases", n);
  for (int i = 0; i < n; ++i) hc(i) = cases[i];
  auto dc = Kokkos::create_mirror_view_and_copy(MemSpace(), hc);
  Kokkos::View<double*, MemSpace> out("hdz::test::settling_speed", n);
  Kokkos::parallel_for(
      "hdz::test::settle", Kokkos::RangePolicy<ExecSpace>(0, n), KOKKOS_LAMBDA(int i) {
        const SettlingCase c = dc(i);
        const double V = 4.0 / 3.0 * M_PI * c.r * c.r * c.r, m = 2650.0 * V;
        const Vec3 g{0.0, 0.0, -9.81}, uf{0.0, 0.0, 0.0};
        Vec3 u{0.0, 0.0, 0.0};
        for (long k = 0; k < c.steps; ++k) {
          const double mu = c.slurry ? slurry_viscosity(c.hb, grain_shear_rate(norm(u), c.r)) : c.mu;
          const Vec3 f = di_felice_drag(uf, u, 1.0, c.rho_f, mu, c.r) + buoyancy(c.rho_f, V, g) + m * g;
          u = u + (c.dt / m) * f;
        }
        out(i) = -u.z;
      });
  auto h = Kokkos::create_mirror_view_and_copy(HostSpace(), out);
  return std::vector<double>(h.data(), h.data() + n);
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

}  // namespace

TEST(CouplingSettling, TerminalVelocityNewtonianFromRe01To1000) {
  // 1 mm quartz-density sphere in a water-density fluid; the viscosity sets Re_t.
  std::vector<SettlingCase> cases;
  for (double mu : {0.3, 0.1, 0.03, 0.01, 3e-3, 1e-3, 4e-4}) {
    SettlingCase c;
    c.mu = mu;
    choose_step(c);
    cases.push_back(c);
  }
  const std::vector<double> u = settle(cases);
  double re_min = 1e300, re_max = 0.0;
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const double ut = terminal_velocity(cases[i]);
    const double re = 2.0 * cases[i].rho_f * cases[i].r * ut / cases[i].mu;
    re_min = std::min(re_min, re);
    re_max = std::max(re_max, re);
    // The target is 2%. The explicit step has the exact force balance as its fixed point and the run
    // lasts 30 response times (transient e^-30), so what remains is the bisection's 1e-15 and the
    // sum of round-off over <= 1e6 steps: 1e-6 is the stated tolerance, far inside 2%.
    EXPECT_NEAR(u[i] / ut, 1.0, 1e-6)
        << "mu " << cases[i].mu << " Re_t " << re << " steps " << cases[i].steps;
    std::printf("settling mu %.1e Pa s: Re_t %.3g, u_t %.6g m/s, integrated %.6g m/s (%ld steps)\n",
                cases[i].mu, re, ut, u[i], cases[i].steps);
  }
  EXPECT_LE(re_min, 0.1);
  EXPECT_GE(re_max, 1000.0);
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
    choose_step(c);
    cases.push_back(c);
  }
  const std::vector<double> u = settle(cases);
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
    EXPECT_NEAR(u[i] / u_cap, 1.0, 1e-6) << c.r;  // as in the Newtonian test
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
    choose_step(c);
    cases.push_back(c);
  }
  const std::vector<double> u = settle(cases);
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const double ut = terminal_velocity(cases[i]);
    EXPECT_NEAR(u[i] / ut, 1.0, 1e-6);
    std::printf("slurry Y %.4f (r %.3f m): u %.4e m/s, 2 r gdot_cap %.4e m/s\n", yield_parameter(cases[i]),
                cases[i].r, u[i], 2.0 * cases[i].r * gc);
  }
  EXPECT_LT(u[0], 2.0 * cases[0].r * gc);
  EXPECT_GT(u[1], 10.0 * 2.0 * cases[1].r * gc);
}
