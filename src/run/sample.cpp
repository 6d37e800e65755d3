// Sample generation dispatch, see sample.hpp.
#include "src/run/sample.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>

#include "src/dem/deposition.hpp"
#include "src/io/grain_import.hpp"

namespace hdz {

HostGrains make_lattice_sample(const Scene& s, const SceneDerived& d) {
  const double a = 2 * d.r_max;
  const double Lp = s.real("geometry.sample_length"), W = s.real("geometry.width");
  const int nx = static_cast<int>(std::floor(Lp / a + 1e-9)), ny = static_cast<int>(std::floor(W / a + 1e-9));
  const int per_layer = nx * ny;
  const long long n = d.n_grains;
  const int nz = static_cast<int>((n + per_layer - 1) / per_layer);
  if (nz * a > s.real("geometry.sample_height") + 1e-9)
    throw SceneError(s.name() + ": the lattice of " + std::to_string(n) +
                     " grains is taller than geometry.sample_height");
  std::vector<double> radii;
  for (size_t k = 0; k < d.radii.size(); ++k) radii.insert(radii.end(), d.counts[k], d.radii[k]);
  std::mt19937_64 rng(static_cast<std::uint64_t>(s.integer("scene.seed")));
  std::shuffle(radii.begin(), radii.end(), rng);
  HostGrains g(static_cast<int>(n), "hdz::sample");
  const double rho = s.real("grains.density");
  for (long long i = 0; i < n; ++i) {
    const long long ix = i % nx, iy = (i / nx) % ny, iz = i / per_layer;
    g.x(i, 0) = (ix + 0.5) * a;
    g.x(i, 1) = (iy + 0.5) * a;
    g.x(i, 2) = (iz + 0.5) * a;
    g.r(i) = radii[i];
    g.m(i) = rho * 4.0 / 3.0 * M_PI * std::pow(radii[i], 3);
    g.mat(i) = 0;
    g.gid(i) = i;
  }
  g.n_owned = static_cast<int>(n);
  return g;
}

HostGrains make_sample(const Scene& s, const SceneDerived& d, std::string& log) {
  const auto& method = s.string("sample.method");
  if (method == "lattice") {
    log = "hdz: sample: simple cubic lattice of " + std::to_string(d.n_grains) + " grains";
    return make_lattice_sample(s, d);
  }
  if (method == "import") {
    io::GrainImportOptions o;
    o.format = io::grain_file_format_from_string(s.string("sample.format"));
    o.type_to_material = io::type_materials_from_array(s.reals("sample.type_materials"));
    const double W = s.real("geometry.width");
    o.domain = io::AxisBox{{0, 0, 0}, {d.x_end, W, d.top}};
    o.walls = {{"bed", {0, 0, 0}, {0, 0, 1}},
               {"side y=0", {0, 0, 0}, {0, 1, 0}},
               {"side y=W", {0, W, 0}, {0, -1, 0}},
               {"back", {0, 0, 0}, {1, 0, 0}}};
    std::filesystem::path file = s.string("sample.file");
    if (file.is_relative()) file = std::filesystem::path(s.name()).parent_path() / file;
    auto imported = io::import_grains(file.string(), o);
    log = "hdz: sample: " + imported.log;
    return io::to_host_grains(imported);
  }
  return make_deposited_sample(s, d, log);
}

HostGrains make_deposited_sample(const Scene& s, const SceneDerived& d, std::string& log) {
  dem::DepositionParams p;
  p.lo = {0, 0, 0};
  p.hi = {s.real("geometry.sample_length"), s.real("geometry.width"), s.real("geometry.sample_height")};
  p.radii = d.radii;
  p.mass_fractions = s.reals("grains.mass_fractions");
  p.n_grains = static_cast<int>(d.n_grains);
  p.density = s.real("grains.density");
  p.seed = static_cast<std::uint64_t>(s.integer("scene.seed"));
  p.E_settle = s.is_set("sample.settle_youngs_modulus")
                   ? s.real("sample.settle_youngs_modulus")
                   : std::min(s.real("grains.youngs_modulus"), p.E_settle);
  if (s.is_set("sample.settle_time")) p.max_time = s.real("sample.settle_time");
  p.gravity = {0, 0, -s.real("geometry.gravity")};
  dem::DepositionReport rep;
  HostGrains g = dem::generate_deposition(p, &rep);
  char buf[320];
  std::snprintf(
      buf, sizeof buf,
      "hdz: sample: %d grains deposited (seed %llu): %d steps, %.3f s settled, height %.4f m, solid fraction "
      "%.3f, largest overlap %.2e r, %.1f s wall",
      rep.n_grains, static_cast<unsigned long long>(p.seed), rep.steps, rep.settle_time, rep.height,
      rep.solid_fraction, rep.max_overlap, rep.wall_seconds);
  log = buf;
  const double E = s.real("grains.youngs_modulus");
  if (E > 10 * p.E_settle) {
    std::snprintf(
        buf, sizeof buf,
        "\nhdz: warning: the sample settled at E = %.3g Pa, %.0fx softer than the grains: its overlaps are "
        "too deep for E = %.3g Pa and push the grains apart in the first steps (set "
        "sample.settle_youngs_modulus, or hold the gate closed with geometry.gate_release_time to let it "
        "relax)",
        p.E_settle, E / p.E_settle, E);
    log += buf;
  }
  return g;
}

}  // namespace hdz
