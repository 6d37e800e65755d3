// Kernel launch helpers of the fluid solver: 3-D index ranges that run on the host's serial
// space when they are small (coarse multigrid levels, the 1-D and 2-D verification cases), where
// a parallel region costs more than the work, and on the default execution space otherwise.
// On a GPU build (memory not host-accessible) every launch goes to the device.
#pragma once

#include <Kokkos_Core.hpp>
#include <cstddef>
#include <utility>

#include "src/core_base/types.hpp"

namespace hdz::cfd {

/// The index range [lo, n) of a launch per axis (lo is 0 unless a decomposed fluid cuts x).
struct Ext3 {
  int n[3];
  int lo[3] = {0, 0, 0};
};

/// e with its x range cut to [lo, hi) of an axis of n cells: the planes of a rank's slab
/// (decomposed runs), of cells or of faces; a slab reaching the end (hi >= n) keeps the array's
/// last planes (the face n of faces along x). lo = 0 and hi >= n leave e whole.
inline Ext3 cut_x(Ext3 e, int lo, int hi, int n) {
  e.lo[0] = lo;
  if (hi < n) e.n[0] = hi;
  return e;
}

/// Below this many points a host-accessible launch runs serially.
inline constexpr std::size_t small_launch = 4096;

namespace detail {
inline bool run_serial(const Ext3& e) {
#if defined(KOKKOS_ENABLE_SERIAL)
  return Kokkos::SpaceAccessibility<Kokkos::Serial, MemSpace>::accessible &&
         std::size_t(e.n[0] - e.lo[0]) * (e.n[1] - e.lo[1]) * (e.n[2] - e.lo[2]) < small_launch;
#else
  (void)e;
  return false;
#endif
}
}  // namespace detail

template <class F>
void for3(const char* label, const Ext3& e, const F& f) {
#if defined(KOKKOS_ENABLE_SERIAL)
  if constexpr (Kokkos::SpaceAccessibility<Kokkos::Serial, MemSpace>::accessible) {
    if (detail::run_serial(e)) {
      Kokkos::parallel_for(label,
                           Kokkos::MDRangePolicy<Kokkos::Serial, Kokkos::Rank<3>>({e.lo[0], e.lo[1], e.lo[2]},
                                                                                  {e.n[0], e.n[1], e.n[2]}),
                           f);
      return;
    }
  }
#endif
  Kokkos::parallel_for(label,
                       Kokkos::MDRangePolicy<ExecSpace, Kokkos::Rank<3>>({e.lo[0], e.lo[1], e.lo[2]},
                                                                         {e.n[0], e.n[1], e.n[2]}),
                       f);
}

template <class F, class R>
void reduce3(const char* label, const Ext3& e, const F& f, R&& r) {
#if defined(KOKKOS_ENABLE_SERIAL)
  if constexpr (Kokkos::SpaceAccessibility<Kokkos::Serial, MemSpace>::accessible) {
    if (detail::run_serial(e)) {
      Kokkos::parallel_reduce(label,
                              Kokkos::MDRangePolicy<Kokkos::Serial, Kokkos::Rank<3>>(
                                  {e.lo[0], e.lo[1], e.lo[2]}, {e.n[0], e.n[1], e.n[2]}),
                              f, std::forward<R>(r));
      return;
    }
  }
#endif
  Kokkos::parallel_reduce(label,
                          Kokkos::MDRangePolicy<ExecSpace, Kokkos::Rank<3>>({e.lo[0], e.lo[1], e.lo[2]},
                                                                            {e.n[0], e.n[1], e.n[2]}),
                          f, std::forward<R>(r));
}

}  // namespace hdz::cfd
