// The contact walk of one grain, written once for every kernel that visits its contacts (the
// force kernel, the elastic energy, the largest overlap): the slots of its row of the CSR half
// list, then the walls of a given set, each handed to a per-contact operation. And the typed
// accessor of the per-grain wall history (the springs of grain i against wall q).
#pragma once

#include <cstdint>

#include "src/core_base/types.hpp"

// The per-contact operations are lambdas defined in the kernels. GCC does not inline a lambda
// this large by itself (the force kernel's pair operation holds the whole contact law): called out
// of line, it kept the kernel's force sums in memory. Marked so, the walk compiles to the loop it
// replaced. nvcc inlines them in device code unasked, and its host pass is left alone.
#if defined(__GNUC__) && !defined(__CUDACC__)
#define HDZ_INLINE_LAMBDA __attribute__((always_inline))
#else
#define HDZ_INLINE_LAMBDA
#endif

namespace hdz {
namespace dem {

/// Grain i's row of the half list and the number of walls: `walk(i, walls, pair, wall)` calls
/// pair(s, j) for every slot s of row i (j = neighbors(s), j > i, in slot order), then wall(q)
/// for every wall q whose bit is set in `walls`, in increasing q. The operations decide what a
/// contact is (the geometry, the stored overlap or the touch flags); the walk only orders them, so
/// every kernel that uses it sums in the order it always did. Force-inlined, with its operations
/// marked HDZ_INLINE_LAMBDA: the force kernel is the hot loop of the DEM.
struct ContactWalk {
  Kokkos::View<const int*, MemSpace> offsets, neighbors;
  int n_walls = 0;

  template <class PairOp, class WallOp>
  KOKKOS_FORCEINLINE_FUNCTION void operator()(int i, std::uint32_t walls, PairOp&& pair,
                                              WallOp&& wall) const {
    const int end = offsets(i + 1);
    for (int s = offsets(i); s < end; ++s) pair(s, neighbors(s));
    for (int q = 0; q < n_walls; ++q)
      if ((walls >> q) & 1u) wall(q);
  }
};

/// The springs each grain carries against each wall (they live with the grain, not in the list):
/// n x (6 n_walls) doubles, for wall q the tangential spring (columns 6q..6q+2) and the EPSD2
/// rolling spring (6q+3..6q+5). Checkpoints and re-ordering copy the raw rows.
struct WallHistory {
  static constexpr int cols_per_wall = 6;
  using View = Kokkos::View<double**, MemSpace>;
  View h;

  static int columns(int n_walls) { return cols_per_wall * n_walls; }

  KOKKOS_FORCEINLINE_FUNCTION Vec3 shear(int i, int q) const {
    return Vec3{h(i, 6 * q), h(i, 6 * q + 1), h(i, 6 * q + 2)};
  }
  KOKKOS_FORCEINLINE_FUNCTION Vec3 roll(int i, int q) const {
    return Vec3{h(i, 6 * q + 3), h(i, 6 * q + 4), h(i, 6 * q + 5)};
  }
  KOKKOS_FORCEINLINE_FUNCTION void store(int i, int q, Vec3 sh, Vec3 ro) const {
    h(i, 6 * q) = sh.x;
    h(i, 6 * q + 1) = sh.y;
    h(i, 6 * q + 2) = sh.z;
    h(i, 6 * q + 3) = ro.x;
    h(i, 6 * q + 4) = ro.y;
    h(i, 6 * q + 5) = ro.z;
  }
  /// Out of touch: the springs start afresh at the next contact.
  KOKKOS_FORCEINLINE_FUNCTION void clear(int i, int q) const {
    for (int k = 0; k < cols_per_wall; ++k) h(i, cols_per_wall * q + k) = 0.0;
  }
};

}  // namespace dem
}  // namespace hdz
