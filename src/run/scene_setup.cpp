// Scene -> solver parameters, see scene_setup.hpp.
#include "src/run/scene_setup.hpp"

#include <cmath>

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

}  // namespace hdz
