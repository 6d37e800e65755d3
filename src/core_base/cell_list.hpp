// The cell-list search of hdz, written once for every neighbour search (the DEM's Verlet list,
// the deposition's insertion test, the importer's overlap check): a regular grid of cubic cells,
// points binned into it in CSR form (count -> exclusive scan -> fill, each cell sorted by index,
// so the bins are the same for any thread count) or one by one (a set that grows while it is
// searched), and the walk over the 3 x 3 x 3 block of cells around a cell. Two points closer than
// the cell edge always lie in neighbouring cells.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "src/core_base/types.hpp"

// A host-device template called with a host-only callback (the host searches pass lambdas that
// use std::vector) makes nvcc warn about calling a host function from a host-device one; that
// instantiation never runs on the device.
#if defined(__CUDACC__)
#define HDZ_NO_HOST_DEVICE_CHECK _Pragma("nv_exec_check_disable")
#else
#define HDZ_NO_HOST_DEVICE_CHECK
#endif

namespace hdz {

/// A regular grid of nx x ny x nz cubic cells of edge h from lo; cell (cx, cy, cz) is numbered
/// (cz * ny + cy) * nx + cx, so the cells of one x-row are consecutive.
struct CellGrid {
  Vec3 lo;
  double h = 0;
  double inv_h = 0;
  int nx = 0, ny = 0, nz = 0;

  /// Cells of edge h (1 if h <= 0) covering the box [lo, hi]. The edge grows by factors of 1.25
  /// until there are at most max_cells: a dilute set spread far apart would otherwise allocate
  /// without bound; coarser cells only cost more candidates, never a missed pair.
  static CellGrid covering(const double lo[3], const double hi[3], double h, double max_cells) {
    if (h <= 0) h = 1;
    auto ncells = [&](double hh) {
      double c = 1;
      for (int d = 0; d < 3; ++d) c *= std::floor((hi[d] - lo[d]) / hh) + 1;
      return c;
    };
    while (ncells(h) > max_cells) h *= 1.25;
    CellGrid g;
    g.lo = Vec3{lo[0], lo[1], lo[2]};
    g.h = h;
    g.inv_h = 1.0 / h;
    g.nx = static_cast<int>(std::floor((hi[0] - lo[0]) / h)) + 1;
    g.ny = static_cast<int>(std::floor((hi[1] - lo[1]) / h)) + 1;
    g.nz = static_cast<int>(std::floor((hi[2] - lo[2]) / h)) + 1;
    return g;
  }

  KOKKOS_INLINE_FUNCTION int n_cells() const { return nx * ny * nz; }

  /// The cell holding p; points outside the box go to the nearest boundary cell (which keeps
  /// every pair closer than h in neighbouring cells).
  KOKKOS_INLINE_FUNCTION int cell_of(double px, double py, double pz) const {
    int cx = static_cast<int>((px - lo.x) * inv_h);
    int cy = static_cast<int>((py - lo.y) * inv_h);
    int cz = static_cast<int>((pz - lo.z) * inv_h);
    cx = cx < 0 ? 0 : (cx >= nx ? nx - 1 : cx);
    cy = cy < 0 ? 0 : (cy >= ny ? ny - 1 : cy);
    cz = cz < 0 ? 0 : (cz >= nz ? nz - 1 : cz);
    return (cz * ny + cy) * nx + cx;
  }

  /// The block of cells around cell c (c included), clamped to the grid: x in [x0, x1], y in
  /// [y0, y1], z in [z0, z1]. The cells of one x-row are consecutive (row(y, z) + x), so a CSR
  /// list reads each row of the block as one range of entries.
  struct Block {
    int x0, x1, y0, y1, z0, z1;
  };
  KOKKOS_INLINE_FUNCTION Block neighbor_block(int c) const {
    const int cx = c % nx, cy = (c / nx) % ny, cz = c / (nx * ny);
    Block b;
    b.x0 = cx > 0 ? cx - 1 : 0;
    b.x1 = cx < nx - 1 ? cx + 1 : nx - 1;
    b.y0 = cy > 0 ? cy - 1 : 0;
    b.y1 = cy < ny - 1 ? cy + 1 : ny - 1;
    b.z0 = cz > 0 ? cz - 1 : 0;
    b.z1 = cz < nz - 1 ? cz + 1 : nz - 1;
    return b;
  }
  KOKKOS_INLINE_FUNCTION int row(int y, int z) const { return (z * ny + y) * nx; }
};

/// Points binned into a CellGrid in CSR form (bin_points).
template <class MS = MemSpace>
struct CellList {
  CellGrid grid;
  IntView<MS> cell_of;     ///< cell of each point
  IntView<MS> cell_start;  ///< CSR offsets into `order`, size n_cells + 1
  IntView<MS> order;       ///< points by cell, ascending index inside each cell

  int n_cells() const { return grid.n_cells(); }

  /// f(j) for every point j binned in the cells around cell c (c included): cell by cell in
  /// (z, y, x) order, by ascending index inside each cell.
  HDZ_NO_HOST_DEVICE_CHECK
  template <class F>
  KOKKOS_INLINE_FUNCTION void for_each_near(int c, F&& f) const {
    const CellGrid::Block b = grid.neighbor_block(c);
    for (int z = b.z0; z <= b.z1; ++z)
      for (int y = b.y0; y <= b.y1; ++y) {
        const int row = grid.row(y, z);
        for (int a = cell_start(row + b.x0); a < cell_start(row + b.x1 + 1); ++a) f(order(a));
      }
  }
};

/// Bin points [0, n) of x (positions, n x 3, in ExecSpaceT's memory) on `grid` into `cells`,
/// in `space`. The per-point arrays are reallocated only when they are too small. Kernels and
/// Views are labelled `label`::bin_count, ... (e.g. "hdz::dem").
template <class ExecSpaceT, class MS>
void bin_points(const ExecSpaceT& space, const Vec3View<MS>& x, int n, const CellGrid& grid,
                CellList<MS>& cells, const std::string& label) {
  using Policy = Kokkos::RangePolicy<ExecSpaceT>;
  const int nc = grid.n_cells();
  cells.grid = grid;
  if (static_cast<int>(cells.cell_of.extent(0)) < n) cells.cell_of = IntView<MS>(label + "::cell_of", n);
  if (static_cast<int>(cells.order.extent(0)) < n) cells.order = IntView<MS>(label + "::cell_order", n);
  cells.cell_start = IntView<MS>(label + "::cell_start", nc + 1);
  IntView<MS> count(label + "::cell_count", nc);

  auto cell_of = cells.cell_of;
  auto cell_start = cells.cell_start;
  auto order = cells.order;
  Kokkos::parallel_for(
      label + "::bin_count", Policy(space, 0, n), KOKKOS_LAMBDA(int i) {
        const int c = grid.cell_of(x(i, 0), x(i, 1), x(i, 2));
        cell_of(i) = c;
        Kokkos::atomic_increment(&count(c));  // integer counts: order-independent
      });
  Kokkos::parallel_scan(
      label + "::bin_scan", Policy(space, 0, nc), KOKKOS_LAMBDA(int c, int& upd, bool fin) {
        if (fin) cell_start(c) = upd;
        upd += count(c);
        if (fin && c == nc - 1) cell_start(nc) = upd;
      });
  Kokkos::deep_copy(space, count, 0);
  Kokkos::parallel_for(
      label + "::bin_fill", Policy(space, 0, n), KOKKOS_LAMBDA(int i) {
        const int c = cell_of(i);
        const int k = Kokkos::atomic_fetch_add(&count(c), 1);
        order(cell_start(c) + k) = i;
      });
  // The fill order inside a cell depends on thread timing: sort each cell by index so that the
  // bins, and whatever is summed in their order, are identical from run to run.
  Kokkos::parallel_for(
      label + "::bin_sort_cells", Policy(space, 0, nc), KOKKOS_LAMBDA(int c) {
        const int b = cell_start(c), e = cell_start(c + 1);
        for (int a = b + 1; a < e; ++a) {
          const int v = order(a);
          int q = a - 1;
          while (q >= b && order(q) > v) {
            order(q + 1) = order(q);
            --q;
          }
          order(q + 1) = v;
        }
      });
}

/// Host cell list that grows point by point (linked cells): for a set searched while it is
/// built, such as the grains placed so far by a random insertion.
class GrowingCellList {
 public:
  GrowingCellList(const CellGrid& grid, int capacity)
      : grid_(grid),
        head_(static_cast<std::size_t>(grid.n_cells()), -1),
        next_(static_cast<std::size_t>(capacity), -1) {}

  const CellGrid& grid() const { return grid_; }

  /// Add point i (< capacity) at p.
  void insert(int i, const Vec3& p) {
    const int c = grid_.cell_of(p.x, p.y, p.z);
    next_[static_cast<std::size_t>(i)] = head_[static_cast<std::size_t>(c)];
    head_[static_cast<std::size_t>(c)] = i;
  }

  /// f(j) for every point j inserted so far in the cells around the cell of p.
  template <class F>
  void for_each_near(const Vec3& p, F&& f) const {
    const CellGrid::Block b = grid_.neighbor_block(grid_.cell_of(p.x, p.y, p.z));
    for (int z = b.z0; z <= b.z1; ++z)
      for (int y = b.y0; y <= b.y1; ++y)
        for (int c = grid_.row(y, z) + b.x0; c <= grid_.row(y, z) + b.x1; ++c)
          for (int j = head_[static_cast<std::size_t>(c)]; j >= 0; j = next_[static_cast<std::size_t>(j)])
            f(j);
  }

 private:
  CellGrid grid_;
  std::vector<int> head_;  ///< last point inserted into each cell (-1: none)
  std::vector<int> next_;  ///< the point inserted into the same cell before each (-1: none)
};

}  // namespace hdz
