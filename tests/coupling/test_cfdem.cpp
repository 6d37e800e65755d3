// The cfdem coupling scheme (src/coupling/cfdem_scheme.cpp) against closed forms: a single
// sphere's held-drag relaxation by the factor 1 - K per interval and its stability bound K < 2,
// the per-step drag's factors for theta = 0, 1/2, 1, momentum exchanged exactly with the explicit
// fluid side, the semi-implicit fluid side's relaxation of a uniform flow through a lattice bed, and
// the viscous force the grains read there (the stress's alone, without the fluid side's drag).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include "kernels/coupling/fluid_forces.hpp"
#include "src/coupling/coupled_fluid.hpp"
#include "tests/coupling/coupled_test_util.hpp"
#include "tests/dem/dem_test_util.hpp"

using namespace hdz;
using namespace hdz::coupling;
using namespace hdz::coupling::test;

namespace {

// One sphere (r = 1 mm, 2650 kg/m^3) moving at v0 through a Newtonian fluid at rest (1000 kg/m^3,
// 10 cm box of 1 cm cells, no gravity), exchanging every N_c = 10 steps of 1e-5 s (T = 1e-4 s).
// mu sets K = beta T / m; in the Stokes range beta ~ 5.76 pi mu r.
struct OneSphere {
  double r = 1e-3, rho_s = 2650, dt = 1e-5;
  int nc = 10;
  double m() const { return rho_s * 4.0 / 3.0 * M_PI * r * r * r; }
  double T() const { return nc * dt; }
  /// The viscosity that gives K at zero slip (the slip's small Re correction comes on top).
  double mu_for(double K) const { return K * m() / T() / (5.76 * M_PI * r); }
};

struct SphereRun {
  std::vector<double> v;  // the grain's x velocity after each interval (v[0] = v0)
  std::vector<double> K;  // K_max of each exchange
  std::string error;      // the divergence diagnosis, if the run stopped
  double m_over_kernel_mass = 0;
};

SphereRun run_sphere(const OneSphere& c, double mu, double v0, ParticleDrag mode, double theta, int exchanges,
                     double divergence_speed = 100.0) {
  auto prm = dem::test::two_material_params(5e7, 0.3, c.rho_s, 5e8, 0.3, 0.5, 0.5, 0.0, c.dt);
  prm.gravity = Vec3{0, 0, 0};
  prm.track_dissipation = false;
  dem::test::Sphere sp{Vec3{0.05, 0.05, 0.05}, Vec3{v0, 0, 0}, Vec3{0, 0, 0}, c.r, c.rho_s};
  dem::DemSolver dem(prm, dem::test::make_grains({sp}));
  CouplingParams cp;
  cp.interval = c.nc;
  cp.smoothing.bandwidth = 0.01;
  cp.virtual_mass = false;  // the closed form is the drag's alone
  cp.viscous_force = false;
  cp.scheme = CouplingScheme::cfdem;
  cp.cfdem.particle = mode;
  cp.cfdem.theta = theta;
  cp.cfdem.fluid = FluidDrag::explicit_impulse;
  cp.cfdem.divergence_speed = divergence_speed;
  CoupledFluid cf(box_fluid(10, 0.1, mu, false, Vec3{0, 0, 0}), cp);
  cf.fluid().fill_slurry();
  cf.start(dem);
  SphereRun out;
  out.m_over_kernel_mass = c.m() / (1000.0 * std::pow(0.01 * std::sqrt(M_PI), 3));
  out.v.push_back(v0);
  try {
    for (int e = 0; e < exchanges; ++e) {
      for (int s = 0; s < c.nc; ++s) dem.step();
      HostGrains h(1, "copy");
      deep_copy_grains(h, dem.grains());
      out.v.push_back(h.v(0, 0));
      const auto st = cf.exchange(dem, c.T());
      out.K.push_back(st.K_max);
    }
  } catch (const std::runtime_error& e) {
    out.error = e.what();
  }
  return out;
}

/// The closed form of the held drag in a fluid at rest: v_{n+1} = v_n (1 - K(v_n)), K from the
/// Di Felice beta at the slip v_n (eps = 1: the grain's own volume fraction in its cell is 4e-6).
std::vector<double> held_closed_form(const OneSphere& c, double mu, double v0, int n) {
  std::vector<double> v{v0};
  for (int e = 0; e < n; ++e) {
    const double beta = di_felice_beta(1.0, 1000.0, mu, c.r, std::fabs(v.back()));
    v.push_back(v.back() * (1.0 - beta * c.T() / c.m()));
  }
  return v;
}

}  // namespace

// The tolerance: the fluid at the grain is not exactly at rest. It receives the grain's momentum
// change spread over the kernel's fluid mass M ~ rho (sqrt(pi) b)^3 = 5.6 g against m = 11 mg, so
// u_f reaches ~ m/M ~ 2e-3 of the grain's speed change and the slip differs from the closed form's
// by that fraction (the cell read of u_f at the grain's cell sees the kernel's peak, a few times
// more). 1e-2 of v0 bounds it; the factor 1 - K itself is checked far tighter by its sign and decay.
TEST(CouplingCfdem, HeldDragRelaxesByOneMinusKPerInterval) {
  const OneSphere c;
  const double v0 = 0.01;
  for (double K : {0.5, 1.5}) {
    const double mu = c.mu_for(K);
    const auto run = run_sphere(c, mu, v0, ParticleDrag::held, 0.0, 8);
    const auto ref = held_closed_form(c, mu, v0, 8);
    ASSERT_TRUE(run.error.empty()) << run.error;
    double worst = 0;
    for (std::size_t e = 0; e < ref.size(); ++e) worst = std::max(worst, std::fabs(run.v[e] - ref[e]) / v0);
    std::printf(
        "K = %.2f (mu %.4g Pa s, measured K_max %.4f): v after 1, 2, 8 intervals %.5e %.5e %.5e m/s, "
        "closed form %.5e %.5e %.5e; worst |v - ref| / v0 = %.2e (m / M_kernel %.1e)\n",
        K, mu, run.K.front(), run.v[1], run.v[2], run.v[8], ref[1], ref[2], ref[8], worst,
        run.m_over_kernel_mass);
    EXPECT_LT(worst, 1e-2);
    if (K > 1) {  // 1 < K < 2: overshoots every interval, and decays
      EXPECT_LT(run.v[1], 0.0);
      EXPECT_GT(run.v[2], 0.0);
      EXPECT_LT(std::fabs(run.v[8]), std::fabs(run.v[2]));
    } else {
      for (int e = 1; e <= 8; ++e) EXPECT_GT(run.v[e], 0.0);
    }
  }
}

TEST(CouplingCfdem, HeldDragAboveKTwoDivergesAndTheRunStopsWithTheDiagnosis) {
  const OneSphere c;
  const double v0 = 0.01, K = 2.5, mu = c.mu_for(K);
  // |1 - K| = 1.5 per interval: 0.01 m/s passes 0.05 m/s after 4 intervals.
  const auto run = run_sphere(c, mu, v0, ParticleDrag::held, 0.0, 12, 0.05);
  const auto ref = held_closed_form(c, mu, v0, 3);
  std::printf("K = %.1f: v after 1..3 intervals %.4e %.4e %.4e (closed form %.4e %.4e %.4e); stopped: %s\n",
              K, run.v[1], run.v[2], run.v[3], ref[1], ref[2], ref[3], run.error.c_str());
  for (int e = 1; e <= 3; ++e) EXPECT_NEAR(run.v[e], ref[e], 1e-2 * std::fabs(ref[e]));
  EXPECT_GT(std::fabs(run.v[3]), std::fabs(run.v[2]));
  ASSERT_FALSE(run.error.empty());
  EXPECT_NE(run.error.find("diverged"), std::string::npos);
  EXPECT_NE(run.error.find("K = 2.5"), std::string::npos);  // the grain's own K, from the message
  EXPECT_NE(run.error.find("cell (5, 5, 5)"), std::string::npos);
  EXPECT_LT(run.v.size(), 8u);  // stopped at the first interval that crossed the bound
}

// Per step, beta and u_f = 0 held over the first interval (the fluid is exactly at rest until the
// first exchange returns the grain's impulse): each half kick h = dt/2 multiplies v by
// (1 - (1 - theta) a) / (1 + theta a), a = h beta / m; the interval by that to the power 2 N_c.
// beta is the one the scheme computed at the start (the drag state's column), so the closed form
// is exact to round-off. a = 3: explicit kicks grow by 2 each, theta = 1/2 and 1 decay.
TEST(CouplingCfdem, PerStepDragFollowsItsImplicitnessFactor) {
  const OneSphere c;
  const double v0 = 0.01;
  const double mu = c.mu_for(60.0);  // beta T / m = 60, beta dt / m = 6
  for (double theta : {0.0, 0.5, 1.0}) {
    auto prm = dem::test::two_material_params(5e7, 0.3, c.rho_s, 5e8, 0.3, 0.5, 0.5, 0.0, c.dt);
    prm.gravity = Vec3{0, 0, 0};
    prm.track_dissipation = false;
    dem::test::Sphere sp{Vec3{0.05, 0.05, 0.05}, Vec3{v0, 0, 0}, Vec3{0, 0, 0}, c.r, c.rho_s};
    dem::DemSolver dem(prm, dem::test::make_grains({sp}));
    CouplingParams cp;
    cp.interval = c.nc;
    cp.smoothing.bandwidth = 0.01;
    cp.virtual_mass = false;
    cp.viscous_force = false;
    cp.scheme = CouplingScheme::cfdem;
    cp.cfdem.particle = ParticleDrag::per_step;
    cp.cfdem.theta = theta;
    CoupledFluid cf(box_fluid(10, 0.1, mu, false, Vec3{0, 0, 0}), cp);
    cf.fluid().fill_slurry();
    cf.start(dem);
    const double beta =
        Kokkos::create_mirror_view_and_copy(HostSpace(), cf.drag()->view())(0, DragState::beta);
    for (int s = 0; s < c.nc; ++s) dem.step();
    HostGrains h(1, "copy");
    deep_copy_grains(h, dem.grains());
    const double a = 0.5 * c.dt * beta / c.m();
    const double expect = v0 * std::pow((1.0 - (1.0 - theta) * a) / (1.0 + theta * a), 2 * c.nc);
    std::printf("theta %.1f: a = %.4f, v after the first interval %.9e m/s, closed form %.9e\n", theta, a,
                h.v(0, 0), expect);
    EXPECT_NEAR(a, 3.0, 0.3);  // the configuration is the intended one (the slip's Re adds 2-4 %)
    EXPECT_NEAR(h.v(0, 0), expect, 1e-12 * std::fabs(expect));  // 20 kicks of round-off
    EXPECT_EQ(h.v(0, 1), 0.0);
  }
}

// The suspension of test_coupled.cpp (1000 grains of 3 mm, solid fraction 0.22) in a fluid of
// 0.5 Pa s: whatever the grains lose to the drag and the buoyancy the fluid receives, to round-off,
// with the explicit fluid side (held drag, K < 1 here; and per-step backward Euler).
TEST(CouplingCfdem, MomentumIsExchangedExactlyWithTheExplicitFluidSide) {
  for (ParticleDrag mode : {ParticleDrag::held, ParticleDrag::per_step}) {
    const double L = 0.08, r = 0.003, dt = 2e-5;
    auto prm = dem::test::two_material_params(5e7, 0.3, 2650, 5e8, 0.3, 0.5, 0.5, 0.0, dt);
    prm.track_dissipation = false;
    dem::DemSolver dem(prm, dem::test::make_grains(suspension(1000, L, r, 7)));
    CouplingParams cp;
    cp.interval = 10;
    cp.smoothing.bandwidth = 0.01;
    cp.scheme = CouplingScheme::cfdem;
    cp.cfdem.particle = mode;
    cp.cfdem.theta = 1.0;
    cp.cfdem.fluid = FluidDrag::explicit_impulse;
    CoupledFluid cf(box_fluid(8, L, 0.5, true, Vec3{0, 0, 0}), cp);
    cf.fluid().fill_slurry();
    cf.start(dem);
    const double T = cp.interval * dt;
    const Vec3 P0 = grain_momentum(dem);
    double worst_rel = 0, kmax = 0;
    for (int e = 0; e < 20; ++e) {
      const Vec3 before = grain_momentum(dem);
      for (int s = 0; s < cp.interval; ++s) dem.step();
      const Vec3 after = grain_momentum(dem);
      const Vec3 Pv = T * held_viscous_force(dem, cf);  // not returned (as in the converged scheme)
      const auto st = cf.exchange(dem, T);
      kmax = std::max(kmax, st.K_max);
      const Vec3 got = fluid_received(cf, T);
      const Vec3 lost = before - after + Pv;
      worst_rel = std::max(worst_rel, norm(lost - got) / (norm(before) + norm(lost)));
    }
    std::printf("%s: K_max %.3g; grain momentum %.4e -> %.4e; worst |lost - received| / |P| = %.2e\n",
                mode == ParticleDrag::held ? "held" : "per_step", kmax, norm(P0), norm(grain_momentum(dem)),
                worst_rel);
    if (mode == ParticleDrag::held) EXPECT_LT(kmax, 1.0);
    EXPECT_LT(worst_rel, 1e-12);                           // round-off of sums over 1000 grains
    EXPECT_LT(norm(grain_momentum(dem)), 0.7 * norm(P0));  // the drag did act
  }
}

// The semi-implicit fluid side against its closed form. Grains at rest on a lattice, one per cell
// of a box periodic in x and y (so K_sl and eps are the same in every cell, as in test_bed.cpp),
// the fluid moving uniformly at u0 through them, no gravity. Away from the no-slip walls at z = 0
// and z = L the viscous term vanishes for a uniform flow, and each fluid sub-step of dt_s is
// backward Euler on du/dt = -(k/rho) (u - U_s) with U_s = 0: after the first exchange
// u = u0 / (1 + dt_s k / rho)^n_sub, k = K_sl / eps = beta / (eps V_c).
namespace {
// Grains at rest on a lattice, one per cell of a box periodic in x and y (so K_sl and eps are the
// same in every cell, as in test_bed.cpp), the fluid filling it and moving uniformly at u0 through
// them, no gravity; the cfdem scheme with the semi-implicit fluid side, started.
struct LatticeBed {
  static constexpr int n = 8;
  static constexpr double h = 0.01, L = n * h, r = 0.0045, dt = 2e-5, u0 = 0.05, mu = 0.5;
  CouplingParams cp;
  dem::DemSolver dem;
  CoupledFluid cf;

  static dem::DemParams dem_params() {
    auto prm = dem::test::two_material_params(5e7, 0.3, 2650, 5e8, 0.3, 0.5, 0.5, 0.0, dt);
    prm.gravity = Vec3{0, 0, 0};
    prm.track_dissipation = false;
    return prm;
  }
  static std::vector<dem::test::Sphere> spheres() {
    std::vector<dem::test::Sphere> g;
    for (int q = 0; q < n * n * n; ++q) {
      const int i = q % n, j = (q / n) % n, k = q / (n * n);
      g.push_back(dem::test::Sphere{Vec3{(i + 0.5) * h, (j + 0.5) * h, (k + 0.5) * h}, Vec3{0, 0, 0},
                                    Vec3{0, 0, 0}, r, 1e12});  // immovable: held at rest by their mass
    }
    return g;
  }
  static CouplingParams coupling(bool viscous_force) {
    CouplingParams c;
    c.interval = 50;
    c.smoothing.bandwidth = 0.01;
    c.virtual_mass = false;
    c.viscous_force = viscous_force;
    c.scheme = CouplingScheme::cfdem;
    c.cfdem.fluid = FluidDrag::semi_implicit;
    return c;
  }
  explicit LatticeBed(bool viscous_force)
      : cp(coupling(viscous_force)),
        dem(dem_params(), dem::test::make_grains(spheres())),
        cf(box_fluid(n, L, mu, true, Vec3{0, 0, 0}), cp) {
    cf.fluid().fill_slurry();
    Kokkos::deep_copy(cf.fluid().velocity(0), u0);
    cf.start(dem);
  }
};
}  // namespace

TEST(CouplingCfdem, SemiImplicitFluidSideRelaxesAUniformFlowAsBackwardEuler) {
  LatticeBed bed(false);
  auto& [cp, dem, cf] = bed;
  constexpr int n = LatticeBed::n;
  constexpr double h = LatticeBed::h, r = LatticeBed::r, dt = LatticeBed::dt, u0 = LatticeBed::u0,
                   mu = LatticeBed::mu;
  const double T = cp.interval * dt;
  for (int s = 0; s < cp.interval; ++s) dem.step();
  const auto st = cf.exchange(dem, T);
  const double eps = 1.0 - 4.0 / 3.0 * M_PI * r * r * r / (h * h * h);
  // beta at the slip u0 and the eps of the lattice, read at the grains' cells before the step.
  const double beta = di_felice_beta(eps, 1000.0, mu, r, u0);
  const double k = beta / (eps * h * h * h);
  const double expect = u0 / std::pow(1.0 + st.dt_fluid * k / 1000.0, st.substeps);
  const auto u = cf.fluid().host_cell_velocity(0);
  double lo = 1e300, hi = -1e300;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int kk = 3; kk <= 4; ++kk) {  // the middle layers, three cells from either wall
        const double x = u[(i * n + j) * n + kk];
        lo = std::min(lo, x), hi = std::max(hi, x);
      }
  std::printf(
      "eps %.6f, k / rho %.4g 1/s, %d sub-step(s) of %.3g s: u = %.8e .. %.8e m/s, closed form %.8e\n", eps,
      k / 1000.0, st.substeps, st.dt_fluid, lo, hi, expect);
  // The walls' no-slip layer reaches the middle layers at about (nu dt_s / h^2)^3 = (5e-3)^3 of u0
  // through the implicit viscous step; the cells are alike otherwise to round-off.
  EXPECT_NEAR(lo, expect, 1e-6 * u0);
  EXPECT_NEAR(hi, expect, 1e-6 * u0);
  EXPECT_LT(expect, 0.8 * u0);  // the drag did act on the fluid
}

// The viscous force V div(tau) the grains read must be the stress's alone, also once the
// semi-implicit fluid side has set its exchange drag in the fluid. The lattice bed above, with the
// viscous force on: after the first exchange the fluid moves uniformly through the middle layers
// (u = u0 / (1 + dt_s k / rho)^n_sub there), where div(2 mu D u) vanishes, so the second exchange's
// viscous force on those grains is zero up to the walls' layer. Read with the fluid's viscous
// operator as it stood, it was -V k u: the exchange drag's diagonal k u taken for a stress, 0.63 of
// the grain's own drag beta u here (k of the first exchange's slip), and for a large grain among small ones
// many times its drag (the blow-up of the polydisperse reduced cases, docs/coupling_schemes.md).
TEST(CouplingCfdem, ViscousForceIsTheStressAloneUnderTheSemiImplicitFluidSide) {
  LatticeBed bed(true);
  auto& [cp, dem, cf] = bed;
  constexpr int n = LatticeBed::n;
  constexpr double h = LatticeBed::h, dt = LatticeBed::dt;
  const double T = cp.interval * dt;
  for (int e = 0; e < 2; ++e) {
    for (int s = 0; s < cp.interval; ++s) dem.step();
    cf.exchange(dem, T);
  }
  ASSERT_TRUE(cf.fluid().implicit_drag());  // the second exchange read the fluid with it set
  HostGrains hg(dem.grains().capacity(), "copy");
  deep_copy_grains(hg, dem.grains());
  auto S = Kokkos::create_mirror_view_and_copy(HostSpace(), cf.drag()->view());
  double worst = 0.0, drag_min = 1e300;
  int checked = 0;
  for (int i = 0; i < hg.n_owned; ++i) {
    const double z = hg.x(i, 2);
    if (z < 3 * h || z > 5 * h) continue;  // the middle layers, three cells from either wall
    const Vec3 fv{S(i, DragState::visc), S(i, DragState::visc + 1), S(i, DragState::visc + 2)};
    const Vec3 fd{S(i, DragState::drag_held), S(i, DragState::drag_held + 1), S(i, DragState::drag_held + 2)};
    worst = std::max(worst, norm(fv) / norm(fd));
    drag_min = std::min(drag_min, norm(fd));
    ++checked;
  }
  std::printf(
      "%d grains in the middle layers: |V div tau| / |beta (u_f - v)| at most %.3e (drag >= %.3e N)\n",
      checked, worst, drag_min);
  EXPECT_EQ(checked, 2 * n * n);
  EXPECT_GT(drag_min, 0.0);  // the fluid still moves through the bed: a drag to compare with
  // The walls' layer: (nu dt_s / h^2)^3 of u0 in the velocity (the test above), times mu / h^2 in
  // div tau, about 1e-8 of the drag; the drag's diagonal, if read as a stress, gave 0.63.
  EXPECT_LT(worst, 1e-6);
}
