// Tracked-group regimes from known energy histories, and the fit in time at a monitored window
// through the host phase (frames built directly, no grains needed).
#include <gtest/gtest.h>

#include <cmath>

#include "tests/analysis/synthetic.hpp"

using namespace hdz;
using namespace hdz::analysis;
using hdz::analysis::test::Rng;

TEST(TrackedGroups, RegimesFromEnergySlopes) {
  // Four phases of 25 frames: both fall (impact-up), translational falls while rotational rises
  // (roll-up), both fall again (heap-up), both rise (overflow).
  std::vector<double> t, kt, kr;
  double a = 10, b = 1;
  for (int k = 0; k < 100; ++k) {
    const int phase = k / 25;
    const double dkt = phase == 3 ? 0.1 : -0.1, dkr = (phase == 1 || phase == 3) ? 0.01 : -0.01;
    t.push_back(0.01 * k);
    kt.push_back(a);
    kr.push_back(b);
    a += dkt;
    b += dkr;
  }
  const auto reg = tracer_regimes(t, kt, kr, 5);
  for (int k = 0; k < 100; ++k) {
    if (k % 25 < 6 || k % 25 > 18) continue;  // the +-5-frame slope straddles a phase change
    EXPECT_EQ(reg[k], k / 25 + 1) << "frame " << k;
  }
}

TEST(MonitoredWindows, TimeFitThroughTheHostPhase) {
  AnalysisGeometry geom;
  geom.x_B = 1.0;
  geom.x_gauge = 0.7;
  AnalysisParams p;
  p.window = 0.008;
  InSituAnalysis an(geom, p, 0.0);  // only for its resolved grid and parameters
  AnalysisPost post(an.geometry(), an.params());
  const WindowGrid g = an.grid();
  // T_s(t) at every window: a logistic falling from 1e-2 (DGI) to 1e-6 (HDZ) at t = 1.2 s with
  // d = -0.15 s, 2% noise; the monitored windows read it.
  const double T_HDZ = 1e-6, T_DGI = 1e-2, t_i = 1.2, d = -0.15;
  Rng rng(17);
  for (int k = 0; k <= 300; ++k) {
    AnalysisFrame f;
    f.time = 0.01 * k;
    f.step = 10 * k;
    f.grid = g;
    f.fabric_dx = 0.5 * g.s;
    const int nw = g.n_windows();
    const double T = T_HDZ + (T_DGI - T_HDZ) / (1 + std::exp(-(f.time - t_i) / d));
    f.T_s.assign(nw, T * (1 + 0.02 * rng.normal()));
    f.T_t = f.T_s;
    f.T_r.assign(nw, 0.0);
    f.count.assign(nw, 10.0);
    f.phi.assign(nw, 0.5);
    f.vx.assign(nw, 0.0);
    f.vz.assign(nw, 0.0);
    post.finalize(f);
    ASSERT_EQ(f.monitored_Ts.size(), 3u);
  }
  const SigmoidFit fit = post.fit_monitored(0);
  ASSERT_TRUE(fit.ok);
  // Within 3 standard errors (a 99.7% interval per parameter; deterministic by the seed).
  EXPECT_NEAR(fit.x_i, t_i, 3 * fit.se_x_i);
  EXPECT_NEAR(fit.d, d, 3 * fit.se_d);
  EXPECT_NEAR(fit.T_DGI, T_DGI, 3 * fit.se_T_DGI);
  EXPECT_NEAR(fit.T_HDZ, T_HDZ, 3 * fit.se_T_HDZ);
  EXPECT_LT(fit.se_x_i, 0.01);
  EXPECT_EQ(post.times().size(), 301u);
  const auto line = AnalysisPost::progress(AnalysisFrame{});
  EXPECT_NE(line.find("L_d="), std::string::npos);
  EXPECT_NE(line.find("N_Fr="), std::string::npos);
}
