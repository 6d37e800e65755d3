// Boltzmann sigmoid fits by Levenberg-Marquardt (Eigen) and the transition metrics of SPEC.md
// section 5: |dT_s/dx|, the four sub-regimes, the thickness delta and the asymmetry Q.
// Host-only code (no Kokkos), safe to run on a background thread.
#pragma once

#include <vector>

#include "src/analysis/analysis_types.hpp"

namespace hdz::analysis {

/// Least-squares fit of T(x) = T_HDZ + (T_DGI - T_HDZ) / (1 + exp(-(x - x_i) / d)) to (x, y);
/// NaN entries are skipped. Standard errors from the covariance s^2 (J^T J)^-1 at the optimum,
/// s^2 = SS_res / (n - 4). ok is false with fewer than 5 points or without convergence.
SigmoidFit fit_boltzmann(const std::vector<double>& x, const std::vector<double>& y);

/// Transition metrics of a profile (x, y) and its fit; `level` sets the regime limits where
/// |dT/dx| = level * max |dT/dx| (docs/analysis.md gives the integrals exactly).
TransitionMetrics transition_metrics(const std::vector<double>& x, const std::vector<double>& y,
                                     const SigmoidFit& fit, double level);

}  // namespace hdz::analysis
