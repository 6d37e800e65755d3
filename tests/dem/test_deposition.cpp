// Sample generation: reproducible from the seed, the requested mass fractions, a loose packing
// at rest inside the box.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "src/dem/deposition.hpp"

namespace hdz {
namespace dem {
namespace {

DepositionParams params(std::uint64_t seed) {
  DepositionParams p;
  p.lo = Vec3{0, 0, 0};
  p.hi = Vec3{0.03, 0.03, 0.05};
  p.radii = {0.0015, 0.003};
  p.mass_fractions = {0.15, 0.85};  // B1-like mass fractions, size ratio 2
  p.solid_volume = 1.2e-5;
  p.seed = seed;
  p.max_time = 0.3;
  p.ke_stop = 1e-9;
  return p;
}

TEST(Deposition, ReproducibleMassFractionsAtRest) {
  DepositionReport rep;
  const HostGrains a = generate_deposition(params(3), &rep);
  const HostGrains b = generate_deposition(params(3));
  const HostGrains c = random_insertion(params(4), 0.1);
  ASSERT_EQ(a.n_owned, b.n_owned);
  EXPECT_EQ(std::memcmp(a.x.data(), b.x.data(), sizeof(double) * 3 * a.n_owned), 0);
  EXPECT_NE(std::memcmp(a.x.data(), c.x.data(), sizeof(double) * 3 * std::min(a.n_owned, c.n_owned)), 0);
  // Counts from the mass fractions: n_k = V w_k / (4/3 pi r_k^3), rounded.
  const int n_small = static_cast<int>(std::lround(1.2e-5 * 0.15 / (4.0 / 3.0 * M_PI * 3.375e-9)));
  const int n_large = static_cast<int>(std::lround(1.2e-5 * 0.85 / (4.0 / 3.0 * M_PI * 27e-9)));
  EXPECT_EQ(rep.count_per_radius[0], n_small);
  EXPECT_EQ(rep.count_per_radius[1], n_large);
  double ms = 0, mt = 0;
  for (int i = 0; i < a.n_owned; ++i) {
    mt += a.m(i);
    if (a.r(i) == 0.0015) ms += a.m(i);
    EXPECT_GE(a.x(i, 0), -0.01 * a.r(i));
    EXPECT_LE(a.x(i, 0), 0.03 + 0.01 * a.r(i));
    EXPECT_GE(a.x(i, 2), a.r(i) * 0.95);
  }
  // the rounding of the counts moves the fraction by < 1 small grain's mass
  EXPECT_NEAR(ms / mt, 0.15, 0.01);
  // The column (inserted at 0.30) collapsed to a packing: bulk solid fraction below 80 % of the
  // height above 0.45 even with the loose wall layers of a box 5 large grains wide, and below
  // random close packing (0.66).
  EXPECT_GT(rep.solid_fraction, 0.45);
  EXPECT_LT(rep.solid_fraction, 0.66);
  EXPECT_LT(rep.max_overlap, 0.02);
  std::printf(
      "deposition: %d grains, %.3f s simulated in %d steps, %.2f s wall, phi %.3f, max overlap %.4f\n",
      rep.n_grains, rep.settle_time, rep.steps, rep.wall_seconds, rep.solid_fraction, rep.max_overlap);
}

}  // namespace
}  // namespace dem
}  // namespace hdz
