// The quantities the grain <-> grid transfers carry, as the small functors that
// walk_kernel_window (kernels/coupling/kernel_window.hpp) drives over one grain's window: deposits
// (grain to grid, through the ScatterView access the functor holds) of volume and of a scalar;
// reads (grid to grain) of a scalar and of a vector; and the fluid part of a grain's kernel
// weight. Each keeps the association of its products that its transfer had when it wrote its own
// loop, so the sums are unchanged to the bit.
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

/// Deposit of the vector q: ((w_x w_y) w_z) q_e into the three components of cell (i, j, k).
template <class Acc>
struct VectorP2G {
  Acc acc;
  double qx, qy, qz;
  double wxy = 0.0;
  KOKKOS_FORCEINLINE_FUNCTION void row(double wx, double wy) { wxy = wx * wy; }
  KOKKOS_FORCEINLINE_FUNCTION void cell(int i, int j, int k, double wz) const {
    const double w = wxy * wz;
    acc(i, j, k, 0) += w * qx;
    acc(i, j, k, 1) += w * qy;
    acc(i, j, k, 2) += w * qz;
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

/// The read of up to two cell vectors and three cell scalars in one walk (the drag's inputs):
/// the vectors as VectorG2P, the scalars as ScalarG2P, so that each result is bit-identical to
/// its own read. A field whose View is empty (data() == nullptr, has_* false) is skipped.
template <class VecField, class ScaField>
struct ManyG2P {
  const VecField &v0, &v1;
  const ScaField &f0, &f1, &f2;
  bool has_v0, has_v1, has_f0, has_f1, has_f2;
  double a0[3] = {0.0, 0.0, 0.0}, a1[3] = {0.0, 0.0, 0.0};
  double s0 = 0.0, s1 = 0.0, s2 = 0.0;
  double wxy = 0.0, z0 = 0.0, z1 = 0.0, z2 = 0.0;
  KOKKOS_FORCEINLINE_FUNCTION void row(double wx, double wy) {
    wxy = wx * wy;
    z0 = z1 = z2 = 0.0;
  }
  KOKKOS_FORCEINLINE_FUNCTION void cell(int i, int j, int k, double wz) {
    const double w = wxy * wz;
    if (has_v0)
      for (int e = 0; e < 3; ++e) a0[e] += w * v0(i, j, k, e);
    if (has_v1)
      for (int e = 0; e < 3; ++e) a1[e] += w * v1(i, j, k, e);
    if (has_f0) z0 += wz * f0(i, j, k);
    if (has_f1) z1 += wz * f1(i, j, k);
    if (has_f2) z2 += wz * f2(i, j, k);
  }
  KOKKOS_FORCEINLINE_FUNCTION void end_row() {
    s0 += wxy * z0;
    s1 += wxy * z1;
    s2 += wxy * z2;
  }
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
