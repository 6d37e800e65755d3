// Checkpoints: the complete state of a run in one HDF5 file, written to NAME.partial and renamed,
// so a checkpoint on disk is always whole. Restoring it reproduces the uninterrupted run bit for
// bit (the DEM state includes the neighbour list, its reference positions and every history).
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
  std::vector<char> analysis_state;                  ///< AnalysisPost::save_state()
  bool tracer_selected = false;                      ///< the tracked group was chosen (and replayed)
  std::vector<std::int64_t> tracer_gids;             ///< its global ids
  std::shared_ptr<coupling::CoupledState> fluid;     ///< the fluid and the exchange (wet runs)
  double slurry_volume0 = 0;                         ///< slurry volume at the start (wet runs)
};

void write_checkpoint_file(const std::string& path, const RunCheckpoint& c);
RunCheckpoint read_checkpoint(const std::string& path);

/// Rows of every extendible dataset under /thermo and /timeseries (and /tracers) of `out`.
std::map<std::string, std::uint64_t> series_rows(const io::H5File& out);
/// Cut every listed dataset back to its recorded rows, and every series of `out` the list does
/// not hold back to none (a resumed run rewrites what follows).
void truncate_series(io::H5File& out, const std::map<std::string, std::uint64_t>& rows);

}  // namespace hdz
