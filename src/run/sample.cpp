// Sample generation dispatch, see sample.hpp.
#include "src/run/sample.hpp"

#include <unistd.h>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>
#include <sstream>

#include <Kokkos_Core.hpp>

#include "hdz/config.hpp"
#include "src/dem/deposition.hpp"
#include "src/dem/grains_from_import.hpp"
#include "src/io/grain_import.hpp"
#include "src/io/h5file.hpp"
#include "src/run/simulation.hpp"

namespace hdz {

HostGrains make_lattice_sample(const RunParams& p) {
  const GrainParams& d = p.grains;
  const double a = 2 * d.r_max;
  const double Lp = p.geometry.sample_length, W = p.geometry.width;
  const int nx = static_cast<int>(std::floor(Lp / a + 1e-9)), ny = static_cast<int>(std::floor(W / a + 1e-9));
  const int per_layer = nx * ny;
  const long long n = d.n_grains;
  const int nz = static_cast<int>((n + per_layer - 1) / per_layer);
  if (nz * a > p.geometry.sample_height + 1e-9)
    throw SceneError(p.run.scene_file + ": the lattice of " + std::to_string(n) +
                     " grains is taller than geometry.sample_height");
  std::vector<double> radii;
  for (size_t k = 0; k < d.radii.size(); ++k) radii.insert(radii.end(), d.counts[k], d.radii[k]);
  std::mt19937_64 rng(static_cast<std::uint64_t>(p.sample.seed));
  std::shuffle(radii.begin(), radii.end(), rng);
  HostGrains g(static_cast<int>(n), "hdz::sample");
  const double rho = d.density;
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

HostGrains make_sample(const RunParams& p, std::string& log) {
  if (p.sample.method == SampleMethod::lattice) {
    log = "hdz: sample: simple cubic lattice of " + std::to_string(p.grains.n_grains) + " grains";
    return make_lattice_sample(p);
  }
  if (p.sample.method == SampleMethod::import) {
    io::GrainImportOptions o;
    o.format = io::grain_file_format_from_string(p.sample.format);
    o.type_to_material = io::type_materials_from_array(p.sample.type_materials);
    const double W = p.geometry.width;
    o.domain = io::AxisBox{{0, 0, 0}, {p.geometry.x_end, W, p.geometry.top}};
    o.walls = {{"bed", {0, 0, 0}, {0, 0, 1}},
               {"side y=0", {0, 0, 0}, {0, 1, 0}},
               {"side y=W", {0, W, 0}, {0, -1, 0}},
               {"back", {0, 0, 0}, {1, 0, 0}}};
    auto imported = io::import_grains(p.sample.file, o);
    log = "hdz: sample: " + imported.log;
    return to_host_grains(imported);
  }
  return make_deposited_sample(p, log);
}

namespace {
// Bump when the insertion or the settling changes what they produce for the same parameters.
constexpr int kSettlingVersion = 3;

std::string settled_cache_path(const std::string& output_dir, const dem::DepositionParams& p) {
  // Everything that shapes the settled sample, and what makes a run reproducible (the build's
  // version and compiler, the backend and the thread count).
  std::ostringstream k;
  k.precision(17);
  k << "settled v" << kSettlingVersion << " " << HDZ_VERSION << " " << HDZ_CXX_COMPILER << " " << HDZ_BACKEND
    << " threads " << Kokkos::DefaultExecutionSpace().concurrency() << " box " << p.lo.x << " " << p.lo.y
    << " " << p.lo.z << " " << p.hi.x << " " << p.hi.y << " " << p.hi.z << " n " << p.n_grains << " V "
    << p.solid_volume << " rho " << p.density << " seed " << p.seed << " phi " << p.phi_insert << " E "
    << p.E_settle << " e " << p.restitution << " mu " << p.friction << " mur " << p.rolling_friction << " dt "
    << p.dt_fraction << " tmax " << p.max_time << " ke " << p.ke_stop << " g " << p.gravity.x << " "
    << p.gravity.y << " " << p.gravity.z << " shrink " << dem::settle_shrink(p) << " radii";
  for (double r : p.radii) k << " " << r;
  k << " w";
  for (double w : p.mass_fractions) k << " " << w;
  std::uint64_t h = 1469598103934665603ull;  // FNV-1a
  for (unsigned char c : k.str()) {
    h ^= c;
    h *= 1099511628211ull;
  }
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(h));
  return output_dir + "/samples/settled-" + hex + ".h5";
}

bool read_settled(const std::string& path, HostGrains& g) {
  if (!std::filesystem::exists(path)) return false;
  io::H5File f(path, io::H5File::Mode::read);
  const auto dims = f.dims("/grains/radius");
  const int n = dims.empty() ? 0 : static_cast<int>(dims[0]);
  g = HostGrains(n, "hdz::sample");  // the fields the cache does not hold stay zero (material 0)
  g.n_owned = n;
  for_each_grain_field([&](const GrainField& fd, auto field) {
    if (!(fd.use & GrainField::sample)) return;
    auto& v = field(g);
    const std::string ds = std::string("/grains/") + fd.label;
    const auto want = static_cast<std::size_t>(n) * grain_field_width(v);
    auto check = [&](std::size_t got) {
      if (got != want)
        throw std::runtime_error(path + ": inconsistent cached sample (delete the file to deposit anew)");
    };
    if constexpr (std::is_floating_point_v<typename std::decay_t<decltype(v)>::non_const_value_type>) {
      const auto rows = f.read_doubles(ds);
      check(rows.size());
      set_grain_field_rows(v, rows, n);
    } else {
      const auto rows = f.read_ints(ds);
      check(rows.size());
      set_grain_field_rows(v, rows, n);
    }
  });
  return true;
}

void write_settled(const std::string& path, const HostGrains& g) {
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  // A private name first, then an atomic rename: concurrent runs never see half a file.
  const std::string tmp = path + "." + std::to_string(::getpid());
  const int n = g.n_owned;
  {
    io::H5File f(tmp, io::H5File::Mode::create);
    for_each_grain_field([&](const GrainField& fd, auto field) {
      if (!(fd.use & GrainField::sample)) return;
      const auto& v = field(g);
      f.write_array(std::string("/grains/") + fd.label, grain_field_rows(v, n), grain_field_dims(v, n));
    });
    f.close();
  }
  std::filesystem::rename(tmp, path);
}
}  // namespace

HostGrains make_deposited_sample(const RunParams& rp, std::string& log) {
  dem::DepositionParams p = rp.sample.deposition;
  const double E = rp.dem.params.materials[0].E;
  p.progress = [](const std::string& line) { std::fprintf(stderr, "hdz: %s\n", line.c_str()); };
  p.cancelled = [] { return stop_requested(); };
  std::string cache_file;
  if (rp.sample.cache) {
    cache_file = settled_cache_path(rp.sample.cache_dir, p);
    p.load_settled = [cache_file](HostGrains& g) { return read_settled(cache_file, g); };
    p.save_settled = [cache_file](const HostGrains& g) { write_settled(cache_file, g); };
  }
  dem::DepositionReport rep;
  HostGrains g = dem::generate_deposition(p, &rep);
  char buf[512];
  std::snprintf(
      buf, sizeof buf,
      "hdz: sample: %d grains deposited (seed %llu): %d steps, %.3f s settled, height %.4f m, solid fraction "
      "%.3f, largest overlap %.2e r, %.1f s wall",
      rep.n_grains, static_cast<unsigned long long>(p.seed), rep.steps, rep.settle_time, rep.height,
      rep.solid_fraction, rep.max_overlap, rep.wall_seconds);
  log = buf;
  if (rep.from_cache)
    log = "hdz: sample: " + std::to_string(rep.n_grains) + " grains, settled sample read from " + cache_file +
          " (sample.cache = false to deposit anew)";
  else if (!cache_file.empty())
    log += "\nhdz: sample: settled sample cached in " + cache_file;
  if (rep.relax_stages > 0) {
    std::snprintf(
        buf, sizeof buf,
        "\nhdz: sample: settled in a box narrower by %.2g %%, then relaxed from E = %.3g Pa to the grains' "
        "%.3g Pa in %d stiffness steps (%d steps, %.4f s simulated): largest overlap %.2e r -> %.2e r, "
        "kinetic "
        "energy %.1e J per grain",
        100 * rep.shrink, p.E_settle, E, rep.relax_stages, rep.relax_steps, rep.relax_time,
        rep.max_overlap_settled, rep.max_overlap, rep.ke_per_grain);
    log += buf;
    if (!rep.relax_converged) {
      std::snprintf(
          buf, sizeof buf,
          "\nhdz: warning: a relaxation stage reached its %.3g s limit above %.1e J per grain; the run "
          "starts from a sample still moving that much (hold the gate with geometry.gate_release_time "
          "to let it settle in the run)",
          p.relax_max_time, p.ke_stop);
      log += buf;
    }
  }
  if (E > 10 * p.E_settle && rep.relax_stages == 0) {
    std::snprintf(
        buf, sizeof buf,
        "\nhdz: warning: the sample settled at E = %.3g Pa, %.0fx softer than the grains: its overlaps are "
        "too deep for E = %.3g Pa and push the grains apart in the first steps (set "
        "sample.settle_youngs_modulus, or hold the gate closed with geometry.gate_release_time to let it "
        "relax, or leave sample.relax on)",
        p.E_settle, E / p.E_settle, E);
    log += buf;
  }
  return g;
}

}  // namespace hdz
