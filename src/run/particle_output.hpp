// Grain snapshots in the run's HDF5 file (/particles/<step>/) and the XDMF sidecar that lets
// ParaView open them as a time series of points (radius, velocity, angular velocity, id).
#pragma once

#include <string>

#include "src/dem/grains.hpp"
#include "src/io/h5file.hpp"

namespace hdz {

/// Write the owned grains of `g` under /particles/<step>/ and rewrite NAME.xmf beside the final
/// output name `h5_path` (the XDMF refers to the final name, valid once the run completes).
void write_particles(io::H5File& out, const HostGrains& g, long long step, double time,
                     const std::string& h5_path);

/// The XDMF text for every /particles/<step> group of `out`.
std::string particles_xdmf(const io::H5File& out, const std::string& h5_name);

}  // namespace hdz
