// Granular temperatures of one coarse-graining window from its moments (SPEC.md section 5):
//   T_s = C * sum_i (m_i u_i'^2 + I_i w_i'^2),  u_i' = |u_i| - <|u|>,  w_i' = |w_i| - <|w|>,
//   T_t = C * sum_i m_i u_i'^2,  T_r = C * sum_i I_i w_i'^2,
// with C = 1 / (D N_r sum m_i) (SPEC's form, the default) or C = 1 / (D sum m_i) (per mass).
// The fluctuations are computed in two passes (window means first), so a uniform state gives
// exactly zero rather than the round-off of a one-pass variance.
#pragma once

#include <Kokkos_Core.hpp>

#include "kernels/dem/sphere.hpp"
#include "src/core_base/types.hpp"

namespace hdz::analysis {

enum class Normalization : int {
  spec = 0,     ///< 1 / (D N_r sum m_i), as SPEC.md writes it
  per_mass = 1  ///< 1 / (D sum m_i), the conventional per-mass temperature
};

/// Space dimension D of the temperature definition.
constexpr double temperature_dimension = 3.0;

/// Moment of inertia of a solid sphere, I = 2 m r^2 / 5 (kernels/dem/sphere.hpp).
using dem::sphere_inertia;

/// The prefactor C of the temperatures for a window of n grains with total mass sum_m.
KOKKOS_INLINE_FUNCTION double temperature_prefactor(Normalization norm, double n, double sum_m) {
  const double denom =
      norm == Normalization::spec ? temperature_dimension * n * sum_m : temperature_dimension * sum_m;
  return denom > 0.0 ? 1.0 / denom : 0.0;
}

/// Translational part of the modified temperature, from sum_i m_i (|u_i| - <|u|>)^2.
KOKKOS_INLINE_FUNCTION double translational_temperature(Normalization norm, double n, double sum_m,
                                                        double sum_m_du2) {
  return temperature_prefactor(norm, n, sum_m) * sum_m_du2;
}

/// Rotational part, from sum_i I_i (|w_i| - <|w|>)^2.
KOKKOS_INLINE_FUNCTION double rotational_temperature(Normalization norm, double n, double sum_m,
                                                     double sum_i_dw2) {
  return temperature_prefactor(norm, n, sum_m) * sum_i_dw2;
}

/// The modified granular temperature T_s = T_t + T_r.
KOKKOS_INLINE_FUNCTION double modified_granular_temperature(Normalization norm, double n, double sum_m,
                                                            double sum_m_du2, double sum_i_dw2) {
  return temperature_prefactor(norm, n, sum_m) * (sum_m_du2 + sum_i_dw2);
}

}  // namespace hdz::analysis
