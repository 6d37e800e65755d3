// The device phase of the in-situ HDZ analysis: Kokkos kernels over a snapshot of the grains and
// contacts that fill the raw part of an AnalysisFrame (window moments and temperatures, fabric
// per column, gauge profile, energy and tracer sums). The host phase is in postprocess.hpp.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Kokkos_Core.hpp>
#include <Kokkos_ScatterView.hpp>

#include "src/analysis/analysis_types.hpp"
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

  /// Device kernels on the snapshot; fences, copies the small results to the host and returns.
  /// Reads grains.{x, v, w, r, m, f_fluid, gid} of the owned grains and the contacts.
  AnalysisFrame compute(const Grains& grains, const ContactSnapshot& contacts, double time,
                        std::int64_t step);

  // The stages of compute(), each filling its part of the frame. Public only because CUDA
  // forbids extended device lambdas in private member functions; call compute().
  void window_maps(const Grains& grains, AnalysisFrame& frame);
  void fabric(const Grains& grains, const ContactSnapshot& contacts, AnalysisFrame& frame);
  void gauge(const Grains& grains, AnalysisFrame& frame);
  void sums(const Grains& grains, AnalysisFrame& frame);

 private:
  using MomentView = Kokkos::View<double**, Kokkos::LayoutRight, MemSpace>;
  using CountView = Kokkos::View<int**, Kokkos::LayoutRight, MemSpace>;
  using SumScatter = Kokkos::Experimental::ScatterView<double**, Kokkos::LayoutRight, ExecSpace>;
  using CountScatter = Kokkos::Experimental::ScatterView<int**, Kokkos::LayoutRight, ExecSpace>;
  using MaxScatter = Kokkos::Experimental::ScatterView<double*, Kokkos::LayoutRight, ExecSpace,
                                                       Kokkos::Experimental::ScatterMax>;

  AnalysisGeometry geom_;
  AnalysisParams params_;
  WindowGrid grid_;
  std::vector<TracerGroup> groups_;
  std::vector<Kokkos::View<std::int64_t*, MemSpace>> group_gids_;  // sorted, per group
  ScalarView<MemSpace> e_diss_;

  // Work arrays, allocated once (a call must not allocate on the run loop's critical path).
  MomentView mom1_, mom2_, out_;
  SumScatter sv1_, sv2_;
  CountView fab_hist_;
  CountScatter sv_fab_;
  MomentView fab_tensor_;
  SumScatter sv_fab_tensor_;
  MomentView gauge_sums_;
  SumScatter sv_gauge_;
  Kokkos::View<double*, Kokkos::LayoutRight, MemSpace> gauge_top_;
  MaxScatter sv_gauge_top_;
  double fabric_dx_ = 0, gauge_dz_ = 0, gauge_len_ = 0;
  int fabric_cols_ = 0, gauge_bins_ = 0;
};

}  // namespace hdz::analysis
