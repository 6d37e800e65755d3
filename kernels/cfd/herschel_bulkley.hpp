// Herschel–Bulkley apparent viscosity tau = tau0 + kappa gdot^n (SPEC §3) with the two
// regularizations hdz offers: the capped apparent viscosity of OpenFOAM's `HerschelBulkley`
// viscosity model (mu = min(rho nu0, (tau0 + kappa gdot^n)/gdot)) and Papanastasiou (1987),
// mu = tau0 (1 - exp(-m gdot))/gdot + kappa max(gdot, gdot_min)^(n-1).
#pragma once

#include <Kokkos_Core.hpp>

#include "src/core_base/types.hpp"

namespace hdz::cfd {

enum class Regularization : int { capped = 0, papanastasiou = 1 };

struct HerschelBulkley {
  double tau0 = 180.0;     // yield stress [Pa]
  double kappa = 90.0;     // consistency [Pa s^n]
  double n = 0.34;         // flow index
  double mu_max = 1.6e4;   // capped: rho nu0 [Pa s] (nu0 = 10 m^2/s at rho = 1600)
  double m = 1000.0;       // Papanastasiou exponent [s]
  double gdot_min = 1e-3;  // Papanastasiou: floor of gdot in the power-law term [1/s]
  Regularization reg = Regularization::capped;
};

/// Apparent (dynamic) viscosity at shear rate gdot = sqrt(2 D:D) >= 0.
KOKKOS_INLINE_FUNCTION double apparent_viscosity(const HerschelBulkley& hb, double gdot) {
  if (hb.reg == Regularization::capped) {
    // OpenFOAM: min(nu0, (tau0 + k sr^n) / max(sr, vSmall)).
    const double g = gdot > 1e-300 ? gdot : 1e-300;
    const double mu = (hb.tau0 + hb.kappa * math::pow(g, hb.n)) / g;
    return mu < hb.mu_max ? mu : hb.mu_max;
  }
  // Papanastasiou: (1 - e^{-m g})/g -> m as g -> 0; the series keeps it exact in floating point.
  const double x = hb.m * gdot;
  const double yield = x < 1e-6 ? hb.tau0 * hb.m * (1.0 - 0.5 * x) : hb.tau0 * (1.0 - math::exp(-x)) / gdot;
  const double g = gdot > hb.gdot_min ? gdot : hb.gdot_min;
  return yield + hb.kappa * math::pow(g, hb.n - 1.0);
}

}  // namespace hdz::cfd
