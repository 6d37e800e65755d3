// Scene -> solver parameters, see scene_setup.hpp.
#include "src/run/scene_setup.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace hdz {

dem::DemParams make_dem_params(const Scene& s, const SceneDerived& d) {
  dem::DemParams p;
  p.materials = {dem::Material{s.real("grains.youngs_modulus"), s.real("grains.poisson_ratio"),
                               s.real("grains.density"), false},
                 dem::Material{s.real("walls.youngs_modulus"), s.real("walls.poisson_ratio"),
                               s.real("grains.density"), true}};
  p.set_pair(0, 0, s.real("grains.restitution"), s.real("grains.friction"),
             s.real("grains.rolling_friction"));
  p.set_pair(0, 1, s.real("walls.restitution"), s.real("walls.friction"), s.real("walls.rolling_friction"));
  p.set_pair(1, 1, s.real("walls.restitution"), s.real("walls.friction"), s.real("walls.rolling_friction"));
  p.dt = s.real("dem.timestep");
  const double th = s.real("geometry.slope_deg") * M_PI / 180.0, g = s.real("geometry.gravity");
  p.gravity = Vec3{g * std::sin(th), 0.0, -g * std::cos(th)};
  const auto& rm = s.string("grains.rolling_model");
  p.rolling = rm == "cdt"     ? dem::RollingModel::cdt
              : rm == "epsd2" ? dem::RollingModel::epsd2
                              : dem::RollingModel::none;
  p.skin = d.skin;
  p.sort_interval = static_cast<int>(s.integer("dem.sort_interval"));
  p.force_dt = s.boolean("dem.force_timestep");
  const double W = s.real("geometry.width"), Lp = s.real("geometry.sample_length");
  using dem::WallSpec;
  p.walls.push_back(WallSpec::plane("bed", {0, 0, 0}, {0, 0, 1}));
  p.walls.push_back(WallSpec::plane("side_y0", {0, 0, 0}, {0, 1, 0}));
  p.walls.push_back(WallSpec::plane("side_yW", {0, W, 0}, {0, -1, 0}));
  p.walls.push_back(WallSpec::plane("back", {0, 0, 0}, {1, 0, 0}));
  // The gate: a thin box across the channel at x = L_p, as tall as the domain.
  const double gate_t = 0.01;
  p.walls.push_back(WallSpec::box("gate", {Lp, -0.01, 0}, {Lp + gate_t, W + 0.01, d.top + 1.0}, 1,
                                  std::max(0.0, s.real("geometry.gate_release_time"))));
  if (s.boolean("geometry.barrier")) {
    const double xB = s.real("geometry.barrier_x");
    p.walls.push_back(WallSpec::box(
        "barrier", {xB, -0.01, -0.01},
        {xB + s.real("geometry.barrier_thickness"), W + 0.01, s.real("geometry.barrier_height")}));
  }
  if (s.boolean("geometry.end_wall")) {
    p.walls.push_back(WallSpec::plane("end", {d.x_end, 0, 0}, {-1, 0, 0}));
  } else {
    p.x_end = d.x_end;
  }
  return p;
}

FluidSetup make_fluid_setup(const Scene& s, const SceneDerived& d, const HostGrains& grains) {
  FluidSetup fs;
  auto& f = fs.fluid;
  const double h = s.real("fluid.cell_size"), W = s.real("geometry.width");
  f.n[0] = static_cast<int>(std::ceil(d.x_end / h - 1e-9)) + 1;
  f.n[1] = std::max(1, static_cast<int>(std::lround(W / h)));
  f.n[2] = static_cast<int>(std::ceil(d.top / h - 1e-9));
  f.length[0] = f.n[0] * h;
  f.length[1] = W;
  f.length[2] = f.n[2] * h;
  const double th = s.real("geometry.slope_deg") * M_PI / 180.0, g = s.real("geometry.gravity");
  f.gravity[0] = g * std::sin(th);
  f.gravity[1] = 0.0;
  f.gravity[2] = -g * std::cos(th);
  if (s.boolean("geometry.barrier")) {
    cfd::Box b;
    const double xB = s.real("geometry.barrier_x");
    b.lo[0] = xB;
    b.hi[0] = xB + s.real("geometry.barrier_thickness");
    b.lo[1] = 0;
    b.hi[1] = W;
    b.lo[2] = 0;
    b.hi[2] = s.real("geometry.barrier_height");
    f.solids.push_back(b);
  }
  f.rho_slurry = s.real("fluid.slurry_density");
  f.rho_air = s.real("fluid.air_density");
  f.mu_air = s.real("fluid.air_viscosity");
  f.slurry.tau0 = s.real("fluid.yield_stress");
  f.slurry.kappa = s.real("fluid.consistency");
  f.slurry.n = s.real("fluid.flow_index");
  f.slurry.reg = s.string("fluid.regularization") == "papanastasiou" ? cfd::Regularization::papanastasiou
                                                                     : cfd::Regularization::capped;
  f.set_capped_cap_from_nu0(s.real("fluid.nu0"));
  f.slurry.m = s.real("fluid.papanastasiou_m");
  f.cfl = s.real("fluid.cfl");
  f.viscous_rtol = s.real("fluid.viscous_rtol");
  f.viscous_warm_start = s.boolean("fluid.viscous_warm_start");
  f.viscous_multigrid = s.boolean("fluid.viscous_multigrid");
  f.poisson_rtol = s.real("fluid.pressure_rtol");
  auto& c = fs.coupling;
  c.interval = static_cast<int>(s.integer("fluid.coupling_interval"));
  c.smoothing.bandwidth = d.kernel_width;
  c.smoothing.eps_min = s.real("fluid.eps_min");
  c.virtual_mass = s.boolean("fluid.virtual_mass");
  c.vm_mass_limit = s.real("fluid.vm_mass_limit");
  c.viscous_force = s.boolean("fluid.viscous_force");
  c.mixture_inertia = s.boolean("fluid.mixture_inertia");
  {
    const std::string m = s.string("fluid.drag_shear_rate");
    c.drag_shear_rate = m == "slip"   ? coupling::DragShearRate::slip
                        : m == "cell" ? coupling::DragShearRate::cell
                                      : coupling::DragShearRate::combined;
  }
  c.drain_x = d.x_end;
  if (s.is_set("fluid.fill_height")) {
    fs.fill_height = s.real("fluid.fill_height");
  } else {
    std::vector<double> top;
    const double Lp = s.real("geometry.sample_length");
    for (int i = 0; i < grains.n_owned; ++i)
      if (grains.x(i, 0) < Lp) top.push_back(grains.x(i, 2) + grains.r(i));
    if (top.empty()) {
      fs.fill_height = 0;
    } else {
      std::sort(top.begin(), top.end());
      fs.fill_height = top[static_cast<size_t>(0.99 * (top.size() - 1))];
    }
  }
  return fs;
}

}  // namespace hdz
