// DragState: the fluid coupling's per-grain drag state and the half kick that takes the drag
// implicitly (docs/coupling.md, "The coupled step"). The exchange (coupled_fluid.cpp) fills it;
// the DEM calls its half kick in place of its own through the dem::HalfKick hook and has it
// follow the grains' re-ordering.
#pragma once

#include "src/dem/half_kick.hpp"

namespace hdz {
namespace coupling {

class DragState final : public dem::HalfKick {
 public:
  /// Columns of the per-grain state, re-ordered with the grains and part of a checkpoint.
  enum Col : int {
    beta = 0,      ///< Di Felice drag coefficient beta [kg/s] (F^d = beta (u_f - v))
    inv_mf = 1,    ///< 1 / m_f: the inverse of the grain's share of the fluid's mass [1/kg]
    up = 2,        ///< 2-4: the partner's (the fluid share's) velocity, advanced with the grain
    impulse = 5,   ///< 5-7: drag impulse on the grain since the last exchange [N s]
    v_prev = 8,    ///< 8-10: grain velocity at the last exchange (virtual mass)
    uf_prev = 11,  ///< 11-13: fluid velocity at the grain at the last exchange (virtual mass)
    visc = 14,     ///< 14-16: the held viscous force V div(tau) [N] (its reaction is not returned)
    n_cols = 17,
    // The cfdem scheme's extra columns (a converged run keeps 17, and its checkpoints their shape).
    beta_x = 17,     ///< the exchange's drag coefficient beta [kg/s], whatever the particle side does with it
    drag_held = 18,  ///< 18-20: cfdem held: the drag force beta (u_f - v) held for the interval [N]
    n_cols_cfdem = 21
  };
  using View = Kokkos::View<double**, MemSpace>;
  using HostView = Kokkos::View<double**, HostSpace>;

  /// Zeroed state for `capacity` grains: no drag until the first exchange fills it.
  explicit DragState(int capacity, int columns = n_cols);

  /// Implicitness of the half kick's drag: 1 (backward Euler, the converged scheme) or, for the
  /// cfdem scheme's per-step drag, 0 (explicit) to 1.
  void set_theta(double theta) { theta_ = theta; }
  double theta() const { return theta_; }

  View& view() { return s_; }
  const View& view() const { return s_; }

  /// One velocity half kick h with the held drag taken implicitly (see .cpp).
  dem::KickDissipation half_kick(const Grains& g, double h, const dem::DissView& diss) override;
  void gather(const IntView<>& old_index, int n_new) override;
  int columns() const override { return static_cast<int>(s_.extent(1)); }
  std::vector<double> rows(int n) const override;
  void set_rows(const std::vector<double>& rows, int n, int capacity) override;

  /// The fluid's whole force on every owned grain now [N]: the held forces plus the drag
  /// beta (u_p - v) the last half kick applied (out is resized to the capacity).
  void total_fluid_force(const Grains& g, Vec3View<>& out) const;
  /// Work done on the grains by the fluid forces (held forces and drag) since the start [J].
  double fluid_work() const { return fluid_work_; }
  /// Count work the fluid did on the grains outside the half kicks (the exchange's
  /// mixture-inertia velocity change, coupled_fluid.cpp) [J].
  void add_fluid_work(double w) { fluid_work_ += w; }

  /// The state on the host, for a checkpoint.
  HostView save() const;
  /// Take a checkpoint's state (throws unless it has this state's shape) and its fluid work.
  void restore(const HostView& h, double fluid_work);

 private:
  View s_, s_tmp_;
  double theta_ = 1.0;
  double fluid_work_ = 0;
};

}  // namespace coupling
}  // namespace hdz
