// MpiFluidDecomposition: the fluid grid cut into slabs of cells along x over MPI ranks
// (src/cfd/fluid_decomposition.hpp). The halo planes go point to point between neighbouring
// slabs (MPI_Isend / MPI_Irecv, periodic x wrapping round), a gather is one MPI_Allgatherv,
// and the sums are MPI_Allreduce (a fixed order for a given rank count).
#pragma once

#include <mpi.h>

#include <memory>
#include <vector>

#include "src/cfd/fluid_decomposition.hpp"

namespace hdz {
namespace parallel {

class MpiFluidDecomposition final : public cfd::FluidDecomposition {
 public:
  /// first_cells: the first cell of ranks 1 .. size-1 along x (ascending); empty: n_x split
  /// evenly (the first n_x mod size ranks one cell more). overlap = false: begin_halos completes
  /// the exchange at once (the blocking form, for measuring the overlap).
  explicit MpiFluidDecomposition(MPI_Comm comm, std::vector<int> first_cells = {}, bool overlap = true);

  int rank() const override { return rank_; }
  int n_ranks() const override { return size_; }
  std::vector<int> x_cuts(int nx) const override;
  void exchange_halo(const cfd::Field3<>& f, const std::vector<int>& cuts, bool periodic) const override;
  void exchange_halos(const std::vector<cfd::Field3<>>& fs, const std::vector<int>& cuts,
                      bool periodic) const override;
  void begin_halos(const std::vector<cfd::Field3<>>& fs, const std::vector<int>& cuts,
                   bool periodic) const override;
  void progress_halos() const override;
  void end_halos() const override;
  void allgather(const cfd::Field3<>& f, const std::vector<int>& cuts) const override;
  void sum(double* v, int n) const override;
  void max(double* v, int n) const override;

  /// The first cells of ranks 1 .. size-1 for slabs that begin at the positions x_cuts (the
  /// DEM's inner cuts, metres), snapped to the nearest cell face of spacing h and kept at least
  /// FluidDecomposition::halo_depth cells apart within [0, nx].
  static std::vector<int> cells_from_positions(const std::vector<double>& x_cuts, double h, int nx);

  /// Wall seconds this rank spent in the halo exchanges, the gathers and the sums (packing,
  /// transfer and waiting) since it was made.
  double halo_seconds() const { return halo_s_; }
  double gather_seconds() const { return gather_s_; }
  double sum_seconds() const { return sum_s_; }
  /// Of halo_seconds(), the seconds spent waiting for messages in end_halos (after the rank
  /// computed what it could while they travelled).
  double halo_wait_seconds() const { return wait_s_; }

 private:
  mutable double halo_s_ = 0.0, gather_s_ = 0.0, sum_s_ = 0.0, wait_s_ = 0.0;
  // The exchange between begin_halos and end_halos.
  struct Pending;
  mutable std::shared_ptr<Pending> pending_;
  MPI_Comm comm_;
  int rank_ = 0, size_ = 1;
  std::vector<int> first_cells_;
  bool overlap_ = true;
};

}  // namespace parallel
}  // namespace hdz
