// The cell-list search (src/core_base/cell_list.hpp) against a brute-force pair search: every
// point closer than the cell edge is a candidate, once, for the CSR bins and the growing list,
// with points outside the grid's box and a grid coarsened by its cell cap; the CSR bins are the
// same on the device as on the host.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <vector>

#include "src/core_base/cell_list.hpp"

namespace hdz {
namespace {

constexpr int kN = 1200;

/// Points in [0, 0.3] x [0, 0.1] x [0, 0.2] with a dense cluster, and a few outside the box the
/// grid is made for (they go to its boundary cells).
Vec3View<HostSpace> make_points() {
  Vec3View<HostSpace> x("x", kN);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  const double L[3] = {0.3, 0.1, 0.2};
  for (int i = 0; i < kN; ++i)
    for (int d = 0; d < 3; ++d) {
      double c = i < kN / 4 ? 0.02 * u(rng) : L[d] * u(rng);  // a quarter in a 2 cm cluster
      if (i % 97 == 0) c = d == 2 ? L[d] + 0.05 * u(rng) : -0.03 * u(rng);
      x(i, d) = c;
    }
  return x;
}

double dist2(const Vec3View<HostSpace>& x, int i, int j) {
  double s = 0;
  for (int d = 0; d < 3; ++d) s += (x(i, d) - x(j, d)) * (x(i, d) - x(j, d));
  return s;
}

/// Every j with |x_i - x_j| < h is among i's candidates, and no candidate comes twice.
template <class Near>
void expect_covers(const Vec3View<HostSpace>& x, int n, double h, Near&& near) {
  int pairs = 0;
  for (int i = 0; i < n; ++i) {
    std::vector<int> cand;
    near(i, cand);
    std::vector<int> sorted = cand;
    std::sort(sorted.begin(), sorted.end());
    EXPECT_TRUE(std::adjacent_find(sorted.begin(), sorted.end()) == sorted.end()) << "point " << i;
    for (int j = 0; j < n; ++j)
      if (j != i && dist2(x, i, j) < h * h) {
        ++pairs;
        EXPECT_TRUE(std::binary_search(sorted.begin(), sorted.end(), j)) << "pair " << i << " " << j;
      }
  }
  EXPECT_GT(pairs, 2 * n);  // the test does exercise close pairs
}

TEST(CellList, BinsCoverEveryCloseNeighbour) {
  const auto x = make_points();
  const double lo[3] = {0, 0, 0}, hi[3] = {0.3, 0.1, 0.2}, h = 0.012;
  const CellGrid grid = CellGrid::covering(lo, hi, h, 1e9);
  EXPECT_EQ(grid.h, h);
  CellList<HostSpace> cells;
  bin_points(HostExec(), x, kN, grid, cells, "test");
  // CSR: every point once, ascending inside each cell, in the cell it maps to.
  ASSERT_EQ(cells.cell_start(grid.n_cells()), kN);
  for (int c = 0; c < grid.n_cells(); ++c)
    for (int a = cells.cell_start(c); a < cells.cell_start(c + 1); ++a) {
      EXPECT_EQ(cells.cell_of(cells.order(a)), c);
      if (a > cells.cell_start(c)) EXPECT_LT(cells.order(a - 1), cells.order(a));
    }
  for (int i = 0; i < kN; ++i) EXPECT_EQ(cells.cell_of(i), grid.cell_of(x(i, 0), x(i, 1), x(i, 2)));
  expect_covers(x, kN, h, [&](int i, std::vector<int>& cand) {
    cells.for_each_near(cells.cell_of(i), [&](int j) {
      if (j != i) cand.push_back(j);
    });
  });
}

TEST(CellList, CappedGridStillCovers) {
  const auto x = make_points();
  const double lo[3] = {0, 0, 0}, hi[3] = {0.3, 0.1, 0.2}, h = 0.012;
  const CellGrid grid = CellGrid::covering(lo, hi, h, 200);
  EXPECT_LE(grid.n_cells(), 200);
  EXPECT_GT(grid.h, h);
  CellList<HostSpace> cells;
  bin_points(HostExec(), x, kN, grid, cells, "test");
  expect_covers(x, kN, h, [&](int i, std::vector<int>& cand) {
    cells.for_each_near(cells.cell_of(i), [&](int j) {
      if (j != i) cand.push_back(j);
    });
  });
}

TEST(CellList, GrowingListCoversThePointsInsertedSoFar) {
  const auto x = make_points();
  const double lo[3] = {0, 0, 0}, hi[3] = {0.3, 0.1, 0.2}, h = 0.012;
  GrowingCellList cells(CellGrid::covering(lo, hi, h, 1e9), kN);
  auto at = [&](int i) { return Vec3{x(i, 0), x(i, 1), x(i, 2)}; };
  for (int i = 0; i < kN; ++i) cells.insert(i, at(i));
  expect_covers(x, kN, h, [&](int i, std::vector<int>& cand) {
    cells.for_each_near(at(i), [&](int j) {
      if (j != i) cand.push_back(j);
    });
  });
  // Half inserted: only those are found.
  GrowingCellList half(CellGrid::covering(lo, hi, h, 1e9), kN);
  for (int i = 0; i < kN; i += 2) half.insert(i, at(i));
  for (int i = 0; i < kN; ++i) half.for_each_near(at(i), [&](int j) { EXPECT_EQ(j % 2, 0); });
}

TEST(CellList, DeviceBinsEqualHostBins) {
  const auto hx = make_points();
  const double lo[3] = {0, 0, 0}, hi[3] = {0.3, 0.1, 0.2};
  const CellGrid grid = CellGrid::covering(lo, hi, 0.012, 1e9);
  CellList<HostSpace> host;
  bin_points(HostExec(), hx, kN, grid, host, "test::host");
  Vec3View<> x("x", kN);
  Kokkos::deep_copy(x, hx);
  CellList<> dev;
  bin_points(ExecSpace(), x, kN, grid, dev, "test::device");
  auto cell_of = Kokkos::create_mirror_view_and_copy(HostSpace(), dev.cell_of);
  auto start = Kokkos::create_mirror_view_and_copy(HostSpace(), dev.cell_start);
  auto order = Kokkos::create_mirror_view_and_copy(HostSpace(), dev.order);
  for (int i = 0; i < kN; ++i) {
    EXPECT_EQ(cell_of(i), host.cell_of(i));
    EXPECT_EQ(order(i), host.order(i));
  }
  for (int c = 0; c <= grid.n_cells(); ++c) EXPECT_EQ(start(c), host.cell_start(c));
}

}  // namespace
}  // namespace hdz
