// From a scene to the solvers' plain parameter structs.
#pragma once

#include "src/coupling/coupled_fluid.hpp"
#include "src/dem/dem_params.hpp"
#include "src/dem/grains.hpp"
#include "src/io/scene.hpp"
#include "src/run/derived.hpp"

namespace hdz {

/// Materials (0: grains, 1: walls), pair table, step, gravity in the channel frame, walls of the
/// channel (bed, sides, back), the gate (a box at x = L_p removed at gate_release_time), the
/// barrier (a box), and the outflow plane.
dem::DemParams make_dem_params(const Scene& scene, const SceneDerived& d);

/// The fluid of a wet scene: a grid of fluid.cell_size cells over the channel (x from the back wall
/// to one cell past the outflow plane, the width, z up to the domain top), the barrier as solid
/// cells, the slurry and air of [fluid], the coupling of SPEC §4 (N_c, smoothing), slurry drained
/// past the outflow plane.
struct FluidSetup {
  cfd::FluidParams fluid;
  coupling::CouplingParams coupling;
  double fill_height = 0;  ///< slurry fills [0, L_p] x [0, W] x [0, fill_height] at t = 0
};
/// fill_height auto: the sample's top, the 99th percentile of z + r over the grains in the sample box.
FluidSetup make_fluid_setup(const Scene& scene, const SceneDerived& d, const HostGrains& grains);

}  // namespace hdz
