// The fluid grid over ranks: slabs of cells along x. A decomposed FluidSolver computes the cells
// [x_cut(r), x_cut(r+1)) of its rank r in every stage of a step (the faces and edges of those
// cells, and on the last rank the planes beyond n_x), exchanges the halo planes the next stencil
// reads, and sums its reductions over the ranks. src/parallel/mpi_fluid_decomposition.hpp
// implements it over MPI; the fluid knows no MPI.
//
// The arrays stay whole on every rank (the memory is not divided; docs/parallel.md says what
// that costs): a rank's planes outside its slab and halo are stale between gathers.
#pragma once

#include <vector>

#include "kernels/cfd/mac_grid.hpp"
#include "src/core_base/rank_reduction.hpp"

namespace hdz::cfd {

class FluidDecomposition : public hdz::RankReduction {
 public:
  /// The depth of the halo a stage's stencil reads (the second upwind neighbour of the
  /// momentum advection, the THINC cell beyond the upwind one).
  static constexpr int halo_depth = 2;

  virtual int rank() const = 0;
  virtual int n_ranks() const = 0;
  /// The first cell of every rank along x and n_x at the end (n_ranks() + 1 values) for a grid of
  /// n_x cells; each slab holds at least halo_depth cells.
  virtual std::vector<int> x_cuts(int nx) const = 0;
  /// Fill the halo planes of f, an array of x-extent f.extent(0) (cells: n_x, faces along x:
  /// n_x + 1, periodic: n_x), from the neighbours' slabs: the halo_depth planes before the slab
  /// and after it (wrapped round a periodic axis). Rank r holds the planes [cuts[r], cuts[r+1]),
  /// the last rank up to f.extent(0).
  virtual void exchange_halo(const Field3<>& f, const std::vector<int>& cuts, bool periodic) const = 0;
  /// The halos of several fields at once: their messages travel together (one wait for all), so
  /// a stage that writes several fields pays the latency once.
  virtual void exchange_halos(const std::vector<Field3<>>& fs, const std::vector<int>& cuts,
                              bool periodic) const {
    for (const auto& f : fs) exchange_halo(f, cuts, periodic);
  }
  /// exchange_halos in two halves, to compute what does not read the halo while it travels:
  /// begin_halos posts the messages, progress_halos lets them move (an MPI library may move a
  /// message only inside its calls), end_halos completes them and writes the received planes.
  /// One exchange at a time; by default begin does it all.
  virtual void begin_halos(const std::vector<Field3<>>& fs, const std::vector<int>& cuts,
                           bool periodic) const {
    exchange_halos(fs, cuts, periodic);
  }
  virtual void progress_halos() const {}
  virtual void end_halos() const {}
  /// Every rank's slab of f to every rank: f whole and equal on all of them afterwards.
  virtual void allgather(const Field3<>& f, const std::vector<int>& cuts) const = 0;
};

}  // namespace hdz::cfd
