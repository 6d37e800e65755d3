// From a scene to the solvers' plain parameter structs.
#pragma once

#include "src/dem/dem_params.hpp"
#include "src/io/scene.hpp"
#include "src/run/derived.hpp"

namespace hdz {

/// Materials (0: grains, 1: walls), pair table, step, gravity in the channel frame, walls of the
/// channel (bed, sides, back), the gate (a box at x = L_p removed at gate_release_time), the
/// barrier (a box), and the outflow plane.
dem::DemParams make_dem_params(const Scene& scene, const SceneDerived& d);

}  // namespace hdz
