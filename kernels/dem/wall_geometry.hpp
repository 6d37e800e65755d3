// Closest-point geometry of a sphere against the rigid walls: infinite planes and finite
// axis-aligned boxes (faces, edges and corners all follow from clamping the centre to the box).
#pragma once

#include "src/core_base/types.hpp"

namespace hdz {
namespace dem {

enum class WallKind : int { plane = 0, box = 1 };

/// One rigid, static wall. Plane: point p, unit normal n pointing into the grains' side.
/// Box: [lo, hi]. A wall with t_remove >= 0 disappears at that time (the gate).
struct WallGeom {
  WallKind kind = WallKind::plane;
  Vec3 p, n;
  Vec3 lo, hi;
};

/// Overlap and contact normal (from the wall towards the centre) of a sphere (x, r).
/// Returns delta = r - distance (> 0 in contact).
KOKKOS_INLINE_FUNCTION double wall_overlap(const WallGeom& w, Vec3 x, double r, Vec3& en) {
  if (w.kind == WallKind::plane) {
    en = w.n;
    return r - dot(x - w.p, w.n);
  }
  // Box: closest point by clamping; inside the box (deep penetration) push out through the
  // nearest face so that the normal stays defined.
  const Vec3 c{math::fmin(math::fmax(x.x, w.lo.x), w.hi.x), math::fmin(math::fmax(x.y, w.lo.y), w.hi.y),
               math::fmin(math::fmax(x.z, w.lo.z), w.hi.z)};
  const Vec3 d = x - c;
  const double dist = norm(d);
  if (dist > 0.0) {
    en = (1.0 / dist) * d;
    return r - dist;
  }
  const double gaps[6] = {x.x - w.lo.x, w.hi.x - x.x, x.y - w.lo.y, w.hi.y - x.y, x.z - w.lo.z, w.hi.z - x.z};
  int k = 0;
  for (int q = 1; q < 6; ++q)
    if (gaps[q] < gaps[k]) k = q;
  const double s = (k % 2 == 0) ? -1.0 : 1.0;
  en = Vec3{k / 2 == 0 ? s : 0.0, k / 2 == 1 ? s : 0.0, k / 2 == 2 ? s : 0.0};
  return r + gaps[k];
}

}  // namespace dem
}  // namespace hdz
