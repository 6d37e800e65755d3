// MpiDecomposition: the DEM's domain cut into slabs along the channel (x) over MPI ranks, the
// cuts placed by a 1-D prefix sum of the grain counts and moved when the counts drift apart
// (rebalancing, logged). Implements src/dem/decomposition.hpp: migration with the pairs' springs,
// the halo of ghosts, and the ghosts' state every step.
//
// The exchanges are MPI_Alltoallv over the communicator (the counts are zero beyond the
// neighbouring slabs); a grain may therefore move any number of slabs at a rebalance.
#pragma once

#include <mpi.h>

#include <cstdint>
#include <string>
#include <vector>

#include "src/core_base/rank_reduction.hpp"
#include "src/dem/decomposition.hpp"

namespace hdz {
namespace parallel {

struct DecompositionOptions {
  /// Rebalance at a rebuild when the largest rank holds more than this times the mean count.
  double imbalance = 1.10;
  /// And at most once per this many steps (the cuts move, grains migrate).
  std::int64_t rebalance_min_steps = 1000;
  int histogram_bins = 4096;  ///< resolution of the prefix-sum split
  bool log = true;            ///< rank 0 prints each rebalance on stderr
  /// Post the ghosts' exchange before the interior contacts and complete it after them (false:
  /// complete it at once, the blocking exchange; for measuring the overlap).
  bool overlap = true;
  /// The inner cuts (size - 1 ascending x positions) fixed by the user: no prefix-sum split and
  /// no rebalancing. Empty: placed by the grain counts.
  std::vector<double> fixed_cuts;
};

/// Also the ranks' reduction of the analysis (RankReduction: InSituAnalysis::set_rank_reduction).
class MpiDecomposition final : public dem::Decomposition, public RankReduction {
 public:
  explicit MpiDecomposition(MPI_Comm comm, DecompositionOptions opt = {});

  int rank() const override { return rank_; }
  int size() const override { return size_; }
  double max_over_ranks(double v) const override;
  void sum_over_ranks(double* v, int n) const override;
  void sum(double* v, int n) const override { sum_over_ranks(v, n); }
  void max(double* v, int n) const override;
  std::vector<dem::PairRecord> migrate(dem::HostOwned& owned, const std::vector<dem::PairRecord>& pairs,
                                       std::int64_t step) override;
  HostGrains borders(const HostGrains& owned, double r_max, double skin) override;
  void forward_begin(Grains& g) override;
  void forward_end(Grains& g) override;
  void forward_progress() override;
  void interior(double r_max, double skin, double& lo, double& hi) const override;
  std::vector<double> save_state() const override;
  void restore_state(const std::vector<double>& s) override;
  Costs costs() const override {
    Costs c;
    c.forward_s = forward_s_;
    c.forward_wait_s = wait_s_;
    c.forward_calls = forward_calls_;
    c.rebuild_s = rebuild_s_;
    c.migrated = migrated_;
    c.ghosts = n_ghost_;
    c.rebalances = n_rebalances_;
    c.rebuilds = migrate_calls_;
    return c;
  }

  /// The slab of rank k is [cuts()[k], cuts()[k + 1]) (the outer two are -inf and +inf).
  const std::vector<double>& cuts() const { return cuts_; }
  int owner_of(double x) const;
  int n_rebalances() const { return n_rebalances_; }
  std::int64_t grains_migrated() const { return migrated_; }  ///< sent by this rank, in all
  int n_ghosts_sent() const { return static_cast<int>(send_idx_host_.size()); }
  /// Wall seconds spent in the ghosts' exchange (pack, post, wait, unpack; not the interior
  /// work between its halves), of which waiting for the messages in forward_end, and in
  /// migrate() + borders().
  double forward_seconds() const { return forward_s_; }
  double forward_wait_seconds() const { return wait_s_; }
  double rebuild_seconds() const { return rebuild_s_; }
  std::int64_t forward_calls() const { return forward_calls_; }
  int n_ghosts() const { return n_ghost_; }
  /// One line per rebalance: step, cuts, counts before.
  const std::vector<std::string>& rebalance_log() const { return log_; }

 private:
  void balance(const HostGrains& owned, bool global);
  void upload_send_plan();

  MPI_Comm comm_;
  int rank_ = 0, size_ = 1;
  DecompositionOptions opt_;
  std::vector<double> cuts_;
  bool partitioned_ = false;
  std::int64_t last_balance_step_ = 0;
  int n_rebalances_ = 0;
  std::int64_t migrate_calls_ = 0;
  std::int64_t migrated_ = 0;
  std::vector<std::string> log_;
  // The forward plan of the last borders(): owned indices sent, by destination rank.
  std::vector<int> send_idx_host_;
  std::vector<int> send_counts_, send_displs_, recv_counts_, recv_displs_;
  IntView<> send_idx_;
  Kokkos::View<double*, MemSpace> sbuf_, rbuf_;
  int n_ghost_ = 0;
  double forward_s_ = 0, rebuild_s_ = 0, wait_s_ = 0;
  std::vector<MPI_Request> requests_;
  bool in_flight_ = false;  // forward_begin posted, forward_end not yet run
  Kokkos::View<double*, MemSpace>::HostMirror sbuf_host_, rbuf_host_;
  std::int64_t forward_calls_ = 0;
};

}  // namespace parallel
}  // namespace hdz
