// The hbDamBreak3D scene of the interFoam comparison in hdz: a 0.4 m x 0.1 m x 0.5628 m column of
// the Herschel–Bulkley slurry (kappa 90 Pa s^n, n 0.34, tau0 180 Pa, rho 1600, apparent
// kinematic viscosity capped at nu0 = 10 m^2/s as OpenFOAM's HerschelBulkley model) collapses in
// air on the 18° slope; 1.6 x 0.1 x 0.6 m box, walls but the open top, fixed step 5e-5 s.
// Prints the time per step (after one warm-up step) and the slurry front on the bed. Under mpirun
// with more than one rank the grid is decomposed in slabs along x (src/parallel/
// mpi_fluid_decomposition.hpp); rank 0 prints, with the exchanges' seconds per step.
//   hdz_hbdambreak [--nx 160 --ny 10 --nz 60] [--end 0.01 | --steps N] [--dt 5e-5] [--no-overlap]
#include <Kokkos_Core.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "hdz/config.hpp"
#include "perf/ranks_main.hpp"
#include "src/cfd/fluid_solver.hpp"

#if HDZ_ENABLE_MPI
#include <mpi.h>

#include <memory>

#include "src/parallel/mpi_fluid_decomposition.hpp"
#endif

int run(int argc, char** argv, int ranks, int rank);

int main(int argc, char** argv) { return hdz::perf::main_over_ranks(argc, argv, run); }

int run(int argc, char** argv, int ranks, int rank) {
  Kokkos::ScopeGuard guard(argc, argv);
  int nx = 160, ny = 10, nz = 60;
  double end = 0.01, dt = 5e-5;
  long steps = -1;
  for (int a = 1; a + 1 < argc; a += 2) {
    const std::string k = argv[a];
    const char* v = argv[a + 1];
    if (k == "--nx")
      nx = std::atoi(v);
    else if (k == "--ny")
      ny = std::atoi(v);
    else if (k == "--nz")
      nz = std::atoi(v);
    else if (k == "--end")
      end = std::atof(v);
    else if (k == "--steps")
      steps = std::atol(v);
    else if (k == "--dt")
      dt = std::atof(v);
  }
  bool overlap = true;  // decomposed: x's halo behind the viscous stresses that do not read it
  for (int a = 1; a < argc; ++a)
    if (std::string(argv[a]) == "--no-overlap") overlap = false;
  (void)overlap;  // a build without MPI has one rank
  if (steps < 0) steps = long(end / dt + 0.5);
  hdz::cfd::FluidParams p;
  p.n[0] = nx;
  p.n[1] = ny;
  p.n[2] = nz;
  p.length[0] = 1.6;
  p.length[1] = 0.1;
  p.length[2] = 0.6;
  p.gravity[0] = 3.03147;  // OpenFOAM's constant/g of the scene
  p.gravity[1] = 0.0;
  p.gravity[2] = -9.32985;
  p.rho_slurry = 1600.0;
  p.rho_air = 1.0;
  p.mu_air = 1.48e-5;
  p.slurry.tau0 = 180.0;
  p.slurry.kappa = 90.0;
  p.slurry.n = 0.34;
  p.slurry.reg = hdz::cfd::Regularization::capped;
  p.set_capped_cap_from_nu0(10.0);
  p.dt_fixed = dt;
  // Tolerances of the same order as the scene's fvSolution (p_rgh 1e-7 absolute on a
  // pressure of ~1e4 Pa; U 1e-6): relative 1e-7 on both solves.
  p.poisson_rtol = 1e-7;
  p.viscous_rtol = 1e-7;
  for (int a = 1; a + 1 < argc; a += 2) {  // solver tolerances may be loosened for the timing study
    if (std::string(argv[a]) == "--poisson-rtol") p.poisson_rtol = std::atof(argv[a + 1]);
    if (std::string(argv[a]) == "--viscous-rtol") p.viscous_rtol = std::atof(argv[a + 1]);
    if (std::string(argv[a]) == "--viscous-multigrid") p.viscous_multigrid = std::atoi(argv[a + 1]) != 0;
  }
  hdz::cfd::FluidSolver s(p);
  hdz::cfd::Box col;
  col.lo[0] = col.lo[1] = col.lo[2] = -1.0;
  col.hi[0] = 0.4;
  col.hi[1] = 1.0;
  col.hi[2] = 0.5628;
  s.set_slurry_box(col);
#if HDZ_ENABLE_MPI
  std::unique_ptr<hdz::parallel::MpiFluidDecomposition> dec;
  if (ranks > 1) {  // slabs along x, split evenly
    dec = std::make_unique<hdz::parallel::MpiFluidDecomposition>(MPI_COMM_WORLD, std::vector<int>{}, overlap);
    s.set_decomposition(dec.get());
  }
#endif
  const double v0 = s.slurry_volume();
  s.step(dt);  // warm-up: first touch of the memory and the hydrostatic start
  Kokkos::fence();
  long pit = 0, vit = 0;
  double stage[6] = {0, 0, 0, 0, 0, 0};
  const auto t0 = std::chrono::steady_clock::now();
  for (long n = 1; n < steps; ++n) {
    const auto st = s.step(dt);
    pit += st.poisson_iterations;
    for (int q = 0; q < 6; ++q) stage[q] += st.seconds[q];
    vit += st.viscous_iterations;
  }
  Kokkos::fence();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const long timed = steps > 1 ? steps - 1 : 1;
  if (rank == 0)
    std::printf("hdz hbDamBreak3D %dx%dx%d dt %.3g: %ld steps to t = %.5f s\n", nx, ny, nz, dt, steps,
                s.time());
  if (rank == 0)
    std::printf("poisson_iterations_per_step %.2f viscous_iterations_per_step %.2f\n", double(pit) / timed,
                double(vit) / timed);
  const char* names[6] = {"viscosity", "vof", "predictor", "viscous_solve", "projection", "correct"};
  if (rank == 0) {
    std::printf("profile (s/step):");
    for (int q = 0; q < 6; ++q) std::printf(" %s %.4f", names[q], stage[q] / timed);
    std::printf("\n");
  }
  // Collective under a decomposition: every rank computes them, rank 0 prints.
  const double vol = s.slurry_volume(), vmax = s.max_speed(), column = s.column_height();
  if (rank == 0)
    std::printf("volume_rel_change %.3e max_speed %.4f column_height %.4f\n", (vol - v0) / v0, vmax, column);
  // How much of the slurry the regularization holds: the share of slurry cells (alpha >= 0.5) at
  // the cap rho nu0 and below three apparent kinematic viscosities, and the median (the same
  // figures run.sh reads from interFoam's nu1 field).
  {
    const hdz::cfd::FluidSolver& cs = s;
    const auto a = cs.host_cell_field(cs.alpha());
    const auto mu = cs.host_cell_field(cs.viscosity());
    std::vector<double> nu;
    for (std::size_t c = 0; c < a.size(); ++c)
      if (a[c] >= 0.5) nu.push_back(mu[c] / p.rho_slurry);
    std::sort(nu.begin(), nu.end());
    auto share = [&](double below) {
      if (nu.empty()) return 0.0;
      return double(std::lower_bound(nu.begin(), nu.end(), below) - nu.begin()) / double(nu.size());
    };
    const double cap = p.slurry.mu_max / p.rho_slurry;
    if (rank == 0)
      std::printf(
          "regularization: slurry cells %zu, at the cap %.4f, nu < 1 %.4f, nu < 0.1 %.4f, nu < 0.01 %.4f, "
          "median nu %.4g m2/s\n",
          nu.size(), nu.empty() ? 0.0 : 1.0 - share(0.9999 * cap), share(1.0), share(0.1), share(0.01),
          nu.empty() ? 0.0 : nu[nu.size() / 2]);
  }
  double wall_max = wall;
#if HDZ_ENABLE_MPI
  if (dec) {
    dec->max(&wall_max, 1);
    if (rank == 0)
      std::printf(
          "ranks %d threads %d: halo exchanges %.4f s/step (waiting %.4f), gathers %.4f s/step, sums %.4f "
          "s/step "
          "(rank 0); "
          "multigrid levels split %d of %d\n",
          ranks, Kokkos::DefaultExecutionSpace().concurrency(), dec->halo_seconds() / timed,
          dec->halo_wait_seconds() / timed, dec->gather_seconds() / timed, dec->sum_seconds() / timed,
          s.poisson_split_levels(), s.poisson_levels());
  }
#endif
  const double front = s.front_position();
  if (rank == 0) std::printf("s_per_step %.6f\n", wall_max / timed);
  if (rank == 0) std::printf("front %.6f\n", front);
  return 0;
}
