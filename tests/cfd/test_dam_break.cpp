// Free-surface cases: the dam break of water against Martin & Moyce (1952), Phil. Trans. R. Soc.
// A 244:312–324 (surge front Z = x/a against T = t sqrt(2g/a), column width a, height 2a);
// slurry volume conservation and boundedness of the VOF fraction through a Herschel–Bulkley dam
// break on the 18° channel; a hydrostatic column that must stay at rest.
// CI sizes: 10 cells per column width for the water dam break (2-D, one periodic cell across),
// 2 cm cells for the slurry case (the interFoam comparison uses 1 cm in 3-D).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "src/cfd/fluid_solver.hpp"

using namespace hdz::cfd;

namespace {

FluidParams water_tank(double lx, double lz, int nx, int nz) {
  FluidParams p;
  p.n[0] = nx;
  p.n[1] = 1;
  p.n[2] = nz;
  p.length[0] = lx;
  p.length[1] = lx / nx;
  p.length[2] = lz;
  p.periodic_y = true;
  p.gravity[0] = p.gravity[1] = 0.0;
  p.gravity[2] = -9.81;
  p.rho_slurry = 1000.0;  // water as the Newtonian limit of the Herschel–Bulkley law
  p.slurry.tau0 = 0.0;
  p.slurry.kappa = 1e-3;
  p.slurry.n = 1.0;
  p.slurry.mu_max = 1e30;
  return p;
}

// Martin & Moyce (1952), n^2 = 2, surge front: (T, Z).
const double mm_T[] = {0.41, 0.84, 1.19, 1.43, 1.63, 1.83, 1.98, 2.20, 2.32, 2.51, 2.65, 2.81, 2.97, 3.12};
const double mm_Z[] = {1.11, 1.22, 1.44, 1.67, 1.89, 2.11, 2.33, 2.56, 2.78, 3.00, 3.22, 3.44, 3.67, 3.89};

}  // namespace

TEST(CfdDamBreak, WaterFrontAgainstMartinMoyce) {
  const double a = 0.1;
  const int cells_per_a = 10;
  FluidParams p = water_tank(5.0 * a, 2.5 * a, 5 * cells_per_a, int(2.5 * cells_per_a));
  p.cfl = 0.4;
  FluidSolver s(p);
  Box col;
  col.lo[0] = col.lo[1] = col.lo[2] = -1.0;
  col.hi[0] = a;
  col.hi[1] = 1.0;
  col.hi[2] = 2.0 * a;
  s.set_slurry_box(col);
  const double v0 = s.slurry_volume();
  const double tscale = std::sqrt(a / (2.0 * 9.81));
  int next = 2;  // compare from T = 1.19 on: before, the front is within the first cells of the toe
  double worst = 0.0;
  while (next < 14) {
    const double t_next = mm_T[next] * tscale;
    const double dt = std::min(s.stable_dt(), t_next - s.time());
    s.step(dt);
    if (s.time() >= t_next - 1e-12) {
      const double Z = s.front_position() / a;
      const double H = s.column_height() / (2.0 * a);
      std::printf(
          "[dam break] T = %.2f  Z = %.3f (Martin & Moyce %.2f)  column h/2a = %.3f  (T' = t sqrt(g/a) = "
          "%.2f)\n",
          mm_T[next], Z, mm_Z[next], H, s.time() * std::sqrt(9.81 / a));
      worst = std::max(worst, std::fabs(Z - mm_Z[next]) / mm_Z[next]);
      ++next;
    }
  }
  // Computed fronts lead the experiment (the gate of Martin & Moyce took time to lift; no-slip
  // at 10 cells per a under-resolves the toe): published VOF results sit 5–15% ahead of the
  // measured Z at T ~ 1.5–3. 15% is the experimental spread, not a tuned value.
  EXPECT_LT(worst, 0.15);
  EXPECT_NEAR(s.slurry_volume(), v0, 1e-6 * v0);
}

TEST(CfdDamBreak, SlurryVolumeConservedAndBounded) {
  // The hbDamBreak3D scene in 2-D at 2 cm: 1.6 m x 0.6 m, column 0.4 m x 0.5628 m, 18° slope.
  FluidParams p;
  p.n[0] = 80;
  p.n[1] = 1;
  p.n[2] = 30;
  p.length[0] = 1.6;
  p.length[1] = 0.02;
  p.length[2] = 0.6;
  p.periodic_y = true;
  p.set_capped_cap_from_nu0(10.0);
  p.dt_fixed = 5e-4;
  FluidSolver s(p);
  Box col;
  col.lo[0] = col.lo[1] = col.lo[2] = -1.0;
  col.hi[0] = 0.4;
  col.hi[1] = 1.0;
  col.hi[2] = 0.5628;
  s.set_slurry_box(col);
  const double v0 = s.slurry_volume();
  double clipped = 0.0, vmax = 0.0;
  for (int n = 0; n < 200; ++n) {
    clipped += s.step(s.stable_dt()).vof_clipped;
    vmax = std::max(vmax, s.max_speed());
  }
  const double v1 = s.slurry_volume();
  std::printf(
      "[slurry dam break] t = %.3f s  volume rel. change %.2e  clipped %.2e m^3  front %.4f m  max |u| "
      "%.3f\n",
      s.time(), (v1 - v0) / v0, clipped, s.front_position(), vmax);
  EXPECT_NEAR(v1, v0, 1e-6 * v0);  // SPEC: conserved to 1e-6 relative
  // Bounded by construction of the split update (not by the clip): what the clip removed is
  // round-off, far below the conservation bound.
  EXPECT_LT(clipped, 1e-9 * v0);
  EXPECT_GE(s.alpha_min(), 0.0);
  EXPECT_LE(s.alpha_max(), 1.0);
  EXPECT_GT(s.front_position(), 0.4);  // it moved
}

TEST(CfdDamBreak, HydrostaticColumnStaysAtRest) {
  // Water half filling a closed-sided tank, gravity along -z: body force and pressure gradient
  // balance on every face (incremental projection from the hydrostatic start), so the only
  // velocity left is the Poisson solver's residual. Bound: 1e-8 m/s, i.e. 1e-8 of the
  // gravity-wave speed sqrt(g h) ~ 1 m/s.
  FluidParams p = water_tank(0.2, 0.2, 20, 20);
  p.dt_fixed = 1e-3;
  FluidSolver s(p);
  Box b;
  b.lo[0] = b.lo[1] = b.lo[2] = -1.0;
  b.hi[0] = 1.0;
  b.hi[1] = 1.0;
  b.hi[2] = 0.1;
  s.set_slurry_box(b);
  for (int n = 0; n < 100; ++n) s.step(s.stable_dt());
  std::printf("[hydrostatic] max |u| after 100 steps = %.3e m/s\n", s.max_speed());
  EXPECT_LT(s.max_speed(), 1e-8);
  // The pressure at the bed is rho g h (the cell centre half a cell above the bed).
  const auto pr = s.host_cell_field(s.pressure());
  EXPECT_NEAR(pr[0], 1000.0 * 9.81 * (0.1 - 0.005) + 1.0 * 9.81 * 0.1, 1e-6 * 1000.0);
}
