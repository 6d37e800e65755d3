// Derived scene values, see derived.hpp.
#include "src/run/derived.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace hdz {

SceneDerived derive(const Scene& s) {
  SceneDerived d;
  d.radii = s.reals("grains.radii");
  const auto& frac = s.reals("grains.mass_fractions");
  d.r_min = *std::min_element(d.radii.begin(), d.radii.end());
  d.r_max = *std::max_element(d.radii.begin(), d.radii.end());
  // One density for all grains: mass fractions are volume fractions. N_k = f_k V / v_k.
  std::vector<double> per_volume(d.radii.size());
  for (size_t k = 0; k < d.radii.size(); ++k)
    per_volume[k] = frac[k] / (4.0 / 3.0 * M_PI * std::pow(d.radii[k], 3));
  double V = s.real("grains.solid_volume");
  if (s.integer("grains.count") > 0) {
    double sum = 0;
    for (double p : per_volume) sum += p;
    V = static_cast<double>(s.integer("grains.count")) / sum;
  }
  d.counts.resize(d.radii.size());
  for (size_t k = 0; k < d.radii.size(); ++k) {
    d.counts[k] = std::llround(V * per_volume[k]);
    d.n_grains += d.counts[k];
    d.solid_volume += static_cast<double>(d.counts[k]) * 4.0 / 3.0 * M_PI * std::pow(d.radii[k], 3);
  }
  if (d.n_grains <= 0) throw SceneError(s.name() + ": the scene has no grains (grains.count / solid_volume)");

  const double E = s.real("grains.youngs_modulus"), nu = s.real("grains.poisson_ratio");
  const double rho = s.real("grains.density");
  const double G = E / (2 * (1 + nu));
  d.t_rayleigh = M_PI * d.r_min * std::sqrt(rho / G) / (0.1631 * nu + 0.8766);
  d.dt_fraction = s.real("dem.timestep") / d.t_rayleigh;
  char buf[256];
  if (d.dt_fraction > kRayleighRefuse && !s.boolean("dem.force_timestep")) {
    std::snprintf(buf, sizeof buf,
                  "%s: key 'dem.timestep' = %g s is %.2f of the Rayleigh time %.3g s (allowed up to %.2f; "
                  "set dem.force_timestep = true to run anyway)",
                  s.name().c_str(), s.real("dem.timestep"), d.dt_fraction, d.t_rayleigh, kRayleighRefuse);
    throw SceneError(buf);
  }
  if (d.dt_fraction > kRayleighWarn) {
    std::snprintf(buf, sizeof buf,
                  "dem.timestep is %.2f of the Rayleigh time (> %.1f): contacts are coarsely resolved",
                  d.dt_fraction, kRayleighWarn);
    d.warnings.push_back(buf);
  }
  if (s.boolean("fluid.enabled")) {
    if (s.real("fluid.surface_tension") > 0)
      throw SceneError(s.name() +
                       ": key 'fluid.surface_tension' > 0: CSF surface tension is not implemented "
                       "(allowed: 0; the Weber number of the scenes is large, SPEC §3)");
    if (s.real("geometry.gate_release_time") > 0)
      throw SceneError(s.name() +
                       ": key 'geometry.gate_release_time' > 0 with fluid.enabled: the fluid has no "
                       "gate, the slurry is released at t = 0 (allowed: <= 0)");
    const long long nc = s.integer("fluid.coupling_interval");
    if (s.real("run.end_time") / s.real("dem.timestep") < nc)
      throw SceneError(s.name() + ": key 'fluid.coupling_interval' = " + std::to_string(nc) +
                       " steps is longer than the whole run");
    // What the held forces and the frozen fluid see is the interval in time, not in steps.
    // docs/coupling_study.md: with the mixture inertia the splitting error is second order in the
    // interval and 3e-4 s is accepted on reduced M (N_c = 10 there; 3e-3 s gives 107 times the
    // grains' kinetic energy at 0.3 s); without it the error is first order and large above 1e-4 s.
    const double T = static_cast<double>(nc) * s.real("dem.timestep");
    const bool mix = s.boolean("fluid.mixture_inertia");
    const double T_ok = mix ? 3e-4 : 1e-4;
    if (T > T_ok * (1.0 + 1e-9)) {
      std::snprintf(
          buf, sizeof buf,
          "the fluid exchange interval fluid.coupling_interval x dem.timestep = %.3g s is %.1f times "
          "the %.0e s the coupling study accepts%s: the coupling's splitting error grows with it "
          "(docs/coupling_study.md)",
          T, T / T_ok, T_ok, mix ? "" : " without the mixture inertia");
      d.warnings.push_back(buf);
    }
  }
  d.skin = s.is_set("dem.skin") ? s.real("dem.skin") : 0.25 * d.r_min;

  const double xB = s.real("geometry.barrier_x"), WB = s.real("geometry.barrier_thickness");
  d.x_end = (s.boolean("geometry.barrier") ? xB + WB : xB) + s.real("geometry.outflow_length");
  const double Lp = s.real("geometry.sample_length"), W = s.real("geometry.width");
  d.sample_fill_height = d.solid_volume / (0.58 * Lp * W);
  if (d.sample_fill_height > s.real("geometry.sample_height") * 1.05) {
    std::snprintf(buf, sizeof buf,
                  "%s: %lld grains fill %.3f m of the sample box at a loose packing, more than "
                  "geometry.sample_height = %.3f m",
                  s.name().c_str(), d.n_grains, d.sample_fill_height, s.real("geometry.sample_height"));
    throw SceneError(buf);
  }
  d.top = s.real("geometry.top") > 0 ? s.real("geometry.top")
                                     : 1.2 * s.real("geometry.sample_height") + 4 * d.r_max;
  d.window = s.is_set("analysis.window") ? s.real("analysis.window") : 2 * d.r_max;
  d.stride = s.is_set("analysis.stride") ? s.real("analysis.stride") : 0.5 * d.window;
  d.gauge_x =
      s.is_set("analysis.gauge_x") ? s.real("analysis.gauge_x") : xB - 4 * s.real("geometry.barrier_height");
  d.n_steps = static_cast<long long>(std::ceil(s.real("run.end_time") / s.real("dem.timestep") - 1e-9));
  if (s.integer("run.max_steps") > 0) d.n_steps = std::min(d.n_steps, s.integer("run.max_steps"));
  // Grains: 10 Views (~200 B) + neighbour slots (~12 per grain x (4 B index + 48 B history)).
  d.memory_bytes = static_cast<double>(d.n_grains) * (200 + 12 * 52);
  d.kernel_width = s.is_set("fluid.kernel_width") ? s.real("fluid.kernel_width")
                                                  : std::max(s.real("fluid.cell_size"), 2 * d.r_max);
  if (s.boolean("fluid.enabled")) {
    const double h = s.real("fluid.cell_size");
    const double cells = (d.x_end / h) * (W / h) * (d.top / h);
    d.memory_bytes += cells * 8 * 30;
  }
  return d;
}

std::string describe(const Scene& s, const SceneDerived& d) {
  std::ostringstream os;
  os << "# scene " << s.name() << " (hash " << s.hash() << "), resolved\n" << s.resolved_toml() << "\n";
  char buf[256];
  os << "# derived\n";
  for (size_t k = 0; k < d.radii.size(); ++k) {
    std::snprintf(buf, sizeof buf, "grains of r = %g m: %lld\n", d.radii[k], d.counts[k]);
    os << buf;
  }
  std::snprintf(buf, sizeof buf, "grains in all: %lld (solid volume %.5f m^3)\n", d.n_grains, d.solid_volume);
  os << buf;
  std::snprintf(buf, sizeof buf, "Rayleigh time: %.4g s; timestep %.3g s = %.3f of it\n", d.t_rayleigh,
                s.real("dem.timestep"), d.dt_fraction);
  os << buf;
  std::snprintf(buf, sizeof buf, "Verlet skin: %.3g m; outflow at x = %.3f m; domain top %.3f m\n", d.skin,
                d.x_end, d.top);
  os << buf;
  std::snprintf(buf, sizeof buf, "sample fills %.3f m of the box (loose packing 0.58)\n",
                d.sample_fill_height);
  os << buf;
  std::snprintf(buf, sizeof buf,
                "analysis window %.4g m, stride %.4g m, gauge at x = %.3f m, every %lld steps\n", d.window,
                d.stride, d.gauge_x, s.integer("analysis.interval"));
  os << buf;
  std::snprintf(buf, sizeof buf, "DEM steps: %lld; memory estimate %.1f MiB\n", d.n_steps,
                d.memory_bytes / 1048576.0);
  os << buf;
  if (s.boolean("fluid.enabled")) {
    std::snprintf(buf, sizeof buf,
                  "fluid: cells of %.4g m, smoothing bandwidth %.4g m, exchange every %lld steps\n",
                  s.real("fluid.cell_size"), d.kernel_width, s.integer("fluid.coupling_interval"));
    os << buf;
  }
  for (auto& w : d.warnings) os << "warning: " << w << "\n";
  return os.str();
}

}  // namespace hdz
