// Lid-driven cavity against the centreline tables of Ghia, Ghia & Shin (1982), J. Comput. Phys.
// 48:387–411, Tables I and II (129 x 129 grid). hdz frame: the cavity is the x–z plane (one
// periodic cell across y), the lid is the top wall moving with u = 1; Ghia's y is our z, their v
// our w. The error is the largest difference over Ghia's 17 centreline points (u on x = 0.5,
// v on z = 0.5, linear interpolation between the face samples and the wall values).
// Re = 100 at 32 x 32 and 16 x 16 (t = 10; the error against Ghia and its order between the two
// grids) and Re = 1000 at 48 x 48 (t = 40) run in CI.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "src/cfd/fluid_solver.hpp"

using namespace hdz::cfd;

namespace {

// Ghia et al. (1982) Table I: u along the vertical centre line x = 0.5.
const double ghia_y[17] = {1.0000, 0.9766, 0.9688, 0.9609, 0.9531, 0.8516, 0.7344, 0.6172, 0.5000,
                           0.4531, 0.2813, 0.1719, 0.1016, 0.0703, 0.0625, 0.0547, 0.0000};
const double ghia_u100[17] = {1.00000,  0.84123,  0.78871,  0.73722,  0.68717,  0.23151,
                              0.00332,  -0.13641, -0.20581, -0.21090, -0.15662, -0.10150,
                              -0.06434, -0.04775, -0.04192, -0.03717, 0.00000};
const double ghia_u1000[17] = {1.00000,  0.65928,  0.57492,  0.51117,  0.46604,  0.33304,
                               0.18719,  0.05702,  -0.06080, -0.10648, -0.27805, -0.38289,
                               -0.29730, -0.22220, -0.20196, -0.18109, 0.00000};
// Table II: v along the horizontal centre line y = 0.5.
const double ghia_x[17] = {1.0000, 0.9688, 0.9609, 0.9531, 0.9453, 0.9063, 0.8594, 0.8047, 0.5000,
                           0.2344, 0.2266, 0.1563, 0.0938, 0.0781, 0.0703, 0.0625, 0.0000};
const double ghia_v100[17] = {0.00000,  -0.05906, -0.07391, -0.08864, -0.10313, -0.16914,
                              -0.22445, -0.24533, 0.05454,  0.17527,  0.17507,  0.16077,
                              0.12317,  0.10890,  0.10091,  0.09233,  0.00000};
const double ghia_v1000[17] = {0.00000,  -0.21388, -0.27669, -0.33714, -0.39188, -0.51550,
                               -0.42665, -0.31966, 0.02526,  0.32235,  0.33075,  0.37095,
                               0.32627,  0.30353,  0.29012,  0.28124,  0.00000};

// Linear interpolation of samples f at positions (q + 0.5) h, with the wall values at 0 and 1.
double interp(const std::vector<double>& f, double x, double lo, double hi) {
  const int n = int(f.size());
  const double h = 1.0 / n;
  const double s = x / h - 0.5;
  if (s <= 0.0) return lo + (f[0] - lo) * (x / (0.5 * h));
  if (s >= n - 1) return f[n - 1] + (hi - f[n - 1]) * ((x - (n - 0.5) * h) / (0.5 * h));
  const int q = int(s);
  return f[q] + (f[q + 1] - f[q]) * (s - q);
}

struct CavityError {
  double u = 0, v = 0;  // max |u - u_Ghia| on x = 0.5, max |v - v_Ghia| on z = 0.5
};

CavityError cavity(double re, int n, double t_end, const double* gu, const double* gv) {
  FluidParams p;
  p.n[0] = n;
  p.n[1] = 1;
  p.n[2] = n;
  p.length[0] = 1.0;
  p.length[1] = 1.0 / n;
  p.length[2] = 1.0;
  p.periodic_y = true;
  p.top_open = false;
  p.lid_velocity[0] = 1.0;
  p.gravity[0] = p.gravity[1] = p.gravity[2] = 0.0;
  p.rho_slurry = 1.0;
  p.slurry.tau0 = 0.0;
  p.slurry.kappa = 1.0 / re;  // Newtonian, mu = U L / Re
  p.slurry.n = 1.0;
  p.slurry.mu_max = 1e30;
  p.cfl = 0.5;
  p.dt_max = 0.05;
  p.poisson_rtol = 1e-8;
  p.viscous_rtol = 1e-8;
  FluidSolver s(p);
  s.fill_slurry();
  while (s.time() < t_end) s.step(std::min(s.stable_dt(), t_end - s.time() + 1e-12));
  // u on the faces x = 0.5 (face index n/2), w on the faces z = 0.5.
  auto hu = Kokkos::create_mirror_view(s.velocity(0));
  auto hw = Kokkos::create_mirror_view(s.velocity(2));
  Kokkos::deep_copy(hu, s.velocity(0));
  Kokkos::deep_copy(hw, s.velocity(2));
  std::vector<double> u(n), w(n);
  for (int q = 0; q < n; ++q) {
    u[q] = hu(n / 2, 0, q);
    w[q] = hw(q, 0, n / 2);
  }
  double eu = 0.0, ev = 0.0;
  for (int q = 0; q < 17; ++q) {
    eu = std::max(eu, std::fabs(interp(u, ghia_y[q], 0.0, 1.0) - gu[q]));
    ev = std::max(ev, std::fabs(interp(w, ghia_x[q], 0.0, 0.0) - gv[q]));
  }
  std::printf("[cavity Re=%g %dx%d t=%g] max |u - Ghia| = %.4f, max |v - Ghia| = %.4f (lid speed 1)\n", re, n,
              n, s.time(), eu, ev);
  return {eu, ev};
}

}  // namespace

// Re = 100 at 32 x 32 and 16 x 16, t = 10, against the 129 x 129 reference. Measured
// (max |u - u_G| / max |v - v_G|): 16^2 0.0275 / 0.0361, 32^2 0.0037 / 0.0034 (at t = 20:
// 0.0272 / 0.0353 and 0.0029 / 0.0044, so t = 10 leaves about 1e-3 of the spin-up; 64^2 at t = 10
// gives 0.0033 / 0.0070: below 32^2 the comparison sits at the level of that transient and of the
// reference's own accuracy, so the order is taken between 16^2 and 32^2).
// - 32^2: within 0.0045, about 1e-3 above the measured errors (the transient left at t = 10).
// - 16^2 -> 32^2: the error falls at least as fast as second order (log2 of the ratio > 1.8;
//   measured 2.9 / 3.4, the coarse grid still pre-asymptotic near the lid corners). A first-order
//   step anywhere (the advection limiter, a wall closure) halves the error per refinement and
//   fails here.
TEST(CfdCavity, Re100) {
  const CavityError f = cavity(100.0, 32, 10.0, ghia_u100, ghia_v100);
  const CavityError c = cavity(100.0, 16, 10.0, ghia_u100, ghia_v100);
  std::printf("[cavity Re=100] observed order 16 -> 32 against Ghia: u %.2f, v %.2f\n", std::log2(c.u / f.u),
              std::log2(c.v / f.v));
  EXPECT_LT(f.u, 0.0045);
  EXPECT_LT(f.v, 0.0045);
  EXPECT_GT(std::log2(c.u / f.u), 1.8);
  EXPECT_GT(std::log2(c.v / f.v), 1.8);
}

// Re = 1000, measured near the steady state (max |u - u_G| / max |v - v_G|; t = 60 at 32^2 and
// 48^2, t = 50 at 64^2, where the centreline changes by < 3e-3 per 10 time units):
//   32^2 0.155 / 0.171, 48^2 0.065 / 0.064, 64^2 0.033 / 0.027;
//   order 2.2 / 2.4 (32 -> 48) and 2.3 / 3.1 (48 -> 64): the resolution error of a second-order
//   scheme, largest in the bottom and right-wall boundary layers (y = 0.1016, x = 0.9453).
// At 48^2 the flow at t = 40 is within 0.003 of its steady centreline (0.067 / 0.065 at t = 40).
// 0.08 is that measured resolution error of 48^2 with a fifth for margin. (Before the wall
// ghosts of the second MUSCL neighbour were fixed the same case gave 0.133 / 0.172 steady and
// 0.159 / 0.179 at t = 40: a first-order upwind step in the first cell off every wall.)
TEST(CfdCavity, Re1000Reduced) {
  const CavityError e = cavity(1000.0, 48, 40.0, ghia_u1000, ghia_v1000);
  EXPECT_LT(e.u, 0.08);
  EXPECT_LT(e.v, 0.08);
}
