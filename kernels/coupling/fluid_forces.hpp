// Fluid forces on one grain (SPEC §4): Di Felice (1994) drag, buoyancy, virtual mass with the
// Odar & Hamilton (1964) acceleration-number coefficient, the viscous force -(div tau) V, and
// the apparent Herschel–Bulkley viscosity the drag sees (the fluid solver's regularized law).
// One inline function per law, callable from every loop (host or device) that needs it.
#pragma once

#include <Kokkos_Core.hpp>

#include "kernels/cfd/herschel_bulkley.hpp"
#include "src/core_base/types.hpp"

namespace hdz {
namespace coupling {

/// Particle Reynolds number Re_p = 2 eps rho_f r |U^f - U^p| / mu.
KOKKOS_INLINE_FUNCTION double particle_reynolds(double eps, double rho_f, double r, double urel, double mu) {
  return 2.0 * eps * rho_f * r * urel / mu;
}

/// Dallavalle drag coefficient C_d = (0.63 + 4.8 / sqrt(Re_p))^2 (Re_p > 0). As Re_p -> 0 it
/// tends to 23.04 / Re_p, i.e. 0.96 of Stokes' 24 / Re_p.
KOKKOS_INLINE_FUNCTION double dallavalle_cd(double re) {
  const double a = 0.63 + 4.8 / math::sqrt(re);
  return a * a;
}

/// Di Felice exponent chi = 3.7 - 0.65 exp(-(1.5 - log10 Re_p)^2 / 2); its limit 3.7 at
/// Re_p = 0 (where log10 diverges) and its minimum 3.05 at Re_p = 10^1.5.
KOKKOS_INLINE_FUNCTION double di_felice_chi(double re) {
  if (!(re > 0.0)) return 3.7;
  const double s = 1.5 - math::log10(re);
  return 3.7 - 0.65 * math::exp(-0.5 * s * s);
}

/// Di Felice drag coefficient beta [kg/s] with F^d = beta (U^f - U^p):
/// beta = 1/2 C_d pi rho_f r^2 |U^f - U^p| eps^(1 - chi). Written with C_d |u| =
/// (0.63 sqrt(Re) + 4.8)^2 mu / (2 eps rho_f r) it has no division by Re and is finite at zero slip:
/// beta = pi/4 mu r (0.63 sqrt(Re) + 4.8)^2 eps^(-chi)  (-> 5.76 pi mu r eps^-3.7 at Re = 0).
KOKKOS_INLINE_FUNCTION double di_felice_beta(double eps, double rho_f, double mu, double r, double urel) {
  const double re = particle_reynolds(eps, rho_f, r, urel, mu);
  const double a = 0.63 * math::sqrt(re) + 4.8;
  return 0.25 * M_PI * mu * r * a * a * math::pow(eps, -di_felice_chi(re));
}

/// Di Felice drag on a grain of radius r moving at up in fluid of velocity uf [N].
KOKKOS_INLINE_FUNCTION Vec3 di_felice_drag(Vec3 uf, Vec3 up, double eps, double rho_f, double mu, double r) {
  const Vec3 u = uf - up;
  return di_felice_beta(eps, rho_f, mu, r, norm(u)) * u;
}

/// Buoyancy F^b = -rho_f V g: the weight of the displaced fluid, against gravity g [N].
KOKKOS_INLINE_FUNCTION Vec3 buoyancy(double rho_f, double volume, Vec3 g) { return (-rho_f * volume) * g; }

/// Virtual-mass coefficient C_vm = 2.1 - 0.132 / (0.12 + A_c), A_c = |U^p - U^f|^2 / (|a_rel| 2 r),
/// a_rel = dU^p/dt - dU^f/dt. Evaluated as 2.1 - 0.132 (2 r |a|) / (0.12 (2 r |a|) + |u|^2), which is
/// the same expression without the division by |a|: at |a| = 0 (and |u| > 0) it gives the limit
/// A_c -> infinity, C_vm = 2.1; at u = 0 (a != 0) A_c = 0 and C_vm = 2.1 - 1.1 = 1, the potential-
/// flow added mass (C_vm / 2 = 1/2). At u = a = 0 the limit depends on the path; the force is zero
/// there whatever C_vm is, and the value returned is the one of the u = 0 line, 1.
KOKKOS_INLINE_FUNCTION double virtual_mass_coefficient(double urel, double arel, double r) {
  const double ad = 2.0 * r * arel;
  const double den = 0.12 * ad + urel * urel;
  if (!(den > 0.0)) return 1.0;
  return 2.1 - 0.132 * ad / den;
}

/// Virtual-mass force on the grain [N]: magnitude C_vm rho_f V |a_rel| / 2 as SPEC §4 writes it,
/// directed against the relative acceleration a_rel = dU^p/dt - dU^f/dt (Odar & Hamilton 1964;
/// Maxey & Riley 1983): F^vm = -C_vm rho_f V (dU^p/dt - dU^f/dt) / 2. SPEC prints the bracket
/// without the minus sign, which would be a negative added mass (a grain accelerated from rest
/// would gain inertia-free speed); hdz takes the physical sign (docs/coupling.md).
KOKKOS_INLINE_FUNCTION Vec3 virtual_mass_force(Vec3 up, Vec3 uf, Vec3 dup_dt, Vec3 duf_dt, double rho_f,
                                               double volume, double r) {
  const Vec3 a = dup_dt - duf_dt;
  const double cvm = virtual_mass_coefficient(norm(up - uf), norm(a), r);
  return (-0.5 * cvm * rho_f * volume) * a;
}

/// Viscous force F^v = -(div tau) V, with div tau the divergence of the fluid's deviatoric stress
/// at the grain (SPEC §4, as written there) [N].
KOKKOS_INLINE_FUNCTION Vec3 viscous_force(Vec3 div_tau, double volume) { return (-volume) * div_tau; }

/// Shear rate a grain imposes on the fluid around it, |U^f - U^p| / (2 r): the scale at which the
/// drag law reads the apparent viscosity of a shear-thinning fluid.
KOKKOS_INLINE_FUNCTION double grain_shear_rate(double urel, double r) { return urel / (2.0 * r); }

/// Which shear rate the drag reads the apparent viscosity at (docs/coupling.md, "The drag's
/// viscosity"): the grain's own |u|/(2r), the fluid's resolved shear rate of the cell around the
/// grain, or the two added in quadrature (the default).
enum class DragShearRate { slip, cell, combined };

KOKKOS_INLINE_FUNCTION double drag_shear_rate(DragShearRate mode, double urel, double r, double gdot_cell) {
  const double gs = grain_shear_rate(urel, r);
  switch (mode) {
    case DragShearRate::slip:
      return gs;
    case DragShearRate::cell:
      return gdot_cell;
    default:
      return math::sqrt(gs * gs + gdot_cell * gdot_cell);
  }
}

/// Apparent Herschel–Bulkley viscosity at shear rate gdot, by the fluid solver's regularized law
/// (kernels/cfd/herschel_bulkley.hpp; capped or Papanastasiou, as the scene selects).
KOKKOS_INLINE_FUNCTION double slurry_viscosity(const cfd::HerschelBulkley& hb, double gdot) {
  return cfd::apparent_viscosity(hb, gdot);
}

}  // namespace coupling
}  // namespace hdz
