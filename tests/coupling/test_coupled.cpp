// The coupled exchange (src/coupling/coupled_fluid.hpp) driving a DemSolver and a FluidSolver:
// momentum exchanged exactly, stability of the implicit drag in a dense suspension where
// beta dt / m is far above 1, terminal settling of one sphere through the whole chain (deposit,
// fluid step, interpolation, drag, implicit kicks), and a bit-identical restart.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "kernels/coupling/fluid_forces.hpp"
#include "src/coupling/coupled_fluid.hpp"
#include "tests/coupling/coupled_test_util.hpp"
#include "tests/dem/dem_test_util.hpp"

using namespace hdz;
using namespace hdz::coupling;

using namespace hdz::coupling::test;

TEST(CouplingStep, MomentumIsExchangedExactlyAndTheStiffDragStaysBounded) {
  const double L = 0.08, r = 0.003, dt = 2e-5;
  const int N = 1000;  // solid fraction 1000 * 1.13e-7 / 5.12e-4 = 0.22
  auto prm = dem::test::two_material_params(5e7, 0.3, 2650, 5e8, 0.3, 0.5, 0.5, 0.0, dt);
  prm.track_dissipation = false;
  dem::DemSolver dem(prm, dem::test::make_grains(suspension(N, L, r, 7)));
  CouplingParams cp;
  cp.interval = 10;
  cp.smoothing.bandwidth = 0.01;
  CoupledFluid cf(box_fluid(8, L, 500.0, true, Vec3{0, 0, 0}), cp);
  cf.fluid().fill_slurry();
  cf.start(dem);
  const double T = cp.interval * dt;
  {
    HostGrains h(dem.grains().capacity(), "copy");
    deep_copy_grains(h, dem.grains());
    auto S = Kokkos::create_mirror_view_and_copy(HostSpace(), cf.drag()->view());
    double worst = 0;
    for (int i = 0; i < h.n_owned; ++i) worst = std::max(worst, S(i, DragState::beta) * dt / h.m(i));
    std::printf("largest beta dt / m per DEM step: %.3g\n", worst);
    EXPECT_GT(worst, 2.0);  // above 2 an explicit (held) drag diverges
  }
  const double v0 = max_speed(dem);
  const Vec3 P0 = grain_momentum(dem);
  double worst_rel = 0;
  Vec3 Pf_total{0, 0, 0};
  double visc_share = 0;
  for (int e = 0; e < 20; ++e) {
    const Vec3 before = grain_momentum(dem);
    for (int s = 0; s < cp.interval; ++s) dem.step();
    const Vec3 after = grain_momentum(dem);
    // The held viscous force V div(tau) is the grains' share of the stress, which the fluid's
    // eps div(tau) leaves out: it is not returned (coupled_fluid.cpp, grain_impulse).
    const Vec3 Pv = T * held_viscous_force(dem, cf);
    cf.exchange(dem, T);
    const Vec3 got = fluid_received(cf, T);
    Pf_total = Pf_total + got;
    const Vec3 lost = before - after + Pv;
    visc_share = std::max(visc_share, norm(Pv) / (norm(before - after) + 1e-300));
    const double scale = norm(before) + norm(lost);
    worst_rel = std::max(worst_rel, norm(lost - got) / scale);
  }
  const Vec3 P1 = grain_momentum(dem);
  std::printf(
      "grain momentum %.6e -> %.6e kg m/s; fluid received %.6e; worst |lost - received| / |P| = %.2e\n",
      norm(P0), norm(P1), norm(Pf_total), worst_rel);
  std::printf("largest share of the viscous force in an interval's momentum change: %.3g\n", visc_share);
  EXPECT_GT(visc_share, 1e-6);                    // the exception above is exercised
  EXPECT_LT(worst_rel, 1e-12);                    // round-off of sums over 1000 grains
  EXPECT_LT(norm(P1), 0.5 * norm(P0));            // the drag did act
  EXPECT_LE(max_speed(dem), v0 * (1.0 + 1e-12));  // and nothing overshoots
  EXPECT_EQ(cf.exchanges(), 20);
}

TEST(CouplingStep, SingleSphereSettlesAtTheDallavalleSlipThroughTheWholeChain) {
  // r = 1 mm, rho_s = 2650, rho_f = 1000, mu = 0.05 Pa s: Re_t ~ 4, response time ~ 0.01 s.
  const double r = 1e-3, rho_f = 1000, mu = 0.05, dt = 1e-4, g0 = 9.81;
  auto prm = dem::test::two_material_params(5e7, 0.3, 2650, 5e8, 0.3, 0.5, 0.5, 0.0, dt);
  prm.gravity = Vec3{0, 0, -g0};
  prm.track_dissipation = false;
  dem::test::Sphere sp{Vec3{0.05, 0.05, 0.15}, Vec3{0, 0, 0}, Vec3{0, 0, 0}, r, 2650};
  dem::DemSolver dem(prm, dem::test::make_grains({sp}));
  CouplingParams cp;
  cp.interval = 10;
  cp.smoothing.bandwidth = 0.01;
  auto fp = box_fluid(10, 0.1, mu, false, Vec3{0, 0, -g0});
  fp.length[2] = 0.2;
  fp.n[2] = 20;
  CoupledFluid cf(fp, cp);
  cf.fluid().fill_slurry();
  cf.start(dem);
  const double T = cp.interval * dt;
  for (int e = 0; e < 200; ++e) {  // 0.2 s, ~ 20 response times
    for (int s = 0; s < cp.interval; ++s) dem.step();
    cf.exchange(dem, T);
  }
  // The slip the drag saw at the last exchange: v - u_f at the grain, and eps there.
  HostGrains h(1, "copy");
  deep_copy_grains(h, dem.grains());
  auto S = Kokkos::create_mirror_view_and_copy(HostSpace(), cf.drag()->view());
  const double vz = h.v(0, 2), ufz = S(0, DragState::up + 2);
  ScalarView<> eg("eps", 1);
  interpolate_scalar(cf.fluid().grid(), cp.smoothing, dem.grains().x, 1, cf.fluid().void_fraction(), eg);
  const double eps = Kokkos::create_mirror_view_and_copy(HostSpace(), eg)(0);
  // Reference: bisection of the Di Felice drag at that eps against the net weight (SPEC buoyancy).
  const double W = (2650 - rho_f) * 4.0 / 3.0 * M_PI * r * r * r * g0;
  double lo = 1e-8, hi = 10;
  for (int it = 0; it < 200; ++it) {
    const double u = std::sqrt(lo * hi);
    const double F = di_felice_beta(eps, rho_f, mu, r, u) * u;
    (F > W ? hi : lo) = u;
  }
  const double ut = std::sqrt(lo * hi);
  const double slip = ufz - vz;
  std::printf(
      "eps at the grain %.6f; slip %.6f m/s, Dallavalle/Di Felice u_t %.6f m/s (ratio %.5f); grain "
      "%.6f m/s and fluid %.6f m/s at it in the lab frame\n",
      eps, slip, ut, slip / ut, -vz, -ufz);
  EXPECT_NEAR(slip / ut, 1.0, 0.02);  // SPEC's 2 %
  // The work the fluid forces did on the grain is its whole change of mechanical energy (no
  // contacts): m v^2 / 2 + m g (z - z0) - W = 0 to round-off of the per-kick count.
  const double E = 0.5 * h.m(0) * vz * vz + h.m(0) * g0 * (h.x(0, 2) - 0.15) - cf.fluid_work();
  std::printf("energy: kinetic %.6e, potential %.6e, fluid work %.6e J, closure %.2e J\n",
              0.5 * h.m(0) * vz * vz, h.m(0) * g0 * (h.x(0, 2) - 0.15), cf.fluid_work(), E);
  EXPECT_LT(std::fabs(E), 1e-6 * std::fabs(cf.fluid_work()));
  EXPECT_GT(eps, 0.99);
}

// A dense bed (simple cubic packing of touching 4 mm grains, solid fraction 0.52, eps = 0.48) in a
// viscous fluid, the grains stirred, no gravity, with the virtual mass and the viscous force on:
// nothing feeds energy in, so the kinetic energy of grains plus fluid must not grow, and the
// virtual mass's stability limit (CouplingParams::vm_mass_limit) must be what acts in a bed this
// dense (its added mass is (1 - eps) / eps C_vm / 2 ~ 1.1 times the fluid's). This bed does not
// reproduce the divergence the limit removed on the reduced wet case (that needed the gravity-driven
// shear of the yield-stress slurry; docs/coupling.md gives the runs): it checks that the limited
// exchange stays passive where it acts on every grain.
namespace {
struct StirredBed {
  double worst;  // largest E / E(first exchange with the virtual mass)
  int limited;   // most grains with the virtual mass limited in one exchange
};
StirredBed stirred_bed(bool mixture) {
  const double L = 0.08, r = 0.004, dt = 2e-5;
  const int m = 10;  // 10^3 grains on a lattice of pitch 2 r = L / m
  auto prm = dem::test::two_material_params(5e7, 0.3, 2650, 5e8, 0.3, 0.5, 0.5, 0.0, dt);
  prm.track_dissipation = false;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  std::vector<dem::test::Sphere> g;
  for (int q = 0; q < m * m * m; ++q) {
    const int i = q % m, j = (q / m) % m, k = q / (m * m);
    g.push_back(dem::test::Sphere{Vec3{(i + 0.5) * 2 * r, (j + 0.5) * 2 * r, (k + 0.5) * 2 * r},
                                  Vec3{0.3 * U(rng), 0.3 * U(rng), 0.3 * U(rng)}, Vec3{0, 0, 0}, r, 2650});
  }
  dem::DemSolver dem(prm, dem::test::make_grains(g));
  CouplingParams cp;
  cp.interval = 20;
  cp.smoothing.bandwidth = 0.01;
  cp.mixture_inertia = mixture;
  CoupledFluid cf(box_fluid(8, L, 5.0, true, Vec3{0, 0, 0}), cp);
  cf.fluid().fill_slurry();
  cf.start(dem);
  const double T = cp.interval * dt;
  double E1 = 0, worst = 0;
  int limited = 0;
  for (int e = 0; e < 40; ++e) {
    for (int s = 0; s < cp.interval; ++s) dem.step();
    const auto st = cf.exchange(dem, T);
    limited = std::max(limited, st.vm_limited);
    const double E = total_kinetic_energy(dem, cf, 1000.0);
    if (!std::isfinite(E)) return StirredBed{HUGE_VAL, limited};
    if (e == 1) E1 = E;  // from the first exchange with the virtual mass on
    if (e > 1) worst = std::max(worst, E / E1);
  }
  std::printf(
      "mixture inertia %d: largest E / E(exchange 1) over 40 exchanges %.4g; grains with the virtual mass "
      "limited %d\n",
      mixture, worst, limited);
  return StirredBed{worst, limited};
}
}  // namespace

TEST(CouplingStep, DenseStirredBedWithTheVirtualMassLimitedGainsNoEnergy) {
  // The limit where it was made for: the fluid's mass alone takes the explicit reaction.
  const StirredBed a = stirred_bed(false);
  EXPECT_LE(a.worst, 1.0);
  EXPECT_EQ(a.limited, 1000);
  // With the mixture inertia the reaction acts on the fluid and its held grains, A / (M + L) is
  // about 1.1 / 3.2 here, under the limit: SPEC's whole virtual mass acts, and still nothing
  // gains energy.
  const StirredBed b = stirred_bed(true);
  EXPECT_LE(b.worst, 1.0);
  EXPECT_EQ(b.limited, 0);
}

// A suspension held to a very viscous fluid by its drag (beta T / m ~ 10^3 per interval), driven
// down a periodic channel by its weight between two no-slip walls: plane Poiseuille flow of the
// mixture. Its steady state does not depend on the coupling interval: grains and fluid creep
// together at u(z) = f z (H - z) / (2 mu), f = (eps rho_f + (1 - eps) rho_s) g, the mean speed
// f H^2 / (12 mu) (the fluid carries eps div(tau), the grains' held viscous force the rest, so the
// mixture feels mu u''). The fluid's own forces (its weight, viscous stress, pressure) only reach the
// grains at the exchanges; without the mixture inertia (CouplingParams::mixture_inertia) the grains
// run ahead of the fluid by O(G T / m) each interval (G their net force less the drag), so their
// creep grows with T — the splitting error of the wet cases (docs/coupling_study.md).
namespace {
struct CreepResult {
  double grains, fluid;  // mean down-slope speeds [m/s]
};
CreepResult locked_suspension_creep(int interval, bool mixture, double mu) {
  const int n = 10;
  const double L = 0.1, h = L / n, r = 0.0039, dt = 1e-5, gx = 1.0;
  auto prm = dem::test::two_material_params(5e7, 0.3, 2650, 5e8, 0.3, 0.5, 0.5, 0.0, dt);
  prm.gravity = Vec3{gx, 0, 0};
  prm.track_dissipation = false;
  std::vector<dem::test::Sphere> s;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k)
        s.push_back(dem::test::Sphere{Vec3{(i + 0.5) * h, (j + 0.5) * h, (k + 0.5) * h}, Vec3{0, 0, 0},
                                      Vec3{0, 0, 0}, r, 2650});
  dem::DemSolver dem(prm, dem::test::make_grains(s));
  CouplingParams cp;
  cp.interval = interval;
  cp.smoothing.bandwidth = h;
  cp.virtual_mass = false;
  cp.mixture_inertia = mixture;
  CoupledFluid cf(box_fluid(n, L, mu, true, Vec3{gx, 0, 0}), cp);
  cf.fluid().fill_slurry();
  cf.start(dem);
  const double T = interval * dt;
  // 0.01 s: 35 times the slowest mode's decay time rho_mix H^2 / (pi^2 mu) = 0.29 ms.
  const int exchanges = static_cast<int>(std::lround(0.01 / T));
  for (int e = 0; e < exchanges; ++e) {
    for (int q = 0; q < interval; ++q) dem.step();
    cf.exchange(dem, T);
  }
  CreepResult out{};
  HostGrains hg(dem.grains().capacity(), "copy");
  deep_copy_grains(hg, dem.grains());
  for (int i = 0; i < hg.n_owned; ++i) out.grains += hg.v(i, 0) / hg.n_owned;
  const auto u = cf.fluid().host_cell_velocity(0);
  for (double q : u) out.fluid += q / u.size();
  return out;
}
}  // namespace

TEST(CouplingStep, LockedSuspensionCreepsAtTheMixtureViscosityWhateverTheInterval) {
  const double mu = 5000.0, L = 0.1, r = 0.0039, h = 0.01;
  const double eps = 1.0 - 4.0 / 3.0 * M_PI * r * r * r / (h * h * h);
  const double f = (eps * 1000.0 + (1.0 - eps) * 2650.0) * 1.0;
  // The closed form of the grid's equations: the cell-centred no-slip wall (ghost = - first cell)
  // makes the discrete mean exactly (1 + 2 (h/H)^2) times the continuum's f H^2 / (12 mu) (the
  // tridiagonal system of u'' = -f/mu on n cells: 1.02 at n = 10).
  const double U = f * L * L / (12.0 * mu) * (1.0 + 2.0 * (h / L) * (h / L));
  double grains[2][2];
  for (int mixture = 1; mixture >= 0; --mixture)
    for (int q = 0; q < 2; ++q) {
      const int nc = q ? 100 : 10;
      const CreepResult c = locked_suspension_creep(nc, mixture, mu);
      grains[mixture][q] = c.grains;
      std::printf(
          "mixture inertia %d, N_c = %3d: grains %.6e, fluid %.6e m/s; closed form %.6e (ratios %.5f, "
          "%.5f)\n",
          mixture, nc, c.grains, c.fluid, U, c.grains / U, c.fluid / U);
      EXPECT_NEAR(c.fluid / U, 1.0, 1e-3);  // the fluid's steady state is the same in both schemes
      // Grains and fluid creep together at the closed form. 1e-3 covers the grains' slip: their
      // net force less the drag, V (rho_s - rho_f - rho_mix) g, over beta, is 2.4e-4 of U (the grains'
      // mean exceeds the fluid's by 2e-4, slip and the kernel's reading of the profile together).
      if (mixture) {
        EXPECT_NEAR(c.grains / U, 1.0, 1e-3);
      }
    }
  // With the mixture inertia the interval does not matter; without it the grains run ahead of the
  // fluid in proportion to T (5 % at N_c = 10, 33 % at 100 when this test was written), so the test
  // is in the regime where the splitting error shows.
  EXPECT_LT(std::fabs(grains[1][1] / grains[1][0] - 1.0), 1e-4);
  EXPECT_GT(grains[0][1] / U, 1.2);
}
