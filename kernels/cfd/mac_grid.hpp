// The channel-aligned staggered (MAC) grid of the fluid solver and the device-side accessors
// that implement its boundary rules: cell fields at centres, velocity component d on the faces
// normal to axis d, no-slip walls and solid cells by mirror ghosts, an open (atmospheric) or
// lid-driven top, periodic x / y on request.
#pragma once

#include <Kokkos_Core.hpp>

#include "src/core_base/types.hpp"

namespace hdz::cfd {

template <class MS = MemSpace>
using Field3 = Kokkos::View<double***, MS>;
template <class MS = MemSpace>
using Flag3 = Kokkos::View<int***, MS>;

/// Face mask values: a wall face (velocity fixed at zero), an unknown of the viscous solve, and
/// a face whose velocity is a boundary value of the viscous solve (the open top).
enum FaceMaskValue : int { face_wall = 0, face_unknown = 1, face_known = 2 };

/// What lies at a face position asked for by a stencil.
enum FaceKind : int { kind_active = 0, kind_wall = 1, kind_open = 2, kind_lid = 3 };

/// The three velocity components (or any face-staggered vector), one View per direction.
template <class MS = MemSpace>
struct FaceSet {
  Field3<MS> c[3];
};

struct MacGrid {
  int n[3] = {1, 1, 1};                      // cells per axis (x down-slope, y across, z bed-normal)
  double h[3] = {1.0, 1.0, 1.0};             // spacing
  bool periodic[3] = {false, false, false};  // z is never periodic
  bool top_open = true;             // open top at atmospheric pressure; otherwise a (possibly moving) wall
  double lid[3] = {0.0, 0.0, 0.0};  // tangential velocity of the top wall when !top_open
  /// The cells [xlo, xhi) along x that this rank's solver stages compute (a decomposed fluid,
  /// src/cfd/fluid_decomposition.hpp); the whole grid by default. The arrays stay whole: only
  /// the launches are cut (src/cfd/fluid_solver_detail.hpp).
  int xlo = 0, xhi = 1 << 30;

  /// Extent of the face array of component d along axis e (a periodic axis stores n faces).
  KOKKOS_INLINE_FUNCTION int nface(int d, int e) const { return (d == e && !periodic[e]) ? n[e] + 1 : n[e]; }
  /// True where axis e carries no variation at all (one periodic cell): its stencils vanish.
  KOKKOS_INLINE_FUNCTION bool flat(int e) const { return periodic[e] && n[e] == 1; }
  KOKKOS_INLINE_FUNCTION double cell_volume() const { return h[0] * h[1] * h[2]; }
  std::size_t n_cells() const { return std::size_t(n[0]) * n[1] * n[2]; }
};

KOKKOS_INLINE_FUNCTION int wrap_index(int i, int n) { return ((i % n) + n) % n; }

/// Cell (i,j,k) after periodic wrap; false outside the domain or inside a solid.
template <class FlagView>
KOKKOS_INLINE_FUNCTION bool cell_fluid(const MacGrid& g, const FlagView& solid, int i, int j, int k) {
  int idx[3] = {i, j, k};
  for (int e = 0; e < 3; ++e) {
    if (g.periodic[e]) {
      idx[e] = wrap_index(idx[e], g.n[e]);
    } else if (idx[e] < 0 || idx[e] >= g.n[e]) {
      return false;
    }
  }
  return solid(idx[0], idx[1], idx[2]) == 0;
}

/// Resolve the face of component d at (possibly out-of-range) index I: its kind, and for an
/// active face the wrapped index in I.
template <class MaskView>
KOKKOS_INLINE_FUNCTION int face_resolve(const MacGrid& g, const MaskView& mask, int d, int* I) {
  for (int e = 0; e < 3; ++e) {
    const int ext = g.nface(d, e);
    if (g.periodic[e]) {
      I[e] = wrap_index(I[e], g.n[e]);
    } else if (I[e] < 0) {
      return kind_wall;
    } else if (I[e] >= ext) {
      if (e == 2) return g.top_open ? kind_open : kind_lid;
      return kind_wall;
    }
  }
  return mask(I[0], I[1], I[2]) == face_wall ? kind_wall : kind_active;
}

/// Velocity-gradient component d_e q_d on the edge between the faces (d; I) and (d; I + e_e)
/// (or, for e == d, the cell between them), with the ghost rules of the walls:
/// an inactive face along its own axis carries zero normal velocity; a tangential neighbour
/// behind a wall is the mirror ghost 2 U_wall - q (no-slip halfway between the two nodes);
/// behind the open top the gradient vanishes. `bc` scales the lid velocity (0 for the
/// homogeneous operator of the viscous solve).
template <class V, class MaskView>
KOKKOS_INLINE_FUNCTION double face_gradient(const MacGrid& g, const V& q, const MaskView& mask, int d, int e,
                                            int i, int j, int k, double bc) {
  int A[3] = {i, j, k};
  int B[3] = {i, j, k};
  B[e] += 1;
  if (g.flat(e)) return 0.0;
  const int ka = face_resolve(g, mask, d, A);
  const int kb = face_resolve(g, mask, d, B);
  const double inv_h = 1.0 / g.h[e];
  const bool a_on = ka == kind_active, b_on = kb == kind_active;
  if (a_on && b_on) return (q(B[0], B[1], B[2]) - q(A[0], A[1], A[2])) * inv_h;
  if (e == d) {  // normal component: the missing face is a wall with zero normal velocity
    if (a_on) return kb == kind_open ? 0.0 : -q(A[0], A[1], A[2]) * inv_h;
    if (b_on) return q(B[0], B[1], B[2]) * inv_h;
    return 0.0;
  }
  if (a_on) {
    if (kb == kind_open) return 0.0;
    const double uw = kb == kind_lid ? bc * g.lid[d] : 0.0;
    return 2.0 * (uw - q(A[0], A[1], A[2])) * inv_h;
  }
  if (b_on) {
    const double uw = ka == kind_lid ? bc * g.lid[d] : 0.0;
    return 2.0 * (q(B[0], B[1], B[2]) - uw) * inv_h;
  }
  return 0.0;
}

/// Value of component d at face I + s e_e seen from the face I (value q0), for upwind
/// stencils: the same ghost rules as face_gradient.
template <class V, class MaskView>
KOKKOS_INLINE_FUNCTION double face_neighbor(const MacGrid& g, const V& q, const MaskView& mask, int d, int e,
                                            int i, int j, int k, int s, double q0) {
  int B[3] = {i, j, k};
  B[e] += s;
  const int kb = face_resolve(g, mask, d, B);
  if (kb == kind_active) return q(B[0], B[1], B[2]);
  if (kb == kind_open) return q0;
  if (e == d) return 0.0;
  const double uw = kb == kind_lid ? g.lid[d] : 0.0;
  return 2.0 * uw - q0;
}

/// Value of component d at face I + 2 s e_e seen from the face I (value q0): the second upwind
/// neighbour of a MUSCL stencil, with ghosts consistent with face_neighbor. A tangential
/// component (e != d) behind a wall or the lid is the mirror ghost of the face on the other side
/// of that wall: 2 U_wall - q(I + s e_e) when the wall lies between I + s e_e and I + 2 s e_e,
/// 2 U_wall - q(I - s e_e) when it lies between I and I + s e_e. Without a mirror image (a
/// normal component, the open top, a one-cell gap) it is the first neighbour, so the limited
/// slope there vanishes.
template <class V, class MaskView>
KOKKOS_INLINE_FUNCTION double face_neighbor2(const MacGrid& g, const V& q, const MaskView& mask, int d, int e,
                                             int i, int j, int k, int s, double q0) {
  int B1[3] = {i, j, k}, B2[3] = {i, j, k};
  B1[e] += s;
  B2[e] += 2 * s;
  const int k1 = face_resolve(g, mask, d, B1);
  const int k2 = face_resolve(g, mask, d, B2);
  if (k1 == kind_active) {
    const double q1 = q(B1[0], B1[1], B1[2]);
    if (k2 == kind_active) return q(B2[0], B2[1], B2[2]);
    if (e == d || k2 == kind_open) return q1;
    return 2.0 * (k2 == kind_lid ? g.lid[d] : 0.0) - q1;
  }
  const double q1 = face_neighbor(g, q, mask, d, e, i, j, k, s, q0);
  if (e == d || k1 == kind_open) return q1;
  int A[3] = {i, j, k};
  A[e] -= s;
  if (face_resolve(g, mask, d, A) != kind_active) return q1;
  return 2.0 * (k1 == kind_lid ? g.lid[d] : 0.0) - q(A[0], A[1], A[2]);
}

/// Value of a face component at I, zero where the face is a wall or outside.
template <class V, class MaskView>
KOKKOS_INLINE_FUNCTION double face_value(const MacGrid& g, const V& q, const MaskView& mask, int d, int i,
                                         int j, int k) {
  int A[3] = {i, j, k};
  return face_resolve(g, mask, d, A) == kind_active ? q(A[0], A[1], A[2]) : 0.0;
}

/// Cell field at (i,j,k) after periodic wrap, `fallback` outside the domain.
template <class V>
KOKKOS_INLINE_FUNCTION double cell_value(const MacGrid& g, const V& f, int i, int j, int k, double fallback) {
  int idx[3] = {i, j, k};
  for (int e = 0; e < 3; ++e) {
    if (g.periodic[e]) {
      idx[e] = wrap_index(idx[e], g.n[e]);
    } else if (idx[e] < 0 || idx[e] >= g.n[e]) {
      return fallback;
    }
  }
  return f(idx[0], idx[1], idx[2]);
}

}  // namespace hdz::cfd
