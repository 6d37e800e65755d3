// Fluid fields in the run's HDF5 file (cell-centred arrays, x fastest, as ParaView's XDMF
// reader expects for a 3DCoRectMesh), the XDMF sidecar that lets ParaView open them, and the
// checkpoint of the full FluidSolver state (host arrays, restored bit for bit).
#pragma once

#include <string>
#include <vector>

#include "src/cfd/fluid_solver.hpp"
#include "src/io/h5file.hpp"

namespace hdz::cfd {

/// One written snapshot: its HDF5 group and time.
struct FieldSnapshot {
  std::string group;
  double time = 0.0;
};

/// Write alpha, p, mu, u_x, u_y, u_z (cell centres) and the solid flag under `group`
/// (e.g. "/fluid/fields/000100"); returns the snapshot record for the XDMF index.
FieldSnapshot write_fields(io::H5File& file, FluidSolver& solver, const std::string& group);

/// XDMF 3 temporal collection over `snapshots` of the HDF5 file `h5_name` (the name as the
/// .xmf file should refer to it, normally relative).
void write_xdmf(const std::string& xmf_path, const std::string& h5_name, const MacGrid& grid,
                const std::vector<FieldSnapshot>& snapshots);

/// Checkpoint: the full state under `group` (time, step, alpha, p, the three face velocities).
void save_checkpoint(io::H5File& file, const FluidSolver& solver, const std::string& group);
void load_checkpoint(const io::H5File& file, FluidSolver& solver, const std::string& group);

}  // namespace hdz::cfd
