// Incoming flow at the gauge (h, v, N_Fr, pre-impact values) on a planted uniform flow, and the
// energy budget of a closed, frictionless, elastic system (closure to round-off).
#include <gtest/gtest.h>

#include <cmath>

#include "tests/analysis/synthetic.hpp"

using namespace hdz;
using namespace hdz::analysis;
using namespace hdz::analysis::test;

namespace {

AnalysisGeometry flow_geometry() {
  AnalysisGeometry g;
  g.x_B = 1.6;
  g.x_gauge = 1.3;
  return g;
}

// A layer of n_layers simple-cubic layers (r = 4 mm, spacing 8 mm) around the gauge, all moving
// at v0 down-slope, plus one saltating grain well above it.
std::vector<HostGrain> uniform_flow(double xg, int n_layers, double v0, double x_shift = 0.0) {
  std::vector<HostGrain> hg;
  const double r = 0.004;
  for (int i = -12; i <= 12; ++i)
    for (int l = 0; l < 12; ++l)
      for (int j = 0; j < n_layers; ++j) {
        HostGrain h;
        h.r = r;
        h.x = {xg + i * 2 * r + x_shift, r + l * 2 * r, r + j * 2 * r};
        h.v = {v0, 0.0, 0.0};
        hg.push_back(h);
      }
  HostGrain salt;
  salt.x = {xg, 0.05, 0.3};
  salt.v = {5 * v0, 0, 2};
  hg.push_back(salt);
  return hg;
}

}  // namespace

TEST(IncomingFlow, PlantedUniformFlow) {
  const AnalysisGeometry geom = flow_geometry();
  AnalysisParams p;
  p.window = 0.008;
  InSituAnalysis an(geom, p, 0.0);
  AnalysisPost post(an.geometry(), an.params());
  const int layers = 5;
  const double v0 = 2.5, h0 = layers * 0.008;  // top of the top layer: 2 r n
  auto frame = an.compute(make_grains(uniform_flow(geom.x_gauge, layers, v0)), ContactSnapshot{}, 0.0, 0);
  post.finalize(frame);
  // The lattice fills every gauge bin of the body; the saltating grain is above an empty bin.
  EXPECT_NEAR(frame.h, h0, 1e-12);
  EXPECT_NEAR(frame.v, v0, 1e-12);
  const double fr = v0 / std::sqrt(geom.g * h0 * std::cos(geom.theta_deg * M_PI / 180));
  EXPECT_NEAR(frame.N_Fr, fr, 1e-10 * fr);
  EXPECT_NEAR(frame.HB_over_h, geom.H_B / h0, 1e-10);
}

TEST(IncomingFlow, PreImpactValuesAreTheMeanBeforeTheFrontArrives) {
  const AnalysisGeometry geom = flow_geometry();
  AnalysisParams p;
  p.window = 0.008;
  p.pre_impact_window = 0.045;
  InSituAnalysis an(geom, p, 0.0);
  AnalysisPost post(an.geometry(), an.params());
  // v = 1 + t; the front (the downstream end of the lattice) reaches the face at t = 0.15.
  const double xg = geom.x_gauge, front0 = xg + 12 * 0.008 + 0.004;
  for (int k = 0; k <= 20; ++k) {
    const double t = 0.01 * k;
    const double shift = t < 0.15 - 1e-12 ? 0.0 : geom.x_B - front0;  // jump to the face at 0.15
    auto frame = an.compute(make_grains(uniform_flow(xg, 4, 1.0 + t, shift)), ContactSnapshot{}, t, k);
    post.finalize(frame);
  }
  EXPECT_NEAR(post.impact_time(), 0.15, 1e-12);
  // Frames 0.11 .. 0.14 are within 0.045 s before impact (at 0.15 the lattice has moved past
  // the gauge, which then sees no flow): mean v = 1.125; h = 4 * 8 mm.
  EXPECT_NEAR(post.pre_impact_v(), 1.125, 1e-12);
  EXPECT_NEAR(post.pre_impact_h(), 0.032, 1e-12);
  EXPECT_NEAR(post.pre_impact_N_Fr(), 1.125 / std::sqrt(9.81 * 0.032 * std::cos(18 * M_PI / 180)), 1e-10);
  const auto s = post.summary();
  EXPECT_NEAR(s.at("flow_N_Fr_pre_impact"), post.pre_impact_N_Fr(), 1e-15);
}

TEST(EnergyBudget, ClosedFrictionlessElasticSystemClosesToRoundOff) {
  // Ballistic grains under gravity with constant spin (torque-free), plus a pair in a linear
  // elastic contact oscillating about rest (exact solution, the spring energy supplied as
  // E_elastic): E_kt + E_kr + E_p + E_elastic is constant, so the closure is round-off.
  const AnalysisGeometry geom = flow_geometry();
  AnalysisParams p;
  p.window = 0.008;
  InSituAnalysis an(geom, p, 0.0);
  AnalysisPost post(an.geometry(), an.params());
  const double th = geom.theta_deg * M_PI / 180;
  const Vec3 g{geom.g * std::sin(th), 0.0, -geom.g * std::cos(th)};
  Rng rng(3);
  std::vector<HostGrain> base(200);
  for (auto& h : base) {
    h.x = {rng.uniform(0.5, 1.5), rng.uniform(0, 0.1), rng.uniform(0.5, 1.0)};
    h.v = rng.uniform(0, 2) * rng.direction();
    h.w = rng.uniform(0, 50) * rng.direction();
    h.r = rng.uniform(0.002, 0.006);
  }
  // The pair: equal masses m, spring k along x, no gravity component on the pair's relative
  // motion (their centre of mass falls freely like the others).
  const double r = 0.004, m = sphere_mass(r), k = 1e4, A = 1e-4, om = std::sqrt(2 * k / m);
  double max_rel = 0;
  for (int f = 0; f <= 20; ++f) {
    const double t = 0.005 * f;
    std::vector<HostGrain> hg = base;
    for (auto& h : hg) {
      h.x = h.x + t * h.v + (0.5 * t * t) * g;
      h.v = h.v + t * g;
    }
    const double s = A * std::sin(om * t), ds = A * om * std::cos(om * t);  // each grain's displacement
    HostGrain a, b;
    a.r = b.r = r;
    const Vec3 c = Vec3{1.0, 0.05, 0.8} + (0.5 * t * t) * g, vc = t * g;
    a.x = c + Vec3{-r - s, 0, 0};
    b.x = c + Vec3{r + s, 0, 0};
    a.v = vc + Vec3{-ds, 0, 0};
    b.v = vc + Vec3{ds, 0, 0};
    hg.push_back(a);
    hg.push_back(b);
    auto frame = an.compute(make_grains(hg), ContactSnapshot{}, t, f);
    frame.energy_in.elastic = 0.5 * k * (2 * s) * (2 * s);  // spring stretched by 2 s
    post.finalize(frame);
    max_rel = std::max(max_rel, std::fabs(frame.energy_closure_rel));
  }
  // Round-off of sums of ~200 terms of O(1) J against a kinetic scale of O(1) J.
  EXPECT_LT(max_rel, 1e-12);
  EXPECT_LT(post.summary().at("energy_closure_rel_max"), 1e-12);
}

TEST(EnergyBudget, MissingDissipationShowsInTheClosure) {
  // A grain slowing down with the dissipation reported gives closure 0; reporting only half of
  // it leaves the other half as the closure error.
  const AnalysisGeometry geom = flow_geometry();
  AnalysisParams p;
  p.window = 0.008;
  InSituAnalysis an(geom, p, 0.0);
  for (double reported : {1.0, 0.5}) {
    AnalysisPost post(an.geometry(), an.params());
    double last = 0;
    for (int f = 0; f < 5; ++f) {
      HostGrain h;
      h.x = {1.0, 0.05, 0.004};  // on the bed: E_p constant
      h.v = {2.0 - 0.3 * f, 0, 0};
      const double m = sphere_mass(h.r);
      auto frame = an.compute(make_grains({h}), ContactSnapshot{}, 0.01 * f, f);
      const double lost = 0.5 * m * (4.0 - h.v.x * h.v.x);
      frame.energy_in.dissipated_sliding = reported * lost;
      post.finalize(frame);
      last = frame.energy_closure;
      if (reported == 1.0) {
        EXPECT_NEAR(frame.energy_closure, 0.0, 1e-15);
      }
      if (reported == 0.5 && f == 4) {
        EXPECT_NEAR(last, -0.5 * lost, 1e-15);
      }
    }
  }
}
