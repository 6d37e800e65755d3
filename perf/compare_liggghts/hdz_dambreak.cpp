// The LIGGGHTS anchor scene in.dambreak set up in hdz: 42,000 spheres of r = 4 mm on a simple
// cubic lattice (touching), walls bed/sides/back/front, 18° slope, Hertz-Mindlin with history
// and CDT rolling friction, grains 70 GPa / walls 700 GPa, dt = 5e-7 s, skin 2 mm. Runs
// nsettle + nmeasure steps like the two `run` blocks of the input and prints the translational
// and rotational kinetic energy and the rate of the second block.
#include <Kokkos_Core.hpp>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "perf/compare_liggghts/anchor_params.hpp"
#include "src/dem/dem_solver.hpp"

using namespace hdz;
using namespace hdz::dem;

int main(int argc, char** argv) {
  Kokkos::ScopeGuard guard(argc, argv);
  int nsettle = 4000, nmeasure = 4000;
  int lx = 50, ly = 12, lz = 70;  // lattice sc 0.008 origin 0.5 in the 0.4 x 0.1 x 0.56 block
  int sort_interval = 2000;
  for (int a = 1; a < argc; ++a) {
    if (!std::strcmp(argv[a], "--nsettle") && a + 1 < argc)
      nsettle = std::atoi(argv[++a]);
    else if (!std::strcmp(argv[a], "--nmeasure") && a + 1 < argc)
      nmeasure = std::atoi(argv[++a]);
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
  s.run(nsettle);
  Kokkos::fence();
  const auto t0 = std::chrono::steady_clock::now();
  s.run(nmeasure);
  Kokkos::fence();
  const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const Energies e = s.energies();
  std::printf(
      "hdz steps %d grains %d ke %.6e rke %.6e loop_seconds %.3f grain_steps_per_s %.4e rebuilds %d "
      "contacts %d threads %d\n",
      nsettle + nmeasure, s.n_grains(), e.kinetic_translational, e.kinetic_rotational, sec,
      static_cast<double>(s.n_grains()) * nmeasure / sec, s.n_rebuilds(), s.n_contacts(),
      ExecSpace::concurrency());
  return 0;
}
