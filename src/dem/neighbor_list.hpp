// Neighbour search of the DEM: cell binning (the shared cell list, src/core_base/cell_list.hpp)
// and a Verlet half list in CSR form (count -> exclusive scan -> fill), with the contact-history slots
// aligned with the list and carried across rebuilds and re-orderings of the grains by one owner
// (carry_history).
#pragma once

#include "src/core_base/cell_list.hpp"
#include "src/core_base/types.hpp"

namespace hdz {
namespace dem {

/// Grains binned into cells of edge >= 2 r_max + skin (bin_grains), so that every pair within
/// cutoff r_i + r_j + skin lies in neighbouring cells, whatever the size ratio.
using CellBins = CellList<MemSpace>;

/// Half list: row i holds neighbours j > i within r_i + r_j + skin.
struct NeighborList {
  IntView<> offsets;     ///< size n + 1
  IntView<> neighbors;   ///< size offsets(n)
  Vec3View<> shear;      ///< tangential spring xi per slot [m]
  Vec3View<> roll;       ///< EPSD2 rolling spring torque per slot [N m]
  ScalarView<> overlap;  ///< overlap of the pair at the last force evaluation (0: not touching)
  int n = 0;
  int n_slots = 0;
};

/// Bin grains [0, n). Deterministic for any thread count.
void bin_grains(const Vec3View<>& x, const ScalarView<>& r, int n, double skin, CellBins& bins);

/// Build the half list from the bins (history Views allocated and zeroed). Rows [0, n_rows) are
/// listed against every binned grain j > i; with a decomposed domain the grains [n_rows, n) are
/// the ghosts, which have no rows (n_rows < 0: every grain has a row).
void build_half_list(const Vec3View<>& x, const ScalarView<>& r, int n, double skin, const CellBins& bins,
                     NeighborList& list, bool with_roll, int n_rows = -1);

/// Copy the history of pairs still listed from `old` into `list`. `old_index(i)` is the index
/// in `old` of the grain now at i (identity when nothing was re-ordered; -1 for a grain that was
/// not there, which carries nothing). A pair found as (j, i) in the old list carries the negated
/// springs (they are defined for i relative to j).
void carry_history(const NeighborList& old, const IntView<>& old_index, NeighborList& list, bool with_roll);

}  // namespace dem
}  // namespace hdz
