// Front of the flowing body (docs/analysis.md, "Incoming flow"): the solid area accumulated from
// the downstream end on a planted profile, and a synthetic surge of known speed with fast saltating grains
// ahead of it, whose leading grain is not the front.
#include <gtest/gtest.h>

#include <cmath>

#include "tests/analysis/synthetic.hpp"

using namespace hdz;
using namespace hdz::analysis;
using namespace hdz::analysis::test;

TEST(BodyFront, SolidAreaAccumulatedFromTheDownstreamEnd) {
  const double dx = 0.01;
  // Solid depth per bin; scanning up-slope the bins hold 0, 0.5 dx, 2 dx, ... of solid area.
  const std::vector<double> depth = {3.0, 0.2, 3.0, 2.0, 0.5, 0.0};
  // 1.5 dx of area: bin 4 holds 0.5 dx, the remaining 1.0 dx is half of bin 3 (2 dx).
  EXPECT_NEAR(body_front(depth, dx, 1.5 * dx), 4 * dx - 0.5 * dx, 1e-15);
  // Exactly the last bins' content: the upstream end of bin 3.
  EXPECT_NEAR(body_front(depth, dx, 2.5 * dx), 3 * dx, 1e-15);
  // A gap does not stop the sum: 6 dx reaches into bin 0 (bins 1-4 hold 5.7 dx).
  EXPECT_NEAR(body_front(depth, dx, 6.0 * dx), dx - 0.3 * dx / 3.0, 1e-15);
  // More than the bins hold: NaN.
  EXPECT_TRUE(std::isnan(body_front(depth, dx, 9.0 * dx)));
}

TEST(BodyFront, SlopeOfALineAndOfTheTrailingSamples) {
  std::vector<double> t, x;
  for (int k = 0; k <= 10; ++k) {
    t.push_back(0.1 * k);
    x.push_back(k < 5 ? 0.0 : 2.0 + 3.0 * t.back());  // a line from t = 0.5 on
  }
  EXPECT_NEAR(slope_since(t, x, 0.5 - 1e-12), 3.0, 1e-12);
  x[7] = analysis::nan;  // a frame without a front is skipped
  EXPECT_NEAR(slope_since(t, x, 0.5 - 1e-12), 3.0, 1e-12);
  EXPECT_TRUE(std::isnan(slope_since(t, x, 0.95)));  // one sample
}

namespace {

// A surge of depth h and length L whose front is at xf, every grain moving at v0, made of fixed
// random grains (the same set translated, each with a fresh random jitter per frame: the mean
// front moves at exactly v0), plus `n_salt` saltating grains ahead of it at speeds 2.6-3.4 m/s.
struct Surge {
  std::vector<HostGrain> body, salt;
  std::vector<double> salt_v;
  double v0, xf0;
  double jitter = 0;  // each frame, each body grain is displaced along x by N(0, jitter)
  std::vector<HostGrain> at(double t, std::uint64_t frame = 0) const {
    std::vector<HostGrain> hg;
    Rng rng(1000 + frame);
    for (auto g : body) {
      g.x.x += xf0 + v0 * t + (jitter > 0 ? jitter * rng.normal() : 0.0);
      hg.push_back(g);
    }
    for (std::size_t k = 0; k < salt.size(); ++k) {
      HostGrain g = salt[k];
      g.x.x += xf0 + salt_v[k] * t;
      hg.push_back(g);
    }
    return hg;
  }
};

Surge make_surge(double v0, double xf0, double h, double L, double phi, int n_salt, std::uint64_t seed) {
  Surge s;
  s.v0 = v0;
  s.xf0 = xf0;
  Rng rng(seed);
  const double r = 0.004, vol = 4.0 / 3.0 * M_PI * r * r * r, W = 0.1;
  const int n = static_cast<int>(phi * L * W * h / vol);
  for (int k = 0; k < n; ++k) {
    HostGrain g;
    g.r = r;
    g.x = {rng.uniform(-L, -r), rng.uniform(r, W - r), rng.uniform(r, h - r)};  // relative to the front
    g.v = {v0, 0, 0};
    s.body.push_back(g);
  }
  for (int k = 0; k < n_salt; ++k) {
    HostGrain g;
    g.r = r;
    g.x = {rng.uniform(0.03, 0.08), rng.uniform(r, W - r), rng.uniform(h, 2 * h)};
    s.salt_v.push_back(rng.uniform(2.6, 3.4));
    g.v = {s.salt_v.back(), 0, 0};
    s.salt.push_back(g);
  }
  return s;
}

}  // namespace

TEST(BodyFront, SyntheticSurgeOfKnownSpeed) {
  AnalysisGeometry geom;
  geom.x_B = 1.6;
  geom.x_gauge = 1.12;
  AnalysisParams p;
  p.window = 0.008;  // front bins of 8 mm, 4 window^2 = 2.56e-4 m^2 of solid area ahead (the defaults)
  InSituAnalysis an(geom, p, 0.0);
  AnalysisPost post(an.geometry(), an.params());
  // Surge: 2.0 m/s, 4 cm deep at solid fraction 0.5 (solid depth 2 cm, 2.5 times the threshold),
  // 0.5 m long; 5 saltating grains ahead reach the face (the impact) after 0.24 s.
  const double v0 = 2.0, h = 0.04;
  Surge s = make_surge(v0, 0.7, h, 0.5, 0.5, 5, 21);
  s.jitter = 0.004;  // half a grain diameter, independent per frame: a harsher noise than a flow's
  const double cos_t = std::cos(geom.theta_deg * M_PI / 180);
  double worst_series = 0, lead_series = 0;
  int n_series = 0;
  for (int k = 0; k <= 300 && std::isnan(post.impact_time()); ++k) {
    const double t = 1e-3 * k;
    auto frame = an.compute(make_grains(s.at(t, k)), ContactSnapshot{}, t, k);
    post.finalize(frame);
    // The body front lies behind the true front by the body's length that holds 4 dx^2 of solid
    // area (the default), 1.6 dx at this surge's 2.5 dx of solid depth: not ahead, and within 3 dx.
    const double xf = s.xf0 + v0 * t;
    EXPECT_LT(frame.x_front_body, xf) << "t = " << t;
    EXPECT_GT(frame.x_front_body, xf - 3 * p.window) << "t = " << t;
    EXPECT_GT(frame.x_front, xf + 0.025);  // the leading grain is a saltating one
    if (t >= p.front_window) {             // a full trailing window
      worst_series = std::max(worst_series, std::fabs(frame.v_front - v0));
      lead_series = std::max(lead_series, std::fabs(frame.v_front_lead - v0));
      ++n_series;
      if (frame.h > 0)
        EXPECT_NEAR(frame.N_Fr_front, frame.v_front / std::sqrt(geom.g * frame.h * cos_t), 1e-12);
    }
  }
  ASSERT_TRUE(std::isfinite(post.impact_time()));
  ASSERT_GT(post.impact_time(), p.front_pre_window);  // the pre-impact fit has its full window
  ASSERT_GT(n_series, 100);
  // Tolerances. The position error has two parts: the fixed 8 mm bins (each bin's solid is taken
  // as spread evenly over it, so the front wobbles by a fraction of a bin as the body moves across
  // them, period dx / v0 = 4 ms) and the jitter (about 60 grains per bin: the bins' contents
  // scatter by ~13 %). Measured over 8 seeds of this surge: the 0.05 s slopes within 0.07 % of v0
  // without jitter and 0.8 % with 4 mm; the 0.2 s pre-impact slope within 0.004 % and 0.05 %. The
  // tolerances, 1.5 % and 0.1 %, are about twice the worst of those.
  EXPECT_LT(worst_series, 0.015 * v0);
  EXPECT_NEAR(post.pre_impact_v_front(), v0, 0.001 * v0);
  EXPECT_NEAR(post.pre_impact_N_Fr_front(),
              post.pre_impact_v_front() / std::sqrt(geom.g * post.pre_impact_h() * cos_t), 1e-12);
  EXPECT_NEAR(post.pre_impact_h(), h, 0.004);  // the highest grain top of the body at the gauge
  // The leading grain runs with the saltating grains (2.6-3.4 m/s), not with the surge.
  EXPECT_GT(lead_series, 0.5);
  EXPECT_GT(post.pre_impact_v_front_lead(), v0 + 0.5);
  const auto sm = post.summary();
  EXPECT_EQ(sm.at("flow_v_front_pre_impact"), post.pre_impact_v_front());
  EXPECT_EQ(sm.at("flow_N_Fr_front_pre_impact"), post.pre_impact_N_Fr_front());
}

TEST(BodyFront, CheckpointStateCarriesTheFrontHistory) {
  AnalysisGeometry geom;
  geom.x_B = 1.6;
  geom.x_gauge = 1.12;
  AnalysisParams p;
  p.window = 0.008;
  InSituAnalysis an(geom, p, 0.0);
  AnalysisPost a(an.geometry(), an.params()), b(an.geometry(), an.params());
  const Surge s = make_surge(2.0, 0.7, 0.04, 0.5, 0.5, 5, 5);
  for (int k = 0; k <= 260; ++k) {
    const double t = 1e-3 * k;
    auto fa = an.compute(make_grains(s.at(t)), ContactSnapshot{}, t, k);
    auto fb = fa;
    a.finalize(fa);
    if (k == 120) b.load_state(a.save_state());
    if (k > 120) {
      b.finalize(fb);
      EXPECT_EQ(fa.v_front, fb.v_front);
      EXPECT_EQ(fa.v_front_lead, fb.v_front_lead);
    }
  }
  ASSERT_TRUE(std::isfinite(a.pre_impact_v_front()));
  EXPECT_EQ(a.pre_impact_v_front(), b.pre_impact_v_front());
  EXPECT_EQ(a.pre_impact_N_Fr_front(), b.pre_impact_N_Fr_front());
}
