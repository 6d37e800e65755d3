// HalfKick: the hook through which a component outside the DEM takes over the grains'
// translational velocity half kicks (the fluid coupling's implicit drag,
// src/coupling/drag_state.hpp) and keeps its per-grain state in the grains' order. The DEM knows
// nothing of that state; the dependency points from the coupling to the DEM only.
#pragma once

#include <vector>

#include "src/dem/grains.hpp"

namespace hdz {
namespace dem {

/// Per grain, the rate-dissipative forces and torques of the last force computation (columns:
/// normal damping force 0-2, tangential damping force 3-5 and its torque 6-8, CDT rolling torque
/// 9-11), kept when the dissipation is counted exactly (DemParams::exact_dissipation).
using DissView = Kokkos::View<double* [12], typename Vec3View<>::array_layout, MemSpace>;

/// The work of the rate-dissipative forces over one half kick, counted by the kick [J] (positive:
/// energy lost).
struct KickDissipation {
  double normal = 0;   ///< normal damping
  double sliding = 0;  ///< tangential damping and sliding
};

class HalfKick {
 public:
  virtual ~HalfKick() = default;
  /// v += h f / m and whatever the kick adds, over the owned grains, in place of the DEM's
  /// explicit kick (both halves of a step; the rotational kick stays the DEM's). diss holds the
  /// rate-dissipative forces (empty when they are not counted exactly): the kick counts their
  /// translational work itself, since the DEM's reconstruction of the kick, v' - v = h f / m,
  /// no longer holds once the kick adds an impulse of its own.
  virtual KickDissipation half_kick(const Grains& g, double h, const DissView& diss) = 0;
  /// The grains were re-ordered (outflow, sort): new grain i is old grain old_index(i), i < n_new.
  virtual void gather(const IntView<>& old_index, int n_new) = 0;
  /// On a decomposed domain a grain takes its state to the rank it migrates to: the state's
  /// columns per grain (0: none to carry), rows [0, n) on the host (row-major, n x columns()),
  /// and rows [0, n) set from the host after a migration, the state first grown to `capacity`
  /// rows (the grains' capacity).
  virtual int columns() const { return 0; }
  virtual std::vector<double> rows(int /*n*/) const { return {}; }
  virtual void set_rows(const std::vector<double>& /*rows*/, int /*n*/, int /*capacity*/) {}
};

}  // namespace dem
}  // namespace hdz
