// Import of initial grain states written by LIGGGHTS/LAMMPS (data files with atom_style
// granular, text dump files with named columns) or by hand (CSV with a header), so that a scene
// can start from an existing packing. Host-side: the reader fills std::vectors (ImportedGrains,
// src/io/grain_table.hpp); the DEM copies them into its storage (src/dem/grains_from_import.hpp).
// The grain-grain overlap check bins the grains with hdz's cell list on the host execution
// space, so Kokkos must be initialised. Every file is read in SI units and checked for plausibility
// and consistency; any problem throws ImportError naming file, line and column, and nothing is
// returned half-filled. Formats and thresholds are documented in docs/import.md.
#pragma once

#include <array>
#include <cstdint>
#include <istream>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "src/io/grain_table.hpp"

namespace hdz::io {

/// A malformed, inconsistent or implausible grain file. what() reads
/// "FILE:LINE:COLUMN: MESSAGE (at 'TEXT')"; line and column are 1-based, 0 where the problem has
/// no single place (for example a file that cannot be opened).
class ImportError : public std::runtime_error {
 public:
  ImportError(const std::string& file, int line, int column, const std::string& message,
              const std::string& text);
  const std::string& file() const { return file_; }
  int line() const { return line_; }
  int column() const { return column_; }
  const std::string& message() const { return message_; }  ///< the reason alone
  const std::string& text() const { return text_; }        ///< the offending text as written

 private:
  std::string file_;
  int line_;
  int column_;
  std::string message_;
  std::string text_;
};

/// An infinite wall plane through `point`, with `normal` pointing into the domain (the side the
/// grains live on); the normal need not be unit length.
struct WallPlane {
  std::string name;  ///< for messages ("bed", "side y=0")
  std::array<double, 3> point{0, 0, 0};
  std::array<double, 3> normal{0, 0, 1};
};

/// A rigid block (the barrier), as an axis-aligned solid box.
struct WallBlock {
  std::string name;
  AxisBox box;
};

/// Plausibility limits for SI input: a file outside them was almost surely written in other
/// units (mm, cm, g/cm^3) or is not a grain file of this problem class.
struct SiLimits {
  double max_extent = 100.0;                    ///< [m] box edge and |coordinate|
  double min_radius = 1e-6, max_radius = 1.0;   ///< [m]
  double min_density = 1.0, max_density = 1e5;  ///< [kg/m^3]
};

struct GrainImportOptions {
  GrainFileFormat format = GrainFileFormat::automatic;  ///< automatic: recognised from content
  /// File atom type -> hdz material index (from the scene). A type not in the map is an error.
  std::map<int, int> type_to_material;
  /// If set, every grain centre must lie inside (boundary included).
  std::optional<AxisBox> domain;
  /// Each grain may overlap each plane (and block) by at most max_wall_overlap_fraction of its radius.
  std::vector<WallPlane> walls;
  /// Solid blocks (the barrier): same rule; a centre inside a block always fails.
  std::vector<WallBlock> blocks;
  double max_wall_overlap_fraction = 0.05;
  /// If set, two grains may overlap by at most this fraction of the smaller radius. Unset: not
  /// enforced (a packing at rest has small overlaps), but the largest is always reported.
  std::optional<double> max_grain_overlap_fraction;
  /// Dump files: the snapshot with this timestep; unset means the last snapshot in the file.
  std::optional<std::int64_t> dump_timestep;
  SiLimits limits;
};

/// Read a grain file. Throws ImportError on any problem; returns a complete state otherwise.
ImportedGrains import_grains(const std::string& path, const GrainImportOptions& options);
/// Same, from a stream; `name` is used in messages and in the log.
ImportedGrains import_grains(std::istream& in, const std::string& name, const GrainImportOptions& options);

/// The scene's spelling of a format ("auto", "data", "dump", "csv"); throws std::invalid_argument.
GrainFileFormat grain_file_format_from_string(const std::string& s);
/// The scene's sample.type_materials (entry k: material of atom type k + 1) as a type map;
/// entries must be non-negative integers (throws std::invalid_argument).
std::map<int, int> type_materials_from_array(const std::vector<double>& materials);

/// The format a file's first meaningful line suggests (dump: "ITEM:", CSV: a header of known
/// column names separated by commas, otherwise a data file).
GrainFileFormat detect_grain_file_format(std::istream& in);

}  // namespace hdz::io
