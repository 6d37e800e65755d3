// The smoothing kernel that spreads a grain's volume (and force) over the cell centres of the
// fluid's uniform grid (kernels/cfd/mac_grid.hpp, origin at 0) and reads cell fields back at the
// grain: a tensor product of 1-D truncated Gaussians of bandwidth b, independent of the cell size
// (SPEC §4; unresolved coupling with grains as large as cells).
//
// Per axis, the raw weight of the cell whose centre is at distance d from the grain is, with
// u = d^2/b^2 and U = R^2/b^2,
//   phi(d) = exp(-u) - exp(-U) (1 + U - u)  for |d| <= R,  R = max(support b, h)
// (the Gaussian of Sun & Xiao 2015, variance b^2/2, minus its tangent in u at R, so that it
// vanishes with its slope at R: a cell entering the window brings no jump). The weights are
// then corrected linearly, w = phi (a + c d), so that sum w = 1 and sum w d = 0 on the unbounded
// lattice: a grain's deposit has its centroid at the grain and a linear field is interpolated
// exactly away from walls. Below b = 0.6 h that correction would need negative weights, and the
// cloud-in-cell weights (the same two moment conditions on two cells) are used. A cell beyond a wall is
// folded back onto its mirror cell (reflection at the cell faces 0 and n h, the image-grain rule, zero normal
// gradient), so each axis' weights still sum to 1 and no volume leaves the domain; a periodic axis
// wraps. The 3-D weight is the product of the three axes', so the whole deposit sums to 1.
#pragma once

#include <Kokkos_Core.hpp>

#include "kernels/cfd/mac_grid.hpp"
#include "src/core_base/types.hpp"

namespace hdz {
namespace coupling {

/// Most cells one axis' window may hold (R <= (max_kernel_cells / 2 - 1) h is enforced).
constexpr int max_kernel_cells = 32;

/// Smallest bandwidth, in cells, of the Gaussian branch: from b = 0.55 h up the corrected weights
/// are all >= 0 (support 3); below, the linear correction needs negative weights at some positions
/// and the cloud-in-cell weights are used instead.
constexpr double min_bandwidth_cells = 0.6;

/// One axis' normalised weights: w[k] belongs to the (unfolded) cell index i0 + k.
struct AxisWeights {
  int i0 = 0;
  int count = 0;
  double w[max_kernel_cells];
};

namespace detail {
/// floor(x) as an int, for |x| well inside the int range (cell indices).
KOKKOS_INLINE_FUNCTION int floor_int(double x) {
  const int i = static_cast<int>(x);
  return x < i ? i - 1 : i;
}
KOKKOS_INLINE_FUNCTION int ceil_int(double x) {
  const int i = static_cast<int>(x);
  return x > i ? i + 1 : i;
}
}  // namespace detail

/// Reflect (walls at the faces 0 and n) or wrap (periodic) a cell index into [0, n).
KOKKOS_INLINE_FUNCTION int fold_cell_index(int i, int n, bool periodic) {
  if (periodic) return cfd::wrap_index(i, n);
  const int j = cfd::wrap_index(i, 2 * n);  // the reflections about 0 and n have period 2n
  return j < n ? j : 2 * n - 1 - j;
}

/// Weights along one axis of n cells of size h for a grain at coordinate x; b the bandwidth,
/// support the truncation radius in units of b.
KOKKOS_INLINE_FUNCTION void axis_weights(double x, double h, int n, bool periodic, double b, double support,
                                         AxisWeights& aw) {
  if (periodic && n == 1) {  // a flat axis: everything lands in its one cell
    aw.i0 = 0;
    aw.count = 1;
    aw.w[0] = 1.0;
    return;
  }
  const double s = x / h - 0.5;  // position in cell-centre units
  if (b < min_bandwidth_cells * h) {
    // Narrower than the grid resolves with positive moment-exact weights: the linear
    // (cloud-in-cell) weights of the two cells around x.
    const int il = detail::floor_int(s);
    const double t = s - il;
    aw.i0 = il;
    aw.count = 2;
    aw.w[0] = 1.0 - t;
    aw.w[1] = t;
    return;
  }
  const double rmax = (0.5 * max_kernel_cells - 1.0) * h;
  double R = support * b > h ? support * b : h;  // R >= h: at least the two cells around x
  R = R < rmax ? R : rmax;
  const int i0 = detail::ceil_int(s - R / h);
  const int i1 = detail::floor_int(s + R / h);
  aw.i0 = i0;
  aw.count = i1 - i0 + 1;
  const double inv_b2 = 1.0 / (b * b);
  const double U = R * R * inv_b2, tail = math::exp(-U);
  double s0 = 0.0, s1 = 0.0;
  for (int k = 0; k < aw.count; ++k) {
    const double d = (i0 + k + 0.5) * h - x;
    const double u = d * d * inv_b2;
    const double phi = math::exp(-u) - tail * (1.0 + U - u);  // >= 0: e^-u is convex in u
    aw.w[k] = phi > 0.0 ? phi : 0.0;
    s0 += aw.w[k];
    s1 += aw.w[k] * d;
  }
  // Linear correction in centred form (no cancellation): with mu = s1/s0 and
  // m2 = sum phi (d - mu)^2, w = phi (1/s0 - mu (d - mu) / m2) has sum w = 1 and sum w d = 0.
  const double mu = s1 / s0;
  double m2 = 0.0;
  for (int k = 0; k < aw.count; ++k) {
    const double e = (i0 + k + 0.5) * h - x - mu;
    m2 += aw.w[k] * e * e;
  }
  double sum = 0.0;
  for (int k = 0; k < aw.count; ++k) {
    const double e = (i0 + k + 0.5) * h - x - mu;
    aw.w[k] *= 1.0 / s0 - mu * e / m2;
    sum += aw.w[k];
  }
  const double inv = 1.0 / sum;  // 1 to round-off already; makes sum w = 1 to the last bit
  for (int k = 0; k < aw.count; ++k) aw.w[k] *= inv;
}

/// Normalised kernel weights of a grain at position p on grid g (the three axes).
struct KernelWeights {
  AxisWeights ax[3];
};

KOKKOS_INLINE_FUNCTION void kernel_weights(const cfd::MacGrid& g, Vec3 p, double b, double support,
                                           KernelWeights& kw) {
  const double x[3] = {p.x, p.y, p.z};
  for (int e = 0; e < 3; ++e) axis_weights(x[e], g.h[e], g.n[e], g.periodic[e], b, support, kw.ax[e]);
}

}  // namespace coupling
}  // namespace hdz
