// Cell binning (through the shared cell list), Verlet half list (CSR) and history carry of the
// DEM neighbour search.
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
  // Cells of edge 2 r_max + skin, at most ~4 per grain (a dilute gas flying apart would otherwise
  // allocate without bound).
  bin_points(ExecSpace(), x, n, CellGrid::covering(lo, hi, 2 * rmax + skin, 4.0 * n + 64), bins, "hdz::dem");
  Kokkos::Profiling::popRegion();
}

void build_half_list(const Vec3View<>& x, const ScalarView<>& r, int n, double skin, const CellBins& bins,
                     NeighborList& list, bool with_roll, int n_rows) {
  Kokkos::Profiling::pushRegion("hdz::dem::build_half_list");
  if (n_rows < 0 || n_rows > n) n_rows = n;
  list.n = n_rows;
  list.offsets = IntView<>("hdz::dem::nlist_offsets", n_rows + 1);
  auto offsets = list.offsets;
  const CellBins cells = bins;

  // One traversal for both passes: `fill` false counts, true writes.
  auto visit = KOKKOS_LAMBDA(int i, bool fill, int slot, const IntView<>& nb) {
    const Vec3 xi = load3(x, i);
    const double ri = r(i);
    int cnt = 0;
    cells.for_each_near(cells.cell_of(i), [&](int j) {
      if (j <= i) return;
      const Vec3 d = xi - load3(x, j);
      const double cut = ri + r(j) + skin;
      if (dot(d, d) < cut * cut) {
        if (fill) nb(slot + cnt) = j;
        ++cnt;
      }
    });
    return cnt;
  };
  IntView<> none;
  Kokkos::parallel_for(
      "hdz::dem::nlist_count", Kokkos::RangePolicy<ExecSpace>(0, n_rows),
      KOKKOS_LAMBDA(int i) { offsets(i) = visit(i, false, 0, none); });
  Kokkos::parallel_scan(
      "hdz::dem::nlist_scan", Kokkos::RangePolicy<ExecSpace>(0, n_rows + 1),
      KOKKOS_LAMBDA(int i, int& upd, bool fin) {
        const int c = i < n_rows ? offsets(i) : 0;
        if (fin) offsets(i) = upd;
        upd += c;
      });
  int total = 0;
  Kokkos::deep_copy(total, Kokkos::subview(offsets, n_rows));
  list.n_slots = total;
  list.neighbors = IntView<>("hdz::dem::nlist_neighbors", total);
  list.shear = Vec3View<>("hdz::dem::nlist_shear", total);
  list.roll = Vec3View<>("hdz::dem::nlist_roll", with_roll ? total : 0);
  list.overlap = ScalarView<>("hdz::dem::nlist_overlap", total);
  auto nb = list.neighbors;
  Kokkos::parallel_for(
      "hdz::dem::nlist_fill", Kokkos::RangePolicy<ExecSpace>(0, n_rows),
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
        if (oi < 0) return;
        for (int s = offsets(i); s < offsets(i + 1); ++s) {
          const int oj = old_index(nb(s));
          if (oj < 0) continue;
          int found = -1;
          double sign = 1.0;
          // Ghosts of the old list (index >= old_n) had no rows.
          if (oi < old_n)
            for (int q = o_off(oi); q < o_off(oi + 1); ++q)
              if (o_nb(q) == oj) found = q;
          if (found < 0 && oj < old_n) {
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
