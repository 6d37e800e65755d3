// The statistics of the analysis' host phase (docs/analysis.md): normalization of the
// temperature maps, zonation (L_d, alpha), fabric of the contacts in the zone, the gauge's flow
// depth and velocity, the tracked groups' flowing-layer regimes. Host code, no Kokkos; AnalysisPost
// (src/analysis/postprocess.hpp) applies them to each frame.
#pragma once

#include <vector>

#include "src/analysis/analysis_types.hpp"

namespace hdz::analysis {

/// Zonation of one map (docs/analysis.md): windows with T^N < threshold, connected (4-neighbour)
/// to the windows that touch the barrier's upstream face below its crest. `depth` bounds the
/// boundary points used for alpha (z of the window centre <= depth).
Zone zonate(const WindowGrid& grid, const std::vector<double>& TN, double x_B, double H_B, double threshold,
            double depth);

/// T / max T over the non-empty windows (NaN stays NaN; an all-zero map gives zeros).
std::vector<double> normalize_map(const std::vector<double>& T);

/// Fabric of the contacts in the statistical zone x_B - L_d <= x <= x_B, 0 <= z <= H_B, from the
/// per-column histograms of a frame (the zone edge is rounded to the column width).
FabricStats fabric_in_zone(const AnalysisFrame& frame, double L_d);

/// Gauge flow depth h, depth-averaged velocity v (mass-weighted mean of v_x in the flowing body).
void gauge_flow(const AnalysisFrame& frame, double phi_min, double& h, double& v);

/// Front of the flowing body from the solid depth per bin along the channel (bin b covers
/// [b dx, (b + 1) dx)): the point downstream of which the bins hold the solid area `area`
/// (sum of depth x dx, accumulated up-slope from the last bin; each bin's solid spread evenly over
/// it). NaN if all the bins together hold less.
double body_front(const std::vector<double>& depth, double dx, double area);

/// Least-squares slope dx/dt over the samples with t >= t_from and finite x (centred sums); `t`
/// ascending. NaN with fewer than two distinct times.
double slope_since(const std::vector<double>& t, const std::vector<double>& x, double t_from);

/// Flowing-layer regime of a tracked group from the signs of dE_kt/dt and dE_kr/dt:
/// 0 unclassified, 1 impact-up, 2 roll-up, 3 heap-up, 4 overflow (SPEC.md section 5).
std::vector<int> tracer_regimes(const std::vector<double>& t, const std::vector<double>& E_kt,
                                const std::vector<double>& E_kr, int span);

/// Index of the window (of n, the first centred at `first`, `step` apart) whose centre is nearest
/// to `value`, clamped to [0, n).
int nearest_index(double value, double first, double step, int n);

}  // namespace hdz::analysis
