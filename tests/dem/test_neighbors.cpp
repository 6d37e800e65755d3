// The Verlet half list against a brute-force pair search, for the size ratio 6 (2 to 12 mm).
#include <gtest/gtest.h>

#include <random>
#include <set>

#include "src/dem/neighbor_list.hpp"

namespace hdz {
namespace dem {
namespace {

TEST(NeighborList, HalfListEqualsBruteForceSizeRatio6) {
  const int n = 1500;
  const double skin = 0.002;
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u(0, 1);
  Vec3View<> x("x", n);
  ScalarView<> r("r", n);
  auto hx = Kokkos::create_mirror_view(x);
  auto hr = Kokkos::create_mirror_view(r);
  for (int i = 0; i < n; ++i) {
    hr(i) = u(rng) < 0.8 ? 0.002 : 0.012;
    for (int d = 0; d < 3; ++d) hx(i, d) = (d == 1 ? 0.1 : 0.3) * u(rng);
  }
  Kokkos::deep_copy(x, hx);
  Kokkos::deep_copy(r, hr);
  CellBins bins;
  bin_grains(x, r, n, skin, bins);
  NeighborList list;
  build_half_list(x, r, n, skin, bins, list, false);
  auto off = Kokkos::create_mirror_view_and_copy(HostSpace(), list.offsets);
  auto nb = Kokkos::create_mirror_view_and_copy(HostSpace(), list.neighbors);
  std::set<std::pair<int, int>> got, want;
  for (int i = 0; i < n; ++i)
    for (int q = off(i); q < off(i + 1); ++q) {
      EXPECT_GT(nb(q), i);  // half list
      got.insert({i, nb(q)});
    }
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {
      double d2 = 0;
      for (int d = 0; d < 3; ++d) d2 += (hx(i, d) - hx(j, d)) * (hx(i, d) - hx(j, d));
      const double c = hr(i) + hr(j) + skin;
      if (d2 < c * c) want.insert({i, j});
    }
  EXPECT_GT(want.size(), 500u);  // the test does exercise pairs of all size classes
  EXPECT_EQ(got, want);
  EXPECT_EQ(static_cast<int>(got.size()), list.n_slots);
}

}  // namespace
}  // namespace dem
}  // namespace hdz
