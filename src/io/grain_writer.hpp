// Writer of grain states as LIGGGHTS/LAMMPS data files (atom_style granular), the inverse of the
// data-file reader, so that another code can start from a state hdz made or imported.
#pragma once

#include <ostream>
#include <string>

#include "src/io/grain_table.hpp"

namespace hdz::io {

/// Write grains as a LIGGGHTS/LAMMPS data file for atom_style granular (header, box, Atoms
/// "id type diameter density x y z 0 0 0", Velocities "id vx vy vz wx wy wz") with 17
/// significant digits, so that LIGGGHTS' read_data and import_grains read back the same
/// positions, velocities and radii exactly and the masses to rounding (the file holds density).
/// n_atom_types must cover every grain type (and any wall type the LIGGGHTS input uses).
/// Throws std::invalid_argument for an inconsistent request, std::runtime_error on I/O failure.
void write_lammps_data(std::ostream& out, const ImportedGrains& g, const AxisBox& box, int n_atom_types,
                       const std::string& title = "hdz grain state");
void write_lammps_data(const std::string& path, const ImportedGrains& g, const AxisBox& box, int n_atom_types,
                       const std::string& title = "hdz grain state");

}  // namespace hdz::io
