// Checkpoints: the complete state of a run in one HDF5 file, written to NAME.partial and renamed,
// so a checkpoint on disk is always whole. Restoring it reproduces the uninterrupted run bit for
// bit (the DEM state includes the neighbour list, its reference positions and every history).
// The previous checkpoint stays in place until the new one is whole on the disk (fsync, then
// rename): a kill at any moment leaves one usable checkpoint.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "src/coupling/coupled_fluid.hpp"
#include "src/dem/dem_solver.hpp"
#include "src/io/h5file.hpp"

namespace hdz {

struct RunCheckpoint {
  dem::DemCheckpoint dem;
  std::string scene_hash;
  double wall_s = 0;                                 ///< wall time spent up to the checkpoint (all segments)
  std::map<std::string, std::uint64_t> series_rows;  ///< rows of each extendible output dataset
  /// Their values up to the checkpoint (row-major) and dims: an output file that a hard kill
  /// left unreadable is rebuilt from them.
  std::map<std::string, std::pair<std::vector<double>, std::vector<std::uint64_t>>> series_data;
  std::vector<char> analysis_state;               ///< AnalysisPost::save_state()
  bool tracer_selected = false;                   ///< the tracked group was chosen (and replayed)
  std::vector<std::int64_t> tracer_gids;          ///< its global ids
  std::shared_ptr<coupling::CoupledState> fluid;  ///< the fluid and the exchange (wet runs)
  double slurry_volume0 = 0;                      ///< slurry volume at the start (wet runs)
};

void write_checkpoint_file(const std::string& path, const RunCheckpoint& c);
RunCheckpoint read_checkpoint(const std::string& path);

/// Rows of every extendible dataset under /thermo and /timeseries (and /tracers) of `out`.
std::map<std::string, std::uint64_t> series_rows(const io::H5File& out);
/// The values and dims of every listed dataset of `out` (for RunCheckpoint::series_data).
std::map<std::string, std::pair<std::vector<double>, std::vector<std::uint64_t>>> series_data(
    const io::H5File& out, const std::map<std::string, std::uint64_t>& rows);
/// Append recorded series to a fresh output file (the rebuild after a hard kill).
void restore_series(
    io::H5File& out,
    const std::map<std::string, std::pair<std::vector<double>, std::vector<std::uint64_t>>>& data);
/// Cut every listed dataset back to its recorded rows, and every series of `out` the list does
/// not hold back to none (a resumed run rewrites what follows).
void truncate_series(io::H5File& out, const std::map<std::string, std::uint64_t>& rows);

}  // namespace hdz
