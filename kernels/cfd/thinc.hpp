// THINC (Xiao, Honma & Kono 2005, Int. J. Numer. Meth. Fluids 48:1023) one-dimensional flux of
// the volume fraction: inside the upwind cell the fraction is the hyperbolic tangent
//   alpha(X) = (1 + gamma tanh(beta (X - Xc))) / 2,  X in [0, 1],
// whose mean is the cell value; the flux is its exact integral over the region swept in one
// step. The jump position Xc has the closed form tanh(beta Xc) = (cosh beta - e^{beta s})/sinh beta,
// s = gamma (2 alpha - 1). Used by the directionally split, Weymouth–Yue conservative VOF update.
#pragma once

#include <Kokkos_Core.hpp>

#include "src/core_base/types.hpp"

namespace hdz::cfd {

namespace detail {
/// ln cosh x without overflow.
KOKKOS_INLINE_FUNCTION double log_cosh(double x) {
  const double a = math::fabs(x);
  return a + math::log(0.5 * (1.0 + math::exp(-2.0 * a)));
}
}  // namespace detail

/// Fraction of the upwind cell's volume that is slurry and crosses its downwind face in one
/// step, for a Courant number c = |u| dt / h in [0, 1]. a_m, a, a_p: the fraction in the cells
/// at -h, 0, +h along the axis (positive axis orientation); `to_plus`: the flow leaves through
/// the +h face. Result in [max(0, a - (1 - c)), min(a, c)].
KOKKOS_INLINE_FUNCTION double thinc_flux(double a_m, double a, double a_p, double c, bool to_plus,
                                         double beta) {
  constexpr double eps = 1e-8;
  // Only a monotone interface cell gets the tanh profile; elsewhere the donor value (exact for
  // full and empty cells, and bounded).
  if (a < eps || a > 1.0 - eps || (a_p - a) * (a - a_m) <= 0.0) return a * c;
  const double gamma = a_p >= a_m ? 1.0 : -1.0;
  const double s = gamma * (2.0 * a - 1.0);
  const double eb = math::exp(beta), emb = 1.0 / eb;
  const double t = (0.5 * (eb + emb) - math::exp(beta * s)) / (0.5 * (eb - emb));
  const double xc = 0.5 * math::log((1.0 + t) / (1.0 - t)) / beta;  // atanh(t)/beta
  const double x0 = to_plus ? 1.0 - c : 0.0;
  const double x1 = to_plus ? 1.0 : c;
  double f =
      0.5 * (c + gamma / beta * (detail::log_cosh(beta * (x1 - xc)) - detail::log_cosh(beta * (x0 - xc))));
  // Round-off guard: the exact integral lies in these bounds.
  const double lo = a - (1.0 - c) > 0.0 ? a - (1.0 - c) : 0.0;
  const double hi = a < c ? a : c;
  return f < lo ? lo : (f > hi ? hi : f);
}

}  // namespace hdz::cfd
