// Private pieces shared by the fluid solver's source files (src/cfd/*.cpp): the launch extents of the
// MAC grid's cell, face and edge fields, the face density every stage reads and the volume-flux
// divergence. Not part of the
// interface (src/cfd/fluid_solver.hpp is).
#pragma once

#include "kernels/cfd/mac_grid.hpp"
#include "kernels/cfd/viscous_stress.hpp"
#include "src/cfd/launch.hpp"

namespace hdz::cfd::detail {

// The launch extents cut to the rank's cells [g.xlo, g.xhi) along x (the whole axis unless the
// fluid is decomposed): an array of x-extent ext, cells or faces, computes the planes [xlo, xhi),
// and the last rank (xhi reaching n_x) also the planes beyond n_x (the face n_x of the faces and
// nodes along x).
inline Ext3 x_window(const MacGrid& g, Ext3 x) { return cut_x(x, g.xlo, g.xhi, g.n[0]); }
inline Ext3 face_policy(const MacGrid& g, int d) {
  return x_window(g, Ext3{{g.nface(d, 0), g.nface(d, 1), g.nface(d, 2)}});
}
inline Ext3 cell_policy(const MacGrid& g) { return x_window(g, Ext3{{g.n[0], g.n[1], g.n[2]}}); }
// Edges of family f (edge_family): nodes along its two axes, cells along the third.
inline Ext3 edge_policy(const MacGrid& g, int f) {
  int d, e, t;
  edge_axes(f, d, e, t);
  Ext3 x;
  x.n[d] = g.nface(d, d);
  x.n[e] = g.nface(e, e);
  x.n[t] = g.n[t];
  return x_window(g, x);
}

// Mean of a cell quantity, read by at(i, j, k), over the fluid cells of the two beside the face
// (D; I) (0 if neither is a fluid cell), periodic indices wrapped.
template <class At>
KOKKOS_INLINE_FUNCTION double face_fluid_mean_of(const MacGrid& g, const Flag3<>& solid, int D, const int* I,
                                                 const At& at) {
  int L[3] = {I[0], I[1], I[2]};
  L[D] -= 1;
  double s = 0.0;
  int c = 0;
  const int* C[2] = {I, L};
  for (int q = 0; q < 2; ++q) {
    if (!cell_fluid(g, solid, C[q][0], C[q][1], C[q][2])) continue;
    int W[3] = {C[q][0], C[q][1], C[q][2]};
    for (int e = 0; e < 3; ++e)
      if (g.periodic[e]) W[e] = wrap_index(W[e], g.n[e]);
    s += at(W[0], W[1], W[2]);
    ++c;
  }
  return c ? s / c : 0.0;
}

// A cell field on the face (D; I): the implicit exchange drag's coefficients, which may be
// negative (k U_s).
KOKKOS_INLINE_FUNCTION double face_fluid_mean(const MacGrid& g, const Flag3<>& solid, const Field3<>& f,
                                              int D, const int* I) {
  return face_fluid_mean_of(g, solid, D, I, [&](int i, int j, int k) { return f(i, j, k); });
}

// Component D of a cell-centred vector field on the face (D; I) (the grains' force densities).
KOKKOS_INLINE_FUNCTION double face_fluid_mean(const MacGrid& g, const Flag3<>& solid,
                                              const Kokkos::View<double*** [3], MemSpace>& f, int D,
                                              const int* I) {
  return face_fluid_mean_of(g, solid, D, I, [&](int i, int j, int k) { return f(i, j, k, D); });
}

// Density of the face (D; I): mean of the two cells (the open top face: the cell below).
KOKKOS_INLINE_FUNCTION double face_density(const MacGrid& g, const Field3<>& rho, int D, const int* I) {
  int L[3] = {I[0], I[1], I[2]};
  L[D] -= 1;
  const double rl = cell_value(g, rho, L[0], L[1], L[2], -1.0);
  const double rr = cell_value(g, rho, I[0], I[1], I[2], -1.0);
  if (rr < 0.0) return rl;
  if (rl < 0.0) return rr;
  return 0.5 * (rl + rr);
}

// div(eps u) of cell (i, j, k): the net volume flux of the face velocities U through the faces
// with volume fractions EF, per unit volume. The projection's right-hand side and the largest
// divergence of a step use it, so both measure the same thing.
KOKKOS_INLINE_FUNCTION double volume_flux_divergence(const MacGrid& g, const FaceSet<>& U,
                                                     const FaceSet<>& EF, const MaskSet& M, int i, int j,
                                                     int k) {
  double s = 0.0;
  for (int d = 0; d < 3; ++d) {
    if (g.flat(d)) continue;
    int P[3] = {i, j, k};
    P[d] += 1;
    s += (face_value(g, U.c[d], M.c[d], d, P[0], P[1], P[2]) *
              face_value(g, EF.c[d], M.c[d], d, P[0], P[1], P[2]) -
          face_value(g, U.c[d], M.c[d], d, i, j, k) * face_value(g, EF.c[d], M.c[d], d, i, j, k)) /
         g.h[d];
  }
  return s;
}

}  // namespace hdz::cfd::detail
