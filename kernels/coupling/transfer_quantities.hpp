// The quantities the grain <-> grid transfers carry, as the small functors that
// walk_kernel_window (kernels/coupling/kernel_window.hpp) drives over one grain's window: deposits
// (grain to grid, through the ScatterView access the functor holds) of volume and of a scalar;
// reads (grid to grain) of a scalar and of a vector; and the fluid part of a grain's kernel
// weight. Each keeps the association of its products that its transfer had when it wrote its own
// loop, so the sums are unchanged to the bit. The three-component deposit and the five-field read
// keep their own loops (src/coupling/void_fraction.cpp says why).
#pragma once

#include <Kokkos_Core.hpp>

namespace hdz {
namespace coupling {

/// Deposit of the amount v (a grain's volume): v w_x w_y w_z, formed as ((v w_x) w_y) w_z.
template <class Acc>
struct VolumeP2G {
  Acc acc;
  double v;
  double vxy = 0.0;
  KOKKOS_FORCEINLINE_FUNCTION void row(double wx, double wy) { vxy = v * wx * wy; }
  KOKKOS_FORCEINLINE_FUNCTION void cell(int i, int j, int k, double wz) const { acc(i, j, k) += vxy * wz; }
  KOKKOS_FORCEINLINE_FUNCTION void end_row() const {}
};

/// Deposit of the scalar s: ((w_x w_y) w_z) s.
template <class Acc>
struct ScalarP2G {
  Acc acc;
  double s;
  double wxy = 0.0;
  KOKKOS_FORCEINLINE_FUNCTION void row(double wx, double wy) { wxy = wx * wy; }
  KOKKOS_FORCEINLINE_FUNCTION void cell(int i, int j, int k, double wz) const {
    acc(i, j, k) += (wxy * wz) * s;
  }
  KOKKOS_FORCEINLINE_FUNCTION void end_row() const {}
};

/// Read of a cell scalar f: each (x, y) row summed along z first, sum (w_x w_y) (sum w_z f).
template <class Field>
struct ScalarG2P {
  const Field& f;
  double s = 0.0;
  double wxy = 0.0, sz = 0.0;
  KOKKOS_FORCEINLINE_FUNCTION void row(double wx, double wy) {
    wxy = wx * wy;
    sz = 0.0;
  }
  KOKKOS_FORCEINLINE_FUNCTION void cell(int i, int j, int k, double wz) { sz += wz * f(i, j, k); }
  KOKKOS_FORCEINLINE_FUNCTION void end_row() { s += wxy * sz; }
};

/// Read of a cell vector f: sum ((w_x w_y) w_z) f_e, cell by cell, into (sx, sy, sz).
template <class Field>
struct VectorG2P {
  const Field& f;
  double sx = 0.0, sy = 0.0, sz = 0.0;
  double wxy = 0.0;
  KOKKOS_FORCEINLINE_FUNCTION void row(double wx, double wy) { wxy = wx * wy; }
  KOKKOS_FORCEINLINE_FUNCTION void cell(int i, int j, int k, double wz) {
    const double w = wxy * wz;
    sx += w * f(i, j, k, 0);
    sy += w * f(i, j, k, 1);
    sz += w * f(i, j, k, 2);
  }
  KOKKOS_FORCEINLINE_FUNCTION void end_row() const {}
};

/// The kernel weight of a grain over its whole window (all) and over its fluid cells (fluid),
/// each cell's weight formed as (w_x w_y) w_z.
template <class Flags>
struct FluidWeight {
  const Flags& solid;
  double all = 0.0, fluid = 0.0;
  double wxy = 0.0;
  KOKKOS_FORCEINLINE_FUNCTION void row(double wx, double wy) { wxy = wx * wy; }
  KOKKOS_FORCEINLINE_FUNCTION void cell(int i, int j, int k, double wz) {
    const double w = wxy * wz;
    all += w;
    if (!solid(i, j, k)) fluid += w;
  }
  KOKKOS_FORCEINLINE_FUNCTION void end_row() const {}
};

}  // namespace coupling
}  // namespace hdz
