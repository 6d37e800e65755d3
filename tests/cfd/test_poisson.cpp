// The multigrid-preconditioned CG pressure solver: a manufactured discrete solution is recovered
// (Dirichlet top and the singular all-Neumann case), with a large density jump, in few iterations.
#include <gtest/gtest.h>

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

}  // namespace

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
