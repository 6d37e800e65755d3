// The LIGGGHTS anchor scene in.dambreak set up in hdz: 42,000 spheres of r = 4 mm on a simple
// cubic lattice (touching), walls bed/sides/back/front, 18° slope, Hertz-Mindlin with history
// and CDT rolling friction, grains 70 GPa / walls 700 GPa, dt = 5e-7 s, skin 2 mm. Runs
// nsettle + nmeasure steps like the two `run` blocks of the input and prints the translational
// and rotational kinetic energy and the rate of the second block.
//
// Under mpirun with more than one rank (a build with MPI) the domain is decomposed in slabs along
// x (src/parallel/mpi_decomposition.hpp); rank 0 prints the sums over the ranks and a second line
// with the halo: ghosts, the forward exchange's share of the loop and its bytes per step.
#include <Kokkos_Core.hpp>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <vector>

#include "hdz/config.hpp"
#include "perf/compare_liggghts/anchor_params.hpp"
#include "perf/ranks_main.hpp"
#include "src/dem/dem_solver.hpp"
#if HDZ_ENABLE_MPI
#include <mpi.h>

#include "src/parallel/mpi_decomposition.hpp"
#endif

using namespace hdz;
using namespace hdz::dem;

int run(int argc, char** argv, int ranks, int rank);

int main(int argc, char** argv) { return hdz::perf::main_over_ranks(argc, argv, run); }

int run(int argc, char** argv, int ranks, int rank) {
  Kokkos::ScopeGuard guard(argc, argv);
  int nsettle = 4000, nmeasure = 4000;
  int lx = 50, ly = 12, lz = 70;  // lattice sc 0.008 origin 0.5 in the 0.4 x 0.1 x 0.56 block
  int sort_interval = 2000;
  bool overlap = true;  // decomposed: the ghosts' exchange behind the interior contacts
  for (int a = 1; a < argc; ++a) {
    if (!std::strcmp(argv[a], "--nsettle") && a + 1 < argc)
      nsettle = std::atoi(argv[++a]);
    else if (!std::strcmp(argv[a], "--nmeasure") && a + 1 < argc)
      nmeasure = std::atoi(argv[++a]);
    else if (!std::strcmp(argv[a], "--no-overlap"))
      overlap = false;
    else if (!std::strcmp(argv[a], "--sort") && a + 1 < argc)
      sort_interval = std::atoi(argv[++a]);
    else if (!std::strcmp(argv[a], "--lattice") && a + 3 < argc) {
      lx = std::atoi(argv[++a]);
      ly = std::atoi(argv[++a]);
      lz = std::atoi(argv[++a]);
    }
  }
  DemParams p = liggghts_anchor_params(sort_interval);

  const int n = lx * ly * lz;
  HostGrains g(n, "dambreak");
  g.n_owned = n;
  const double a = 0.008, r = 0.004, m = 2650 * 4.0 / 3.0 * M_PI * r * r * r;
  int i = 0;
  for (int k = 0; k < lz; ++k)
    for (int jy = 0; jy < ly; ++jy)
      for (int ix = 0; ix < lx; ++ix, ++i) {
        g.x(i, 0) = (ix + 0.5) * a;
        g.x(i, 1) = (jy + 0.5) * a;
        g.x(i, 2) = (k + 0.5) * a;
        g.r(i) = r;
        g.m(i) = m;
        g.mat(i) = 0;
        g.gid(i) = i;
      }
  DemSolver s(p, g);
#if HDZ_ENABLE_MPI
  std::shared_ptr<parallel::MpiDecomposition> dec;
  if (ranks > 1) {
    parallel::DecompositionOptions opt;
    opt.log = rank == 0;
    opt.overlap = overlap;
    dec = std::make_shared<parallel::MpiDecomposition>(MPI_COMM_WORLD, opt);
    s.set_decomposition(dec);
  }
#endif
  s.run(nsettle);
  Kokkos::fence();
#if HDZ_ENABLE_MPI
  MPI_Barrier(MPI_COMM_WORLD);
  const double fw0 = dec ? dec->forward_seconds() : 0.0, rb0 = dec ? dec->rebuild_seconds() : 0.0;
  const double wt0 = dec ? dec->forward_wait_seconds() : 0.0;
#endif
  const auto t0 = std::chrono::steady_clock::now();
  s.run(nmeasure);
  Kokkos::fence();
#if HDZ_ENABLE_MPI
  MPI_Barrier(MPI_COMM_WORLD);
#endif
  const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const Energies e = s.energies();
  double sums[4] = {e.kinetic_translational, e.kinetic_rotational, static_cast<double>(s.n_grains()),
                    static_cast<double>(s.n_contacts())};
#if HDZ_ENABLE_MPI
  if (dec) dec->sum_over_ranks(sums, 4);
#endif
  const int n_grains = static_cast<int>(sums[2]);
  if (rank == 0)
    std::printf(
        "hdz steps %d grains %d ke %.12e rke %.12e loop_seconds %.3f grain_steps_per_s %.4e rebuilds %d "
        "contacts %d threads %d ranks %d\n",
        nsettle + nmeasure, n_grains, sums[0], sums[1], sec, static_cast<double>(n_grains) * nmeasure / sec,
        s.n_rebuilds(), static_cast<int>(sums[3]), ExecSpace::concurrency(), ranks);
#if HDZ_ENABLE_MPI
  if (dec) {
    // Per rank: ghosts, owned grains, the seconds of the ghosts' exchange (and of its wait) and of
    // the rebuild's exchanges.
    double mine[5] = {static_cast<double>(dec->n_ghosts()), static_cast<double>(s.n_grains()),
                      dec->forward_seconds() - fw0, dec->rebuild_seconds() - rb0,
                      dec->forward_wait_seconds() - wt0};
    std::vector<double> all(5 * static_cast<std::size_t>(ranks));
    MPI_Gather(mine, 5, MPI_DOUBLE, all.data(), 5, MPI_DOUBLE, 0, MPI_COMM_WORLD);
    if (rank == 0)
      for (int q = 0; q < ranks; ++q)
        std::printf(
            "hdz rank %d owned %.0f ghosts %.0f forward_share %.4f forward_wait_share %.4f "
            "rebuild_exchange_share %.4f forward_bytes_per_step %.0f rebalances %d overlap %d\n",
            q, all[5 * q + 1], all[5 * q], all[5 * q + 2] / sec, all[5 * q + 4] / sec, all[5 * q + 3] / sec,
            all[5 * q] * 9 * 8.0, dec->n_rebalances(), overlap ? 1 : 0);
  }
#endif
  return 0;
}
