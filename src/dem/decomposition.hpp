// The DEM's view of a decomposed domain: what DemSolver asks of the ranks at a neighbour-list
// rebuild (migration, the halo of ghosts) and at every other step (the ghosts' new state). The
// MPI implementation is src/parallel/mpi_decomposition.hpp; the DEM itself knows no MPI.
//
// The scheme (LAMMPS' "newton off" across ranks): each rank owns the grains in its box and holds
// as ghosts copies of the other ranks' grains within the halo width (2 r_max + skin) of its box.
// A pair of an owned grain and a ghost is computed on both ranks (each keeps its own grain's
// force); pairs of two ghosts are not listed. Each rank therefore keeps the springs of every pair
// that touches one of its grains, and a grain that changes owner takes the springs of its pairs
// with it (PairRecord), so that no tangential or rolling spring is lost.
#pragma once

#include <cstdint>
#include <vector>

#include "src/dem/grains.hpp"

namespace hdz {
namespace dem {

/// The springs of one listed pair, by grain ids: a's spring relative to b (the list's orientation).
struct PairRecord {
  std::int64_t a = 0, b = 0;
  double shear[3] = {0, 0, 0};
  double roll[3] = {0, 0, 0};
  double overlap = 0;
};

/// The owned grains of a rank on the host, with what travels with a grain: its wall springs and
/// wall touch flags (n x columns and n).
struct HostOwned {
  HostGrains grains;  ///< n_owned entries, n_ghost = 0
  Kokkos::View<double**, HostSpace> wall_hist;
  Kokkos::View<int*, HostSpace> wall_touch;
};

class Decomposition {
 public:
  virtual ~Decomposition() = default;
  virtual int rank() const = 0;
  virtual int size() const = 0;
  /// The largest of every rank's v (the list-rebuild trigger is global: all ranks rebuild at once).
  virtual double max_over_ranks(double v) const = 0;
  /// The sum of every rank's values, in place (counts, energies). Deterministic for a rank count.
  virtual void sum_over_ranks(double* v, int n) const = 0;
  /// At a rebuild: the grains of `owned` that left this rank's box go to their new owners, with
  /// the records of their pairs (`pairs`: every listed pair of this rank with a spring or in
  /// touch); `owned` becomes this rank's grains (those staying, in order, then those arriving, by
  /// id), and the records that came with the arrivals are returned. May move the cuts (rebalance).
  virtual std::vector<PairRecord> migrate(HostOwned& owned, const std::vector<PairRecord>& pairs,
                                          std::int64_t step) = 0;
  /// After migrate (and any re-sort of the owned grains): the ghosts this rank needs, copies of
  /// the other ranks' grains within the halo (ordered by sending rank, then its order). Remembers
  /// who sends what for forward(). r_max and skin fix the halo width.
  virtual HostGrains borders(const HostGrains& owned, double r_max, double skin) = 0;
  /// Between rebuilds: the ghosts' positions, velocities and spins from their owners
  /// (entries [n_owned, n_owned + n_ghost) of g), in two halves: forward_begin posts the
  /// exchange, forward_end completes it and writes the ghosts. DemSolver computes the interior
  /// grains' contacts in between (they have no ghost partner), hiding the messages.
  virtual void forward_begin(Grains& g) = 0;
  virtual void forward_end(Grains& g) = 0;
  /// Between forward_begin and forward_end: let the messages advance (MPI progresses only when it
  /// is called; DemSolver calls this between chunks of the interior rows).
  virtual void forward_progress() {}
  void forward(Grains& g) {
    forward_begin(g);
    forward_end(g);
  }
  /// The x range [lo, hi) whose owned grains can have no ghost partner: this rank's slab less the
  /// halo width 2 r_max + skin on each side (lo >= hi: none).
  virtual void interior(double r_max, double skin, double& lo, double& hi) const = 0;
  /// What a checkpoint keeps of the decomposition (the cuts, the halo's send plan), so that a run
  /// on the same rank count resumes bit for bit; restore_state takes it back.
  virtual std::vector<double> save_state() const = 0;
  virtual void restore_state(const std::vector<double>& s) = 0;

  /// What the exchanges have cost this rank so far (a run's log reports them over the ranks).
  struct Costs {
    double forward_s = 0;         ///< the ghosts' exchange every step (pack, post, wait, unpack)
    double forward_wait_s = 0;    ///< of which waiting for the messages
    long long forward_calls = 0;  ///< ghosts' exchanges
    double rebuild_s = 0;         ///< migration and halo at the list rebuilds
    long long migrated = 0;       ///< grains sent to other ranks, in all
    long long ghosts = 0;         ///< ghosts held now
    int rebalances = 0;
    long long rebuilds = 0;  ///< migrations (one per list rebuild)
  };
  virtual Costs costs() const { return {}; }
};

}  // namespace dem
}  // namespace hdz
