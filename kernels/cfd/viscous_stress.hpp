// Viscous stress of the MAC grid for the implicit viscous step: the edge shear rate
// S_de = d_e u_d + d_d u_e with the wall ghosts of mac_grid.hpp and a traction-free open top,
// the edge viscosity, and the face residual of (rho/dt) u - div(2 mu D(u)). Written as
// the transpose pair "strain from faces, divergence back to faces", so the discrete operator is
// symmetric positive definite and conjugate gradients apply.
#pragma once

#include "kernels/cfd/mac_grid.hpp"

namespace hdz::cfd {

struct MaskSet {
  Flag3<> c[3];
};

/// Shear rate S_de on the edge at node index a along d, b along e (third axis: cell index in I).
KOKKOS_INLINE_FUNCTION double edge_shear(const MacGrid& g, const FaceSet<>& U, const MaskSet& M, int d, int e,
                                         const int* I, int a, int b, double bc) {
  if (g.top_open && ((e == 2 && b == g.n[2]) || (d == 2 && a == g.n[2]))) return 0.0;  // free surface
  int K[3] = {I[0], I[1], I[2]};
  K[d] = a;
  K[e] = b - 1;
  int L[3] = {I[0], I[1], I[2]};
  L[d] = a - 1;
  L[e] = b;
  return face_gradient(g, U.c[d], M.c[d], d, e, K[0], K[1], K[2], bc) +
         face_gradient(g, U.c[e], M.c[e], e, d, L[0], L[1], L[2], bc);
}

/// Mean viscosity of the fluid cells around that edge.
template <class FlagView>
KOKKOS_INLINE_FUNCTION double edge_viscosity(const MacGrid& g, const Field3<>& mu, const FlagView& solid,
                                             int d, int e, const int* I, int a, int b) {
  double s = 0.0;
  int cnt = 0;
  for (int p = -1; p <= 0; ++p)
    for (int q = -1; q <= 0; ++q) {
      int C[3] = {I[0], I[1], I[2]};
      C[d] = a + p;
      C[e] = b + q;
      if (cell_fluid(g, solid, C[0], C[1], C[2])) {
        s += cell_value(g, mu, C[0], C[1], C[2], 0.0);
        ++cnt;
      }
    }
  return cnt ? s / cnt : 0.0;
}

/// div(2 mu D(x)) at the face (D; I) of an unknown velocity.
template <class FlagView>
KOKKOS_INLINE_FUNCTION double viscous_divergence(const MacGrid& g, const FaceSet<>& X, const MaskSet& M,
                                                 const Field3<>& mu, const FlagView& solid, int D,
                                                 const int* I, double bc) {
  double div = 0.0;
  if (!g.flat(D)) {
    int Im[3] = {I[0], I[1], I[2]};
    Im[D] -= 1;
    const double mu_p = cell_value(g, mu, I[0], I[1], I[2], 0.0);
    const double mu_m = cell_value(g, mu, Im[0], Im[1], Im[2], 0.0);
    const double t_p = 2.0 * mu_p * face_gradient(g, X.c[D], M.c[D], D, D, I[0], I[1], I[2], bc);
    const double t_m = 2.0 * mu_m * face_gradient(g, X.c[D], M.c[D], D, D, Im[0], Im[1], Im[2], bc);
    div += (t_p - t_m) / g.h[D];
  }
  for (int E = 0; E < 3; ++E) {
    if (E == D || g.flat(E)) continue;
    const int a = I[D];
    const double t_up =
        edge_viscosity(g, mu, solid, D, E, I, a, I[E] + 1) * edge_shear(g, X, M, D, E, I, a, I[E] + 1, bc);
    const double t_dn =
        edge_viscosity(g, mu, solid, D, E, I, a, I[E]) * edge_shear(g, X, M, D, E, I, a, I[E], bc);
    div += (t_up - t_dn) / g.h[E];
  }
  return div;
}

/// The same div(2 mu D(x)) for a face whose whole stencil is interior (every face and cell it
/// touches is fluid and in range without wrapping): direct differences, no ghost logic.
KOKKOS_INLINE_FUNCTION double viscous_divergence_interior(const MacGrid& g, const FaceSet<>& X,
                                                          const Field3<>& mu, int D, int i, int j, int k) {
  int o[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  const int* eD = o[D];
  const auto& q = X.c[D];
  const double ihD = 1.0 / g.h[D];
  const double mu0 = mu(i, j, k), mum = mu(i - eD[0], j - eD[1], k - eD[2]);
  const double q0 = q(i, j, k);
  double div =
      2.0 * ihD * ihD *
      (mu0 * (q(i + eD[0], j + eD[1], k + eD[2]) - q0) - mum * (q0 - q(i - eD[0], j - eD[1], k - eD[2])));
  for (int E = 0; E < 3; ++E) {
    if (E == D || g.flat(E)) continue;
    const int* eE = o[E];
    const auto& w = X.c[E];
    const double ihE = 1.0 / g.h[E];
    const double mu_up = 0.25 * (mu0 + mum + mu(i + eE[0], j + eE[1], k + eE[2]) +
                                 mu(i - eD[0] + eE[0], j - eD[1] + eE[1], k - eD[2] + eE[2]));
    const double mu_dn = 0.25 * (mu0 + mum + mu(i - eE[0], j - eE[1], k - eE[2]) +
                                 mu(i - eD[0] - eE[0], j - eD[1] - eE[1], k - eD[2] - eE[2]));
    const double s_up =
        (q(i + eE[0], j + eE[1], k + eE[2]) - q0) * ihE +
        (w(i + eE[0], j + eE[1], k + eE[2]) - w(i + eE[0] - eD[0], j + eE[1] - eD[1], k + eE[2] - eD[2])) *
            ihD;
    const double s_dn = (q0 - q(i - eE[0], j - eE[1], k - eE[2])) * ihE +
                        (w(i, j, k) - w(i - eD[0], j - eD[1], k - eD[2])) * ihD;
    div += (mu_up * s_up - mu_dn * s_dn) * ihE;
  }
  return div;
}

/// True where the face (D; I) may take viscous_divergence_interior: cells I + o with o_D in
/// [-2, 1] and o_E in [-1, 1] (non-flat E) are all in range and fluid, and the face is below the
/// top row (the free-surface edges are boundary edges).
template <class FlagView>
KOKKOS_INLINE_FUNCTION bool viscous_interior(const MacGrid& g, const FlagView& solid, int D, const int* I) {
  if (g.flat(D)) return false;
  int lo[3], hi[3];
  for (int e = 0; e < 3; ++e) {
    if (g.flat(e)) {
      lo[e] = hi[e] = 0;
      continue;
    }
    lo[e] = e == D ? -2 : -1;
    hi[e] = 1;
    if (I[e] + lo[e] < 0 || I[e] + hi[e] >= g.n[e]) return false;
  }
  for (int a = lo[0]; a <= hi[0]; ++a)
    for (int b = lo[1]; b <= hi[1]; ++b)
      for (int c = lo[2]; c <= hi[2]; ++c)
        if (solid(I[0] + a, I[1] + b, I[2] + c)) return false;
  return true;
}

// --- Two-pass form of the same operator (FluidSolver::apply_viscous) ---
// Pass 1 stores each stress once: 2 mu d_d u_d at the cell centres (three arrays) and
// mu_edge S_de on the edges (three families); pass 2 takes their differences at the faces. Every
// face of a cell or edge reads the same stored value, so the result equals viscous_divergence
// (the summation order of the edge viscosity aside) at about a third of the stencil work, and
// the boundary logic runs once per cell and edge instead of once per face and neighbour.

/// Edge family of the axis pair (d, e), d != e: 0 = xy, 1 = xz, 2 = yz.
KOKKOS_INLINE_FUNCTION int edge_family(int d, int e) { return d + e - 1; }
/// The axes (d < e) of family f and the third axis, along which an edge index is a cell index.
KOKKOS_INLINE_FUNCTION void edge_axes(int f, int& d, int& e, int& t) {
  d = f == 2 ? 1 : 0;
  e = f == 0 ? 1 : 2;
  t = 2 - f;
}

/// True where the edge (family axes d < e, node a along d, node b along e, cell I[t]) is
/// surrounded by four in-range fluid cells and is not on the open top: its shear is the plain
/// difference of four active faces (edge_shear_inner).
template <class FlagView>
KOKKOS_INLINE_FUNCTION bool edge_inner(const MacGrid& g, const FlagView& solid, int d, int e, const int* I,
                                       int a, int b) {
  if (g.flat(d) || g.flat(e)) return false;
  if (a < 1 || a > g.n[d] - 1 || b < 1 || b > g.n[e] - 1) return false;
  for (int p = -1; p <= 0; ++p)
    for (int q = -1; q <= 0; ++q) {
      int C[3] = {I[0], I[1], I[2]};
      C[d] = a + p;
      C[e] = b + q;
      if (solid(C[0], C[1], C[2])) return false;
    }
  return true;
}

/// edge_shear where edge_inner holds.
KOKKOS_INLINE_FUNCTION double edge_shear_inner(const MacGrid& g, const FaceSet<>& U, int d, int e,
                                               const int* I, int a, int b) {
  int K[3] = {I[0], I[1], I[2]};
  K[d] = a;
  K[e] = b - 1;
  int K1[3] = {K[0], K[1], K[2]};
  K1[e] += 1;
  int L[3] = {I[0], I[1], I[2]};
  L[d] = a - 1;
  L[e] = b;
  int L1[3] = {L[0], L[1], L[2]};
  L1[d] += 1;
  return (U.c[d](K1[0], K1[1], K1[2]) - U.c[d](K[0], K[1], K[2])) / g.h[e] +
         (U.c[e](L1[0], L1[1], L1[2]) - U.c[e](L[0], L[1], L[2])) / g.h[d];
}

/// Jacobi estimate of the diagonal of (rho/dt) - div(2 mu D) at the face (D; I).
template <class FlagView>
KOKKOS_INLINE_FUNCTION double viscous_diagonal(const MacGrid& g, const Field3<>& mu, const FlagView& solid,
                                               int D, const int* I, double rho_over_dt) {
  double s = rho_over_dt;
  if (!g.flat(D)) {
    int Im[3] = {I[0], I[1], I[2]};
    Im[D] -= 1;
    s += 2.0 * (cell_value(g, mu, I[0], I[1], I[2], 0.0) + cell_value(g, mu, Im[0], Im[1], Im[2], 0.0)) /
         (g.h[D] * g.h[D]);
  }
  for (int E = 0; E < 3; ++E) {
    if (E == D || g.flat(E)) continue;
    const int a = I[D];
    s += (edge_viscosity(g, mu, solid, D, E, I, a, I[E] + 1) +
          edge_viscosity(g, mu, solid, D, E, I, a, I[E])) /
         (g.h[E] * g.h[E]);
  }
  return s;
}

}  // namespace hdz::cfd
