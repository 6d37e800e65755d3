// The DEM's grain storage filled from the io layer's plain grain table (an imported packing,
// io::ImportedGrains) and read back into one (to write a state that another code starts from).
// It lives here, not in io, because io sits below dem: the readers know no solver storage.
#pragma once

#include <map>
#include <string>

#include "src/dem/grains.hpp"
#include "src/io/grain_table.hpp"

namespace hdz {

/// Host storage holding the imported grains as owned entries (n_owned = size(), no ghosts);
/// forces, torques and fluid forces are zero. capacity 0 means exactly size().
/// Needs Kokkos initialised.
HostGrains to_host_grains(const io::ImportedGrains& g, int capacity = 0,
                          const std::string& prefix = "hdz::grains");

/// Owned grains of a HostGrains as an ImportedGrains (id = gid, type from material through
/// material_to_type, which must map every material present; throws std::invalid_argument).
/// The inverse of to_host_grains, for writing a state that another code should start from.
io::ImportedGrains imported_from_host(const HostGrains& h, const std::map<int, int>& material_to_type);

}  // namespace hdz
