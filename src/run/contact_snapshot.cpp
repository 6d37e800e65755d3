// Contact gathering, see contact_snapshot.hpp.
#include "src/run/contact_snapshot.hpp"

namespace hdz {

void gather_contacts(const dem::ContactList& list, const Grains& grains, analysis::ContactSnapshot& snap) {
  Kokkos::Profiling::pushRegion("hdz::run::gather_contacts");
  const int n = list.n_grains;
  auto offsets = list.offsets;
  auto neighbors = list.neighbors;
  auto overlap = list.overlap;
  IntView<> start("hdz::run::contact_start", n + 1);
  Kokkos::parallel_scan(
      "hdz::run::contact_count", Kokkos::RangePolicy<ExecSpace>(0, n),
      KOKKOS_LAMBDA(const int i, int& sum, const bool final) {
        if (final) start(i) = sum;
        int c = 0;
        for (int s = offsets(i); s < offsets(i + 1); ++s)
          if (overlap(s) > 0) ++c;
        sum += c;
        if (final && i == n - 1) start(n) = sum;
      });
  int total = 0;
  if (n > 0) Kokkos::deep_copy(total, Kokkos::subview(start, n));
  if (static_cast<int>(snap.pair.extent(0)) < total) {
    const int cap = total + total / 4 + 16;
    snap.pair = Kokkos::View<int* [2], MemSpace>("hdz::run::contact_pair", cap);
    snap.normal = Kokkos::View<double* [3], MemSpace>("hdz::run::contact_normal", cap);
  }
  auto pair = snap.pair;
  auto normal = snap.normal;
  auto x = grains.x;
  Kokkos::parallel_for(
      "hdz::run::contact_fill", Kokkos::RangePolicy<ExecSpace>(0, n), KOKKOS_LAMBDA(const int i) {
        int c = start(i);
        for (int s = offsets(i); s < offsets(i + 1); ++s) {
          if (overlap(s) <= 0) continue;
          const int j = neighbors(s);
          const Vec3 d = load3(x, i) - load3(x, j);
          const double inv = 1.0 / norm(d);
          pair(c, 0) = i;
          pair(c, 1) = j;
          store3(normal, c, inv * d);
          ++c;
        }
      });
  snap.n = total;
  Kokkos::Profiling::popRegion();
}

}  // namespace hdz
