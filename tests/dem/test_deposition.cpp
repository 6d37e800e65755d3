// Sample generation: reproducible from the seed, the requested mass fractions, a loose packing
// at rest inside the box.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "src/dem/dem_solver.hpp"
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

// A denser insertion (a shorter column) falls a shorter distance, to a packing of about the
// same solid fraction (measured on the 64,009-grain B1-like sample: 0.582 from 0.30,
// see docs/dem.md).
TEST(Deposition, DenserInsertionGivesASimilarPacking) {
  DepositionParams p = params(7);
  DepositionReport loose, dense;
  generate_deposition(p, &loose);
  p.phi_insert = 0.40;
  const HostGrains g = generate_deposition(p, &dense);
  EXPECT_EQ(dense.n_grains, loose.n_grains);
  // (Here the settling ends on the tight ke_stop, not on the fall: the step counts are alike.)
  // The insertion at 0.40 places every grain without overlap.
  const HostGrains ins = random_insertion(p, 1.2e-5 / (0.40 * 0.03 * 0.03));  // column top
  for (int i = 0; i < ins.n_owned; ++i)
    for (int j = i + 1; j < ins.n_owned; ++j) {
      double d2 = 0;
      for (int d = 0; d < 3; ++d) d2 += (ins.x(i, d) - ins.x(j, d)) * (ins.x(i, d) - ins.x(j, d));
      ASSERT_GE(d2, (ins.r(i) + ins.r(j)) * (ins.r(i) + ins.r(j)));
    }
  // a box 5 large grains wide: the bulk fraction of ~800 grains scatters by ~0.01 from seed to seed
  EXPECT_NEAR(dense.solid_fraction, loose.solid_fraction, 0.03);
  EXPECT_LT(dense.max_overlap, 0.02);
  for (int i = 0; i < g.n_owned; ++i) EXPECT_GE(g.x(i, 2), g.r(i) * 0.95);
  std::printf("insertion at 0.30: %d steps, phi %.3f; at 0.40: %d steps, phi %.3f\n", loose.steps,
              loose.solid_fraction, dense.steps, dense.solid_fraction);
}

// Mean kinetic energy per grain after `time` at stiffness E with the deposition box's walls and
// gravity: what a run at that stiffness sees in its first steps.
double kinetic_after(const HostGrains& g0, const DepositionParams& p, double E, double time) {
  DemParams dp;
  dp.materials = {Material{E, 0.3, p.density, false}, Material{10 * E, 0.3, p.density, true}};
  dp.set_pair(0, 0, 0.4, 0.7, 0.15);
  dp.set_pair(0, 1, 0.4, 0.5, 0.15);
  dp.set_pair(1, 1, 0.4, 0.5, 0.15);
  dp.skin = 0.5 * p.radii[0];
  dp.dt = 0.1 * rayleigh_time(p.radii[0], p.density, E, 0.3);
  // The x1 wall removed at the start, as the run removes the gate: a sample that holds overlaps
  // its stiffness cannot is pushed out through that face.
  dp.walls = {WallSpec::plane("bed", p.lo, Vec3{0, 0, 1}), WallSpec::plane("x0", p.lo, Vec3{1, 0, 0}),
              WallSpec::plane("y0", p.lo, Vec3{0, 1, 0}), WallSpec::plane("y1", p.hi, Vec3{0, -1, 0})};
  dp.gravity = Vec3{0, 0, 0};  // only the elastic release, not the collapse of the open face
  HostGrains g(g0.capacity(), "test");
  Kokkos::deep_copy(g.x, g0.x);
  Kokkos::deep_copy(g.r, g0.r);
  Kokkos::deep_copy(g.m, g0.m);
  Kokkos::deep_copy(g.gid, g0.gid);
  g.n_owned = g0.n_owned;
  DemSolver s(dp, g);
  s.run(static_cast<int>(time / dp.dt));
  const Energies e = s.energies();
  return (e.kinetic_translational + e.kinetic_rotational) / s.n_grains();
}

TEST(Deposition, RelaxationToTheRunStiffnessRemovesThePop) {
  DepositionParams p = params(5);
  p.E_final = 100 * p.E_settle;
  DepositionReport rep;
  const HostGrains relaxed = generate_deposition(p, &rep);
  const HostGrains soft = generate_deposition(params(5));
  EXPECT_EQ(rep.relax_stages, 2);  // 100x in steps of at most 10x
  // (Whether each stage comes to rest within relax_max_time depends on the thread count's
  // summation order near ke_stop; the run warns when one does not. Not asserted.)
  // Hertz at a fixed load: delta ~ E^(-2/3), so the deepest overlap shrinks by 100^(-2/3) = 0.046;
  // the bound 0.1 leaves room for the packing's rearrangement (the deepest contact is an extreme).
  EXPECT_LT(rep.max_overlap, 0.1 * rep.max_overlap_settled);
  // 2 ms at the run's stiffness (several wave transits of the 5 cm column): the relaxed sample
  // stays at rest, the one settled 100x softer is pushed apart by its overlaps.
  const double ke_relaxed = kinetic_after(relaxed, p, p.E_final, 2e-3);
  const double ke_soft = kinetic_after(soft, p, p.E_final, 2e-3);
  std::printf("kinetic energy per grain after 2 ms at E = %.3g Pa: relaxed %.3e J, unrelaxed %.3e J\n",
              p.E_final, ke_relaxed, ke_soft);
  EXPECT_LT(ke_relaxed, p.ke_stop);
  EXPECT_GT(ke_soft, 100 * ke_relaxed);
}

TEST(Deposition, ACachedSettledSampleRelaxesToTheSameState) {
  DepositionParams p = params(6);
  p.E_final = 10 * p.E_settle;
  HostGrains saved;
  p.save_settled = [&](const HostGrains& g) {
    saved = HostGrains(g.capacity(), "test");
    deep_copy_grains(saved, g);
  };
  const HostGrains a = generate_deposition(p);
  ASSERT_GT(saved.n_owned, 0);
  DepositionParams q = params(6);
  q.E_final = p.E_final;
  bool loaded = false;
  q.load_settled = [&](HostGrains& g) {
    g = HostGrains(saved.capacity(), "test");
    deep_copy_grains(g, saved);
    return loaded = true;
  };
  DepositionReport rep;
  const HostGrains b = generate_deposition(q, &rep);
  EXPECT_TRUE(loaded);
  EXPECT_TRUE(rep.from_cache);
  EXPECT_EQ(rep.steps, 0);
  ASSERT_EQ(a.n_owned, b.n_owned);
  EXPECT_EQ(std::memcmp(a.x.data(), b.x.data(), sizeof(double) * 3 * a.n_owned), 0);
}

}  // namespace
}  // namespace dem
}  // namespace hdz
