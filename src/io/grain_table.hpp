// The plain host-side table of grains that the importer returns and the writer takes
// (ImportedGrains: std::vectors in SI units, no solver storage), with the box type and the grain
// file formats it comes from. The DEM fills its storage from it (src/dem/grains_from_import.hpp).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace hdz::io {

enum class GrainFileFormat { automatic, lammps_data, lammps_dump, csv };
const char* to_string(GrainFileFormat f);

/// Axis-aligned box [lo, hi] in metres.
struct AxisBox {
  std::array<double, 3> lo{0, 0, 0};
  std::array<double, 3> hi{0, 0, 0};
};

/// The imported state, sorted by file id (so the order does not depend on how the writing code
/// was parallelised). Positions, velocities, angular velocities in the file's frame, SI units.
struct ImportedGrains {
  std::vector<std::int64_t> id;  ///< the file's atom id, kept as the global id
  std::vector<int> type;         ///< the file's atom type
  std::vector<int> material;     ///< hdz material index from type_to_material
  std::vector<std::array<double, 3>> x, v, w;
  std::vector<double> radius, mass;

  std::string source;  ///< file name as given
  GrainFileFormat format = GrainFileFormat::automatic;
  std::int64_t timestep = -1;           ///< dump files: the timestep of the snapshot read
  std::optional<AxisBox> file_box;      ///< box of the data/dump file, if it has one
  bool has_velocities = false;          ///< false: all v were set to zero
  bool has_angular_velocities = false;  ///< false: all w were set to zero
  double max_grain_overlap = 0;         ///< largest grain-grain overlap / smaller radius (0: none)
  double max_wall_overlap = 0;          ///< largest overlap / radius with any wall plane or block (0: none)
  /// Summary for the run log; says that contact history starts empty.
  std::string log;

  int size() const { return static_cast<int>(id.size()); }
};

}  // namespace hdz::io
