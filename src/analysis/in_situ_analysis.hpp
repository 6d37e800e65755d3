// The device phase of the in-situ HDZ analysis: Kokkos kernels over a snapshot of the grains and
// contacts that fill the raw part of an AnalysisFrame (window moments and temperatures, fabric
// per column, gauge profile, energy and tracer sums). The host phase is in postprocess.hpp.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Kokkos_Core.hpp>

#include "src/analysis/analysis_types.hpp"
#include "src/core_base/rank_reduction.hpp"
#include "src/core_base/scatter_reduce.hpp"
#include "src/dem/contact_list.hpp"
#include "src/dem/grains.hpp"

namespace hdz::analysis {

/// Largest grain diameter max_i 2 r_i over the owned grains (the default window, SPEC.md 5).
double max_grain_diameter(const Grains& grains);

/// Global ids of the owned grains whose centre lies in the box [lo, hi] and whose radius is in
/// [r_min, r_max], sorted; at most max_n (the lowest ids) if max_n > 0. Used to pick a tracked
/// group at t_sel.
std::vector<std::int64_t> select_in_box(const Grains& grains, const Vec3& lo, const Vec3& hi,
                                        double r_min = 0.0, double r_max = 1e30, int max_n = 0);

class InSituAnalysis {
 public:
  /// `window_hint`: the window side if params.window is 0 (pass max_grain_diameter(grains)).
  InSituAnalysis(const AnalysisGeometry& geometry, const AnalysisParams& params, double window_hint);

  const WindowGrid& grid() const { return grid_; }
  const AnalysisGeometry& geometry() const { return geom_; }
  const AnalysisParams& params() const { return params_; }

  /// Groups whose equivalent-grain quantities are summed at every compute().
  void set_tracer_groups(const std::vector<TracerGroup>& groups);
  const std::vector<TracerGroup>& tracer_groups() const { return groups_; }

  /// Optional per-grain accumulated dissipation (aligned with the grain snapshot) for E_d of
  /// the tracked groups; an empty View leaves E_d as NaN.
  void set_grain_dissipation(const ScalarView<MemSpace>& e_d) { e_diss_ = e_d; }
  /// Optional per-grain fluid force (aligned with the grains) read instead of grains.f_fluid for
  /// the tracked groups' F^f: in a wet run the held forces plus the drag, which the DEM integrates
  /// in its kicks and does not hold (coupling::DragState::total_fluid_force). An empty View: f_fluid.
  void set_fluid_force(const Vec3View<MemSpace>& f) { ff_total_ = f; }
  /// On a decomposed domain: each rank passes its owned grains (and its rows, whose ghosts follow
  /// the owned grains), and the frame is reduced over the ranks, the same frame on every rank.
  /// A contact with a ghost is counted by the rank that owns its lower id. Null: this rank alone.
  void set_rank_reduction(const RankReduction* r) { ranks_ = r; }

  /// Device kernels on the snapshot; fences, copies the small results to the host and returns.
  /// Reads grains.{x, v, w, r, m, f_fluid, gid} of the owned grains and the contacts.
  AnalysisFrame compute(const Grains& grains, const ContactSnapshot& contacts, double time,
                        std::int64_t step);
  /// The same with the grain-grain contacts read in place from the DEM's neighbour rows (slots
  /// with overlap > 0, normal (x_i - x_j)/|x_i - x_j|, point at r_i/(r_i + r_j) on the line of
  /// centres): no snapshot is built, and the fabric is summed in the pass over the grains. What
  /// the run loop calls.
  AnalysisFrame compute(const Grains& grains, const dem::ContactList& contacts, double time,
                        std::int64_t step);

  // The stages of compute(). Public only because CUDA forbids extended device lambdas in private
  // member functions; call compute(). Few kernels on purpose: on a host backend every kernel is a
  // fork-join of the DEM's thread pool, and with busy cores each join can wait for a descheduled
  // thread (measured: the launches, not the arithmetic, were the cost of the analysis).
  /// Pass 1 over the grains (one kernel): window moments, gauge bins, fabric of the grains' rows
  /// (if `rows`), system and tracer sums, front; then the snapshot's fabric (if `snapshot`).
  void grain_pass(const Grains& grains, const dem::ContactList* rows, const ContactSnapshot* snapshot,
                  AnalysisFrame& frame);
  void snapshot_fabric(const Grains& grains, const ContactSnapshot& contacts);
  /// Pass 2 over the grains: fluctuations about the window means of pass 1.
  void fluctuation_pass(const Grains& grains);
  /// Host: window values (temperatures from the moments), gauge and fabric arrays of the frame.
  void collect(AnalysisFrame& frame);

 private:
  using FlatView = Kokkos::View<double*, Kokkos::LayoutRight, MemSpace>;
  void reduce_over_ranks(const FlatView& a) const;
  using FlatScatter = ScatterOf<FlatView>;

  AnalysisGeometry geom_;
  AnalysisParams params_;
  WindowGrid grid_;
  std::vector<TracerGroup> groups_;
  Kokkos::View<std::int64_t*, MemSpace> tracer_ids_;  // the groups' sorted ids, concatenated
  Kokkos::View<int*, MemSpace> tracer_offsets_;       // group g: [offsets(g), offsets(g + 1))
  ScalarView<MemSpace> e_diss_;
  Vec3View<MemSpace> ff_total_;
  const RankReduction* ranks_ = nullptr;

  // Work arrays, allocated once (a call must not allocate on the run loop's critical path).
  // acc1_: pass-1 sums, one flat array so that one scatter serves them all: window moments
  // (n_windows x 7: count, mass, sum |u|, sum |w|, volume, m v_x, m v_z), gauge bins (x 3: volume,
  // mass, m v_x), fabric histogram (columns x 36), fabric tensor (columns x 3) and the solid
  // volume per front bin along the channel (front_bins_ of front_dx_ from x = 0).
  // acc2_: pass-2 sums (n_windows x 2: sum m u'^2, sum I w'^2).
  FlatView acc1_, acc2_;
  FlatScatter sv_acc1_, sv_acc2_;
  int off_gauge_ = 0, off_hist_ = 0, off_tensor_ = 0, off_front_ = 0;
  Kokkos::View<double*, HostSpace> sums_;       // result of the pass-1 reduction
  Kokkos::View<double*, HostSpace> gauge_top_;  // the gauge bins' tops, from sums_
  double fabric_dx_ = 0, gauge_dz_ = 0, gauge_len_ = 0;
  int fabric_cols_ = 0, gauge_bins_ = 0;
  double front_dx_ = 0;
  int front_bins_ = 0;
};

}  // namespace hdz::analysis
