// The scene resolved into typed parameters, see params.hpp. The arithmetic of every derived value
// is the one the run has always used (same order, same defaults): the answers do not move.
#include "src/run/params.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <sstream>

#include "src/core_base/slope.hpp"
#include "src/io/grain_import.hpp"

namespace hdz {

namespace {

void resolve_geometry(const Scene& s, GeometryParams& g) {
  g.slope_deg = s.real("geometry.slope_deg");
  g.g = s.real("geometry.gravity");
  g.gravity = slope_gravity(g.g, g.slope_deg);
  g.width = s.real("geometry.width");
  g.sample_length = s.real("geometry.sample_length");
  g.sample_height = s.real("geometry.sample_height");
  g.gate_release_time = s.real("geometry.gate_release_time");
  g.barrier = s.boolean("geometry.barrier");
  g.barrier_x = s.real("geometry.barrier_x");
  g.barrier_height = s.real("geometry.barrier_height");
  g.barrier_thickness = s.real("geometry.barrier_thickness");
  g.outflow_length = s.real("geometry.outflow_length");
  g.end_wall = s.boolean("geometry.end_wall");
  const double xB = g.barrier_x, WB = g.barrier_thickness;
  g.x_end = (g.barrier ? xB + WB : xB) + g.outflow_length;
}

void resolve_grains(const Scene& s, GrainParams& d) {
  d.radii = s.reals("grains.radii");
  d.mass_fractions = s.reals("grains.mass_fractions");
  d.density = s.real("grains.density");
  const auto& frac = d.mass_fractions;
  d.r_min = *std::min_element(d.radii.begin(), d.radii.end());
  d.r_max = *std::max_element(d.radii.begin(), d.radii.end());
  // One density for all grains: mass fractions are volume fractions. N_k = f_k V / v_k.
  std::vector<double> per_volume(d.radii.size());
  for (size_t k = 0; k < d.radii.size(); ++k)
    per_volume[k] = frac[k] / (4.0 / 3.0 * M_PI * std::pow(d.radii[k], 3));
  double V = s.real("grains.solid_volume");
  const long long count = s.integer("grains.count");
  if (count > 0) {
    double sum = 0;
    for (double p : per_volume) sum += p;
    V = static_cast<double>(count) / sum;
  }
  d.counts.resize(d.radii.size());
  for (size_t k = 0; k < d.radii.size(); ++k) {
    d.counts[k] = std::llround(V * per_volume[k]);
    d.n_grains += d.counts[k];
    d.solid_volume += static_cast<double>(d.counts[k]) * 4.0 / 3.0 * M_PI * std::pow(d.radii[k], 3);
  }
  if (d.n_grains <= 0) throw SceneError(s.name() + ": the scene has no grains (grains.count / solid_volume)");
}

// sample.file, a relative path taken from the scene's folder.
std::string sample_file(const Scene& s) {
  std::filesystem::path file = s.string("sample.file");
  if (!file.empty() && file.is_relative()) file = std::filesystem::path(s.name()).parent_path() / file;
  return file.string();
}

// An import scene's grains are the file's: its count, its radii as the size classes (mass
// fractions from the file's masses) and the height its grains reach, read here so that the fill
// check, the step's Rayleigh time, the domain top and `hdz check` describe them. The file is read
// once more, with the domain and walls checked, when the sample is made. [grains] size keys are
// ignored with a note. Returns the top of the imported grains (max z + r) [m].
double resolve_imported_grains(const Scene& s, GrainParams& d, std::vector<std::string>& warnings) {
  io::GrainImportOptions o;
  o.format = io::grain_file_format_from_string(s.string("sample.format"));
  o.type_to_material = io::type_materials_from_array(s.reals("sample.type_materials"));
  const io::ImportedGrains g = io::import_grains(sample_file(s), o);
  if (g.size() == 0) throw SceneError(s.name() + ": sample.file " + sample_file(s) + " holds no grains");
  std::vector<std::string> ignored;
  for (const char* k : {"grains.radii", "grains.mass_fractions", "grains.count", "grains.solid_volume"})
    if (s.given(k)) ignored.push_back(k);
  if (!ignored.empty()) {
    std::string keys;
    for (auto& k : ignored) keys += (keys.empty() ? "" : ", ") + k;
    warnings.push_back("sample.method = \"import\": " + keys +
                       " ignored (the grain count and sizes are those of sample.file)");
  }
  d.density = s.real("grains.density");
  std::map<double, std::pair<long long, double>> classes;  // radius -> count, mass
  double mass = 0, top = 0;
  for (int i = 0; i < g.size(); ++i) {
    auto& c = classes[g.radius[i]];
    ++c.first;
    c.second += g.mass[i];
    mass += g.mass[i];
    top = std::max(top, g.x[i][2] + g.radius[i]);
    d.solid_volume += 4.0 / 3.0 * M_PI * std::pow(g.radius[i], 3);
  }
  d.radii.clear();
  d.mass_fractions.clear();
  d.counts.clear();
  for (auto& [r, c] : classes) {
    d.radii.push_back(r);
    d.counts.push_back(c.first);
    d.mass_fractions.push_back(mass > 0 ? c.second / mass : 0);
  }
  d.n_grains = g.size();
  d.r_min = d.radii.front();
  d.r_max = d.radii.back();
  return top;
}

// Materials (0: grains, 1: walls), pair table, step, gravity in the channel frame; the walls are
// added by resolve_walls once the domain is known.
void resolve_dem(const Scene& s, const GeometryParams& geo, const GrainParams& gr, DemSetup& ds,
                 std::vector<std::string>& warnings) {
  auto& p = ds.params;
  const double E = s.real("grains.youngs_modulus"), nu = s.real("grains.poisson_ratio");
  p.materials = {
      dem::Material{E, nu, gr.density, false},
      dem::Material{s.real("walls.youngs_modulus"), s.real("walls.poisson_ratio"), gr.density, true}};
  p.set_pair(0, 0, s.real("grains.restitution"), s.real("grains.friction"),
             s.real("grains.rolling_friction"));
  const double e_w = s.real("walls.restitution"), mu_w = s.real("walls.friction"),
               mur_w = s.real("walls.rolling_friction");
  p.set_pair(0, 1, e_w, mu_w, mur_w);
  p.set_pair(1, 1, e_w, mu_w, mur_w);
  p.dt = s.real("dem.timestep");
  p.gravity = geo.gravity;
  ds.rolling_model = s.string("grains.rolling_model");
  p.rolling = ds.rolling_model == "cdt"     ? dem::RollingModel::cdt
              : ds.rolling_model == "epsd2" ? dem::RollingModel::epsd2
                                            : dem::RollingModel::none;
  p.skin = s.is_set("dem.skin") ? s.real("dem.skin") : 0.25 * gr.r_min;
  p.sort_interval = static_cast<int>(s.integer("dem.sort_interval"));
  p.force_dt = s.boolean("dem.force_timestep");

  ds.t_rayleigh = dem::rayleigh_time(gr.r_min, gr.density, E, nu);
  ds.dt_fraction = p.dt / ds.t_rayleigh;
  char buf[256];
  const auto verdict = dem::time_step_verdict(ds.dt_fraction, p.force_dt);
  if (verdict == dem::TimeStepVerdict::refuse) {
    std::snprintf(buf, sizeof buf,
                  "%s: key 'dem.timestep' = %g s is %.2f of the Rayleigh time %.3g s (allowed up to %.2f; "
                  "set dem.force_timestep = true to run anyway)",
                  s.name().c_str(), p.dt, ds.dt_fraction, ds.t_rayleigh, dem::kRayleighRefuse);
    throw SceneError(buf);
  }
  if (verdict == dem::TimeStepVerdict::warn) {
    std::snprintf(buf, sizeof buf,
                  "dem.timestep is %.2f of the Rayleigh time (> %.1f): contacts are coarsely resolved",
                  ds.dt_fraction, dem::kRayleighWarn);
    warnings.push_back(buf);
  }
}

// The channel's walls (bed, sides, back), the gate (a box at x = L_p removed at
// gate_release_time), the barrier (a box), and the end wall or the outflow plane.
void resolve_walls(const GeometryParams& geo, dem::DemParams& p) {
  const double W = geo.width, Lp = geo.sample_length;
  using dem::WallSpec;
  p.walls.push_back(WallSpec::plane("bed", {0, 0, 0}, {0, 0, 1}));
  p.walls.push_back(WallSpec::plane("side_y0", {0, 0, 0}, {0, 1, 0}));
  p.walls.push_back(WallSpec::plane("side_yW", {0, W, 0}, {0, -1, 0}));
  p.walls.push_back(WallSpec::plane("back", {0, 0, 0}, {1, 0, 0}));
  // The gate: a thin box across the channel at x = L_p, as tall as the domain.
  const double gate_t = 0.01;
  p.walls.push_back(WallSpec::box("gate", {Lp, -0.01, 0}, {Lp + gate_t, W + 0.01, geo.top + 1.0}, 1,
                                  std::max(0.0, geo.gate_release_time)));
  if (geo.barrier) {
    const double xB = geo.barrier_x;
    p.walls.push_back(WallSpec::box("barrier", {xB, -0.01, -0.01},
                                    {xB + geo.barrier_thickness, W + 0.01, geo.barrier_height}));
  }
  if (geo.end_wall) {
    p.walls.push_back(WallSpec::plane("end", {geo.x_end, 0, 0}, {-1, 0, 0}));
  } else {
    p.x_end = geo.x_end;
  }
}

void resolve_sample(const Scene& s, const GeometryParams& geo, const GrainParams& gr, SampleParams& sp) {
  const auto& method = s.string("sample.method");
  sp.method = method == "lattice"  ? SampleMethod::lattice
              : method == "import" ? SampleMethod::import
                                   : SampleMethod::deposition;
  sp.seed = s.integer("scene.seed");
  sp.format = s.string("sample.format");
  sp.type_materials = s.reals("sample.type_materials");
  sp.file = sample_file(s);
  auto& p = sp.deposition;
  p.lo = {0, 0, 0};
  p.hi = {geo.sample_length, geo.width, geo.sample_height};
  p.radii = gr.radii;
  p.mass_fractions = gr.mass_fractions;
  p.n_grains = static_cast<int>(gr.n_grains);
  p.density = gr.density;
  p.seed = static_cast<std::uint64_t>(sp.seed);
  const double E = s.real("grains.youngs_modulus");
  p.E_settle = s.is_set("sample.settle_youngs_modulus") ? s.real("sample.settle_youngs_modulus")
                                                        : std::min(E, p.E_settle);
  p.phi_insert = s.real("sample.insert_solid_fraction");
  if (s.is_set("sample.settle_time")) p.max_time = s.real("sample.settle_time");
  p.gravity = {0, 0, -geo.g};
  if (s.boolean("sample.relax")) p.E_final = E;
  sp.cache = s.boolean("sample.cache");
  sp.cache_dir = s.string("run.output_dir");
}

void resolve_fluid(const Scene& s, const GeometryParams& geo, const GrainParams& gr, const dem::DemParams& dp,
                   FluidSetup& fs, CouplingSetup& cs, std::vector<std::string>& warnings) {
  fs.enabled = s.boolean("fluid.enabled");
  fs.cell_size = s.real("fluid.cell_size");
  auto& f = fs.params;
  const double h = fs.cell_size, W = geo.width;
  // A grid of fluid.cell_size cells over the channel: x from the back wall to one cell past the
  // outflow plane, the width, z up to the domain top.
  f.n[0] = static_cast<int>(std::ceil(geo.x_end / h - 1e-9)) + 1;
  f.n[1] = std::max(1, static_cast<int>(std::lround(W / h)));
  f.n[2] = static_cast<int>(std::ceil(geo.top / h - 1e-9));
  f.length[0] = f.n[0] * h;
  f.length[1] = W;
  f.length[2] = f.n[2] * h;
  f.gravity[0] = geo.gravity.x;
  f.gravity[1] = geo.gravity.y;
  f.gravity[2] = geo.gravity.z;
  if (geo.barrier) {  // the barrier as solid cells
    cfd::Box b;
    const double xB = geo.barrier_x;
    b.lo[0] = xB;
    b.hi[0] = xB + geo.barrier_thickness;
    b.lo[1] = 0;
    b.hi[1] = W;
    b.lo[2] = 0;
    b.hi[2] = geo.barrier_height;
    f.solids.push_back(b);
  }
  f.rho_slurry = s.real("fluid.slurry_density");
  f.rho_air = s.real("fluid.air_density");
  f.mu_air = s.real("fluid.air_viscosity");
  f.slurry.tau0 = s.real("fluid.yield_stress");
  f.slurry.kappa = s.real("fluid.consistency");
  f.slurry.n = s.real("fluid.flow_index");
  fs.regularization = s.string("fluid.regularization");
  f.slurry.reg =
      fs.regularization == "papanastasiou" ? cfd::Regularization::papanastasiou : cfd::Regularization::capped;
  f.set_capped_cap_from_nu0(s.real("fluid.nu0"));  // after rho_slurry: the cap is rho nu0
  f.slurry.m = s.real("fluid.papanastasiou_m");
  f.cfl = s.real("fluid.cfl");
  f.viscous_rtol = s.real("fluid.viscous_rtol");
  f.viscous_warm_start = s.boolean("fluid.viscous_warm_start");
  f.viscous_multigrid = s.boolean("fluid.viscous_multigrid");
  f.poisson_rtol = s.real("fluid.pressure_rtol");
  if (s.is_set("fluid.fill_height")) fs.fill_height = s.real("fluid.fill_height");

  auto& c = cs.params;
  c.interval = static_cast<int>(s.integer("fluid.coupling_interval"));
  c.smoothing.bandwidth =
      s.is_set("fluid.kernel_width") ? s.real("fluid.kernel_width") : std::max(h, 2 * gr.r_max);
  c.smoothing.support = s.real("fluid.kernel_support");
  c.smoothing.eps_min = s.real("fluid.eps_min");
  c.virtual_mass = s.boolean("fluid.virtual_mass");
  c.vm_mass_limit = s.real("fluid.vm_mass_limit");
  c.viscous_force = s.boolean("fluid.viscous_force");
  c.mixture_inertia = s.boolean("fluid.mixture_inertia");
  const bool cfdem = s.string("fluid.coupling_scheme") == "cfdem";
  c.scheme = cfdem ? coupling::CouplingScheme::cfdem : coupling::CouplingScheme::converged;
  if (cfdem) {
    if (s.given("fluid.mixture_inertia") && c.mixture_inertia)
      throw SceneError(
          s.name() +
          ": key 'fluid.mixture_inertia' = true with fluid.coupling_scheme = \"cfdem\": the cfdem "
          "scheme has no fluid partner to share the fluid's forces with (allowed: false)");
    c.mixture_inertia = false;
    auto& cf = c.cfdem;
    cf.particle = s.string("fluid.cfdem_particle_drag") == "per_step" ? coupling::ParticleDrag::per_step
                                                                      : coupling::ParticleDrag::held;
    cf.fluid = s.string("fluid.cfdem_fluid_drag") == "explicit" ? coupling::FluidDrag::explicit_impulse
                                                                : coupling::FluidDrag::semi_implicit;
    cf.theta = s.real("fluid.cfdem_theta");
    cf.model_b = s.string("fluid.cfdem_drag_model") == "B";
    cf.interpolate = s.boolean("fluid.cfdem_interpolation");
    cf.divergence_speed = s.real("fluid.cfdem_divergence_speed");
  } else {
    for (const char* k :
         {"fluid.cfdem_particle_drag", "fluid.cfdem_fluid_drag", "fluid.cfdem_theta",
          "fluid.cfdem_drag_model", "fluid.cfdem_interpolation", "fluid.cfdem_divergence_speed"})
      if (s.given(k))
        throw SceneError(s.name() + ": key '" + k +
                         "' is set but fluid.coupling_scheme is \"converged\" (allowed: with "
                         "fluid.coupling_scheme = \"cfdem\" only)");
  }
  // The reference stack reads the drag's viscosity from the fluid's own cell field.
  const std::string m =
      cfdem && !s.given("fluid.drag_shear_rate") ? std::string("cell") : s.string("fluid.drag_shear_rate");
  c.drag_shear_rate = m == "slip"   ? coupling::DragShearRate::slip
                      : m == "cell" ? coupling::DragShearRate::cell
                                    : coupling::DragShearRate::combined;
  c.drain_x = geo.x_end;  // slurry drained past the outflow plane
  const long long nc = s.integer("fluid.coupling_interval");
  cs.exchange_duration = static_cast<double>(nc) * dp.dt;
  if (!fs.enabled) return;

  if (s.real("fluid.surface_tension") > 0)
    throw SceneError(s.name() +
                     ": key 'fluid.surface_tension' > 0: CSF surface tension is not implemented "
                     "(allowed: 0; the Weber number of the scenes is large, SPEC §3)");
  if (geo.gate_release_time > 0)
    throw SceneError(s.name() +
                     ": key 'geometry.gate_release_time' > 0 with fluid.enabled: the fluid has no "
                     "gate, the slurry is released at t = 0 (allowed: <= 0)");
  if (s.real("run.end_time") / dp.dt < nc)
    throw SceneError(s.name() + ": key 'fluid.coupling_interval' = " + std::to_string(nc) +
                     " steps is longer than the whole run");
  // What the held forces and the frozen fluid see is the interval in time, not in steps.
  // docs/coupling_study.md: with the mixture inertia the splitting error is second order in the
  // interval and 3e-4 s is accepted on reduced M (N_c = 10 there; 3e-3 s gives 107 times the
  // grains' kinetic energy at 0.3 s); without it the error is first order and large above 1e-4 s.
  const double T = cs.exchange_duration;
  if (cfdem) return;  // its stiffness K = beta T / m is logged per exchange instead
  const bool mix = c.mixture_inertia;
  const double T_ok = mix ? 3e-4 : 1e-4;
  if (T > T_ok * (1.0 + 1e-9)) {
    char buf[400];
    std::snprintf(buf, sizeof buf,
                  "the fluid exchange interval fluid.coupling_interval x dem.timestep = %.3g s is %.1f times "
                  "the %.0e s the coupling study accepts%s: the coupling's splitting error grows with it "
                  "(docs/coupling_study.md)",
                  T, T / T_ok, T_ok, mix ? "" : " without the mixture inertia");
    warnings.push_back(buf);
  }
}

void resolve_analysis(const Scene& s, const GeometryParams& geo, const GrainParams& gr, const RunControl& rc,
                      double dt, AnalysisSetup& a) {
  a.enabled = s.boolean("analysis.enabled");
  a.window = s.is_set("analysis.window") ? s.real("analysis.window") : 2 * gr.r_max;
  a.stride = s.is_set("analysis.stride") ? s.real("analysis.stride") : 0.5 * a.window;
  auto& geom = a.geometry;
  geom.x_B = geo.barrier_x;
  geom.H_B = geo.barrier_height;
  geom.W_B = geo.barrier_thickness;
  geom.W = geo.width;
  geom.theta_deg = geo.slope_deg;
  geom.g = geo.g;
  geom.x_gauge =
      s.is_set("analysis.gauge_x") ? s.real("analysis.gauge_x") : geo.barrier_x - 4 * geo.barrier_height;
  auto& ap = a.params;
  ap.window = a.window;
  ap.cells_per_window = std::max(1, static_cast<int>(std::lround(a.window / a.stride)));
  a.normalization = s.string("analysis.normalization");
  ap.normalization =
      a.normalization == "per_mass" ? analysis::Normalization::per_mass : analysis::Normalization::spec;
  ap.hdz_threshold = s.real("analysis.hdz_threshold");
  ap.min_grains = static_cast<int>(s.integer("analysis.min_grains"));
  if (s.is_set("analysis.map_upstream")) ap.map_upstream = s.real("analysis.map_upstream");
  ap.arrest_fraction = s.real("analysis.arrest_fraction");
  ap.headline_window = s.real("analysis.headline_window");
  ap.bottom_layer_zrel = s.real("analysis.bottom_layer_zrel");
  ap.headline_min_R2 = s.real("analysis.headline_min_R2");
  a.interval = s.integer("analysis.interval");
  a.dissipation_count = s.string("analysis.dissipation_count");
  a.field_times = s.reals("analysis.field_times");
  a.tracer_box = s.reals("analysis.tracer_box");
  a.tracer_radius = s.reals("analysis.tracer_radius");
  a.tracer_count = s.integer("analysis.tracer_count");
  a.tracer_history = s.real("analysis.tracer_history");
  if (a.tracer()) a.tracer_time = s.real("analysis.tracer_time");  // required with a box

  // The analysis frame nearest each field time; a field time at (or rounding past) the end
  // time takes the run's last frame (the end time is rarely a multiple of the interval).
  const long long ai = a.interval;
  const long long last_frame = std::max(ai, (rc.n_steps / ai) * ai);
  for (double t : a.field_times) {
    long long st = std::llround(t / dt / ai) * ai;
    if (t <= rc.end_time + 1e-12) st = std::min(st, last_frame);
    a.field_steps.insert(std::max(ai, st));
  }
  // The tracked group: chosen at t_sel, its past recorded by replaying from a snapshot at t_sel - Δ.
  if (a.tracer()) {
    a.tracer_select_step = std::max<long long>(1, std::llround(a.tracer_time / dt));
    a.tracer_snapshot_step = std::max<long long>(0, std::llround((a.tracer_time - a.tracer_history) / dt));
  }
}

}  // namespace

RunParams resolve(const Scene& s) {
  RunParams p;
  auto& geo = p.geometry;
  resolve_geometry(s, geo);
  const bool imported = s.string("sample.method") == "import";
  double imported_top = 0;
  if (imported)
    imported_top = resolve_imported_grains(s, p.grains, p.warnings);
  else
    resolve_grains(s, p.grains);
  resolve_dem(s, geo, p.grains, p.dem, p.warnings);
  const double dt = p.dem.params.dt;
  auto& rc = p.run;
  rc.scene_file = s.name();
  rc.name = s.string("scene.name");
  rc.configuration = s.string("scene.configuration");
  rc.output_dir = s.string("run.output_dir");
  rc.end_time = s.real("run.end_time");
  rc.max_steps = s.integer("run.max_steps");
  rc.checkpoint_interval = s.real("run.checkpoint_interval");
  rc.blowup_overlap = s.real("run.blowup_overlap");
  rc.thermo_interval = s.is_set("run.thermo_interval") ? s.integer("run.thermo_interval")
                                                       : std::max<long long>(1, std::llround(0.02 / dt));

  // The fluid's checks come before the sample's (the order of the messages a bad scene gets).
  // Its grid needs the domain top, which needs only the geometry and the grains.
  const double Lp = geo.sample_length, W = geo.width;
  // An imported sample fills what its file says: the height its grains reach, and the default
  // domain top leaves the same room above them as above a generated sample's box.
  p.sample.loose_fill_height = imported ? imported_top : p.grains.solid_volume / (0.58 * Lp * W);
  geo.top = s.real("geometry.top") > 0 ? s.real("geometry.top")
                                       : 1.2 * std::max(geo.sample_height, imported_top) + 4 * p.grains.r_max;
  resolve_fluid(s, geo, p.grains, p.dem.params, p.fluid, p.coupling, p.warnings);
  if (!imported && p.sample.loose_fill_height > geo.sample_height * 1.05) {
    char buf[256];
    std::snprintf(buf, sizeof buf,
                  "%s: %lld grains fill %.3f m of the sample box at a loose packing, more than "
                  "geometry.sample_height = %.3f m",
                  s.name().c_str(), p.grains.n_grains, p.sample.loose_fill_height, geo.sample_height);
    throw SceneError(buf);
  }
  resolve_walls(geo, p.dem.params);
  resolve_sample(s, geo, p.grains, p.sample);

  rc.n_steps = static_cast<long long>(std::ceil(rc.end_time / dt - 1e-9));
  if (rc.max_steps > 0) rc.n_steps = std::min(rc.n_steps, rc.max_steps);
  resolve_analysis(s, geo, p.grains, rc, dt, p.analysis);
  // Only the analysis's energy budget reads the dissipation counters, and counting them costs a
  // per-grain force sum in the contact kernel: the DEM alone does without.
  p.dem.params.track_dissipation = p.analysis.enabled;
  p.dem.params.exact_dissipation = p.analysis.dissipation_count == "end_of_step" ||
                                   (p.analysis.dissipation_count == "auto" && p.fluid.enabled);
  p.fluid.field_times = p.analysis.field_times;
  std::sort(p.fluid.field_times.begin(), p.fluid.field_times.end());

  // Grains: 10 Views (~200 B) + neighbour slots (~12 per grain x (4 B index + 48 B history)).
  rc.memory_bytes = static_cast<double>(p.grains.n_grains) * (200 + 12 * 52);
  if (p.fluid.enabled) {
    const double h = p.fluid.cell_size;
    const double cells = (geo.x_end / h) * (W / h) * (geo.top / h);
    rc.memory_bytes += cells * 8 * 30;
  }
  return p;
}

double fill_height_of(const RunParams& p, const HostGrains& grains) {
  if (p.fluid.fill_height) return *p.fluid.fill_height;
  std::vector<double> top;
  const double Lp = p.geometry.sample_length;
  for (int i = 0; i < grains.n_owned; ++i)
    if (grains.x(i, 0) < Lp) top.push_back(grains.x(i, 2) + grains.r(i));
  if (top.empty()) return 0;
  std::sort(top.begin(), top.end());
  return top[static_cast<size_t>(0.99 * (top.size() - 1))];
}

}  // namespace hdz
