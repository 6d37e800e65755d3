// Grain–grain contacts of the DEM's half neighbour list gathered into the flat list the
// analysis reads (pairs and unit normals), on the device: count -> scan -> fill.
#pragma once

#include "src/analysis/analysis_types.hpp"
#include "src/dem/dem_solver.hpp"

namespace hdz {

/// Fill `snap` (reallocated when too small) with the contacts (overlap > 0) of `list`.
void gather_contacts(const dem::ContactList& list, const Grains& grains, analysis::ContactSnapshot& snap);

}  // namespace hdz
