// Sample generation: random sequential insertion in a column, then settling under gravity with
// the DEM itself (reduced stiffness, strong damping) until the sample is at rest.
#include "src/dem/deposition.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>

#include "src/core_base/cell_list.hpp"
#include "src/dem/dem_solver.hpp"

namespace hdz {
namespace dem {
namespace {
// Uniform double in [0, 1) from the 53 top bits: identical on every standard library.
double uniform01(std::mt19937_64& g) { return static_cast<double>(g() >> 11) * (1.0 / 9007199254740992.0); }
}  // namespace

HostGrains random_insertion(const DepositionParams& p, double z_top) {
  const int ns = static_cast<int>(p.radii.size());
  if (ns == 0 || p.mass_fractions.size() != p.radii.size())
    throw std::runtime_error("hdz::dem::deposition: radii and mass fractions differ in length");
  // Counts from the mass fractions (same density: volume fractions).
  std::vector<int> count(ns);
  double wsum = 0;
  for (double w : p.mass_fractions) wsum += w;
  if (p.n_grains > 0) {
    // Number fractions from mass fractions: n_k ~ w_k / r_k^3.
    double s = 0;
    for (int k = 0; k < ns; ++k) s += p.mass_fractions[k] / std::pow(p.radii[k], 3);
    int tot = 0;
    for (int k = 0; k < ns; ++k) {
      count[k] =
          static_cast<int>(std::lround(p.n_grains * p.mass_fractions[k] / std::pow(p.radii[k], 3) / s));
      tot += count[k];
    }
    count[ns - 1] += p.n_grains - tot;
  } else {
    for (int k = 0; k < ns; ++k)
      count[k] = static_cast<int>(std::lround(p.solid_volume * p.mass_fractions[k] / wsum /
                                              (4.0 / 3.0 * M_PI * std::pow(p.radii[k], 3))));
  }
  std::vector<double> rad;
  for (int k = 0; k < ns; ++k) rad.insert(rad.end(), count[k], p.radii[k]);
  std::mt19937_64 rng(p.seed);
  // Shuffle (Fisher-Yates with our own uniform), then insert larger grains first inside each
  // layer so that they find room; layers fill the column from the bed up.
  for (std::size_t i = rad.size(); i > 1; --i)
    std::swap(rad[i - 1], rad[static_cast<std::size_t>(uniform01(rng) * i)]);
  const int n = static_cast<int>(rad.size());
  double rmax = 0;
  for (double r : rad) rmax = std::max(rmax, r);
  const double Lx = p.hi.x - p.lo.x, Ly = p.hi.y - p.lo.y;
  std::vector<Vec3> pos(n);
  std::vector<double> rr(n);
  // Layer k spans [z0, z0 + dz]: grains are assigned to layers in order of the shuffled list.
  const double height = z_top - p.lo.z;
  // The grains placed so far, in cells of edge 2 r_max: a grain that overlaps a candidate lies in
  // a cell next to the candidate's (grains above z_top, where a crowded layer grows, share the
  // top cells).
  const double box_lo[3] = {p.lo.x, p.lo.y, p.lo.z}, box_hi[3] = {p.hi.x, p.hi.y, z_top};
  GrowingCellList placed_cells(CellGrid::covering(box_lo, box_hi, 2 * rmax, 4.0 * n + 64), n);
  const int n_layers = std::max(1, static_cast<int>(height / (4 * rmax)));
  int placed = 0;
  for (int L = 0; L < n_layers; ++L) {
    const int b = static_cast<int>(static_cast<long long>(n) * L / n_layers);
    const int e = static_cast<int>(static_cast<long long>(n) * (L + 1) / n_layers);
    std::sort(rad.begin() + b, rad.begin() + e, [](double a, double c) { return a > c; });
    for (int q = b; q < e; ++q) {
      const double r = rad[q];
      double zlo = p.lo.z + height * L / n_layers, zhi = p.lo.z + height * (L + 1) / n_layers;
      bool ok = false;
      for (int attempt = 0; attempt < 20000 && !ok; ++attempt) {
        if (attempt > 0 && attempt % 2000 == 0) zhi += 2 * rmax;  // crowded layer: let it grow
        const Vec3 c{p.lo.x + r + uniform01(rng) * (Lx - 2 * r), p.lo.y + r + uniform01(rng) * (Ly - 2 * r),
                     std::max(zlo, p.lo.z + r) + uniform01(rng) * (zhi - std::max(zlo, p.lo.z + r))};
        ok = true;
        placed_cells.for_each_near(c, [&](int o) {
          if (!ok) return;
          const Vec3 d = c - pos[o];
          const double s = r + rr[o];
          if (dot(d, d) < s * s) ok = false;
        });
        if (ok) {
          pos[placed] = c;
          rr[placed] = r;
          placed_cells.insert(placed, c);
          ++placed;
        }
      }
      if (!ok) throw std::runtime_error("hdz::dem::deposition: insertion failed (phi_insert too high)");
    }
  }
  HostGrains g(n, "hdz::dem::deposition");
  g.n_owned = n;
  for (int i = 0; i < n; ++i) {
    g.x(i, 0) = pos[i].x;
    g.x(i, 1) = pos[i].y;
    g.x(i, 2) = pos[i].z;
    g.r(i) = rr[i];
    g.m(i) = p.density * 4.0 / 3.0 * M_PI * rr[i] * rr[i] * rr[i];
    g.mat(i) = p.material;
    g.gid(i) = i;
  }
  return g;
}

double settle_shrink(const DepositionParams& p) {
  if (p.settle_shrink >= 0) return p.settle_shrink;
  if (!(p.E_final > p.E_settle * (1 + 1e-12))) return 0.0;
  // Hertz estimate of the lateral overlap strain at the bottom of the settled sample, where it is
  // largest: pressure p = rho phi g H (phi = 0.58), lateral force K p d^2 on a contact (K = 0.5),
  // pair R* = r/2. (With the mid-depth pressure the bottom corners stayed locked: measured on DM.)
  double vol = p.solid_volume, rsum = 0;
  for (double r : p.radii) rsum += r;
  const double r = rsum / std::max<std::size_t>(1, p.radii.size());
  if (p.n_grains > 0) vol = p.n_grains * 4.0 / 3.0 * M_PI * r * r * r;
  const double area = (p.hi.x - p.lo.x) * (p.hi.y - p.lo.y);
  const double phi = 0.58, H = vol / (phi * area);
  const double pressure = p.density * phi * std::fabs(p.gravity.z) * H;
  const double F = 0.5 * pressure * 4 * r * r;
  const double Es = p.E_settle / (2 * (1 - 0.3 * 0.3));
  const double delta = std::pow(3 * F / (4 * Es * std::sqrt(0.5 * r)), 2.0 / 3.0);
  // The stiff grains keep (E_settle / E_final)^(2/3) of that strain: only the rest is removed.
  return delta / (2 * r) * (1 - std::pow(p.E_settle / p.E_final, 2.0 / 3.0));
}

HostGrains generate_deposition(const DepositionParams& p, DepositionReport* report) {
  const auto t0 = std::chrono::steady_clock::now();
  double vol = p.solid_volume;
  if (p.n_grains > 0) {
    double s = 0, sv = 0;
    for (std::size_t k = 0; k < p.radii.size(); ++k) s += p.mass_fractions[k] / std::pow(p.radii[k], 3);
    for (std::size_t k = 0; k < p.radii.size(); ++k)
      sv += p.n_grains * p.mass_fractions[k] / std::pow(p.radii[k], 3) / s * 4.0 / 3.0 * M_PI *
            std::pow(p.radii[k], 3);
    vol = sv;
  }
  const double area = (p.hi.x - p.lo.x) * (p.hi.y - p.lo.y);
  const double z_top = p.lo.z + vol / (p.phi_insert * area);
  HostGrains g;
  const bool cached = p.load_settled && p.load_settled(g);
  // Settled soft, the packing holds lateral overlaps that a stiffer packing cannot hold in the
  // same box (the walls lock them in and the gate face releases them violently): it is settled in
  // a box narrower by the lateral overlap strain, and the relaxation widens the box to its size.
  const double shrink = settle_shrink(p);
  DepositionParams ps = p;
  for (int d = 0; d < 2; ++d) {
    const double lo = d == 0 ? p.lo.x : p.lo.y, hi = d == 0 ? p.hi.x : p.hi.y;
    const double c = 0.5 * shrink * (hi - lo);
    (d == 0 ? ps.lo.x : ps.lo.y) = lo + c;
    (d == 0 ? ps.hi.x : ps.hi.y) = hi - c;
  }
  if (!cached) g = random_insertion(ps, z_top);

  double rmin = 1e30;
  for (int i = 0; i < g.n_owned; ++i) rmin = std::min(rmin, g.r(i));
  // The settling run at stiffness E: grains material 0, walls ten times stiffer (as in the run).
  auto params_at = [&](double E, RollingModel rolling, const DepositionParams& box) {
    DemParams dp;
    dp.materials = {Material{E, 0.3, p.density, false}, Material{10 * E, 0.3, p.density, true}};
    dp.set_pair(0, 0, p.restitution, p.friction, p.rolling_friction);
    dp.set_pair(0, 1, p.restitution, p.friction, p.rolling_friction);
    dp.set_pair(1, 1, p.restitution, p.friction, p.rolling_friction);
    dp.gravity = p.gravity;
    dp.rolling = rolling;
    dp.skin = p.skin * rmin;
    dp.sort_interval = 500;
    dp.dt = p.dt_fraction * rayleigh_time(rmin, p.density, E, 0.3);
    dp.force_dt = true;
    dp.dt_warn = 1.0;
    dp.track_dissipation = false;
    dp.walls = {WallSpec::plane("bed", box.lo, Vec3{0, 0, 1}), WallSpec::plane("x0", box.lo, Vec3{1, 0, 0}),
                WallSpec::plane("x1", box.hi, Vec3{-1, 0, 0}), WallSpec::plane("y0", box.lo, Vec3{0, 1, 0}),
                WallSpec::plane("y1", box.hi, Vec3{0, -1, 0})};
    return dp;
  };
  // Runs in chunks until the mean kinetic energy per grain falls below ke_stop (not before
  // min_steps) or max_steps; returns the steps taken.
  auto last_report = std::chrono::steady_clock::now();
  auto settle = [&](DemSolver& solver, int min_steps, int max_steps, const char* stage, double E) {
    const int chunk = 200;
    int steps = 0;
    while (steps < max_steps) {
      solver.run(chunk);
      steps += chunk;
      if (p.cancelled && p.cancelled())
        throw DepositionCancelled("hdz::dem::deposition: stopped on request during the " +
                                  std::string(stage));
      const auto now = std::chrono::steady_clock::now();
      const bool report_now =
          p.progress && std::chrono::duration<double>(now - last_report).count() >= p.progress_seconds;
      if (steps < min_steps && !report_now) continue;
      const Energies e = solver.energies();
      const double ke = (e.kinetic_translational + e.kinetic_rotational) / solver.n_grains();
      if (report_now) {
        last_report = now;
        char buf[256];
        std::snprintf(
            buf, sizeof buf,
            "deposition: %s at E = %.3g Pa: %.4f s simulated (%d of at most %d steps), kinetic energy "
            "%.2e J per grain (stop below %.1e), %.0f s wall",
            stage, E, steps * solver.params().dt, steps, max_steps, ke, p.ke_stop,
            std::chrono::duration<double>(now - t0).count());
        p.progress(buf);
      }
      if (steps >= min_steps && ke < p.ke_stop) break;
    }
    return steps;
  };
  // Material index 0 inside the settling run; restored below.
  for (int i = 0; i < g.n_owned; ++i) g.mat(i) = 0;
  double E = p.E_settle;
  DemParams dp = params_at(E, RollingModel::cdt, ps);
  std::unique_ptr<DemSolver> solver;
  int steps = 0, settle_rebuilds = 0, relax_rebuilds = 0;
  if (!cached) {
    solver = std::make_unique<DemSolver>(dp, g);
    // Do not stop before the top of the column could have fallen to the top of the densest
    // packing it can form (random close packing, 0.64): at the start it is at rest too.
    const double fall = std::max(0.0, z_top - (p.lo.z + vol / (0.64 * area)));
    steps = settle(*solver, static_cast<int>(std::sqrt(2 * fall / std::fabs(p.gravity.z)) / dp.dt),
                   static_cast<int>(p.max_time / dp.dt), "settling", E);
    settle_rebuilds = solver->n_rebuilds();
    g = HostGrains(solver->grains().capacity(), "hdz::dem::deposition");
    deep_copy_grains(g, solver->grains());
    if (p.save_settled) p.save_settled(g);
  }
  const double settle_time = steps * dp.dt;
  const double settle_wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  int relax_stages = 0, relax_steps = 0;
  bool relax_converged = true;
  double relax_time = 0, overlap_settled = -1;
  // Equal geometric steps of at most stiffen_factor from E_settle to E_final. Each stage starts
  // from a copy of the grains (a cached settled sample enters here exactly as a computed one).
  const int n_stages =
      p.E_final > E * (1 + 1e-12)
          ? static_cast<int>(std::ceil(std::log(p.E_final / E) / std::log(p.stiffen_factor) - 1e-9))
          : 0;
  const double factor = n_stages > 0 ? std::pow(p.E_final / E, 1.0 / n_stages) : 1.0;
  for (int k = 1; k <= n_stages; ++k) {
    E = k == n_stages ? p.E_final : E * factor;
    dp = params_at(E, RollingModel::cdt, p);
    solver = std::make_unique<DemSolver>(dp, g);  // contact history restarts (grains at rest)
    if (k == 1) overlap_settled = solver->max_overlap_ratio();
    const int n = settle(*solver, static_cast<int>(p.relax_min_time / dp.dt),
                         static_cast<int>(p.relax_max_time / dp.dt), "relaxation", E);
    if (n >= static_cast<int>(p.relax_max_time / dp.dt)) relax_converged = false;
    ++relax_stages;
    relax_steps += n;
    relax_time += n * dp.dt;
    relax_rebuilds += solver->n_rebuilds();
    g = HostGrains(solver->grains().capacity(), "hdz::dem::deposition");
    deep_copy_grains(g, solver->grains());
  }
  if (!solver) solver = std::make_unique<DemSolver>(dp, g);  // cached and not relaxed
  if (overlap_settled < 0) overlap_settled = solver->max_overlap_ratio();
  HostGrains out(solver->grains().capacity(), "hdz::dem::deposition");
  deep_copy_grains(out, solver->grains());
  double top = 0;
  for (int i = 0; i < out.n_owned; ++i) top = std::max(top, out.x(i, 2) + out.r(i));
  if (report) {
    report->n_grains = out.n_owned;
    report->count_per_radius.assign(p.radii.size(), 0);
    // Bulk solid fraction: spheres with centres below 80 % of the height over that volume
    // (the free surface excluded, the wall layers included).
    double vs = 0;
    const double zc = p.lo.z + 0.8 * (top - p.lo.z);
    for (int i = 0; i < out.n_owned; ++i) {
      for (std::size_t k = 0; k < p.radii.size(); ++k)
        if (out.r(i) == p.radii[k]) report->count_per_radius[k]++;
      if (out.x(i, 2) < zc) vs += 4.0 / 3.0 * M_PI * std::pow(out.r(i), 3);
    }
    const double core = area * (zc - p.lo.z);
    report->from_cache = cached;
    report->shrink = shrink;
    report->settle_time = settle_time;
    report->steps = steps;
    report->max_overlap_settled = overlap_settled;
    report->relax_stages = relax_stages;
    report->relax_converged = relax_converged;
    report->relax_steps = relax_steps;
    report->relax_time = relax_time;
    const Energies e = solver->energies();
    report->ke_per_grain = (e.kinetic_translational + e.kinetic_rotational) / std::max(1, solver->n_grains());
    report->height = top - p.lo.z;
    report->solid_fraction = core > 0 ? vs / core : 0.0;
    report->max_overlap = solver->max_overlap_ratio();
    report->settle_wall_seconds = settle_wall;
    report->settle_rebuilds = settle_rebuilds;
    report->relax_rebuilds = relax_rebuilds;
    report->wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  for (int i = 0; i < out.n_owned; ++i) {
    out.mat(i) = p.material;
    for (int d = 0; d < 3; ++d) out.v(i, d) = out.w(i, d) = out.f(i, d) = out.t(i, d) = out.f_fluid(i, d) = 0;
  }
  return out;
}

}  // namespace dem
}  // namespace hdz
