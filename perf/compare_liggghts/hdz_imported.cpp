// hdz side of the second LIGGGHTS comparison: starts from a LIGGGHTS data file (written by
// gen_imported, read by LIGGGHTS' read_data in in.imported) through hdz::io::import_grains and
// runs it with the physics of in.dambreak (as hdz_dambreak: Hertz-Mindlin with history, CDT
// rolling friction, grains 70 GPa / walls 700 GPa, the five wall planes, 18° gravity,
// dt = 5e-7 s, skin 2 mm). Prints the translational and rotational kinetic energy at the start
// and after nsteps (default 8000), and the rate over the whole run.
//
//   hdz_imported --data FILE [--nsteps 8000] [--sort 2000]
#include <Kokkos_Core.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "perf/compare_liggghts/anchor_params.hpp"
#include "src/dem/dem_solver.hpp"
#include "src/dem/grains_from_import.hpp"
#include "src/io/grain_import.hpp"

using namespace hdz;
using namespace hdz::dem;

int main(int argc, char** argv) {
  Kokkos::ScopeGuard guard(argc, argv);
  std::string data;
  int nsteps = 8000, sort_interval = 2000;
  for (int a = 1; a < argc; ++a) {
    if (!std::strcmp(argv[a], "--data") && a + 1 < argc)
      data = argv[++a];
    else if (!std::strcmp(argv[a], "--nsteps") && a + 1 < argc)
      nsteps = std::atoi(argv[++a]);
    else if (!std::strcmp(argv[a], "--sort") && a + 1 < argc)
      sort_interval = std::atoi(argv[++a]);
  }
  if (data.empty()) {
    std::fprintf(stderr, "usage: hdz_imported --data FILE [--nsteps N] [--sort S]\n");
    return 2;
  }
  DemParams p = liggghts_anchor_params(sort_interval);

  io::GrainImportOptions opt;
  opt.format = io::GrainFileFormat::lammps_data;
  opt.type_to_material = {{1, 0}, {2, 1}};
  opt.domain = io::AxisBox{{0, 0, 0}, {1.6, 0.1, 0.6}};
  opt.walls = {{"bed", {0, 0, 0}, {0, 0, 1}},
               {"side y=0", {0, 0, 0}, {0, 1, 0}},
               {"side y=0.1", {0, 0.1, 0}, {0, -1, 0}},
               {"back x=0", {0, 0, 0}, {1, 0, 0}},
               {"front x=1.6", {1.6, 0, 0}, {-1, 0, 0}}};
  io::ImportedGrains imported;
  try {
    imported = io::import_grains(data, opt);
  } catch (const io::ImportError& e) {
    std::fprintf(stderr, "hdz_imported: %s\n", e.what());
    return 1;
  }
  std::fprintf(stderr, "%s\n", imported.log.c_str());
  const HostGrains host = to_host_grains(imported);

  DemSolver s(p, host);
  const Energies e0 = s.energies();
  Kokkos::fence();
  const auto t0 = std::chrono::steady_clock::now();
  s.run(nsteps);
  Kokkos::fence();
  const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const Energies e = s.energies();
  std::printf(
      "hdz_imported steps %d grains %d ke0 %.8e rke0 %.8e ke %.8e rke %.8e loop_seconds %.3f "
      "grain_steps_per_s %.4e rebuilds %d contacts %d wall_contacts %d threads %d\n",
      nsteps, s.n_grains(), e0.kinetic_translational, e0.kinetic_rotational, e.kinetic_translational,
      e.kinetic_rotational, sec, static_cast<double>(s.n_grains()) * nsteps / std::max(sec, 1e-30),
      s.n_rebuilds(), s.n_contacts(), s.n_wall_contacts(), ExecSpace::concurrency());
  return 0;
}
