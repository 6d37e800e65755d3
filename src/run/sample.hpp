// Initial grains of a scene: a lattice (as the LIGGGHTS anchor scene), a random loose deposition,
// or an imported file.
#pragma once

#include "src/dem/grains.hpp"
#include "src/run/params.hpp"

namespace hdz {

/// Grains on a simple cubic lattice of spacing 2 r_max filling the sample box from the bed up,
/// x fastest, then y, then z; radii of the size classes assigned in a seeded random order.
HostGrains make_lattice_sample(const RunParams& p);

/// Random loose packing by deposition under gravity in the sample box (grains.radii by mass
/// fractions), reproducible from scene.seed.
HostGrains make_deposited_sample(const RunParams& p, std::string& log);

/// The scene's initial grains (sample.method). Material 0 is the grains'.
HostGrains make_sample(const RunParams& p, std::string& log);

}  // namespace hdz
