// Contact fabric: contacts at known angles give exact xi_c counts, including the bin edges, the
// fold at 180 degrees and the limits of the statistical zone; fabric tensor of known sets.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstring>
#include <vector>

#include "tests/analysis/synthetic.hpp"

using namespace hdz;
using namespace hdz::analysis;
using namespace hdz::analysis::test;

namespace {

struct TestContact {
  Vec3 n, p;
  int j = 1;  // second grain; -1 marks a wall contact
};

Vec3 in_plane(double deg) { return {std::cos(deg * M_PI / 180), 0.0, std::sin(deg * M_PI / 180)}; }

AnalysisFrame run(const std::vector<TestContact>& tc, const std::vector<HostGrain>& hg, bool with_points,
                  AnalysisGeometry& geom) {
  geom.x_B = 1.0;
  geom.x_gauge = 0.7;
  AnalysisParams p;
  p.window = 0.008;
  InSituAnalysis an(geom, p, 0.0);
  const int n = static_cast<int>(tc.size());
  ContactSnapshot cs;
  cs.n = n;
  cs.pair = Kokkos::View<int* [2], MemSpace>("test::pair", n);
  cs.normal = Kokkos::View<double* [3], MemSpace>("test::normal", n);
  if (with_points) cs.point = Kokkos::View<double* [3], MemSpace>("test::point", n);
  auto hp = Kokkos::create_mirror_view(cs.pair);
  auto hn = Kokkos::create_mirror_view(cs.normal);
  auto hx = Kokkos::create_mirror_view(cs.point);
  for (int c = 0; c < n; ++c) {
    hp(c, 0) = 0;
    hp(c, 1) = tc[c].j;
    store3(hn, c, tc[c].n);
    if (with_points) store3(hx, c, tc[c].p);
  }
  Kokkos::deep_copy(cs.pair, hp);
  Kokkos::deep_copy(cs.normal, hn);
  if (with_points) Kokkos::deep_copy(cs.point, hx);
  return an.compute(make_grains(hg), cs, 0.0, 0);
}

}  // namespace

TEST(ContactFabric, BinFunctionEdgesAndFold) {
  for (int b = 0; b < 36; ++b)
    EXPECT_EQ(fabric_bin(std::cos(5.0 * b * M_PI / 180), std::sin(5.0 * b * M_PI / 180)), b);
  EXPECT_EQ(fabric_bin(-1.0, 0.0), 0);   // 180 deg folds onto 0
  EXPECT_EQ(fabric_bin(0.0, -1.0), 18);  // -90 deg is 90 deg
  EXPECT_EQ(fabric_bin(0.0, 0.0), -1);   // no in-plane direction
}

TEST(ContactFabric, ExactCountsInTheStatisticalZone) {
  const double L_d = 0.1;  // zone [0.9, 1.0] x [0, H_B]
  const Vec3 inside{0.95, 0.05, 0.05};
  std::vector<TestContact> tc;
  for (int b = 0; b < 36; ++b) tc.push_back({in_plane(5.0 * b), inside});  // every bin edge
  tc.push_back({in_plane(180.0), inside});                                 // fold: bin 0
  tc.push_back({in_plane(185.0), inside});                                 // fold: 5 deg, bin 1
  tc.push_back({in_plane(270.0), inside});                                 // fold: 90 deg, bin 18
  tc.push_back({in_plane(4.999999), inside});                              // just below an edge: bin 0
  tc.push_back({in_plane(179.9999), inside});                              // bin 35
  tc.push_back({in_plane(-0.0001), inside});                               // folds to 179.9999: bin 35
  tc.push_back({{0.0, 1.0, 0.0}, inside});                                 // normal along y: no direction
  tc.push_back({{0.6 * std::cos(M_PI / 6), 0.8, 0.6 * std::sin(M_PI / 6)}, inside});  // projects to 30 deg
  tc.push_back({in_plane(45.0), inside, -1});  // wall contact: excluded
  // Zone limits, all at 45 deg (bin 9): x_B and x_B - L_d and z = 0, H_B are inside.
  const Vec3 n45 = in_plane(45.0);
  tc.push_back({n45, {1.0, 0.05, 0.05}});
  tc.push_back({n45, {1.0 + 1e-7, 0.05, 0.05}});
  tc.push_back({n45, {1.0 - L_d, 0.05, 0.05}});
  tc.push_back({n45, {1.0 - L_d - 1e-7, 0.05, 0.05}});
  tc.push_back({n45, {0.95, 0.05, 0.0}});
  tc.push_back({n45, {0.95, 0.05, 0.12}});
  tc.push_back({n45, {0.95, 0.05, 0.12 + 1e-7}});
  tc.push_back({n45, {0.95, 0.05, -1e-7}});

  std::vector<HostGrain> hg(2);
  AnalysisGeometry geom;
  const auto frame = run(tc, hg, true, geom);
  const FabricStats fs = fabric_in_zone(frame, L_d);
  std::array<double, 36> expect{};
  for (int b = 0; b < 36; ++b) expect[b] = 1;
  expect[0] += 2;   // 180, 4.999999
  expect[1] += 1;   // 185
  expect[18] += 1;  // 270
  expect[35] += 2;  // 179.9999, -0.0001
  expect[6] += 1;   // tilted out of plane, 30 deg projection
  expect[9] += 4;   // x_B, x_B - L_d, z = 0, z = H_B
  for (int b = 0; b < 36; ++b) EXPECT_EQ(fs.xi_c[b], expect[b]) << "bin " << b;
  EXPECT_EQ(fs.n_contacts, 36 + 2 + 1 + 1 + 2 + 1 + 4);
  // Dominant: bin 9 (5), then bins 0 and 35 (3 each; ties keep the lower angle first).
  EXPECT_DOUBLE_EQ(fs.dominant_deg[0], 47.5);
  EXPECT_DOUBLE_EQ(fs.dominant_deg[1], 2.5);
  EXPECT_DOUBLE_EQ(fs.dominant_deg[2], 177.5);

  // A shorter zone drops the contacts upstream of x_B - 0.04 (all the others sit at 0.95 or
  // upstream of it, except the face contact).
  const FabricStats short_zone = fabric_in_zone(frame, 0.04);
  EXPECT_EQ(short_zone.n_contacts, 1);  // only the contact on the face
}

TEST(ContactFabric, ContactPointFromGrainCentres) {
  // No explicit points: the point on the line of centres at r_i / (r_i + r_j) decides the zone.
  std::vector<HostGrain> hg(2);
  hg[0].x = {0.9 - 0.004, 0.05, 0.05};  // contact point at 0.9 - 0.004 + 0.3 * 0.008 = 0.8984: outside
  hg[0].r = 0.003;
  hg[1].x = {0.9 + 0.004, 0.05, 0.05};
  hg[1].r = 0.007;
  AnalysisGeometry geom;
  auto frame = run({{in_plane(0.0), {}}}, hg, false, geom);
  EXPECT_EQ(fabric_in_zone(frame, 0.1).n_contacts, 0);
  hg[0].r = 0.007;  // now at 0.9 - 0.004 + 0.7 * 0.008 = 0.9016: inside
  hg[1].r = 0.003;
  frame = run({{in_plane(0.0), {}}}, hg, false, geom);
  EXPECT_EQ(fabric_in_zone(frame, 0.1).n_contacts, 1);
}

TEST(ContactFabric, FabricTensorPrincipalDirectionAndAnisotropy) {
  std::vector<HostGrain> hg(2);
  AnalysisGeometry geom;
  const Vec3 in{0.95, 0.05, 0.05};
  auto frame = run({{in_plane(30.0), in}, {in_plane(210.0), in}, {in_plane(30.0), in}}, hg, true, geom);
  FabricStats fs = fabric_in_zone(frame, 0.1);
  EXPECT_NEAR(fs.principal_deg, 30.0, 1e-9);
  EXPECT_NEAR(fs.anisotropy, 2.0, 1e-12);  // all normals on one line: l2 = 0
  frame = run({{in_plane(0.0), in}, {in_plane(180.0), in}, {in_plane(90.0), in}}, hg, true, geom);
  fs = fabric_in_zone(frame, 0.1);
  // F = diag(2/3, 1/3): principal direction 0 deg, anisotropy 2 (1/3) / 1.
  EXPECT_NEAR(std::fmod(fs.principal_deg + 1.0, 180.0) - 1.0, 0.0, 1e-9);
  EXPECT_NEAR(fs.anisotropy, 2.0 / 3.0, 1e-12);
}

namespace {

// A jittered lattice of grains (r = 4 mm, spacing 7.9 mm: neighbours overlap) across the barrier
// face and above H_B, moving, and its contacts twice: as the DEM keeps them (CSR half rows, slots with
// overlap > 0, plus listed pairs out of touch) and as a snapshot built from those rows.
struct Packing {
  std::vector<HostGrain> grains;
  dem::ContactList rows;
  ContactSnapshot snapshot;
};

Packing jittered_packing() {
  Packing pk;
  Rng rng(77);
  const double a = 0.0079, r = 0.004;
  for (int k = 0; k < 20; ++k)
    for (int j = 0; j < 12; ++j)
      for (int i = 0; i < 30; ++i) {
        HostGrain g;
        g.x = {0.78 + i * a + rng.uniform(-3e-4, 3e-4), 0.01 + j * a + rng.uniform(-3e-4, 3e-4),
               r + k * a + rng.uniform(-3e-4, 3e-4)};
        g.v = {rng.uniform(-1, 2), rng.uniform(-0.1, 0.1), rng.uniform(-0.3, 0.3)};
        g.w = {rng.uniform(-50, 50), rng.uniform(-50, 50), rng.uniform(-50, 50)};
        g.r = r;
        pk.grains.push_back(g);
      }
  const int n = static_cast<int>(pk.grains.size());
  std::vector<int> off{0}, nb;
  std::vector<double> ov;
  std::vector<std::array<int, 2>> pairs;
  std::vector<Vec3> normals;
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      const Vec3 d = pk.grains[i].x - pk.grains[j].x;
      const double dist = norm(d), radsum = pk.grains[i].r + pk.grains[j].r;
      if (dist >= radsum + 0.002) continue;  // not listed (skin 2 mm)
      nb.push_back(j);
      ov.push_back(dist < radsum ? radsum - dist : 0.0);
      if (dist < radsum) {
        pairs.push_back({i, j});
        normals.push_back((1.0 / dist) * d);  // as the run loop's snapshot builds it
      }
    }
    off.push_back(static_cast<int>(nb.size()));
  }
  pk.rows.n_grains = n;
  pk.rows.offsets = IntView<>("test::offsets", off.size());
  pk.rows.neighbors = IntView<>("test::neighbors", nb.size());
  pk.rows.overlap = ScalarView<>("test::overlap", ov.size());
  auto ho = Kokkos::create_mirror_view(pk.rows.offsets);
  auto hb = Kokkos::create_mirror_view(pk.rows.neighbors);
  auto hv = Kokkos::create_mirror_view(pk.rows.overlap);
  for (std::size_t k = 0; k < off.size(); ++k) ho(k) = off[k];
  for (std::size_t k = 0; k < nb.size(); ++k) {
    hb(k) = nb[k];
    hv(k) = ov[k];
  }
  Kokkos::deep_copy(pk.rows.offsets, ho);
  Kokkos::deep_copy(pk.rows.neighbors, hb);
  Kokkos::deep_copy(pk.rows.overlap, hv);
  const int nc = static_cast<int>(pairs.size());
  pk.snapshot.n = nc;
  pk.snapshot.pair = Kokkos::View<int* [2], MemSpace>("test::pair", nc);
  pk.snapshot.normal = Kokkos::View<double* [3], MemSpace>("test::normal", nc);
  auto hp = Kokkos::create_mirror_view(pk.snapshot.pair);
  auto hn = Kokkos::create_mirror_view(pk.snapshot.normal);
  for (int c = 0; c < nc; ++c) {
    hp(c, 0) = pairs[c][0];
    hp(c, 1) = pairs[c][1];
    store3(hn, c, normals[c]);
  }
  Kokkos::deep_copy(pk.snapshot.pair, hp);
  Kokkos::deep_copy(pk.snapshot.normal, hn);
  return pk;
}

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

}  // namespace

TEST(ContactFabric, NeighbourRowsGiveTheSnapshotsResults) {
  // The run loop reads the contacts in place from the DEM's rows; the snapshot path (a gathered
  // list of pairs and normals) is the reference. Counts are integers: equal exactly. The tensor
  // sums are the same terms added in another order (contacts partitioned by rows, not by
  // contact index): equal to round-off, 1e-12 of the column's count. Everything computed from
  // the grains alone is the same kernel: equal bit for bit.
  const Packing pk = jittered_packing();
  AnalysisGeometry geom;
  geom.x_B = 1.0;
  geom.x_gauge = 0.8;
  AnalysisParams p;
  p.window = 0.008;
  InSituAnalysis an(geom, p, 0.0);
  an.set_tracer_groups({{"g", {5, 6, 7, 400, 1000}}});
  const Grains g = make_grains(pk.grains);
  const AnalysisFrame a = an.compute(g, pk.snapshot, 0.0, 0);
  const AnalysisFrame b = an.compute(g, pk.rows, 0.0, 0);
  double counted = 0;
  for (double c : a.fabric_hist) counted += c;
  EXPECT_GT(pk.snapshot.n, 3000);
  EXPECT_GT(counted, 1000);           // the zone holds contacts
  EXPECT_LT(counted, pk.snapshot.n);  // and some fall outside it (the early reject)
  EXPECT_TRUE(same_bits(a.fabric_hist, b.fabric_hist));
  ASSERT_EQ(a.fabric_tensor.size(), b.fabric_tensor.size());
  for (int c = 0; c < a.fabric_cols; ++c) {
    double nc = 0;
    for (int k = 0; k < fabric_bins; ++k) nc += a.fabric_hist[c * fabric_bins + k];
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR(a.fabric_tensor[3 * c + k], b.fabric_tensor[3 * c + k], 1e-12 * (nc + 1)) << c << " " << k;
  }
  for (auto m : {&AnalysisFrame::count, &AnalysisFrame::T_s, &AnalysisFrame::T_t, &AnalysisFrame::T_r,
                 &AnalysisFrame::phi, &AnalysisFrame::vx, &AnalysisFrame::vz, &AnalysisFrame::gauge_phi,
                 &AnalysisFrame::gauge_mass, &AnalysisFrame::gauge_mvx, &AnalysisFrame::gauge_top})
    EXPECT_TRUE(same_bits(a.*m, b.*m));
  EXPECT_EQ(std::memcmp(&a.E_kt, &b.E_kt, sizeof(double)), 0);
  EXPECT_EQ(a.E_p, b.E_p);
  EXPECT_EQ(a.x_front, b.x_front);
  ASSERT_EQ(a.tracers.size(), 1u);
  EXPECT_EQ(a.tracers[0].n, 5.0);
  EXPECT_EQ(a.tracers[0].E_kt, b.tracers[0].E_kt);
}
