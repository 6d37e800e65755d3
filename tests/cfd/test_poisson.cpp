// The multigrid-preconditioned CG pressure solver: a manufactured discrete solution is recovered
// (Dirichlet top and the singular all-Neumann case), with a large density jump, in few iterations;
// and the operator and the solve against an analytic solution of -div(beta grad phi) = f with a
// smoothly varying beta, converging at second order between two grids.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "src/cfd/poisson_mg.hpp"

using namespace hdz::cfd;

namespace {

// Fill beta = 1/rho with a 1000:1 density jump at z = 0.4 and zero-flux boundary faces.
void fill_beta(PoissonMG& mg, const MacGrid& g) {
  for (int d = 0; d < 3; ++d) {
    auto b = Kokkos::create_mirror_view(mg.beta(d));
    for (std::size_t i = 0; i < b.extent(0); ++i)
      for (std::size_t j = 0; j < b.extent(1); ++j)
        for (std::size_t k = 0; k < b.extent(2); ++k) {
          const std::size_t I[3] = {i, j, k};
          const bool boundary = !g.periodic[d] && (I[d] == 0 || int(I[d]) == g.n[d]);
          const bool top = d == 2 && int(k) == g.n[2];
          const double z = (k + (d == 2 ? 0.0 : 0.5)) * g.h[2];
          const double beta = z < 0.4 ? 1.0 / 1000.0 : 1.0;
          b(i, j, k) = (boundary && !(top && g.top_open)) ? 0.0 : beta;
        }
    Kokkos::deep_copy(mg.beta(d), b);
  }
  mg.update_coefficients();
}

double run_case(bool dirichlet, int* iters, int nx = 32, int ny = 8, int nz = 24, int* levels = nullptr) {
  MacGrid g;
  g.n[0] = nx;
  g.n[1] = ny;
  g.n[2] = nz;
  for (int d = 0; d < 3; ++d) g.h[d] = 1.0 / 32;
  g.top_open = dirichlet;
  PoissonMG mg;
  mg.allocate(g, dirichlet);
  EXPECT_GE(mg.n_levels(), 3);
  if (levels) *levels = mg.n_levels();
  fill_beta(mg, g);
  Field3<> xe("xe", nx, ny, nz), x("x", nx, ny, nz), b("b", nx, ny, nz);
  auto h = Kokkos::create_mirror_view(xe);
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j)
      for (int k = 0; k < nz; ++k) h(i, j, k) = std::sin(0.3 * i + 0.1 * k) + 0.01 * j * k;
  Kokkos::deep_copy(xe, h);
  mg.apply(xe, b);
  const PoissonStats st = mg.solve(x, b, 1e-10, 0.0, 200);
  *iters = st.iterations;
  // Compare up to the constant of the singular case.
  auto hx = Kokkos::create_mirror_view(x);
  Kokkos::deep_copy(hx, x);
  double mean_d = 0.0;
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j)
      for (int k = 0; k < nz; ++k) mean_d += (hx(i, j, k) - h(i, j, k)) / (double(nx) * ny * nz);
  if (dirichlet) mean_d = 0.0;
  double err = 0.0, ref = 0.0;
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j)
      for (int k = 0; k < nz; ++k) {
        err = std::fmax(err, std::fabs(hx(i, j, k) - h(i, j, k) - mean_d));
        ref = std::fmax(ref, std::fabs(h(i, j, k)));
      }
  return err / ref;
}

// The analytic case on [0,1] x [0,0.5] x [0,0.75]: phi = cos(a x) cos(b y) cos(c z) with
// a = pi, b = 2 pi (zero normal derivative on every wall) and c = 4 pi / 3 (zero-flux bed and top)
// or c = 2 pi / 3 (phi = 0 on an open top z = 0.75); beta = 1 + 0.5 sin(2 pi x) cos(pi y) + 0.3 z,
// so grad beta . grad phi brings every first derivative in. f = -div(beta grad phi) =
// -(beta lap phi + grad beta . grad phi), evaluated at the cell centres.
struct Analytic {
  double a = M_PI, b = 2.0 * M_PI, c = 4.0 * M_PI / 3.0;
  double beta(double x, double y, double z) const {
    return 1.0 + 0.5 * std::sin(2 * M_PI * x) * std::cos(M_PI * y) + 0.3 * z;
  }
  double phi(double x, double y, double z) const {
    return std::cos(a * x) * std::cos(b * y) * std::cos(c * z);
  }
  double f(double x, double y, double z) const {
    const double cx = std::cos(a * x), cy = std::cos(b * y), cz = std::cos(c * z);
    const double px = -a * std::sin(a * x) * cy * cz, py = -b * cx * std::sin(b * y) * cz,
                 pz = -c * cx * cy * std::sin(c * z);
    const double lap = -(a * a + b * b + c * c) * cx * cy * cz;
    const double bx = M_PI * std::cos(2 * M_PI * x) * std::cos(M_PI * y),
                 by = -0.5 * M_PI * std::sin(2 * M_PI * x) * std::sin(M_PI * y), bz = 0.3;
    return -(beta(x, y, z) * lap + bx * px + by * py + bz * pz);
  }
};

struct AnalyticErrors {
  double op = 0;   // max |A phi_h - f| / max |f| over the cells
  double sol = 0;  // max |x - phi| / max |phi| after solving A x = f (up to the constant if singular)
  int iterations = 0;
};

// Grid of m x m/2 x 3m/4 cells of size 1/m. The operator is checked on the Neumann (singular)
// configuration only: at a Dirichlet face the mirror ghost is first order in the operator (an
// O(h) truncation error in the top row that the solution error does not show); the solution is
// checked on both.
AnalyticErrors analytic_case(int m, bool dirichlet) {
  Analytic an;
  if (dirichlet) an.c = 2.0 * M_PI / 3.0;
  MacGrid g;
  g.n[0] = m;
  g.n[1] = m / 2;
  g.n[2] = 3 * m / 4;
  for (int d = 0; d < 3; ++d) g.h[d] = 1.0 / m;
  g.top_open = dirichlet;
  PoissonMG mg;
  mg.allocate(g, dirichlet);
  for (int d = 0; d < 3; ++d) {  // beta on the face centres (the boundary faces are the solver's)
    auto bh = Kokkos::create_mirror_view(mg.beta(d));
    for (std::size_t i = 0; i < bh.extent(0); ++i)
      for (std::size_t j = 0; j < bh.extent(1); ++j)
        for (std::size_t k = 0; k < bh.extent(2); ++k) {
          const double x = (i + (d == 0 ? 0.0 : 0.5)) * g.h[0], y = (j + (d == 1 ? 0.0 : 0.5)) * g.h[1],
                       z = (k + (d == 2 ? 0.0 : 0.5)) * g.h[2];
          bh(i, j, k) = an.beta(x, y, z);
        }
    Kokkos::deep_copy(mg.beta(d), bh);
  }
  mg.update_coefficients();
  const int nx = g.n[0], ny = g.n[1], nz = g.n[2];
  Field3<> ph("phi", nx, ny, nz), ap("Aphi", nx, ny, nz), x("x", nx, ny, nz), b("f", nx, ny, nz);
  auto hp = Kokkos::create_mirror_view(ph), hb = Kokkos::create_mirror_view(b);
  double fmean = 0.0;
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j)
      for (int k = 0; k < nz; ++k) {
        const double cx = (i + 0.5) * g.h[0], cy = (j + 0.5) * g.h[1], cz = (k + 0.5) * g.h[2];
        hp(i, j, k) = an.phi(cx, cy, cz);
        hb(i, j, k) = an.f(cx, cy, cz);
        fmean += hb(i, j, k) / (double(nx) * ny * nz);
      }
  Kokkos::deep_copy(ph, hp);
  AnalyticErrors e;
  if (!dirichlet) {
    mg.apply(ph, ap);
    auto ha = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), ap);
    double fmax = 0.0;
    for (int i = 0; i < nx; ++i)
      for (int j = 0; j < ny; ++j)
        for (int k = 0; k < nz; ++k) {
          e.op = std::max(e.op, std::fabs(ha(i, j, k) - hb(i, j, k)));
          fmax = std::max(fmax, std::fabs(hb(i, j, k)));
        }
    e.op /= fmax;
    // The sampled f integrates to zero only up to the quadrature error: the singular system is
    // solvable for f minus its mean (what the projection's divergence always satisfies).
    for (int i = 0; i < nx; ++i)
      for (int j = 0; j < ny; ++j)
        for (int k = 0; k < nz; ++k) hb(i, j, k) -= fmean;
  }
  Kokkos::deep_copy(b, hb);
  const PoissonStats st = mg.solve(x, b, 1e-12, 0.0, 200);
  e.iterations = st.iterations;
  auto hx = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), x);
  double mean_d = 0.0;
  if (!dirichlet)
    for (int i = 0; i < nx; ++i)
      for (int j = 0; j < ny; ++j)
        for (int k = 0; k < nz; ++k) mean_d += (hx(i, j, k) - hp(i, j, k)) / (double(nx) * ny * nz);
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j)
      for (int k = 0; k < nz; ++k) e.sol = std::max(e.sol, std::fabs(hx(i, j, k) - hp(i, j, k) - mean_d));
  return e;  // max |phi| = 1
}

}  // namespace

// The operator's truncation error against the analytic f, and the solution's error against the
// analytic phi, at 16 and 32 cells per unit length: both fall by about 4 (second order).
// Measured (relative to max |f| and max |phi| = 1): operator 1.10e-2 -> 2.74e-3 (order 2.00);
// solution, all Neumann 1.08e-2 -> 2.74e-3 (1.98), Dirichlet top 1.37e-2 -> 3.45e-3 (1.99), in
// 9-10 PCG iterations to 1e-12. Bounds: order above 1.9 and the fine grid within 10 % of its
// measured error (a first-order face coefficient or a misplaced mirror ghost fails both).
TEST(CfdPoisson, OperatorAndSolveConvergeAtSecondOrderToAnAnalyticSolution) {
  for (bool dirichlet : {false, true}) {
    const AnalyticErrors c = analytic_case(16, dirichlet), f = analytic_case(32, dirichlet);
    if (dirichlet)
      std::printf(
          "[poisson analytic, Dirichlet top] solution %.3e -> %.3e (order %.2f), %d / %d iterations\n", c.sol,
          f.sol, std::log2(c.sol / f.sol), c.iterations, f.iterations);
    else
      std::printf(
          "[poisson analytic, all Neumann] operator %.3e -> %.3e (order %.2f), solution %.3e -> %.3e "
          "(order %.2f), %d / %d iterations\n",
          c.op, f.op, std::log2(c.op / f.op), c.sol, f.sol, std::log2(c.sol / f.sol), c.iterations,
          f.iterations);
    if (!dirichlet) {
      EXPECT_GT(std::log2(c.op / f.op), 1.9);
      EXPECT_LT(f.op, 3.0e-3);
    }
    EXPECT_GT(std::log2(c.sol / f.sol), 1.9);
    EXPECT_LT(f.sol, dirichlet ? 3.8e-3 : 3.0e-3);
    EXPECT_LE(f.iterations, 15);
  }
}

TEST(CfdPoisson, RecoversManufacturedSolutionDirichletTop) {
  int it = 0;
  const double err = run_case(true, &it);
  // Residual reduced by 1e-10 on a 1000:1 coefficient jump: the solution error stays below
  // cond(A) * 1e-10; 1e-6 leaves room for the condition number (~1e4 here) without being loose.
  EXPECT_LT(err, 1e-6);
  EXPECT_LE(it, 40) << "the V-cycle should make PCG grid-independent-ish";
}

TEST(CfdPoisson, RecoversManufacturedSolutionSingular) {
  int it = 0;
  const double err = run_case(false, &it);
  EXPECT_LT(err, 1e-6);
  EXPECT_LE(it, 40);
}

// Odd extents coarsen too ((n + 1)/2, the last coarse cell with one child): the reduced wet case's
// channel grid, 99 x 5 x 36, keeps the iteration count of the even grid. Before, odd axes did not
// coarsen, the hierarchy stopped at 99 x 5 x 9 and the solve took about three times as many
// iterations (33 against 12 per projection on that run).
TEST(CfdPoisson, OddExtentsCoarsenAndKeepTheIterationCount) {
  for (bool dirichlet : {true, false}) {
    int it = 0, levels = 0;
    const double err = run_case(dirichlet, &it, 99, 5, 36, &levels);
    std::printf("99 x 5 x 36, %s: %d levels, %d PCG iterations to 1e-10, error %.2e\n",
                dirichlet ? "Dirichlet top" : "singular", levels, it, err);
    EXPECT_LT(err, 1e-6);
    EXPECT_GE(levels, 5);  // 99x5x36 -> 50x3x18 -> 25x2x9 -> 13x2x5 -> 7x2x3 (42 cells)
    EXPECT_LE(it, 30);
  }
}
