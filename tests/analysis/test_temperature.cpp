// Granular temperatures of the coarse-graining windows against closed forms, and every
// reduction of InSituAnalysis::compute against a serial sum written independently here.
#include <gtest/gtest.h>

#include <cmath>

#include "tests/analysis/synthetic.hpp"

using namespace hdz;
using namespace hdz::analysis;
using namespace hdz::analysis::test;

namespace {

AnalysisGeometry test_geometry() {
  AnalysisGeometry g;
  g.x_B = 1.0;
  g.x_gauge = 0.7;
  return g;
}

AnalysisParams test_params(Normalization norm) {
  AnalysisParams p;
  p.window = 0.008;
  p.cells_per_window = 2;
  p.normalization = norm;
  p.min_grains = 2;
  return p;
}

// N grains at one point (so the same k x k windows hold all of them), speeds u0 +- a, spins
// w0 +- b alternately, in random directions.
std::vector<HostGrain> cluster(const WindowGrid& grid, int n, double u0, double a, double w0, double b,
                               std::uint64_t seed) {
  Rng rng(seed);
  std::vector<HostGrain> g(n);
  for (int p = 0; p < n; ++p) {
    const double sgn = p % 2 ? -1.0 : 1.0;
    g[p].x = {grid.x0 + 50.5 * grid.s, 0.05, grid.z0 + 10.5 * grid.s};
    g[p].v = (u0 + sgn * a) * rng.direction();
    g[p].w = (w0 + sgn * b) * rng.direction();
  }
  return g;
}

// The windows holding cell (50, 10) with k = 2.
std::vector<int> cluster_windows(const WindowGrid& grid) {
  return {grid.index(49, 9), grid.index(50, 9), grid.index(49, 10), grid.index(50, 10)};
}

}  // namespace

TEST(GranularTemperature, UniformVelocityGivesZero) {
  for (auto norm : {Normalization::spec, Normalization::per_mass}) {
    InSituAnalysis an(test_geometry(), test_params(norm), 0.0);
    const WindowGrid& grid = an.grid();
    Rng rng(7);
    std::vector<HostGrain> hg(4000);
    const Vec3 v{1.3, -0.2, 0.4}, w{20.0, 5.0, -3.0};
    for (auto& g : hg) {
      g.x = {rng.uniform(grid.x0, grid.x0 + grid.ncx * grid.s), rng.uniform(0, 0.1), rng.uniform(0, 0.1)};
      g.r = rng.uniform(0.002, 0.004);
      g.v = v;
      g.w = w;
    }
    const auto frame = an.compute(make_grains(hg), ContactSnapshot{}, 0.0, 0);
    int nonempty = 0;
    // Bound: the windows' means of identical speeds differ from the speed by a few ulps, so a
    // temperature of order (1e-15 |u|)^2 may remain; anything larger is a real fluctuation.
    const double bound = 1e-28 * (norm2(v) + 1e-4 * norm2(w));
    for (std::size_t q = 0; q < frame.T_s.size(); ++q) {
      if (!std::isfinite(frame.T_s[q])) continue;
      ++nonempty;
      EXPECT_LE(frame.T_s[q], bound);
      EXPECT_LE(frame.T_t[q], bound);
      EXPECT_LE(frame.T_r[q], bound);
      EXPECT_NEAR(frame.vx[q], v.x, 1e-12);
      EXPECT_NEAR(frame.vz[q], v.z, 1e-12);
    }
    EXPECT_GT(nonempty, 1000);
  }
}

TEST(GranularTemperature, KnownSpeedDistributionBothNormalizations) {
  const int n = 10;
  const double u0 = 2.0, a = 0.3;
  for (auto norm : {Normalization::spec, Normalization::per_mass}) {
    InSituAnalysis an(test_geometry(), test_params(norm), 0.0);
    const auto hg = cluster(an.grid(), n, u0, a, 0.0, 0.0, 11);
    const auto frame = an.compute(make_grains(hg), ContactSnapshot{}, 0.0, 0);
    // <|u|> = u0, sum m u'^2 = N m a^2, so T_t = a^2 / (3 N) (SPEC) or a^2 / 3 (per mass).
    const double expected = norm == Normalization::spec ? a * a / (3.0 * n) : a * a / 3.0;
    for (int q : cluster_windows(an.grid())) {
      EXPECT_NEAR(frame.T_t[q], expected, 1e-12 * expected);  // round-off of 10-term sums
      EXPECT_NEAR(frame.T_s[q], expected, 1e-12 * expected);
      EXPECT_EQ(frame.T_r[q], 0.0);
      EXPECT_EQ(frame.count[q], n);
    }
    // Every other window is empty: NaN, not zero.
    int finite = 0;
    for (double t : frame.T_s) finite += std::isfinite(t);
    EXPECT_EQ(finite, 4);
  }
}

TEST(GranularTemperature, PureRotation) {
  const int n = 8;
  const double w0 = 30.0, b = 4.0, r = 0.004;
  for (auto norm : {Normalization::spec, Normalization::per_mass}) {
    InSituAnalysis an(test_geometry(), test_params(norm), 0.0);
    const auto hg = cluster(an.grid(), n, 0.0, 0.0, w0, b, 12);
    const auto frame = an.compute(make_grains(hg), ContactSnapshot{}, 0.0, 0);
    // I = 2 m r^2 / 5: sum I w'^2 / sum m = 0.4 r^2 b^2.
    const double per_mass = 0.4 * r * r * b * b / 3.0;
    const double expected = norm == Normalization::spec ? per_mass / n : per_mass;
    for (int q : cluster_windows(an.grid())) {
      EXPECT_EQ(frame.T_t[q], 0.0);
      EXPECT_NEAR(frame.T_r[q], expected, 1e-12 * expected);
      EXPECT_NEAR(frame.T_s[q], expected, 1e-12 * expected);
    }
  }
}

TEST(GranularTemperature, TooFewGrainsIsEmpty) {
  auto p = test_params(Normalization::spec);
  p.min_grains = 3;
  InSituAnalysis an(test_geometry(), p, 0.0);
  const auto hg = cluster(an.grid(), 2, 1.0, 0.5, 0.0, 0.0, 3);
  const auto frame = an.compute(make_grains(hg), ContactSnapshot{}, 0.0, 0);
  for (int q : cluster_windows(an.grid())) {
    EXPECT_TRUE(std::isnan(frame.T_s[q]));
    EXPECT_EQ(frame.count[q], 2);  // the count is kept, the temperature is undefined
  }
}

TEST(Reductions, RandomStateMatchesSerialSums) {
  const AnalysisGeometry geom = test_geometry();
  InSituAnalysis an(geom, test_params(Normalization::spec), 0.0);
  const WindowGrid grid = an.grid();
  Rng rng(2024);
  std::vector<HostGrain> hg(3000);
  for (std::size_t p = 0; p < hg.size(); ++p) {
    auto& g = hg[p];
    // Some grains fall outside the map (x beyond it, z above it) on purpose.
    g.x = {rng.uniform(0.3, 1.3), rng.uniform(0, 0.1), rng.uniform(0, 0.35)};
    g.r = rng.uniform(0.002, 0.006);
    g.v = rng.uniform(0, 3) * rng.direction();
    g.w = rng.uniform(0, 50) * rng.direction();
    g.ff = {rng.uniform(-1, 1), 0.0, rng.uniform(-1, 1)};
    g.gid = 1000 + static_cast<std::int64_t>(p);
  }
  TracerGroup group{"t", {}};
  for (int p = 0; p < 3000; p += 37) group.gids.push_back(1000 + p);
  group.gids.push_back(99999999);  // an id not in the snapshot is ignored
  an.set_tracer_groups({group});
  const Grains grains = make_grains(hg);
  const auto frame = an.compute(grains, ContactSnapshot{}, 0.0, 0);

  // Serial window sums, window membership by the cell rule of the docs.
  const int nw = grid.n_windows(), k = grid.k;
  std::vector<double> n(nw), sm(nw), su(nw), sw(nw), sv(nw), smvx(nw), du2(nw), dw2(nw);
  auto for_windows = [&](const HostGrain& g, auto&& fn) {
    const double fx = (g.x.x - grid.x0) / grid.s, fz = (g.x.z - grid.z0) / grid.s;
    if (fx < 0 || fz < 0 || fx >= grid.ncx || fz >= grid.ncz) return;
    const int ci = static_cast<int>(std::floor(fx)), cj = static_cast<int>(std::floor(fz));
    for (int j = 0; j < grid.nwz(); ++j)
      for (int i = 0; i < grid.nwx(); ++i)
        if (ci >= i && ci < i + k && cj >= j && cj < j + k) fn(j * grid.nwx() + i);
  };
  for (const auto& g : hg) {
    const double m = sphere_mass(g.r);
    for_windows(g, [&](int q) {
      n[q] += 1;
      sm[q] += m;
      su[q] += std::sqrt(norm2(g.v));
      sw[q] += std::sqrt(norm2(g.w));
      sv[q] += 4.0 / 3.0 * M_PI * g.r * g.r * g.r;
      smvx[q] += m * g.v.x;
    });
  }
  for (const auto& g : hg) {
    const double m = sphere_mass(g.r), I = 0.4 * m * g.r * g.r;
    for_windows(g, [&](int q) {
      du2[q] += m * std::pow(std::sqrt(norm2(g.v)) - su[q] / n[q], 2);
      dw2[q] += I * std::pow(std::sqrt(norm2(g.w)) - sw[q] / n[q], 2);
    });
  }
  int checked = 0;
  for (int q = 0; q < nw; ++q) {
    ASSERT_EQ(frame.count[q], n[q]);
    const double vol = 0.008 * 0.008 * geom.W;
    EXPECT_NEAR(frame.phi[q], sv[q] / vol, 1e-12 * (sv[q] / vol + 1e-300));
    if (n[q] < 2) {
      EXPECT_TRUE(std::isnan(frame.T_s[q]));
      continue;
    }
    const double C = 1.0 / (3.0 * n[q] * sm[q]);
    // Summation order differs between the scatter and this loop: 1e-12 relative is ~1e4 ulps.
    EXPECT_NEAR(frame.T_t[q], C * du2[q], 1e-12 * C * (du2[q] + dw2[q]));
    EXPECT_NEAR(frame.T_r[q], C * dw2[q], 1e-12 * C * (du2[q] + dw2[q]));
    EXPECT_NEAR(frame.T_s[q], C * (du2[q] + dw2[q]), 1e-12 * C * (du2[q] + dw2[q]));
    EXPECT_NEAR(frame.vx[q], smvx[q] / sm[q], 1e-12 * 3.0);
    ++checked;
  }
  EXPECT_GT(checked, 500);

  // System sums and the front.
  const double th = geom.theta_deg * M_PI / 180;
  double ekt = 0, ekr = 0, ep = 0, mass = 0, front = -1e300;
  for (const auto& g : hg) {
    const double m = sphere_mass(g.r);
    ekt += 0.5 * m * norm2(g.v);
    ekr += 0.5 * 0.4 * m * g.r * g.r * norm2(g.w);
    ep += m * geom.g * (g.x.z * std::cos(th) - g.x.x * std::sin(th));
    mass += m;
    front = std::max(front, g.x.x + g.r);
  }
  EXPECT_NEAR(frame.E_kt, ekt, 1e-12 * ekt);
  EXPECT_NEAR(frame.E_kr, ekr, 1e-12 * ekr);
  EXPECT_NEAR(frame.E_p, ep, 1e-12 * std::fabs(ep) + 1e-12 * mass * geom.g);
  EXPECT_NEAR(frame.mass, mass, 1e-12 * mass);
  EXPECT_EQ(frame.n_grains, 3000);
  EXPECT_EQ(frame.x_front, front);  // a max is exact

  // Tracer group sums.
  ASSERT_EQ(frame.tracers.size(), 1u);
  double tn = 0, tkt = 0, tkr = 0, tep = 0, tfx = 0, tfz = 0, tz = 0;
  for (int p = 0; p < 3000; p += 37) {
    const auto& g = hg[p];
    const double m = sphere_mass(g.r);
    tn += 1;
    tkt += 0.5 * m * norm2(g.v);
    tkr += 0.5 * 0.4 * m * g.r * g.r * norm2(g.w);
    tep += m * geom.g * (g.x.z * std::cos(th) - g.x.x * std::sin(th));
    tfx += g.ff.x;
    tfz += g.ff.z;
    tz += g.x.z;
  }
  const auto& ts = frame.tracers[0];
  EXPECT_EQ(ts.n, tn);
  EXPECT_NEAR(ts.E_kt, tkt / tn, 1e-12 * tkt / tn);
  EXPECT_NEAR(ts.E_kr, tkr / tn, 1e-12 * tkr / tn);
  EXPECT_NEAR(ts.E_p, tep / tn, 1e-12 * std::fabs(tep / tn) + 1e-15);
  EXPECT_NEAR(ts.F_fx, tfx / tn, 1e-12);
  EXPECT_NEAR(ts.F_fz, tfz / tn, 1e-12);
  EXPECT_NEAR(ts.z_rel, tz / tn / geom.H_B, 1e-12);
  EXPECT_TRUE(std::isnan(ts.E_d));  // no per-grain dissipation was given

  // Gauge bins.
  const double xg = an.geometry().x_gauge, dz = frame.gauge_dz;
  std::vector<double> gm(frame.gauge_mass.size()), gmv(gm.size()), gtop(gm.size());
  for (const auto& g : hg) {
    if (std::fabs(g.x.x - xg) > 0.5 * an.params().gauge_length) continue;
    const int b = static_cast<int>(g.x.z / dz);
    if (b >= static_cast<int>(gm.size())) continue;
    gm[b] += sphere_mass(g.r);
    gmv[b] += sphere_mass(g.r) * g.v.x;
    gtop[b] = std::max(gtop[b], g.x.z + g.r);
  }
  for (std::size_t b = 0; b < gm.size(); ++b) {
    EXPECT_NEAR(frame.gauge_mass[b], gm[b], 1e-12 * gm[b]);
    EXPECT_NEAR(frame.gauge_mvx[b], gmv[b], 1e-12 * (std::fabs(gmv[b]) + gm[b]));
    EXPECT_EQ(frame.gauge_top[b], gtop[b]);
  }

  // Deterministic for a given build and thread count: a second call gives the same bits.
  const auto again = an.compute(grains, ContactSnapshot{}, 0.0, 0);
  for (int q = 0; q < nw; ++q)
    if (std::isfinite(frame.T_s[q])) {
      ASSERT_EQ(frame.T_s[q], again.T_s[q]);
    }
  EXPECT_EQ(frame.E_kt, again.E_kt);
}

TEST(Reductions, SelectInBoxAndMaxDiameter) {
  std::vector<HostGrain> hg;
  for (int p = 0; p < 50; ++p) {
    HostGrain g;
    g.x = {0.01 * p, 0.05, 0.1};
    g.r = p % 2 ? 0.004 : 0.012;
    g.gid = 500 - p;
    hg.push_back(g);
  }
  const Grains grains = make_grains(hg);
  EXPECT_DOUBLE_EQ(max_grain_diameter(grains), 0.024);
  // x in [0.095, 0.205] holds p = 10..20; radius 4 mm leaves the odd p: 11, 13, ..., 19.
  auto ids = select_in_box(grains, {0.095, 0, 0}, {0.205, 0.1, 0.2}, 0.0039, 0.0041);
  std::vector<std::int64_t> expect = {481, 483, 485, 487, 489};
  EXPECT_EQ(ids, expect);
  ids = select_in_box(grains, {0.095, 0, 0}, {0.205, 0.1, 0.2}, 0.0, 1.0, 3);
  expect = {480, 481, 482};
  EXPECT_EQ(ids, expect);
}
