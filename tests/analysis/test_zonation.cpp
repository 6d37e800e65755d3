// Zonation: a planted static wedge against the barrier under a moving layer; the analysis must
// recover the planted L_d and alpha within one window.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "tests/analysis/synthetic.hpp"

using namespace hdz;
using namespace hdz::analysis;
using namespace hdz::analysis::test;

namespace {

struct Planted {
  double L, alpha_deg;
};

struct WedgeResult {
  AnalysisFrame frame;
  AnalysisParams params;
};

WedgeResult planted_wedge(const Planted& pl) {
  AnalysisGeometry geom;
  geom.x_B = 1.0;
  geom.W = 0.02;  // a narrow channel keeps the lattice small; the maps average over W anyway
  geom.x_gauge = 0.5;
  AnalysisParams p;
  p.window = 0.008;
  p.cells_per_window = 2;
  p.alpha_depth = 0.06;  // boundary points within this depth of the bed (SPEC: one flow depth)
  InSituAnalysis an(geom, p, 0.0);
  const WindowGrid& g = an.grid();
  Rng rng(99);
  std::vector<HostGrain> hg;
  const double r = 0.002, s = g.s, ta = std::tan(pl.alpha_deg * M_PI / 180.0), x_toe = geom.x_B - pl.L;
  // Simple-cubic lattice with one grain per cell and 5 across the width, up to z = 0.1 m;
  // static below the planted line z = (x - x_toe) tan(alpha), moving above it.
  for (int i = 5; i < 150; ++i)
    for (int j = 0; j < 25; ++j)
      for (int l = 0; l < 5; ++l) {
        HostGrain h;
        h.r = r;
        h.x = {g.x0 + (i + 0.5) * s, 0.002 + 0.004 * l, (j + 0.5) * s};
        const bool dead = h.x.z < (h.x.x - x_toe) * ta;
        if (!dead) {
          h.v = rng.uniform(1.0, 1.5) * rng.direction();
          h.w = rng.uniform(0.0, 100.0) * rng.direction();
        }
        hg.push_back(h);
      }
  WedgeResult res{an.compute(make_grains(hg), ContactSnapshot{}, 0.0, 0), an.params()};
  AnalysisPost post(an.geometry(), an.params());
  post.finalize(res.frame);
  return res;
}

}  // namespace

TEST(Zonation, PlantedWedgeRecoversLdAndAlpha) {
  for (Planted pl : {Planted{0.2, 30.0}, Planted{0.12, 45.0}, Planted{0.3, 20.0}}) {
    const auto res = planted_wedge(pl);
    const auto& f = res.frame;
    const auto& p = res.params;
    const double window = p.window;
    // L_d within one window (SPEC's resolution of the maps).
    EXPECT_NEAR(f.zone_s.L_d, pl.L, window) << "planted L = " << pl.L;
    // alpha within the angle change that one window of boundary displacement makes over the
    // fitted depth: |alpha - atan(dz / (dz cot(alpha) + window))|.
    const double dz = p.alpha_depth, ta = std::tan(pl.alpha_deg * M_PI / 180);
    const double tol = pl.alpha_deg - std::atan(dz / (dz / ta + window)) * 180 / M_PI;
    EXPECT_NEAR(f.zone_s.alpha_deg, pl.alpha_deg, tol) << "planted alpha = " << pl.alpha_deg;
    EXPECT_GE(f.zone_s.boundary_x.size(), 10u);
    std::printf(
        "planted L_d = %.3f m, alpha = %.1f deg: recovered %.4f m, %.2f deg (tolerance %.3f m, %.2f deg)\n",
        pl.L, pl.alpha_deg, f.zone_s.L_d, f.zone_s.alpha_deg, window, tol);
    // The dead windows are exactly 0; T_t and T_r zonations see the same wedge here.
    EXPECT_NEAR(f.zone_t.L_d, pl.L, window);
    EXPECT_NEAR(f.zone_r.L_d, pl.L, window);
    // Every zone window is upstream of the face and none is empty.
    for (std::size_t q = 0; q < f.zone_s.mask.size(); ++q)
      if (f.zone_s.mask[q]) {
        EXPECT_TRUE(std::isfinite(f.T_sN[q]));
        EXPECT_LT(f.T_sN[q], 1e-3);
      }
  }
}

TEST(Zonation, DetachedStaticPatchIsNotTheDeadZone) {
  // A static patch away from the face is not attached: L_d = 0, empty mask.
  WindowGrid g;
  g.x0 = 0.0;
  g.s = 0.01;
  g.k = 2;
  g.ncx = 21;
  g.ncz = 10;
  std::vector<double> TN(g.n_windows(), 1.0);
  for (int j = 0; j < 3; ++j)
    for (int i = 2; i < 6; ++i) TN[g.index(i, j)] = 0.0;
  const Zone z = zonate(g, TN, 0.2, 0.05, 1e-3, 0.05);
  EXPECT_EQ(z.L_d, 0.0);
  for (auto m : z.mask) EXPECT_EQ(m, 0);
  // Attach it through the bottom row: now the whole patch is one zone.
  for (int i = 6; i < g.nwx(); ++i) TN[g.index(i, 0)] = 0.0;
  const Zone z2 = zonate(g, TN, 0.2, 0.05, 1e-3, 0.05);
  int n = 0;
  for (auto m : z2.mask) n += m;
  EXPECT_EQ(n, 12 + 13);  // bottom row i = 6..18; i = 19 is centred on the face itself
  // Empty (NaN) windows never join the zone.
  TN[g.index(18, 0)] = std::nan("");  // the seed window at the face
  const Zone z3 = zonate(g, TN, 0.2, 0.05, 1e-3, 0.05);
  for (auto m : z3.mask) EXPECT_EQ(m, 0);
}
