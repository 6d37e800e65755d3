// Second-order upwind (MUSCL) derivative with the van Leer (1974) limiter, for the
// non-conservative momentum advection a dq/dx on the MAC grid: the half-point values are
// reconstructed from the upwind side with the harmonic-mean limited slope, so the scheme is TVD
// and second order where the field is smooth.
#pragma once

#include <Kokkos_Core.hpp>

namespace hdz::cfd {

/// van Leer limited slope of two one-sided differences (their harmonic mean, zero at extrema).
KOKKOS_INLINE_FUNCTION double van_leer(double a, double b) {
  return a * b > 0.0 ? 2.0 * a * b / (a + b) : 0.0;
}

/// dq/dx at node 0 from q_{-2..2} (spacing h), upwinded by the sign of the advecting velocity a.
KOKKOS_INLINE_FUNCTION double upwind_derivative(double a, double qm2, double qm1, double q0, double qp1,
                                                double qp2, double h) {
  if (a >= 0.0) {
    const double up = q0 + 0.5 * van_leer(q0 - qm1, qp1 - q0);
    const double dn = qm1 + 0.5 * van_leer(qm1 - qm2, q0 - qm1);
    return (up - dn) / h;
  }
  const double up = q0 + 0.5 * van_leer(q0 - qp1, qm1 - q0);
  const double dn = qp1 + 0.5 * van_leer(qp1 - qp2, q0 - qp1);
  return (dn - up) / h;
}

}  // namespace hdz::cfd
