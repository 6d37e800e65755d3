// Preconditioned conjugate gradients, written once for the fluid solver's two symmetric positive
// definite systems: the pressure Poisson problem (PoissonMG::solve, multigrid-preconditioned) and
// the implicit viscous step (FluidSolver::viscous_solve, diagonal or multigrid-preconditioned).
// The iteration is Saad, Iterative Methods for Sparse Linear Systems (2003), Algorithm 9.1; the
// vector work is the system's, so that each keeps its fused kernels (the viscous operator returns
// p.q from its own pass, the diagonal preconditioner forms z and r.z in the update's pass) and its
// own sums, in the same order as before the loop was shared.
#pragma once

#include <cmath>

namespace hdz::cfd {

struct PcgResult {
  int iterations = 0;     // updates of x made
  double residual = 0.0;  // ||r||_2 after the last of them (the initial one if none)
};

/// CG on a system whose residual r = b - A x0 is set, with ||r0|| = r0_norm. The system supplies:
///   double first_direction()  z = M^{-1} r, p = z; returns r.z
///   double apply()            q = A p; returns p.q
///   double update(double a)   x += a p, r -= a q; returns r.r
///   double precondition()     z = M^{-1} r; returns r.z
///   void direction(double b)  p = z + b p
/// Stops at ||r|| <= target, after max_iter updates, or when p.q <= 0 (A not positive definite
/// along p, or p = 0: no step can reduce the residual).
template <class System>
PcgResult pcg(System& sys, double r0_norm, double target, int max_iter) {
  PcgResult res;
  res.residual = r0_norm;
  if (r0_norm <= target) return res;
  double rz = sys.first_direction();
  for (int it = 1; it <= max_iter; ++it) {
    const double pq = sys.apply();
    if (!(pq > 0.0)) break;
    const double a = rz / pq;
    res.residual = std::sqrt(sys.update(a));
    res.iterations = it;
    if (res.residual <= target) break;  // converged: no new direction needed
    const double rz_new = sys.precondition();
    const double b = rz_new / rz;
    rz = rz_new;
    sys.direction(b);
  }
  return res;
}

}  // namespace hdz::cfd
