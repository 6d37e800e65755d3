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

AnalysisGeometry wedge_geometry() {
  AnalysisGeometry geom;
  geom.x_B = 1.0;
  geom.W = 0.02;  // a narrow channel keeps the lattice small; the maps average over W anyway
  geom.x_gauge = 0.5;
  return geom;
}

AnalysisParams wedge_params() {
  AnalysisParams p;
  p.window = 0.008;
  p.cells_per_window = 2;
  p.alpha_depth = 0.06;   // boundary points within this depth of the bed (SPEC: one flow depth)
  p.headline_window = 0;  // the per-frame headline; the block headline has its own test below
  return p;
}

// Simple-cubic lattice with one grain per cell and 5 across the width, up to z = 0.1 m;
// static below the planted line z = (x - x_toe) tan(alpha), moving above it with speeds of
// `speed` times [1, 1.5] m/s (and spins of `speed` times [0, 100] rad/s).
std::vector<HostGrain> wedge_grains(const WindowGrid& g, const AnalysisGeometry& geom, const Planted& pl,
                                    double speed = 1.0, std::uint64_t seed = 99, int i_first = 5) {
  Rng rng(seed);
  std::vector<HostGrain> hg;
  const double r = 0.002, s = g.s, ta = std::tan(pl.alpha_deg * M_PI / 180.0), x_toe = geom.x_B - pl.L;
  for (int i = i_first; i < 150; ++i)
    for (int j = 0; j < 25; ++j)
      for (int l = 0; l < 5; ++l) {
        HostGrain h;
        h.r = r;
        h.x = {g.x0 + (i + 0.5) * s, 0.002 + 0.004 * l, (j + 0.5) * s};
        const bool dead = h.x.z < (h.x.x - x_toe) * ta;
        if (!dead) {
          h.v = speed * rng.uniform(1.0, 1.5) * rng.direction();
          h.w = speed * rng.uniform(0.0, 100.0) * rng.direction();
        }
        hg.push_back(h);
      }
  return hg;
}

WedgeResult planted_wedge(const Planted& pl) {
  const AnalysisGeometry geom = wedge_geometry();
  InSituAnalysis an(geom, wedge_params(), 0.0);
  WedgeResult res{an.compute(make_grains(wedge_grains(an.grid(), geom, pl)), ContactSnapshot{}, 0.0, 0),
                  an.params()};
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

TEST(Zonation, HeadlineAfterTheArrestIsTheLastFrameWhileTheFlowMoved) {
  // Three frames of the planted wedge under its moving layer, then the layer slows to 1e-3 of its
  // speed (E_kt to 1e-6 of its peak, below arrest_fraction = 1e-3): every window is then
  // "static" only relative to noise. The summary must keep the zone of the last moving frame
  // and say when the flow stopped; the state survives a checkpoint round trip in between.
  const AnalysisGeometry geom = wedge_geometry();
  const Planted pl{0.2, 30.0};
  InSituAnalysis an(geom, wedge_params(), 0.0);
  AnalysisPost post(an.geometry(), an.params());
  AnalysisPost resumed(an.geometry(), an.params());
  double L_moving = 0;
  for (int k = 0; k < 6; ++k) {
    const double t = 0.1 * k, speed = k < 3 ? 1.0 : 1e-3;
    // After the arrest the noise is not a wedge: a different random field each frame, and a
    // thin planted zone that would give another L_d if it were taken.
    const Planted now = k < 3 ? pl : Planted{0.05, 10.0};
    auto frame =
        an.compute(make_grains(wedge_grains(an.grid(), geom, now, speed, 99 + k)), ContactSnapshot{}, t, k);
    auto copy = frame;
    post.finalize(frame);
    if (k == 2) L_moving = frame.zone_s.L_d;
    if (k == 3) resumed.load_state(post.save_state());
    if (k > 3) resumed.finalize(copy);
    if (k < 3) EXPECT_TRUE(std::isnan(post.arrest_time()));
  }
  EXPECT_NEAR(L_moving, pl.L, 0.008);
  for (const AnalysisPost* p : {&post, &resumed}) {
    const auto s = p->summary();
    EXPECT_DOUBLE_EQ(s.at("hdz_time"), 0.2);
    EXPECT_DOUBLE_EQ(s.at("hdz_L_d"), L_moving);
    EXPECT_DOUBLE_EQ(s.at("flow_t_arrest"), 0.3);
    EXPECT_DOUBLE_EQ(s.at("hdz_L_d_max"), L_moving);  // the noise frames do not count
    EXPECT_EQ(s.at("hdz_L_d_at_map_edge"), 0.0);
  }
  // Moving again: the arrest is cleared and the headline follows the current frame.
  auto frame = an.compute(make_grains(wedge_grains(an.grid(), geom, pl, 1.0, 7)), ContactSnapshot{}, 0.6, 6);
  post.finalize(frame);
  EXPECT_TRUE(std::isnan(post.summary().at("flow_t_arrest")));
  EXPECT_DOUBLE_EQ(post.summary().at("hdz_time"), 0.6);
}

TEST(Zonation, ZoneReachingTheMapEdgeIsFlagged) {
  // The maps reach 0.15 m upstream; the planted zone is 0.2 m long: L_d is cut at the edge.
  const AnalysisGeometry geom = wedge_geometry();
  AnalysisParams p = wedge_params();
  p.map_upstream = 0.15;
  InSituAnalysis an(geom, p, 0.0);
  AnalysisPost post(an.geometry(), an.params());
  auto frame =
      an.compute(make_grains(wedge_grains(an.grid(), geom, Planted{0.2, 30.0})), ContactSnapshot{}, 0.25, 1);
  post.finalize(frame);
  EXPECT_LE(frame.zone_s.L_d, 0.15 + 1e-12);
  EXPECT_TRUE(post.L_d_at_map_edge());
  EXPECT_EQ(post.summary().at("hdz_L_d_at_map_edge"), 1.0);
  EXPECT_DOUBLE_EQ(post.summary().at("hdz_t_map_edge"), 0.25);
  // The default map (5 H_B = 0.6 m) holds the same zone.
  InSituAnalysis an2(geom, wedge_params(), 0.0);
  AnalysisPost post2(an2.geometry(), an2.params());
  auto f2 = an2.compute(make_grains(wedge_grains(an2.grid(), geom, Planted{0.2, 30.0})), ContactSnapshot{},
                        0.25, 1);
  post2.finalize(f2);
  EXPECT_FALSE(post2.L_d_at_map_edge());
}

TEST(Zonation, HeadlineIsTheMeanMapsOfTheLastBlockWithItsZoneInsideTheMaps) {
  // Frames every 0.01 s in blocks of 0.05 s (six frames each). Blocks 0 and 1: the planted wedge
  // (L = 0.2 m, 30 deg) under a moving layer drawn afresh each frame; block 2: a zone longer than
  // the maps (0.7 m against 0.6 m), which must not replace the headline; the flow moves
  // throughout. The headline is then block 1's mean maps: the planted L_d and alpha within the
  // per-frame test's tolerances, and a resumed run (state saved in the middle of block 1) gives
  // the same summary to the last bit. (The wedge's bottom-layer profile is no sigmoid: the windows
  // that straddle the boundary hold static and moving grains and peak in T_s, so its transition
  // does not count as resolved; the ranking by the fit is tested on maps below.)
  const AnalysisGeometry geom = wedge_geometry();
  AnalysisParams p = wedge_params();
  p.headline_window = 0.05;
  InSituAnalysis an(geom, p, 0.0);
  AnalysisPost post(an.geometry(), an.params());
  AnalysisPost resumed(an.geometry(), an.params());
  const Planted pl{0.2, 30.0};
  for (int k = 0; k < 18; ++k) {
    const Planted now = k < 12 ? pl : Planted{0.7, 30.0};
    // The lattice from the maps' upstream edge (i_first = 0), so that the long zone reaches it.
    auto frame = an.compute(make_grains(wedge_grains(an.grid(), geom, now, 1.0, 1000 + k, 0)),
                            ContactSnapshot{}, 0.01 * k, k);
    auto copy = frame;
    post.finalize(frame);
    if (k == 8) resumed.load_state(post.save_state());
    if (k > 8) resumed.finalize(copy);
    if (k == 5) EXPECT_TRUE(post.has_headline());  // block 0 complete at t = 0.05 s
    if (k < 5) EXPECT_FALSE(post.has_headline());
  }
  const auto s = post.summary();
  EXPECT_NEAR(s.at("hdz_window_start"), 0.06, 1e-12);
  EXPECT_NEAR(s.at("hdz_time"), 0.11, 1e-12);
  EXPECT_EQ(s.at("hdz_window_frames"), 6.0);
  EXPECT_EQ(s.at("hdz_window_zone_inside"), 1.0);
  const double window = p.window, dz = p.alpha_depth, ta = std::tan(pl.alpha_deg * M_PI / 180);
  EXPECT_NEAR(s.at("hdz_L_d"), pl.L, window);
  EXPECT_NEAR(s.at("hdz_alpha_deg"), pl.alpha_deg,
              pl.alpha_deg - std::atan(dz / (dz / ta + window)) * 180 / M_PI);
  // The last frame, reported beside it, is the long zone cut at the maps' edge.
  EXPECT_NEAR(s.at("hdz_frame_time"), 0.17, 1e-12);
  EXPECT_GT(s.at("hdz_frame_L_d"), 0.55);
  EXPECT_EQ(s.at("hdz_L_d_at_map_edge"), 1.0);
  // The headline's mean frame is what the summary reports.
  const AnalysisFrame m = post.headline_frame();
  EXPECT_DOUBLE_EQ(m.zone_s.L_d, s.at("hdz_L_d"));
  EXPECT_DOUBLE_EQ(m.zone_s.alpha_deg, s.at("hdz_alpha_deg"));
  const auto r = resumed.summary();
  for (const auto& [key, value] : s) {
    if (std::isnan(value))
      EXPECT_TRUE(std::isnan(r.at(key))) << key;
    else
      EXPECT_EQ(r.at(key), value) << key;
  }
}

TEST(Zonation, HeadlineBlockNeedsTheFlowMovingThroughout) {
  // A block in which the flow stops is not a headline: after the arrest the maps are noise.
  const AnalysisGeometry geom = wedge_geometry();
  AnalysisParams p = wedge_params();
  p.headline_window = 0.05;
  InSituAnalysis an(geom, p, 0.0);
  AnalysisPost post(an.geometry(), an.params());
  for (int k = 0; k < 12; ++k) {
    const double speed = k < 8 ? 1.0 : 1e-3;  // stops within block 1 (frames 6 to 11)
    auto frame = an.compute(make_grains(wedge_grains(an.grid(), geom, Planted{0.2, 30.0}, speed, 2000 + k)),
                            ContactSnapshot{}, 0.01 * k, k);
    post.finalize(frame);
  }
  const auto s = post.summary();
  EXPECT_NEAR(s.at("hdz_time"), 0.05, 1e-12);  // block 0
  EXPECT_NEAR(s.at("flow_t_arrest"), 0.08, 1e-12);
}

namespace {
// A frame made of maps alone: T_s(x, z) given per window centre, T_t = T_r = T_s / 2, eight grains
// per window; the flow's other raw parts empty (no gauge, no front), E_kt = 1 J (moving).
template <class Fn>
AnalysisFrame map_frame(const WindowGrid& g, double t, std::int64_t step, Fn&& T) {
  AnalysisFrame f;
  f.grid = g;
  f.time = t;
  f.step = step;
  f.E_kt = 1.0;
  const int n = g.n_windows();
  f.T_s.resize(n);
  f.T_t.resize(n);
  f.T_r.resize(n);
  f.count.assign(n, 8.0);
  for (int j = 0; j < g.nwz(); ++j)
    for (int i = 0; i < g.nwx(); ++i) {
      const int q = g.index(i, j);
      f.T_s[q] = T(g.center_x(i), g.center_z(j));
      f.T_t[q] = f.T_r[q] = 0.5 * f.T_s[q];
    }
  return f;
}
}  // namespace

TEST(Zonation, HeadlinePrefersTheLastBlockThatResolvesTheTransition) {
  // Blocks of six frames. Blocks 0 and 1: a Boltzmann profile T_s(x) = 1 / (1 + exp((x - x_i) / d))
  // with x_i = x_B - 0.15 m, d = 1 cm (a dead zone T^N < 1e-3 from x_i + d ln 999 on), with 10 %
  // multiplicative noise per frame: rank 2, its fit resolves the transition. Block 2: the same
  // zone under a random upstream field (no sigmoid: rank 1). Block 3: a zone over the whole map
  // (rank 0). The headline is block 1; with an R^2 threshold no fit reaches, block 2.
  const AnalysisGeometry geom = wedge_geometry();
  for (double min_R2 : {0.5, 1.01}) {
    AnalysisParams p = wedge_params();
    p.headline_window = 0.05;
    p.headline_min_R2 = min_R2;
    InSituAnalysis an(geom, p, 0.0);
    AnalysisPost post(an.geometry(), an.params());
    const double x_i = geom.x_B - 0.15, d = 0.01;
    Rng rng(7);
    std::vector<double> field(an.grid().n_windows());
    for (auto& v : field) v = rng.uniform(0.2, 1.0);
    for (int k = 0; k < 24; ++k) {
      const int block = k / 6;
      auto frame = map_frame(an.grid(), 0.01 * k, k, [&](double x, double) {
        const double sig = 1.0 / (1.0 + std::exp((x - x_i) / d));
        if (block < 2) return sig * (1.0 + 0.1 * (2 * rng.uniform() - 1));
        if (block == 2)
          return sig < 1e-3 ? 0.0 : field[static_cast<std::size_t>((x - an.grid().x0) / an.grid().s)];
        return 0.0;  // at rest relative to nothing: the zone fills the maps
      });
      post.finalize(frame);
    }
    const auto s = post.summary();
    const bool resolvable = min_R2 <= 1;
    EXPECT_NEAR(s.at("hdz_window_start"), resolvable ? 0.06 : 0.12, 1e-12) << "min R2 " << min_R2;
    EXPECT_EQ(s.at("hdz_window_zone_inside"), 1.0);
    EXPECT_EQ(s.at("hdz_window_transition_resolved"), resolvable ? 1.0 : 0.0);
    // The zone starts where T^N = 1e-3: x_i + d ln 999, within a window; its boundary is vertical.
    EXPECT_NEAR(s.at("hdz_L_d"), geom.x_B - (x_i + d * std::log(999.0)), p.window);
    if (resolvable) {
      EXPECT_NEAR(s.at("fit_space_x_i"), x_i, 0.1 * d);
      EXPECT_NEAR(std::fabs(s.at("fit_space_d")), d, 0.1 * d);
      EXPECT_GT(s.at("fit_space_R2"), 0.9);
    }
  }
}
