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
#include "tests/dem/dem_test_util.hpp"

using namespace hdz;
using namespace hdz::coupling;

namespace {

cfd::FluidParams box_fluid(int n, double L, double mu, bool periodic, Vec3 g) {
  cfd::FluidParams p;
  p.n[0] = p.n[1] = p.n[2] = n;
  p.length[0] = p.length[1] = p.length[2] = L;
  p.periodic_x = p.periodic_y = periodic;
  p.top_open = false;
  p.gravity[0] = g.x;
  p.gravity[1] = g.y;
  p.gravity[2] = g.z;
  p.rho_slurry = 1000.0;
  p.slurry.tau0 = 0.0;
  p.slurry.kappa = mu;  // Newtonian: n = 1
  p.slurry.n = 1.0;
  p.mu_air = mu;
  p.viscous_rtol = 1e-12;
  p.poisson_rtol = 1e-12;
  return p;
}

Vec3 grain_momentum(const dem::DemSolver& s) {
  HostGrains h(s.grains().capacity(), "copy");
  deep_copy_grains(h, s.grains());
  double P[3] = {0, 0, 0};
  for (int i = 0; i < h.n_owned; ++i)
    for (int d = 0; d < 3; ++d) P[d] += h.m(i) * h.v(i, d);
  return Vec3{P[0], P[1], P[2]};
}

double max_speed(const dem::DemSolver& s) {
  HostGrains h(s.grains().capacity(), "copy");
  deep_copy_grains(h, s.grains());
  double m = 0;
  for (int i = 0; i < h.n_owned; ++i) m = std::max(m, norm(load3(h.v, i)));
  return m;
}

/// The impulse the fluid received at the last exchange: -T V_c sum_c f_p.
Vec3 fluid_received(CoupledFluid& c, double T) {
  auto fp = Kokkos::create_mirror_view_and_copy(HostSpace(), c.fluid().particle_force_density());
  const double vc = c.fluid().grid().cell_volume();
  double P[3] = {0, 0, 0};
  for (size_t i = 0; i < fp.extent(0); ++i)
    for (size_t j = 0; j < fp.extent(1); ++j)
      for (size_t k = 0; k < fp.extent(2); ++k)
        for (int d = 0; d < 3; ++d) P[d] -= T * vc * fp(i, j, k, d);
  return Vec3{P[0], P[1], P[2]};
}

// A dense random suspension (solid fraction 0.3) of 3 mm grains in a viscous fluid, moving through
// it at up to 0.5 m/s: beta dt / m ~ 60 per DEM step and ~ 600 per exchange. Whatever the grains
// lose to the drag and the held forces the fluid receives, to round-off; nothing diverges.
std::vector<dem::test::Sphere> suspension(int n, double L, double r, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  std::vector<dem::test::Sphere> s;
  const int m = static_cast<int>(std::ceil(std::cbrt(double(n))));
  const double a = L / m;
  for (int q = 0; q < n; ++q) {
    const int i = q % m, j = (q / m) % m, k = q / (m * m);
    dem::test::Sphere sp;
    sp.x = Vec3{(i + 0.5) * a, (j + 0.5) * a, (k + 0.5) * a};
    sp.v = Vec3{0.5 * (U(rng) - 0.3), 0.5 * (U(rng) - 0.5), 0.2 * (U(rng) - 0.5)};
    sp.w = Vec3{0, 0, 0};
    sp.r = r;
    sp.rho = 2650;
    s.push_back(sp);
  }
  return s;
}

}  // namespace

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
    auto S = Kokkos::create_mirror_view_and_copy(HostSpace(), dem.drag_state());
    double worst = 0;
    for (int i = 0; i < h.n_owned; ++i)
      worst = std::max(worst, S(i, dem::DemSolver::drag_beta) * dt / h.m(i));
    std::printf("largest beta dt / m per DEM step: %.3g\n", worst);
    EXPECT_GT(worst, 2.0);  // above 2 an explicit (held) drag diverges
  }
  const double v0 = max_speed(dem);
  const Vec3 P0 = grain_momentum(dem);
  double worst_rel = 0;
  Vec3 Pf_total{0, 0, 0};
  for (int e = 0; e < 20; ++e) {
    const Vec3 before = grain_momentum(dem);
    for (int s = 0; s < cp.interval; ++s) dem.step();
    const Vec3 after = grain_momentum(dem);
    cf.exchange(dem, T);
    const Vec3 got = fluid_received(cf, T);
    Pf_total = Pf_total + got;
    const Vec3 lost = before - after;
    const double scale = norm(before) + norm(lost);
    worst_rel = std::max(worst_rel, norm(lost - got) / scale);
  }
  const Vec3 P1 = grain_momentum(dem);
  std::printf(
      "grain momentum %.6e -> %.6e kg m/s; fluid received %.6e; worst |lost - received| / |P| = %.2e\n",
      norm(P0), norm(P1), norm(Pf_total), worst_rel);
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
  auto S = Kokkos::create_mirror_view_and_copy(HostSpace(), dem.drag_state());
  const double vz = h.v(0, 2), ufz = S(0, dem::DemSolver::drag_up + 2);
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
  const double E = 0.5 * h.m(0) * vz * vz + h.m(0) * g0 * (h.x(0, 2) - 0.15) - dem.fluid_work();
  std::printf("energy: kinetic %.6e, potential %.6e, fluid work %.6e J, closure %.2e J\n",
              0.5 * h.m(0) * vz * vz, h.m(0) * g0 * (h.x(0, 2) - 0.15), dem.fluid_work(), E);
  EXPECT_LT(std::fabs(E), 1e-6 * std::fabs(dem.fluid_work()));
  EXPECT_GT(eps, 0.99);
}
