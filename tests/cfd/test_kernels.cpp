// Unit tests of the fluid kernels against their closed forms: Herschel–Bulkley apparent
// viscosity (both regularizations), the THINC flux integral, the van Leer upwind derivative and
// its wall ghosts.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "kernels/cfd/herschel_bulkley.hpp"
#include "kernels/cfd/mac_grid.hpp"
#include "kernels/cfd/thinc.hpp"
#include "kernels/cfd/upwind_tvd.hpp"

using namespace hdz::cfd;

TEST(CfdRheology, CappedMatchesHerschelBulkleyAboveTheCap) {
  HerschelBulkley hb;  // SPEC §3 slurry, mu_max = 1600 * 10
  for (double g : {0.1, 1.0, 10.0, 1000.0}) {
    const double mu = apparent_viscosity(hb, g);
    const double ref = std::min(hb.mu_max, (hb.tau0 + hb.kappa * std::pow(g, hb.n)) / g);
    EXPECT_NEAR(mu, ref, 1e-12 * ref) << g;
  }
  // Below the shear rate where the cap bites the fluid is Newtonian with rho nu0.
  EXPECT_DOUBLE_EQ(apparent_viscosity(hb, 1e-4), hb.mu_max);
  EXPECT_DOUBLE_EQ(apparent_viscosity(hb, 0.0), hb.mu_max);
  // Stress tau = mu gdot is the Herschel–Bulkley law once yielded.
  const double g = 50.0;
  EXPECT_NEAR(apparent_viscosity(hb, g) * g, 180.0 + 90.0 * std::pow(g, 0.34), 1e-10);
}

TEST(CfdRheology, PapanastasiouLimits) {
  HerschelBulkley hb;
  hb.reg = Regularization::papanastasiou;
  hb.m = 1000.0;
  // Large m gdot: the exponential has died out, tau -> tau0 + kappa gdot^n.
  const double g = 20.0;
  EXPECT_NEAR(apparent_viscosity(hb, g) * g, hb.tau0 + hb.kappa * std::pow(g, hb.n), 1e-9);
  // gdot -> 0: tau0 m plus the floored power law, continuous through the series branch.
  const double mu0 = hb.tau0 * hb.m + hb.kappa * std::pow(hb.gdot_min, hb.n - 1.0);
  EXPECT_NEAR(apparent_viscosity(hb, 0.0), mu0, 1e-9 * mu0);
  const double gs = 0.9e-9;  // series branch (m gdot < 1e-6) against the closed form
  const double ref =
      hb.tau0 * (1.0 - std::exp(-hb.m * gs)) / gs + hb.kappa * std::pow(hb.gdot_min, hb.n - 1.0);
  EXPECT_NEAR(apparent_viscosity(hb, gs), ref, 1e-7 * ref);
  // Bingham (n = 1): mu = kappa + tau0 (1 - e^{-m g})/g exactly.
  hb.n = 1.0;
  EXPECT_NEAR(apparent_viscosity(hb, 0.01), hb.kappa + hb.tau0 * (1.0 - std::exp(-10.0)) / 0.01, 1e-9);
}

TEST(CfdThinc, FluxIsTheIntegralOfTheTanhProfile) {
  const double beta = 3.5;
  // a = 1/2, rising interface: Xc = 1/2 and the swept integral has a closed form.
  for (double c : {0.1, 0.3, 0.5, 0.9}) {
    auto lc = [](double x) { return std::log(std::cosh(x)); };
    const double ref = 0.5 * (c + (lc(beta * 0.5) - lc(beta * (0.5 - c))) / beta);
    EXPECT_NEAR(thinc_flux(0.0, 0.5, 1.0, c, true, beta), ref, 1e-13) << c;
  }
  // The cell content splits exactly between the two ends: flux(+, c) + flux(-, 1 - c) = a.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  for (int t = 0; t < 1000; ++t) {
    const double a = U(rng), lo = U(rng) * a, hi = a + U(rng) * (1.0 - a), c = U(rng);
    const double fp = thinc_flux(lo, a, hi, c, true, beta);
    const double fm = thinc_flux(lo, a, hi, 1.0 - c, false, beta);
    EXPECT_NEAR(fp + fm, a, 1e-12);
    // Bounded: the upwind cell can neither give more than it has nor keep more than fits.
    EXPECT_LE(fp, std::min(a, c) + 1e-15);
    EXPECT_GE(fp, std::max(0.0, a - (1.0 - c)) - 1e-15);
  }
  // Whole cell swept: the flux is the cell value.
  EXPECT_NEAR(thinc_flux(0.0, 0.3, 1.0, 1.0, true, beta), 0.3, 1e-13);
  // Non-monotone or full cells fall back to the donor value.
  EXPECT_DOUBLE_EQ(thinc_flux(0.6, 0.4, 0.6, 0.2, true, beta), 0.4 * 0.2);
  EXPECT_DOUBLE_EQ(thinc_flux(1.0, 1.0, 1.0, 0.2, true, beta), 0.2);
}

TEST(CfdUpwind, ExactForLinearAndMonotoneAtExtrema) {
  const double h = 0.1;
  for (double a : {1.0, -1.0}) {
    // q = 3x: both upwind directions exact.
    EXPECT_NEAR(upwind_derivative(a, -0.6, -0.3, 0.0, 0.3, 0.6, h), 3.0, 1e-12);
  }
  // At a local maximum the limited slope is zero: the derivative is the first-order one.
  // up = q0 (slope limited to zero), down = q_{-1} + (q_{-1} - q_{-2})/2 = 0.75.
  EXPECT_NEAR(upwind_derivative(1.0, 0.0, 0.5, 1.0, 0.5, 0.0, h), (1.0 - 0.75) / h, 1e-12);
  EXPECT_NEAR(van_leer(1.0, 3.0), 1.5, 1e-15);
  EXPECT_EQ(van_leer(1.0, -3.0), 0.0);
}

// Couette profile u = U z between a wall (z = 0) and the lid (z = 1, velocity U): the mirror
// ghosts of both neighbours on either side are exact for a linear profile, so the MUSCL
// derivative du/dz is exact in every row, the two next to each wall included, for either sign of
// the advecting velocity. (With the first neighbour standing in for the second behind a wall,
// the first and second rows were off by up to 50%.)
TEST(CfdUpwind, WallGhostsKeepALinearProfileExact) {
  MacGrid g;
  g.n[0] = 2;
  g.n[1] = 1;
  g.n[2] = 6;
  g.h[2] = 1.0 / g.n[2];
  g.periodic[0] = g.periodic[1] = true;
  g.top_open = false;
  const double U = 0.8;
  g.lid[0] = U;
  Kokkos::View<double***, Kokkos::HostSpace> q("q", g.nface(0, 0), g.nface(0, 1), g.nface(0, 2));
  Kokkos::View<int***, Kokkos::HostSpace> m("m", g.nface(0, 0), g.nface(0, 1), g.nface(0, 2));
  for (int i = 0; i < g.nface(0, 0); ++i)
    for (int k = 0; k < g.nface(0, 2); ++k) {
      q(i, 0, k) = U * (k + 0.5) * g.h[2];
      m(i, 0, k) = face_unknown;
    }
  for (int k = 0; k < g.n[2]; ++k)
    for (double a : {1.0, -1.0}) {
      const double q0 = q(0, 0, k);
      const double qm1 = face_neighbor(g, q, m, 0, 2, 0, 0, k, -1, q0);
      const double qp1 = face_neighbor(g, q, m, 0, 2, 0, 0, k, +1, q0);
      const double qm2 = face_neighbor2(g, q, m, 0, 2, 0, 0, k, -1, q0);
      const double qp2 = face_neighbor2(g, q, m, 0, 2, 0, 0, k, +1, q0);
      EXPECT_NEAR(upwind_derivative(a, qm2, qm1, q0, qp1, qp2, g.h[2]), U, 1e-12)
          << "row " << k << " a " << a;
    }
}
