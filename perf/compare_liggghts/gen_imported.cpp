// Writes the start state of the second LIGGGHTS comparison: a random polydisperse gas of spheres
// (radii 2, 4, 6 mm in equal numbers, density 2650 kg/m^3) at random non-overlapping positions
// inside an insertion region of the in.dambreak box, each grain with a velocity uniform in
// [-vmax, vmax] and an angular velocity uniform in [-wmax, wmax] per component. Written with
// hdz::io::write_lammps_data (atom_style granular, types 1 = grains, 2 = walls) so that LIGGGHTS'
// read_data and hdz's import_grains start from the same bits. Reproducible from the seed on
// every platform (own uniform from the top 53 bits of mt19937_64).
//
//   gen_imported --out FILE [--n 9000] [--seed 1] [--vmax 1] [--wmax 50]
//                [--region xlo xhi ylo yhi zlo zhi]   (default: the sample block of in.dambreak)
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <random>
#include <string>
#include <vector>

#include "src/io/grain_import.hpp"
#include "src/io/grain_writer.hpp"

namespace {

struct Rng {
  std::mt19937_64 engine;
  explicit Rng(std::uint64_t seed) : engine(seed) {}
  double uniform() { return static_cast<double>(engine() >> 11) * 0x1.0p-53; }  // [0, 1)
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
};

// Uniform grid of cells of edge 2 r_max over the region, for the overlap test of an insertion.
struct Grid {
  std::array<double, 3> lo;
  double edge;
  std::array<int, 3> n;
  std::vector<std::vector<int>> cells;
  Grid(const hdz::io::AxisBox& region, double cell_edge) : lo(region.lo), edge(cell_edge) {
    for (int d = 0; d < 3; ++d)
      n[d] = std::max(1, static_cast<int>(std::ceil((region.hi[d] - region.lo[d]) / edge)));
    cells.resize(static_cast<std::size_t>(n[0]) * n[1] * n[2]);
  }
  int coord(double x, int d) const {
    const int c = static_cast<int>(std::floor((x - lo[d]) / edge));
    return std::min(std::max(c, 0), n[d] - 1);
  }
  std::vector<int>& cell(int i, int j, int k) {
    return cells[(static_cast<std::size_t>(k) * n[1] + j) * n[0] + i];
  }
};

}  // namespace

int main(int argc, char** argv) {
  std::string out;
  int n = 9000;
  std::uint64_t seed = 1;
  double vmax = 1.0, wmax = 50.0;
  hdz::io::AxisBox region{{0.0, 0.0, 0.0}, {0.4, 0.1, 0.56}};
  const hdz::io::AxisBox box{{0.0, 0.0, 0.0}, {1.6, 0.1, 0.6}};  // create_box of in.dambreak
  for (int a = 1; a < argc; ++a) {
    if (!std::strcmp(argv[a], "--out") && a + 1 < argc)
      out = argv[++a];
    else if (!std::strcmp(argv[a], "--n") && a + 1 < argc)
      n = std::atoi(argv[++a]);
    else if (!std::strcmp(argv[a], "--seed") && a + 1 < argc)
      seed = std::strtoull(argv[++a], nullptr, 10);
    else if (!std::strcmp(argv[a], "--vmax") && a + 1 < argc)
      vmax = std::atof(argv[++a]);
    else if (!std::strcmp(argv[a], "--wmax") && a + 1 < argc)
      wmax = std::atof(argv[++a]);
    else if (!std::strcmp(argv[a], "--region") && a + 6 < argc) {
      for (int d = 0; d < 3; ++d) {
        region.lo[d] = std::atof(argv[++a]);
        region.hi[d] = std::atof(argv[++a]);
      }
    } else {
      std::fprintf(stderr, "gen_imported: unknown or incomplete argument '%s'\n", argv[a]);
      return 2;
    }
  }
  if (out.empty() || n <= 0) {
    std::fprintf(stderr,
                 "usage: gen_imported --out FILE [--n N] [--seed S] [--vmax V] [--wmax W] "
                 "[--region xlo xhi ylo yhi zlo zhi]\n");
    return 2;
  }
  for (int d = 0; d < 3; ++d)
    if (region.lo[d] < box.lo[d] || region.hi[d] > box.hi[d] || region.hi[d] <= region.lo[d]) {
      std::fprintf(stderr, "gen_imported: the region must lie inside the box 0 1.6 0 0.1 0 0.6\n");
      return 2;
    }

  const double radii[3] = {0.002, 0.004, 0.006}, rho = 2650.0, r_max = 0.006;
  Rng rng(seed);
  Grid grid(region, 2.0 * r_max);
  hdz::io::ImportedGrains g;
  // Largest grains first (grain k has radius radii[2 - 3k/n]), so that the small ones fill the gaps.
  const int max_tries = 100000;
  for (int k = 0; k < n; ++k) {
    const double r = radii[2 - (3 * k) / n];
    std::array<double, 3> x{};
    bool placed = false;
    for (int t = 0; t < max_tries && !placed; ++t) {
      for (int d = 0; d < 3; ++d) x[d] = rng.uniform(region.lo[d] + r, region.hi[d] - r);
      const int ci = grid.coord(x[0], 0), cj = grid.coord(x[1], 1), ck = grid.coord(x[2], 2);
      placed = true;
      for (int k3 = std::max(ck - 1, 0); placed && k3 <= std::min(ck + 1, grid.n[2] - 1); ++k3)
        for (int j3 = std::max(cj - 1, 0); placed && j3 <= std::min(cj + 1, grid.n[1] - 1); ++j3)
          for (int i3 = std::max(ci - 1, 0); placed && i3 <= std::min(ci + 1, grid.n[0] - 1); ++i3)
            for (int o : grid.cell(i3, j3, k3)) {
              const double dx = x[0] - g.x[o][0], dy = x[1] - g.x[o][1], dz = x[2] - g.x[o][2];
              const double rr = r + g.radius[o];
              if (dx * dx + dy * dy + dz * dz < rr * rr) {
                placed = false;
                break;
              }
            }
    }
    if (!placed) {
      std::fprintf(stderr, "gen_imported: no room for grain %d of %d after %d tries (region too small)\n",
                   k + 1, n, max_tries);
      return 1;
    }
    grid.cell(grid.coord(x[0], 0), grid.coord(x[1], 1), grid.coord(x[2], 2)).push_back(k);
    g.id.push_back(k + 1);
    g.type.push_back(1);
    g.material.push_back(0);
    g.x.push_back(x);
    g.radius.push_back(r);
    g.mass.push_back(4.0 * M_PI / 3.0 * r * r * r * rho);
    std::array<double, 3> v{}, w{};
    for (int d = 0; d < 3; ++d) v[d] = rng.uniform(-vmax, vmax);
    for (int d = 0; d < 3; ++d) w[d] = rng.uniform(-wmax, wmax);
    g.v.push_back(v);
    g.w.push_back(w);
  }
  g.has_velocities = g.has_angular_velocities = true;

  double et = 0, er = 0, vol = 0;
  for (int k = 0; k < n; ++k) {
    const double r = g.radius[k], m = g.mass[k];
    for (int d = 0; d < 3; ++d) {
      et += 0.5 * m * g.v[k][d] * g.v[k][d];
      er += 0.5 * 0.4 * m * r * r * g.w[k][d] * g.w[k][d];
    }
    vol += 4.0 * M_PI / 3.0 * r * r * r;
  }
  double region_volume = 1;
  for (int d = 0; d < 3; ++d) region_volume *= region.hi[d] - region.lo[d];
  try {
    hdz::io::write_lammps_data(out, g, box, 2,
                               "hdz random moving polydisperse packing, seed " + std::to_string(seed));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gen_imported: %s\n", e.what());
    return 1;
  }
  std::printf("gen_imported grains %d seed %llu solid_fraction %.4f ke %.8e rke %.8e file %s\n", n,
              static_cast<unsigned long long>(seed), vol / region_volume, et, er, out.c_str());
  return 0;
}
