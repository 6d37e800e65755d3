// The DEM parameters of the LIGGGHTS anchor scene (in.dambreak, in.imported): materials as its
// fix property/global lines (0 = grains, LIGGGHTS type 1; 1 = walls, type 2), Hertz-Mindlin with
// CDT rolling, 18° slope, the five wall planes. Shared by both comparison programs.
#pragma once

#include "src/dem/dem_params.hpp"

namespace hdz::dem {

inline DemParams liggghts_anchor_params(int sort_interval) {
  DemParams p;
  p.materials = {Material{7e10, 0.3, 2650, false}, Material{7e11, 0.3, 2650, true}};
  p.set_pair(0, 0, 0.4, 0.7, 0.15);
  p.set_pair(0, 1, 0.4, 0.5, 0.15);
  p.set_pair(1, 1, 0.4, 0.5, 0.15);
  p.rolling = RollingModel::cdt;
  p.dt = 5e-7;
  p.skin = 0.002;
  p.sort_interval = sort_interval;
  p.gravity = Vec3{9.81 * 0.30901699, 0.0, -9.81 * 0.95105652};
  p.track_dissipation = false;  // LIGGGHTS does not tally it either
  p.walls = {WallSpec::plane("bed", Vec3{0, 0, 0}, Vec3{0, 0, 1}),
             WallSpec::plane("side1", Vec3{0, 0, 0}, Vec3{0, 1, 0}),
             WallSpec::plane("side2", Vec3{0, 0.1, 0}, Vec3{0, -1, 0}),
             WallSpec::plane("back", Vec3{0, 0, 0}, Vec3{1, 0, 0}),
             WallSpec::plane("front", Vec3{1.6, 0, 0}, Vec3{-1, 0, 0})};
  return p;
}

}  // namespace hdz::dem
