// The decomposed fluid against the undecomposed one, on however many ranks mpirun gave (ctest
// runs 1, 2 and 3): the hydrostatic column and plane Poiseuille flow of the fluid's verification
// suite (tests/cfd), and a slurry dam break whose column spans the cuts. Every rank also runs the
// whole grid alone (the reference). The decomposed run sums its reductions over the ranks in
// another order than the whole grid does, so it agrees to round-off (1e-8 of the fields, the viscous solve's
// tolerance), not bit for bit; a resume of the decomposed run is bit for bit.
#include <gtest/gtest.h>
#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "src/cfd/fluid_solver.hpp"
#include "src/parallel/mpi_fluid_decomposition.hpp"
#include "tests/cfd/fluid_scenes.hpp"

namespace hdz {
namespace fluid_ranks_test {  // apart from test_mpi_dem.cpp's helpers in a unity build
namespace {
using cfd::Box;
using cfd::FluidParams;
using cfd::FluidSolver;

int n_ranks() {
  int p = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &p);
  return p;
}

// The largest |a - b| relative to the largest |b|.
double rel_diff(const std::vector<double>& a, const std::vector<double>& b) {
  double d = 0.0, m = 0.0;
  for (std::size_t q = 0; q < a.size(); ++q) {
    d = std::max(d, std::fabs(a[q] - b[q]));
    m = std::max(m, std::fabs(b[q]));
  }
  return m > 0.0 ? d / m : d;
}

FluidParams water_tank() {  // tests/cfd/test_dam_break.cpp's tank: 0.2 m x 0.2 m, 20 x 20 cells
  FluidParams p = cfd::test_scenes::water_tank(0.2, 0.2, 20, 20);
  p.dt_fixed = 1e-3;
  return p;
}

TEST(ParallelFluid, HydrostaticColumnStaysAtRest) {
  // The bound of tests/cfd (1e-8 m/s after 100 steps, 1e-8 of the gravity-wave speed) and the
  // bed pressure rho g h, on the ranks; and the fields those of the whole grid to round-off.
  parallel::MpiFluidDecomposition dec(MPI_COMM_WORLD);
  Box b;
  b.lo[0] = b.lo[1] = b.lo[2] = -1.0;
  b.hi[0] = b.hi[1] = 1.0;
  b.hi[2] = 0.1;
  FluidSolver s(water_tank()), ref(water_tank());
  s.set_slurry_box(b);
  ref.set_slurry_box(b);
  s.set_decomposition(&dec);
  for (int n = 0; n < 100; ++n) {
    s.step(s.stable_dt());
    ref.step(ref.stable_dt());
  }
  EXPECT_LT(s.max_speed(), 1e-8);
  const auto pr = s.host_cell_field(s.pressure());
  EXPECT_NEAR(pr[0], 1000.0 * 9.81 * (0.1 - 0.005) + 1.0 * 9.81 * 0.1, 1e-6 * 1000.0);
  // The pressure is set by the residual of the projection, 1e-9 of the right-hand side.
  EXPECT_LT(rel_diff(pr, ref.host_cell_field(ref.pressure())), 1e-9);
}

// Plane Poiseuille flow between no-slip plates along z, periodic in x and y (tests/cfd/
// test_poiseuille.cpp at 32 cells across the gap, six along x so that three ranks hold two each).
std::vector<double> poiseuille(double tau0, bool decomposed, int* steps) {
  FluidParams p;
  const int nz = 32;
  p.n[0] = 6;
  p.n[1] = 1;
  p.n[2] = nz;
  p.length[0] = 6.0 / nz;
  p.length[1] = 1.0 / nz;
  p.length[2] = 1.0;
  p.periodic_x = p.periodic_y = true;
  p.top_open = false;
  p.gravity[0] = 1.0;
  p.gravity[1] = p.gravity[2] = 0.0;
  p.rho_slurry = 1.0;
  p.slurry.tau0 = tau0;
  p.slurry.kappa = 0.1;
  p.slurry.n = 1.0;
  p.slurry.reg = cfd::Regularization::capped;
  p.slurry.mu_max = 1e3;
  p.viscous_rtol = 1e-11;
  FluidSolver s(p);
  s.fill_slurry();
  parallel::MpiFluidDecomposition dec(MPI_COMM_WORLD);
  if (decomposed) s.set_decomposition(&dec);
  std::vector<double> u;
  long its = 0;
  *steps = cfd::test_scenes::step_to_steady(s, 10.0, 4000, u, its);
  return u;
}

TEST(ParallelFluid, PoiseuilleNewtonianAndBingham) {
  for (const double tau0 : {0.0, 0.1}) {
    int sd = 0, sr = 0;
    const auto u = poiseuille(tau0, true, &sd), ur = poiseuille(tau0, false, &sr);
    // Against the analytic profile (G = 1, kappa = 0.1, gap 1): the L2 bound of tests/cfd.
    const double y0 = tau0, umax = (0.5 - y0) * (0.5 - y0) / (2.0 * 0.1);
    double e2 = 0.0;
    const int nz = 32;
    for (int k = 0; k < nz; ++k) {
      const double y = std::fabs((k + 0.5) / nz - 0.5), ys = std::max(y, y0);
      const double ex = ((0.5 - y0) * (0.5 - y0) - (ys - y0) * (ys - y0)) / (2.0 * 0.1);
      e2 += (u[k] - ex) * (u[k] - ex);  // cell (0, 0, k)
    }
    EXPECT_LT(std::sqrt(e2 / nz) / umax, 1e-2) << "tau0 " << tau0;
    // The same profile as one rank to round-off: both are steady states converged to 1e-11 per
    // step, and 1e-8 is the bound of the dam break below.
    std::printf("[parallel poiseuille] tau0 %.1f: %d ranks %d steps, one rank %d; profile %.2e relative\n",
                tau0, n_ranks(), sd, sr, rel_diff(u, ur));
    EXPECT_LT(rel_diff(u, ur), 1e-8) << "tau0 " << tau0;
    EXPECT_NEAR(sd, sr, 2) << "tau0 " << tau0;
  }
}

// The hbDamBreak3D scene in 2-D (tests/cfd): 1.6 m x 0.6 m at 2 cm, the column 0.4 m long; the
// cuts placed inside the column (cell 16 on two ranks, 8 on three, whose second cut at 24 the
// slurry reaches in the first 0.03 s), so the slurry flows through them from the first steps.
// Even cuts split the pressure's multigrid on its levels of 80, 40 and 20 cells (at 16, 8, 4 on
// two ranks; 8, 24 / 4, 12 / 2, 6 on three); the coarsest (10 cells) is whole.
FluidParams slurry_channel() { return cfd::test_scenes::slurry_dam_break_2d(); }

void fill_column(FluidSolver& s) { cfd::test_scenes::fill_slurry_column(s); }

std::vector<int> column_cuts() {
  const int P = n_ranks();
  if (P == 2) return {16};
  if (P == 3) return {8, 24};
  return {};  // one rank; more: even slabs
}

TEST(ParallelFluid, SlurryDamBreakThroughTheCutsEqualsOneRank) {
  parallel::MpiFluidDecomposition dec(MPI_COMM_WORLD, column_cuts());
  FluidSolver s(slurry_channel()), ref(slurry_channel());
  fill_column(s);
  fill_column(ref);
  s.set_decomposition(&dec);
  // All but the coarsest of the four levels (80, 40, 20, 10 cells along x) split.
  if (n_ranks() > 1) {
    EXPECT_EQ(s.poisson_split_levels(), 3) << "of " << s.poisson_levels();
  }
  const double v0 = s.slurry_volume();
  // The iterations of the solves: a preconditioner wrong at the cuts still converges (to the
  // same tolerance), but in more iterations.
  long pit = 0, pit_ref = 0, vit = 0, vit_ref = 0;
  for (int n = 0; n < 200; ++n) {
    const auto a = s.step(s.stable_dt());
    const auto b = ref.step(ref.stable_dt());
    pit += a.poisson_iterations;
    pit_ref += b.poisson_iterations;
    vit += a.viscous_iterations;
    vit_ref += b.viscous_iterations;
  }
  std::printf(
      "[parallel fluid] %d ranks: %ld Poisson and %ld viscous iterations in 200 steps, one rank %ld and "
      "%ld\n",
      n_ranks(), pit, vit, pit_ref, vit_ref);
  // Measured: the same Poisson count, the viscous count 2 or 3 of 10,912 fewer (a solve ending
  // one iteration earlier or later at its tolerance); bound 0.1 %.
  EXPECT_NEAR(double(pit), double(pit_ref), 1e-3 * pit_ref);
  EXPECT_NEAR(double(vit), double(vit_ref), 1e-3 * vit_ref);
  const double v1 = s.slurry_volume();
  EXPECT_NEAR(v1, v0, 1e-6 * v0);
  EXPECT_NEAR(s.front_position(), ref.front_position(), 1e-8);
  EXPECT_GT(s.front_position(), 0.4);
  // The fields after 200 steps, to 1e-8 of their largest values: the relative tolerance the
  // viscous solve stops at each step (the Poisson solve's is 1e-9), below which the iterates of
  // two sum orders are equally good answers. Measured: 3e-11 to 1.3e-10 on two ranks, 6e-11 to
  // 7e-10 on three; one ulp added to the gravity of the one-rank run moves the same fields by
  // 1e-11 to 6e-11 over the 200 steps; a halo left out (the VOF's between its sweeps) by 1.6e-1.
  const double tol = 1e-8;
  EXPECT_LT(rel_diff(s.host_cell_field(s.alpha()), ref.host_cell_field(ref.alpha())), tol);
  for (int d = 0; d < 3; d += 2)
    EXPECT_LT(rel_diff(s.host_cell_velocity(d), ref.host_cell_velocity(d)), tol) << "component " << d;
  EXPECT_LT(rel_diff(s.host_cell_field(s.pressure()), ref.host_cell_field(ref.pressure())), tol);
  std::printf(
      "[parallel fluid] %d ranks, %d of %d multigrid levels split: alpha %.2e  u %.2e  w %.2e  p %.2e "
      "relative to one rank\n",
      n_ranks(), s.poisson_split_levels(), s.poisson_levels(),
      rel_diff(s.host_cell_field(s.alpha()), ref.host_cell_field(ref.alpha())),
      rel_diff(s.host_cell_velocity(0), ref.host_cell_velocity(0)),
      rel_diff(s.host_cell_velocity(2), ref.host_cell_velocity(2)),
      rel_diff(s.host_cell_field(s.pressure()), ref.host_cell_field(ref.pressure())));
}

TEST(ParallelFluid, ResumeIsBitForBit) {
  parallel::MpiFluidDecomposition dec(MPI_COMM_WORLD, column_cuts());
  FluidSolver a(slurry_channel());
  fill_column(a);
  a.set_decomposition(&dec);
  for (int n = 0; n < 60; ++n) a.step(a.stable_dt());
  const cfd::FluidState saved = a.save_state();
  for (int n = 0; n < 60; ++n) a.step(a.stable_dt());
  FluidSolver b(slurry_channel());
  b.set_decomposition(&dec);
  b.restore_state(saved);
  for (int n = 0; n < 60; ++n) b.step(b.stable_dt());
  const auto sa = a.save_state(), sb = b.save_state();
  EXPECT_EQ(sa.alpha, sb.alpha);
  EXPECT_EQ(sa.p, sb.p);
  for (int d = 0; d < 3; ++d) EXPECT_EQ(sa.u[d], sb.u[d]);
}

TEST(ParallelFluid, RefusesWhatIsNotDecomposed) {
  if (n_ranks() < 2) GTEST_SKIP() << "one rank: nothing is refused";
  parallel::MpiFluidDecomposition dec(MPI_COMM_WORLD);
  FluidParams p = slurry_channel();
  p.viscous_multigrid = true;
  FluidSolver s(p);
  EXPECT_THROW(s.set_decomposition(&dec), std::invalid_argument);
  FluidSolver c(slurry_channel());
  c.set_coupled(true);
  EXPECT_THROW(c.set_decomposition(&dec), std::invalid_argument);
  FluidParams narrow = slurry_channel();
  narrow.n[0] = n_ranks();  // one cell per rank: narrower than the halo
  FluidSolver n(narrow);
  EXPECT_THROW(n.set_decomposition(&dec), std::invalid_argument);
}

}  // namespace
}  // namespace fluid_ranks_test
}  // namespace hdz
