// Plane Poiseuille flow driven by a body force between no-slip plates (periodic in x and y):
// Newtonian, Bingham and Herschel–Bulkley against the analytic profile (plug half-width
// y0 = tau0/G and plug velocity), L2 error and observed order on three grids. The steady state is
// reached by the implicit viscous step with a large dt (each step is one Picard iteration of the
// lagged apparent viscosity); the capped regularization with mu_max = 1e3 Pa s (1e4 times the
// sheared viscosity) moves the plug by G y0^2/(2 mu_max) = 5e-6 m/s, far below the grid error.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "src/cfd/fluid_solver.hpp"
#include "tests/cfd/fluid_scenes.hpp"

using namespace hdz::cfd;

namespace {

constexpr double G = 1.0;   // body force rho g_x [Pa/m], rho = 1
constexpr double H = 1.0;   // gap
constexpr double hh = 0.5;  // half gap

struct Law {
  double tau0, kappa, n;
};

// Analytic velocity at distance y from the centre line.
double exact(const Law& L, double y) {
  y = std::fabs(y);
  if (L.tau0 == 0.0 && L.n == 1.0) return G * (hh * hh - y * y) / (2.0 * L.kappa);
  const double y0 = L.tau0 / G;
  const double e = (L.n + 1.0) / L.n;
  const double c = L.n / (L.n + 1.0) * std::pow(1.0 / L.kappa, 1.0 / L.n) / G;
  const double ys = std::max(y, y0);
  return c * (std::pow(G * hh - L.tau0, e) - std::pow(G * ys - L.tau0, e));
}

struct Result {
  double l2 = 0, plug_u = 0, plug_half_width = 0;
  int steps = 0;
};

Result solve(const Law& L, int nz) {
  FluidParams p;
  p.n[0] = 2;
  p.n[1] = 1;
  p.n[2] = nz;
  p.length[0] = 2.0 * H / nz;
  p.length[1] = H / nz;
  p.length[2] = H;
  p.periodic_x = p.periodic_y = true;
  p.top_open = false;
  p.gravity[0] = G;
  p.gravity[1] = p.gravity[2] = 0.0;
  p.rho_slurry = 1.0;
  p.slurry.tau0 = L.tau0;
  p.slurry.kappa = L.kappa;
  p.slurry.n = L.n;
  p.slurry.reg = Regularization::capped;
  p.slurry.mu_max = 1e3;
  p.viscous_rtol = 1e-11;
  FluidSolver s(p);
  s.fill_slurry();
  Result r;
  std::vector<double> u;
  long its = 0;
  r.steps = test_scenes::step_to_steady(s, 10.0, 4000, u, its);
  std::printf("  nz %d: %d steps, %.1f CG iterations per step\n", nz, r.steps, double(its) / r.steps);
  const double dz = H / nz;
  double e2 = 0.0, umax = exact(L, 0.0);
  int plug = 0;
  for (int k = 0; k < nz; ++k) {
    const double z = (k + 0.5) * dz;
    const double d = u[k] - exact(L, z - hh);  // cell (0,0,k)
    e2 += d * d;
    // Unyielded edges: the shear rate of the regularized plug is below tau0/mu_max = 1e-4/s,
    // the sheared layer one cell off the yield surface already has gdot ~ 0.1/s.
    if (L.tau0 > 0.0 && k + 1 < nz && std::fabs(u[k + 1] - u[k]) / dz < 1e-2) ++plug;
  }
  r.l2 = std::sqrt(e2 / nz) / umax;
  r.plug_u = 0.5 * (u[nz / 2 - 1] + u[nz / 2]);
  r.plug_half_width = 0.5 * plug * dz;
  return r;
}

void convergence(const char* name, const Law& L, double min_order, double plug_tol) {
  Result r[3];
  const int n[3] = {16, 32, 64};
  for (int g = 0; g < 3; ++g) r[g] = solve(L, n[g]);
  const double o1 = std::log2(r[0].l2 / r[1].l2), o2 = std::log2(r[1].l2 / r[2].l2);
  std::printf(
      "[poiseuille %s] L2/umax = %.3e %.3e %.3e  order %.2f %.2f  plug u %.6f (exact %.6f) "
      "half-width %.4f (exact %.4f)  steps %d %d %d\n",
      name, r[0].l2, r[1].l2, r[2].l2, o1, o2, r[2].plug_u, exact(L, 0.0), r[2].plug_half_width, L.tau0 / G,
      r[0].steps, r[1].steps, r[2].steps);
  EXPECT_GT(o2, min_order);
  EXPECT_LT(r[2].l2, 1e-2);
  EXPECT_NEAR(r[2].plug_u, exact(L, 0.0), plug_tol * exact(L, 0.0));
  if (L.tau0 > 0.0) {
    EXPECT_NEAR(r[2].plug_half_width, L.tau0 / G, 1.0 / 64);  // the yield surface within one cell
  }
}

}  // namespace

// Second order: the three-point stencil with the mirror ghost at the wall is O(h^2).
TEST(CfdPoiseuille, Newtonian) { convergence("newtonian", {0.0, 0.1, 1.0}, 1.8, 2e-3); }

// The yield surface is a jump of the second derivative: the truncation error is O(1) in the one
// cell that straddles it and O(h^2) elsewhere, so the asymptotic L2 order is 1 (first order
// through the O(h) Green's-function weight of that cell), with order 2 pre-asymptotically.
// The test asserts first order; the measured orders are printed (and reported in docs/cfd.md).
TEST(CfdPoiseuille, Bingham) { convergence("bingham", {0.1, 0.1, 1.0}, 1.0, 5e-3); }
TEST(CfdPoiseuille, HerschelBulkley) { convergence("herschel-bulkley", {0.1, 0.1, 0.5}, 1.0, 5e-3); }
