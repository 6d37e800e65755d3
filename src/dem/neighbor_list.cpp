// Cell binning, Verlet half list (CSR) and history carry of the DEM neighbour search.
#include "src/dem/neighbor_list.hpp"

#include <cmath>

namespace hdz {
namespace dem {

void bin_grains(const Vec3View<>& x, const ScalarView<>& r, int n, double skin, CellBins& bins) {
  Kokkos::Profiling::pushRegion("hdz::dem::bin_grains");
  double lo[3], hi[3], rmax = 0;
  for (int d = 0; d < 3; ++d) {
    double mn = 0, mx = 0;
    Kokkos::parallel_reduce(
        "hdz::dem::bin_bounds_min", Kokkos::RangePolicy<ExecSpace>(0, n),
        KOKKOS_LAMBDA(int i, double& m) { m = math::fmin(m, x(i, d)); }, Kokkos::Min<double>(mn));
    Kokkos::parallel_reduce(
        "hdz::dem::bin_bounds_max", Kokkos::RangePolicy<ExecSpace>(0, n),
        KOKKOS_LAMBDA(int i, double& m) { m = math::fmax(m, x(i, d)); }, Kokkos::Max<double>(mx));
    lo[d] = mn;
    hi[d] = mx;
  }
  Kokkos::parallel_reduce(
      "hdz::dem::bin_rmax", Kokkos::RangePolicy<ExecSpace>(0, n),
      KOKKOS_LAMBDA(int i, double& m) { m = math::fmax(m, r(i)); }, Kokkos::Max<double>(rmax));
  if (n == 0) {
    for (int d = 0; d < 3; ++d) lo[d] = hi[d] = 0;
  }
  double h = 2 * rmax + skin;
  if (h <= 0) h = 1;
  // Cap the grid at ~4 cells per grain (a dilute gas flying apart would otherwise allocate
  // without bound); coarser cells only cost more candidates, never correctness.
  auto ncells = [&](double hh) {
    double c = 1;
    for (int d = 0; d < 3; ++d) c *= std::floor((hi[d] - lo[d]) / hh) + 1;
    return c;
  };
  while (ncells(h) > 4.0 * n + 64) h *= 1.25;
  bins.lo = Vec3{lo[0], lo[1], lo[2]};
  bins.h = h;
  bins.nx = static_cast<int>(std::floor((hi[0] - lo[0]) / h)) + 1;
  bins.ny = static_cast<int>(std::floor((hi[1] - lo[1]) / h)) + 1;
  bins.nz = static_cast<int>(std::floor((hi[2] - lo[2]) / h)) + 1;
  const int nc = bins.n_cells();
  if (static_cast<int>(bins.cell_of.extent(0)) < n) bins.cell_of = IntView<>("hdz::dem::cell_of", n);
  if (static_cast<int>(bins.order.extent(0)) < n) bins.order = IntView<>("hdz::dem::cell_order", n);
  bins.cell_start = IntView<>("hdz::dem::cell_start", nc + 1);
  IntView<> count("hdz::dem::cell_count", nc);

  auto cell_of = bins.cell_of;
  auto cell_start = bins.cell_start;
  auto order = bins.order;
  const double x0 = lo[0], y0 = lo[1], z0 = lo[2], inv_h = 1.0 / h;
  const int nx = bins.nx, ny = bins.ny, nz = bins.nz;
  Kokkos::parallel_for(
      "hdz::dem::bin_count", Kokkos::RangePolicy<ExecSpace>(0, n), KOKKOS_LAMBDA(int i) {
        int cx = static_cast<int>((x(i, 0) - x0) * inv_h);
        int cy = static_cast<int>((x(i, 1) - y0) * inv_h);
        int cz = static_cast<int>((x(i, 2) - z0) * inv_h);
        cx = cx < 0 ? 0 : (cx >= nx ? nx - 1 : cx);
        cy = cy < 0 ? 0 : (cy >= ny ? ny - 1 : cy);
        cz = cz < 0 ? 0 : (cz >= nz ? nz - 1 : cz);
        const int c = (cz * ny + cy) * nx + cx;
        cell_of(i) = c;
        Kokkos::atomic_increment(&count(c));  // integer counts: order-independent
      });
  Kokkos::parallel_scan(
      "hdz::dem::bin_scan", Kokkos::RangePolicy<ExecSpace>(0, nc), KOKKOS_LAMBDA(int c, int& upd, bool fin) {
        if (fin) cell_start(c) = upd;
        upd += count(c);
        if (fin && c == nc - 1) cell_start(nc) = upd;
      });
  Kokkos::deep_copy(count, 0);
  Kokkos::parallel_for(
      "hdz::dem::bin_fill", Kokkos::RangePolicy<ExecSpace>(0, n), KOKKOS_LAMBDA(int i) {
        const int c = cell_of(i);
        const int k = Kokkos::atomic_fetch_add(&count(c), 1);
        order(cell_start(c) + k) = i;
      });
  // The fill order inside a cell depends on thread timing: sort each cell by index so that the
  // list, and hence every force sum, is identical from run to run.
  Kokkos::parallel_for(
      "hdz::dem::bin_sort_cells", Kokkos::RangePolicy<ExecSpace>(0, nc), KOKKOS_LAMBDA(int c) {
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
  Kokkos::Profiling::popRegion();
}

void build_half_list(const Vec3View<>& x, const ScalarView<>& r, int n, double skin, const CellBins& bins,
                     NeighborList& list, bool with_roll) {
  Kokkos::Profiling::pushRegion("hdz::dem::build_half_list");
  list.n = n;
  list.offsets = IntView<>("hdz::dem::nlist_offsets", n + 1);
  auto offsets = list.offsets;
  auto cell_of = bins.cell_of;
  auto cell_start = bins.cell_start;
  auto order = bins.order;
  const int nx = bins.nx, ny = bins.ny, nz = bins.nz;

  // One traversal for both passes: `fill` false counts, true writes.
  auto visit = KOKKOS_LAMBDA(int i, bool fill, int slot, const IntView<>& nb) {
    const Vec3 xi = load3(x, i);
    const double ri = r(i);
    const int c = cell_of(i);
    const int cx = c % nx, cy = (c / nx) % ny, cz = c / (nx * ny);
    int cnt = 0;
    for (int dz = -1; dz <= 1; ++dz) {
      const int z = cz + dz;
      if (z < 0 || z >= nz) continue;
      for (int dy = -1; dy <= 1; ++dy) {
        const int y = cy + dy;
        if (y < 0 || y >= ny) continue;
        for (int dx = -1; dx <= 1; ++dx) {
          const int xx = cx + dx;
          if (xx < 0 || xx >= nx) continue;
          const int cc = (z * ny + y) * nx + xx;
          for (int a = cell_start(cc); a < cell_start(cc + 1); ++a) {
            const int j = order(a);
            if (j <= i) continue;
            const Vec3 d = xi - load3(x, j);
            const double cut = ri + r(j) + skin;
            if (dot(d, d) < cut * cut) {
              if (fill) nb(slot + cnt) = j;
              ++cnt;
            }
          }
        }
      }
    }
    return cnt;
  };
  IntView<> none;
  Kokkos::parallel_for(
      "hdz::dem::nlist_count", Kokkos::RangePolicy<ExecSpace>(0, n),
      KOKKOS_LAMBDA(int i) { offsets(i) = visit(i, false, 0, none); });
  Kokkos::parallel_scan(
      "hdz::dem::nlist_scan", Kokkos::RangePolicy<ExecSpace>(0, n + 1),
      KOKKOS_LAMBDA(int i, int& upd, bool fin) {
        const int c = i < n ? offsets(i) : 0;
        if (fin) offsets(i) = upd;
        upd += c;
      });
  int total = 0;
  Kokkos::deep_copy(total, Kokkos::subview(offsets, n));
  list.n_slots = total;
  list.neighbors = IntView<>("hdz::dem::nlist_neighbors", total);
  list.shear = Vec3View<>("hdz::dem::nlist_shear", total);
  list.roll = Vec3View<>("hdz::dem::nlist_roll", with_roll ? total : 0);
  list.overlap = ScalarView<>("hdz::dem::nlist_overlap", total);
  auto nb = list.neighbors;
  Kokkos::parallel_for(
      "hdz::dem::nlist_fill", Kokkos::RangePolicy<ExecSpace>(0, n),
      KOKKOS_LAMBDA(int i) { visit(i, true, offsets(i), nb); });
  Kokkos::Profiling::popRegion();
}

void carry_history(const NeighborList& old, const IntView<>& old_index, NeighborList& list, bool with_roll) {
  Kokkos::Profiling::pushRegion("hdz::dem::carry_history");
  auto offsets = list.offsets;
  auto nb = list.neighbors;
  auto shear = list.shear;
  auto roll = list.roll;
  auto overlap = list.overlap;
  auto o_off = old.offsets;
  auto o_nb = old.neighbors;
  auto o_shear = old.shear;
  auto o_roll = old.roll;
  auto o_overlap = old.overlap;
  const int n = list.n;
  const int old_n = old.n;
  if (old_n == 0 || old.n_slots == 0) {
    Kokkos::Profiling::popRegion();
    return;
  }
  Kokkos::parallel_for(
      "hdz::dem::carry_history", Kokkos::RangePolicy<ExecSpace>(0, n), KOKKOS_LAMBDA(int i) {
        const int oi = old_index(i);
        for (int s = offsets(i); s < offsets(i + 1); ++s) {
          const int oj = old_index(nb(s));
          int found = -1;
          double sign = 1.0;
          for (int q = o_off(oi); q < o_off(oi + 1); ++q)
            if (o_nb(q) == oj) found = q;
          if (found < 0) {
            for (int q = o_off(oj); q < o_off(oj + 1); ++q)
              if (o_nb(q) == oi) found = q;
            sign = -1.0;
          }
          if (found < 0) continue;
          for (int d = 0; d < 3; ++d) shear(s, d) = sign * o_shear(found, d);
          if (with_roll)
            for (int d = 0; d < 3; ++d) roll(s, d) = sign * o_roll(found, d);
          overlap(s) = o_overlap(found);
        }
      });
  Kokkos::Profiling::popRegion();
}

}  // namespace dem
}  // namespace hdz
