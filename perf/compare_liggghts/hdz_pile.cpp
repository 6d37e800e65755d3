// hdz side of the settled-pile comparison with LIGGGHTS (run_pile.sh, in.pile; docs/stress.md
// "CDT against LIGGGHTS"): the pile of the hard case SettledPileHoldsWithoutDriftEpsd2
// (tests/stress/test_stress.cpp): 150 grains of 2 and 3 mm (mass fractions 0.3 / 0.7) inserted at
// random in a 4 x 4 cm box with a bed and four side walls, 50 MPa grains and 500 MPa walls,
// nu 0.3, e 0.1, mu 0.5, mu_r 0.15, vertical gravity, step 0.3 of the small grains' Rayleigh time.
// The parameters are those of the test, repeated here (the program prints the same line as the
// test, so the two can be compared to the digit).
//
// Two ways in:
//   hdz_pile --seed S --rolling cdt|epsd2 [--settle 20000] [--hold 20000]
//            [--write-insertion FILE] [--write-settled FILE]
//     the test's path: insert, settle, hold; optionally write the inserted state and the state
//     at the start of the hold as LIGGGHTS data files (atom_style granular, types 1 = grains,
//     2 = walls) for read_data;
//   hdz_pile --data FILE --rolling cdt|epsd2 [--hold 20000]
//     hold a state read from a data file (contact history starts empty, as in LIGGGHTS'
//     read_data), so that both codes hold the identical packing from the identical bits.
// Over the hold: every 1000 steps the largest displacement of any grain from its position at the
// start of the hold, the number of grains beyond 20 um (1 % of the small radius) and the
// translational kinetic energy (--trace prints them), then one summary line:
//   pile rolling <cdt|epsd2> seed <S|data>: held <t> s, largest drift <m> (<k> grains beyond 20 um),
//   KE_t <start> -> max <max> J
#include <Kokkos_Core.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <string>

#include "src/dem/dem_solver.hpp"
#include "src/dem/deposition.hpp"
#include "src/dem/grains_from_import.hpp"
#include "src/io/grain_import.hpp"
#include "src/io/grain_writer.hpp"
#include "tests/dem/settled_pile.hpp"

using namespace hdz;
using namespace hdz::dem;

namespace {

constexpr double kBox = test::kPileBox;  // box edge [m]
constexpr double kBound = 0.01 * 0.002;  // 1 % of the small radius [m]

using test::pile_insertion;
using test::pile_params;

std::map<std::int64_t, Vec3> by_gid(const DemSolver& s) {
  auto x = Kokkos::create_mirror_view_and_copy(HostSpace(), s.grains().x);
  auto g = Kokkos::create_mirror_view_and_copy(HostSpace(), s.grains().gid);
  std::map<std::int64_t, Vec3> m;
  for (int i = 0; i < s.n_grains(); ++i) m[g(i)] = load3(x, i);
  return m;
}

// The grains as a LIGGGHTS data file (atom ids from 1: the insertion's ids from 0, plus one);
// the box encloses the walls and the highest grain.
void write_state(const std::string& path, const HostGrains& h) {
  io::ImportedGrains g = imported_from_host(h, {{0, 1}});
  for (auto& id : g.id) ++id;
  double ztop = 0.08;
  for (int i = 0; i < g.size(); ++i) ztop = std::max(ztop, g.x[i][2] + 2 * g.radius[i]);
  io::write_lammps_data(path, g, io::AxisBox{{-0.001, -0.001, -0.001}, {kBox + 0.001, kBox + 0.001, ztop}}, 2,
                        "hdz settled pile");
}

}  // namespace

int main(int argc, char** argv) {
  Kokkos::ScopeGuard guard(argc, argv);
  std::uint64_t seed = 5;
  long long settle = 20000, hold = 20000;
  std::string rolling = "cdt", data, write_insertion, write_settled;
  bool trace = false;
  for (int a = 1; a < argc; ++a) {
    if (!std::strcmp(argv[a], "--seed") && a + 1 < argc)
      seed = std::strtoull(argv[++a], nullptr, 10);
    else if (!std::strcmp(argv[a], "--rolling") && a + 1 < argc)
      rolling = argv[++a];
    else if (!std::strcmp(argv[a], "--settle") && a + 1 < argc)
      settle = std::atoll(argv[++a]);
    else if (!std::strcmp(argv[a], "--hold") && a + 1 < argc)
      hold = std::atoll(argv[++a]);
    else if (!std::strcmp(argv[a], "--data") && a + 1 < argc)
      data = argv[++a];
    else if (!std::strcmp(argv[a], "--write-insertion") && a + 1 < argc)
      write_insertion = argv[++a];
    else if (!std::strcmp(argv[a], "--write-settled") && a + 1 < argc)
      write_settled = argv[++a];
    else if (!std::strcmp(argv[a], "--trace"))
      trace = true;
    else {
      std::fprintf(
          stderr,
          "usage: hdz_pile [--seed S] [--rolling cdt|epsd2] [--settle N] [--hold N] [--write-insertion F] "
          "[--write-settled F] [--data F] [--trace]\n");
      return 2;
    }
  }
  if (rolling != "cdt" && rolling != "epsd2") {
    std::fprintf(stderr, "hdz_pile: --rolling cdt or epsd2\n");
    return 2;
  }
  const RollingModel rm = rolling == "cdt" ? RollingModel::cdt : RollingModel::epsd2;
  const DemParams p = pile_params(rm);

  HostGrains start;
  if (!data.empty()) {
    io::GrainImportOptions opt;
    opt.format = io::GrainFileFormat::lammps_data;
    opt.type_to_material = {{1, 0}};
    opt.domain = io::AxisBox{{0, 0, 0}, {kBox, kBox, 1.0}};
    try {
      start = to_host_grains(io::import_grains(data, opt));
    } catch (const io::ImportError& e) {
      std::fprintf(stderr, "hdz_pile: %s\n", e.what());
      return 1;
    }
    settle = 0;
  } else {
    start = pile_insertion(seed);
    if (!write_insertion.empty()) write_state(write_insertion, start);
  }
  std::printf("hdz_pile dt %.17g threads %d\n", p.dt, ExecSpace::concurrency());

  DemSolver s(p, start);
  const int n0 = s.n_grains();
  s.run(static_cast<int>(settle));
  if (!write_settled.empty()) write_state(write_settled, s.save().grains);
  const auto x0 = by_gid(s);
  const double ke0 = s.energies().kinetic_translational;
  double ke_max = 0, drift = 0;
  int beyond = 0;
  for (long long k = 0; k < hold; k += 1000) {
    s.run(1000);
    const double ke = s.energies().kinetic_translational;
    ke_max = std::max(ke_max, ke);
    drift = 0;
    beyond = 0;
    for (const auto& [id, x] : by_gid(s)) {
      const double d = norm(x - x0.at(id));
      drift = std::max(drift, d);
      beyond += d > kBound ? 1 : 0;
    }
    if (trace)
      std::printf("hold step %lld ke %.6e rke %.6e drift %.6e beyond %d\n", k + 1000, ke,
                  s.energies().kinetic_rotational, drift, beyond);
  }
  const std::string who = data.empty() ? std::to_string(seed) : std::string("data");
  std::printf(
      "pile rolling %s seed %s: held %.3g s, largest drift %.3e m (%d grains beyond 20 um), KE_t %.3e -> max "
      "%.3e J, grains %d of %d\n",
      rolling.c_str(), who.c_str(), hold * p.dt, drift, beyond, ke0, ke_max, s.n_grains(), n0);
  return 0;
}
