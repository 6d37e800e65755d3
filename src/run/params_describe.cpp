// "hdz check": the resolved scene and its typed parameters, grouped, with units (see params.hpp).
#include <cstdarg>
#include <cstdio>
#include <sstream>

#include "src/run/params.hpp"

namespace hdz {

namespace {

struct Lines {
  std::ostringstream os;
  void operator()(const char* fmt, ...) {
    char buf[512];
    va_list ap;
    va_start(ap, fmt);
    std::vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    os << buf;
  }
};

const char* yes_no(bool b) { return b ? "yes" : "no"; }

const char* sample_method_name(SampleMethod m) {
  switch (m) {
    case SampleMethod::lattice:
      return "lattice";
    case SampleMethod::import:
      return "import";
    default:
      return "deposition";
  }
}

const char* drag_shear_rate_name(coupling::DragShearRate m) {
  switch (m) {
    case coupling::DragShearRate::slip:
      return "slip";
    case coupling::DragShearRate::cell:
      return "cell";
    default:
      return "combined";
  }
}

void print_material(Lines& L, const char* what, const dem::Material& m, double e, double mu, double mu_r) {
  L("  %s: E = %.4g Pa, nu = %g, e = %g, mu = %g, mu_r = %g\n", what, m.E, m.nu, e, mu, mu_r);
}

}  // namespace

std::string describe(const Scene& s, const RunParams& p) {
  Lines L;
  L.os << "# scene " << s.name() << " (hash " << s.hash() << "), resolved\n" << s.resolved_toml() << "\n";
  L("# parameters (what the solvers are given; derived values computed once)\n");

  const auto& geo = p.geometry;
  L("[geometry]\n");
  L("  slope %g deg, |g| = %g m/s^2: g = (%.6g, %.6g, %.6g) m/s^2 in the channel frame\n", geo.slope_deg,
    geo.g, geo.gravity.x, geo.gravity.y, geo.gravity.z);
  L("  channel width %g m; sample box %g x %g m (L_p x H_p), gate removed at t = %g s\n", geo.width,
    geo.sample_length, geo.sample_height, geo.gate_release_time);
  if (geo.barrier)
    L("  barrier at x_B = %g m: H_B = %g m, W_B = %g m\n", geo.barrier_x, geo.barrier_height,
      geo.barrier_thickness);
  else
    L("  no barrier\n");
  L("  %s at x = %.3f m; domain top %.3f m\n", geo.end_wall ? "end wall" : "outflow", geo.x_end, geo.top);

  const auto& gr = p.grains;
  L("[grains]\n");
  if (p.sample.method == SampleMethod::import) L("  from %s:\n", p.sample.file.c_str());
  // A polydisperse imported file has a class per grain: the first and the last few then.
  const size_t nk = gr.radii.size();
  for (size_t k = 0; k < nk; ++k) {
    if (nk > 12 && k == 6) L("  ... %zu size classes in all\n", nk);
    if (nk > 12 && k >= 6 && k + 6 < nk) continue;
    L("  grains of r = %g m (mass fraction %g): %lld\n", gr.radii[k], gr.mass_fractions[k], gr.counts[k]);
  }
  L("  grains in all: %lld (solid volume %.5f m^3), density %g kg/m^3\n", gr.n_grains, gr.solid_volume,
    gr.density);

  const auto& dm = p.dem.params;
  L("[dem]\n");
  print_material(L, "grains", dm.materials[0], dm.restitution[0], dm.friction[0], dm.rolling_friction[0]);
  print_material(L, "walls ", dm.materials[1], dm.restitution[1], dm.friction[1], dm.rolling_friction[1]);
  L("  rolling resistance: %s\n", p.dem.rolling_model.c_str());
  L("  Rayleigh time: %.4g s; timestep %.3g s = %.3f of it%s\n", p.dem.t_rayleigh, dm.dt, p.dem.dt_fraction,
    dm.force_dt ? " (forced)" : "");
  L("  Verlet skin: %.3g m; re-sort every %d steps\n", dm.skin, dm.sort_interval);
  L("  walls:");
  for (const auto& w : dm.walls) {
    L(" %s", w.name.c_str());
    if (w.t_remove >= 0) L(" (removed at t = %g s)", w.t_remove);
  }
  L("\n  dissipation counted: %s (%s)\n", yes_no(dm.track_dissipation),
    dm.exact_dissipation ? "per half kick, end of step" : "with the contact law's velocities");

  const auto& sp = p.sample;
  L("[sample]\n");
  if (sp.method == SampleMethod::import)
    L("  %s; the imported grains reach z = %.3f m\n", sample_method_name(sp.method), sp.loose_fill_height);
  else
    L("  %s, seed %lld; sample fills %.3f m of the box (loose packing 0.58)\n", sample_method_name(sp.method),
      sp.seed, sp.loose_fill_height);
  if (sp.method == SampleMethod::import) {
    L("  file %s (format %s)\n", sp.file.c_str(), sp.format.c_str());
  } else if (sp.method == SampleMethod::deposition) {
    const auto& dp = sp.deposition;
    L("  inserted at solid fraction %g, settled at E = %.4g Pa for at most %g s", dp.phi_insert, dp.E_settle,
      dp.max_time);
    if (dp.E_final > 0)
      L(", then relaxed to E = %.4g Pa\n", dp.E_final);
    else
      L(", not relaxed\n");
    L("  settled-sample cache: %s\n", sp.cache ? (sp.cache_dir + "/samples").c_str() : "off");
  }

  const auto& fl = p.fluid;
  const auto& cp = p.coupling.params;
  if (fl.enabled) {
    const auto& f = fl.params;
    L("[fluid]\n");
    L("  fluid: cells of %.4g m, smoothing bandwidth %.4g m, exchange every %d steps\n", fl.cell_size,
      cp.smoothing.bandwidth, cp.interval);
    L("  grid %d x %d x %d cells over %.3f x %.3f x %.3f m\n", f.n[0], f.n[1], f.n[2], f.length[0],
      f.length[1], f.length[2]);
    L("  slurry: rho = %g kg/m^3, tau0 = %g Pa, kappa = %g Pa s^n, n = %g, %s (viscosity cap %g Pa s, m = %g "
      "s)\n",
      f.rho_slurry, f.slurry.tau0, f.slurry.kappa, f.slurry.n, fl.regularization.c_str(), f.slurry.mu_max,
      f.slurry.m);
    L("  air: rho = %g kg/m^3, mu = %g Pa s; CFL %g; viscous rtol %g, pressure rtol %g\n", f.rho_air,
      f.mu_air, f.cfl, f.viscous_rtol, f.poisson_rtol);
    if (fl.fill_height)
      L("  slurry filled to z = %g m\n", *fl.fill_height);
    else
      L("  slurry filled to the sample's top\n");
    L("[coupling]\n");
    L("  exchange every %d DEM steps = %.3g s; eps_min %g; drain at x = %.3f m\n", cp.interval,
      p.coupling.exchange_duration, cp.smoothing.eps_min, cp.drain_x);
    L("  virtual mass %s (limit %g of a cell's fluid mass), viscous force %s, mixture inertia %s, drag shear "
      "rate %s\n",
      yes_no(cp.virtual_mass), cp.vm_mass_limit, yes_no(cp.viscous_force), yes_no(cp.mixture_inertia),
      drag_shear_rate_name(cp.drag_shear_rate));
    if (cp.scheme == coupling::CouplingScheme::cfdem) {
      const auto& cf = cp.cfdem;
      L("  scheme cfdem: particle drag %s (theta %g), fluid drag %s, Di Felice model %s, fluid read at the "
        "grain's %s; a grain above %g m/s stops the run\n",
        cf.particle == coupling::ParticleDrag::held ? "held" : "per_step", cf.theta,
        cf.fluid == coupling::FluidDrag::semi_implicit ? "semi_implicit" : "explicit", cf.model_b ? "B" : "A",
        cf.interpolate ? "kernel" : "cell", cf.divergence_speed);
    } else {
      L("  scheme converged\n");
    }
  }

  const auto& an = p.analysis;
  L("[analysis]\n");
  if (!an.enabled) L("  off\n");
  L("  analysis window %.4g m, stride %.4g m, gauge at x = %.3f m, every %lld steps\n", an.window, an.stride,
    an.geometry.x_gauge, an.interval);
  if (an.enabled) {
    L("  normalization %s, dead-zone threshold %g, at least %d grains per window\n", an.normalization.c_str(),
      an.params.hdz_threshold, an.params.min_grains);
    if (!an.field_steps.empty()) {
      L("  fields at steps");
      for (long long st : an.field_steps) L(" %lld", st);
      L("\n");
    }
    if (an.tracer())
      L("  tracked group chosen at t = %g s (step %lld), its past from t = %g s (step %lld)\n",
        an.tracer_time, an.tracer_select_step, an.tracer_time - an.tracer_history, an.tracer_snapshot_step);
  }

  const auto& rc = p.run;
  L("[run]\n");
  L("  DEM steps: %lld; memory estimate %.1f MiB\n", rc.n_steps, rc.memory_bytes / 1048576.0);
  L("  to t = %g s; thermo every %lld steps; checkpoint every %g s of wall time; output in %s/%s\n",
    rc.end_time, rc.thermo_interval, rc.checkpoint_interval, rc.output_dir.c_str(), rc.name.c_str());
  L("  blow-up checks with each thermo row, every %lld steps and before each checkpoint: stop at an overlap "
    "above %g of the radius, a grain through a wall, a non-finite state or an unabsorbable fluid CFL (exit "
    "status 3)\n",
    an.enabled ? an.interval * ((100 + an.interval - 1) / an.interval) : 100LL, rc.blowup_overlap);
  for (auto& w : p.warnings) L.os << "warning: " << w << "\n";
  return L.os.str();
}

}  // namespace hdz
