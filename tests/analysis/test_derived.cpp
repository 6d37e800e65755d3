// The derived outputs of finalize() against values worked out by hand: the normalised maps
// T^N = T / max T (NaN kept, an all-zero map gives zeros) and the rotational share
// Tr_share = sum T_r / (sum T_t + sum T_r) over the windows centred in the region of interest
// [x_B - max(L_d, H_B), x_B] x [0, H_B]. The maps are planted on a frame of the real window grid,
// piecewise constant, so that each expected value is a small fraction and a window counted on the
// wrong side of the region (or a NaN window counted at all) moves the result far from it.
#include <gtest/gtest.h>

#include <cmath>

#include "tests/analysis/synthetic.hpp"

using namespace hdz;
using namespace hdz::analysis;
using namespace hdz::analysis::test;

TEST(AnalysisDerived, NormalizeMapDividesByTheLargestFiniteValue) {
  const double nan = std::nan("");
  const auto n = normalize_map({2.0, nan, 8.0, 0.0, 4.0});
  ASSERT_EQ(n.size(), 5u);
  EXPECT_EQ(n[0], 0.25);
  EXPECT_TRUE(std::isnan(n[1]));
  EXPECT_EQ(n[2], 1.0);
  EXPECT_EQ(n[3], 0.0);
  EXPECT_EQ(n[4], 0.5);
  const auto z = normalize_map({0.0, nan, 0.0});
  EXPECT_EQ(z[0], 0.0);
  EXPECT_TRUE(std::isnan(z[1]));
  EXPECT_EQ(z[2], 0.0);
}

TEST(AnalysisDerived, NormalisedMapsAndRotationalShareOfPlantedMaps) {
  AnalysisGeometry geom;
  geom.x_B = 1.0;
  geom.W = 0.012;
  geom.x_gauge = 0.6;
  AnalysisParams p;
  p.window = 0.008;
  InSituAnalysis an(geom, p, 0.0);
  AnalysisPost post(an.geometry(), an.params());
  // One grain for a frame with every raw array sized; its maps are then replaced.
  HostGrain one;
  one.x = {0.7, 0.006, 0.01};
  AnalysisFrame f = an.compute(make_grains({one}), ContactSnapshot{}, 0.0, 0);
  const WindowGrid& g = f.grid;
  ASSERT_GT(g.n_windows(), 0);
  const double nan = std::nan("");
  const double H_B = an.geometry().H_B, x_B = an.geometry().x_B;
  // T_s: 1 everywhere, 1.25 in one far-upstream window: T_sN = 0.8 nearly everywhere, above the
  // dead-zone threshold, so no zone (L_d = 0) and the region of interest is x_B - H_B .. x_B.
  // T_t: 3 inside the region, 1 outside; T_r: 1 inside, 9 outside. Inside alone the share is
  // 1 / (3 + 1) = 0.25; any outside window counted pulls it towards 0.9.
  // One window inside the region is empty (NaN in every map): it must not count.
  int i_empty = -1, j_empty = -1, inside = 0;
  for (int j = 0; j < g.nwz(); ++j)
    for (int i = 0; i < g.nwx(); ++i) {
      const bool in = g.center_x(i) >= x_B - H_B && g.center_x(i) <= x_B && g.center_z(j) <= H_B;
      if (in && i_empty < 0 && g.center_z(j) > 0.5 * H_B) {
        i_empty = i;
        j_empty = j;
      }
      inside += in;
    }
  ASSERT_GE(i_empty, 0);
  ASSERT_GT(inside, 100);  // the region spans many windows
  for (int j = 0; j < g.nwz(); ++j)
    for (int i = 0; i < g.nwx(); ++i) {
      const int q = g.index(i, j);
      const bool in = g.center_x(i) >= x_B - H_B && g.center_x(i) <= x_B && g.center_z(j) <= H_B;
      f.T_s[q] = (i == 0 && j == 0) ? 1.25 : 1.0;
      f.T_t[q] = in ? 3.0 : 1.0;
      f.T_r[q] = in ? 1.0 : 9.0;
      if (i == i_empty && j == j_empty) f.T_s[q] = f.T_t[q] = f.T_r[q] = nan;
    }
  post.finalize(f);
  EXPECT_EQ(f.zone_s.L_d, 0.0);
  EXPECT_DOUBLE_EQ(f.Tr_share, 0.25);
  EXPECT_DOUBLE_EQ(f.Ts_max, 1.25);
  EXPECT_DOUBLE_EQ(f.Tt_max, 3.0);
  EXPECT_DOUBLE_EQ(f.Tr_max, 9.0);
  // Normalised maps: T_s / 1.25, T_t / 3, T_r / 9; NaN where the window is empty.
  for (int j = 0; j < g.nwz(); ++j)
    for (int i = 0; i < g.nwx(); ++i) {
      const int q = g.index(i, j);
      if (i == i_empty && j == j_empty) {
        EXPECT_TRUE(std::isnan(f.T_sN[q]) && std::isnan(f.T_tN[q]) && std::isnan(f.T_rN[q]));
        continue;
      }
      const bool in = g.center_x(i) >= x_B - H_B && g.center_x(i) <= x_B && g.center_z(j) <= H_B;
      EXPECT_DOUBLE_EQ(f.T_sN[q], (i == 0 && j == 0) ? 1.0 : 0.8) << i << "," << j;
      EXPECT_DOUBLE_EQ(f.T_tN[q], in ? 1.0 : 1.0 / 3.0) << i << "," << j;
      EXPECT_DOUBLE_EQ(f.T_rN[q], in ? 1.0 / 9.0 : 1.0) << i << "," << j;
    }

  // A dead zone longer than H_B widens the region to x_B - L_d: T_s near zero (T_sN < 1e-3)
  // in the windows centred within 2 H_B of the face, bed to crest. T_t = 3, T_r = 1 in the old
  // region; T_t = T_r = 1 from x_B - 3 H_B to x_B - H_B (so the share does not hang on where
  // within a window the zone edge falls); T_t = 1, T_r = 9 beyond. With n_old windows in the old
  // region and n_in in the added strip x_B - L_d .. x_B - H_B the share is
  // (n_old + n_in) / (4 n_old + 2 n_in): 1/3 for n_in = n_old, 0.25 if the strip were left out.
  AnalysisFrame f2 = an.compute(make_grains({one}), ContactSnapshot{}, 0.1, 1);
  int n_old = 0;
  for (int j = 0; j < g.nwz(); ++j)
    for (int i = 0; i < g.nwx(); ++i) {
      const int q = g.index(i, j);
      const double xc = g.center_x(i), zc = g.center_z(j);
      const bool old_roi = xc >= x_B - H_B && xc <= x_B && zc <= H_B;
      const bool wide = xc >= x_B - 3 * H_B && xc < x_B - H_B && zc <= H_B;
      f2.T_s[q] = (xc >= x_B - 2 * H_B && xc <= x_B && zc <= H_B) ? 1e-6 : 1.0;
      f2.T_t[q] = old_roi ? 3.0 : 1.0;
      f2.T_r[q] = old_roi || wide ? 1.0 : 9.0;
      n_old += old_roi;
    }
  post.finalize(f2);
  ASSERT_GT(f2.zone_s.L_d, 1.9 * H_B);  // the planted zone is found (within a window)
  ASSERT_LT(f2.zone_s.L_d, 2.1 * H_B);
  int n_in = 0;
  for (int j = 0; j < g.nwz(); ++j)
    for (int i = 0; i < g.nwx(); ++i) {
      const double xc = g.center_x(i), zc = g.center_z(j);
      n_in += xc >= x_B - f2.zone_s.L_d && xc < x_B - H_B && zc <= H_B;
    }
  ASSERT_GT(n_in, n_old / 2);
  EXPECT_DOUBLE_EQ(f2.Tr_share, double(n_old + n_in) / (4.0 * n_old + 2.0 * n_in));
}
