// Coarse-graining windows on the xz-plane (averaged over the channel width): the cell grid of
// the moving average and the map from a grain position to the windows that contain it.
#pragma once

#include <Kokkos_Core.hpp>

namespace hdz::analysis {

/// A uniform grid of cells of size `s` (the stride); a window is a block of k x k cells, so the
/// window size is k s and window centres step by s (a moving average). Window (i, j) covers
/// cells [i, i+k) x [j, j+k): x in [x0 + i s, x0 + (i+k) s), z likewise. Plain data so that a
/// kernel can capture it by value.
struct WindowGrid {
  double x0 = 0, z0 = 0;  ///< lower-left corner of cell (0, 0) [m]
  double s = 0;           ///< stride = cell size [m]
  int k = 1;              ///< cells per window side
  int ncx = 0, ncz = 0;   ///< cells along x and z

  KOKKOS_INLINE_FUNCTION int nwx() const { return ncx - k + 1 > 0 ? ncx - k + 1 : 0; }
  KOKKOS_INLINE_FUNCTION int nwz() const { return ncz - k + 1 > 0 ? ncz - k + 1 : 0; }
  KOKKOS_INLINE_FUNCTION int n_windows() const { return nwx() * nwz(); }
  KOKKOS_INLINE_FUNCTION double window_size() const { return k * s; }
  /// Window centres: x0 + (i + k/2) s.
  KOKKOS_INLINE_FUNCTION double center_x(int i) const { return x0 + (i + 0.5 * k) * s; }
  KOKKOS_INLINE_FUNCTION double center_z(int j) const { return z0 + (j + 0.5 * k) * s; }
  /// Row-major window index, x fastest: w = j * nwx + i.
  KOKKOS_INLINE_FUNCTION int index(int i, int j) const { return j * nwx() + i; }

  /// The windows containing point (x, z): i in [i_lo, i_hi], j in [j_lo, j_hi]. False if the
  /// point lies outside every window (then the ranges are meaningless).
  KOKKOS_INLINE_FUNCTION bool windows_of(double x, double z, int& i_lo, int& i_hi, int& j_lo,
                                         int& j_hi) const {
    const double fx = (x - x0) / s, fz = (z - z0) / s;
    if (!(fx >= 0.0) || !(fz >= 0.0) || fx >= ncx || fz >= ncz) return false;  // NaN-safe
    const int ci = static_cast<int>(fx), cj = static_cast<int>(fz);
    i_lo = ci - k + 1 > 0 ? ci - k + 1 : 0;
    i_hi = ci < nwx() - 1 ? ci : nwx() - 1;
    j_lo = cj - k + 1 > 0 ? cj - k + 1 : 0;
    j_hi = cj < nwz() - 1 ? cj : nwz() - 1;
    return i_lo <= i_hi && j_lo <= j_hi;
  }
};

}  // namespace hdz::analysis
