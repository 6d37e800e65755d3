// The small settled pile of the DEM and hard-case tests, and of the LIGGGHTS comparison that holds
// it (perf/compare_liggghts/hdz_pile.cpp): 150 grains of 2 and 3 mm (30 / 70 % by mass) inserted
// at random, without overlap, in a 4 cm box with a bed and four side walls; soft grains
// (E = 50 MPa) so that the step, 0.3 of the small grains' Rayleigh time, is 2.4e-5 s.
#pragma once

#include <cstdint>
#include <vector>

#include "src/dem/dem_solver.hpp"
#include "src/dem/deposition.hpp"

namespace hdz {
namespace dem {
namespace test {

constexpr double kPileBox = 0.04;  ///< the box's edge [m]

/// The pile's grains as inserted (seed: the insertion's).
inline HostGrains pile_insertion(std::uint64_t seed) {
  DepositionParams dp;
  dp.lo = Vec3{0, 0, 0};
  dp.hi = Vec3{kPileBox, kPileBox, kPileBox};
  dp.radii = {0.002, 0.003};
  dp.mass_fractions = {0.3, 0.7};
  dp.n_grains = 150;
  dp.seed = seed;
  return random_insertion(dp, 0.05);
}

/// The bed and the four side walls of the box.
inline std::vector<WallSpec> pile_walls() {
  return {WallSpec::plane("bed", {0, 0, 0}, {0, 0, 1}), WallSpec::plane("x0", {0, 0, 0}, {1, 0, 0}),
          WallSpec::plane("x1", {kPileBox, 0, 0}, {-1, 0, 0}), WallSpec::plane("y0", {0, 0, 0}, {0, 1, 0}),
          WallSpec::plane("y1", {0, kPileBox, 0}, {0, -1, 0})};
}

/// The hard cases' materials: 50 MPa grains, 500 MPa walls, restitution 0.1, friction 0.5,
/// rolling friction 0.15 for every pair; gravity, the step, a 1 mm skin and the rolling model rm.
inline DemParams pile_params(RollingModel rm) {
  DemParams p;
  p.materials = {Material{5e7, 0.3, 2650, false}, Material{5e8, 0.3, 2650, true}};
  p.set_pair(0, 0, 0.1, 0.5, 0.15);
  p.set_pair(0, 1, 0.1, 0.5, 0.15);
  p.set_pair(1, 1, 0.1, 0.5, 0.15);
  p.dt = 0.3 * rayleigh_time(0.002, 2650, 5e7, 0.3);
  p.gravity = Vec3{0, 0, -9.81};
  p.skin = 0.001;
  p.rolling = rm;
  p.walls = pile_walls();
  return p;
}

}  // namespace test
}  // namespace dem
}  // namespace hdz
