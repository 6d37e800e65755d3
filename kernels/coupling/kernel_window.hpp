// The one walk over a grain's smoothing-kernel window, shared by every grain <-> grid transfer
// (in the spirit of Cabana's Cabana_Grid_Interpolation: one loop, the quantity as a small
// functor). The window is a grain's row of the kernel table (src/coupling/void_fraction.hpp): per
// axis its cells, already folded onto the grid and merged, with their weights.
//
// The walk visits the cells in the order (x, y, z), x outermost, and hands the functor the
// weights one axis at a time, so that each quantity keeps its own association of the products
// (the transfers' sums are bit-identical to the loops they replace):
//   q.row(wx, wy)          once per (x, y) pair of the window, before its z cells;
//   q.cell(i, j, k, wz)    for each z cell not skipped;
//   q.end_row()            after them.
// The walk and every functor method are force-inlined and the functor is a template parameter
// (no lambda, no runtime dispatch), so the compiler sees one loop nest, as if written by hand: an
// earlier walker taking the row and cell steps as lambdas was measured 1.45 times slower. Every
// transfer goes through this walk. For the two with the largest functor state (the
// three-component deposit, the five-field read) GCC 12 keeps more of the loop state on the
// stack than it did for their former hand-written loops, which ran 1.12-1.14 times faster in
// perf/bench_coupling (one thread, side by side); both run once per exchange, a fraction of a
// percent of a wet run's time (docs/architecture.md). Measure there before reshaping the walk.
#pragma once

#include <Kokkos_Core.hpp>

#include "kernels/cfd/mac_grid.hpp"

namespace hdz {
namespace coupling {

/// The device-side reading of a kernel table: cell(p, o[e] + a) and w(p, o[e] + a) for
/// a < count(p, e) are the a-th cell of axis e in grain p's window and its weight.
struct KernelWindows {
  Kokkos::View<int**, MemSpace> cell;
  Kokkos::View<double**, MemSpace> w;
  Kokkos::View<int* [3], MemSpace> count;
  int o0 = 0, o1 = 0, o2 = 0;
};

/// No cell skipped (the walk over the whole window).
struct AllCells {
  KOKKOS_FORCEINLINE_FUNCTION bool operator()(int, int, int) const { return false; }
};

/// The solid cells skipped when the mask is on (CellMask in src/coupling/void_fraction.hpp).
struct FluidCells {
  bool on = false;
  cfd::Flag3<> solid;
  KOKKOS_FORCEINLINE_FUNCTION bool operator()(int i, int j, int k) const { return on && solid(i, j, k); }
};

/// Walk grain p's window with functor q (see the file's header for its three methods), skipping
/// the cells for which skip(i, j, k) is true.
template <class Skip, class Quantity>
KOKKOS_FORCEINLINE_FUNCTION void walk_kernel_window(const KernelWindows& t, int p, const Skip& skip,
                                                    Quantity& q) {
  const int nx = t.count(p, 0), ny = t.count(p, 1), nz = t.count(p, 2);
  for (int a = 0; a < nx; ++a) {
    const int i = t.cell(p, t.o0 + a);
    const double wx = t.w(p, t.o0 + a);
    for (int c = 0; c < ny; ++c) {
      const int j = t.cell(p, t.o1 + c);
      q.row(wx, t.w(p, t.o1 + c));
      for (int d = 0; d < nz; ++d) {
        const int k = t.cell(p, t.o2 + d);
        if (skip(i, j, k)) continue;
        q.cell(i, j, k, t.w(p, t.o2 + d));
      }
      q.end_row();
    }
  }
}

}  // namespace coupling
}  // namespace hdz
