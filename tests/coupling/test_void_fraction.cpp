// Tests of the smoothing kernel and the grain <-> grid transfers (kernels/coupling/
// smoothing_kernel.hpp, src/coupling/void_fraction.hpp): weights and their moments, conservation
// of solid volume and of momentum exchanged (walls included), independence of a grain's deposit of
// its position in the cell, exact interpolation of linear fields, the void fraction and its clip,
// the kernel table and the one walk over a grain's window (kernels/coupling/kernel_window.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "kernels/coupling/kernel_window.hpp"
#include "kernels/coupling/smoothing_kernel.hpp"
#include "src/coupling/void_fraction.hpp"

using namespace hdz;
using namespace hdz::coupling;

namespace {

/// A non-cubic box grid (walls on every side): 12 x 5 x 8 cells of 2 x 2.5 x 1.5 cm.
cfd::MacGrid box_grid() {
  cfd::MacGrid g;
  g.n[0] = 12;
  g.n[1] = 5;
  g.n[2] = 8;
  g.h[0] = 0.02;
  g.h[1] = 0.025;
  g.h[2] = 0.015;
  return g;
}

struct HostGrainSet {
  std::vector<Vec3> x;
  std::vector<double> r;
  std::vector<Vec3> v;
};

/// n random grains of radius 2 ... 12 mm anywhere in the box, a quarter of them within 1 cm of a
/// wall (some exactly on one), with random vectors.
HostGrainSet random_grains(const cfd::MacGrid& g, int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const double L[3] = {g.n[0] * g.h[0], g.n[1] * g.h[1], g.n[2] * g.h[2]};
  HostGrainSet s;
  for (int i = 0; i < n; ++i) {
    double p[3];
    for (int e = 0; e < 3; ++e) p[e] = U(rng) * L[e];
    if (i % 4 == 0) {
      const int e = i % 3;
      p[e] = (i % 8 == 0) ? 0.01 * U(rng) : L[e] - 0.01 * U(rng);
      if (i % 40 == 0) p[e] = (i % 80 == 0) ? 0.0 : L[e];
    }
    s.x.push_back(Vec3{p[0], p[1], p[2]});
    s.r.push_back(2e-3 + 10e-3 * U(rng));
    s.v.push_back(Vec3{U(rng) - 0.5, U(rng) - 0.5, 2.0 * U(rng) - 0.3});
  }
  return s;
}

struct DeviceGrainSet {
  int n = 0;
  Vec3View<> x, v;
  ScalarView<> r;
};

DeviceGrainSet to_device(const HostGrainSet& s) {
  DeviceGrainSet d;
  d.n = static_cast<int>(s.x.size());
  d.x = Vec3View<>("hdz::test::x", d.n);
  d.v = Vec3View<>("hdz::test::v", d.n);
  d.r = ScalarView<>("hdz::test::r", d.n);
  auto hx = Kokkos::create_mirror_view(d.x);
  auto hv = Kokkos::create_mirror_view(d.v);
  auto hr = Kokkos::create_mirror_view(d.r);
  for (int i = 0; i < d.n; ++i) {
    store3(hx, i, s.x[i]);
    store3(hv, i, s.v[i]);
    hr(i) = s.r[i];
  }
  Kokkos::deep_copy(d.x, hx);
  Kokkos::deep_copy(d.v, hv);
  Kokkos::deep_copy(d.r, hr);
  return d;
}

cfd::Field3<> cell_field(const cfd::MacGrid& g, const std::string& label) {
  return cfd::Field3<>(label, g.n[0], g.n[1], g.n[2]);
}

double host_sum(const cfd::Field3<>& f) {
  auto h = Kokkos::create_mirror_view_and_copy(HostSpace(), f);
  double s = 0.0;
  for (std::size_t i = 0; i < h.extent(0); ++i)
    for (std::size_t j = 0; j < h.extent(1); ++j)
      for (std::size_t k = 0; k < h.extent(2); ++k) s += h(i, j, k);
  return s;
}

/// Moments of one grain's deposit about its position, along each axis (volume fractions).
struct Moments {
  double m0 = 0.0;
  double m1[3] = {0, 0, 0};
  double m2[3] = {0, 0, 0};
};

Moments deposit_moments(const cfd::MacGrid& g, const SmoothingParams& sp, Vec3 p) {
  HostGrainSet s;
  s.x = {p};
  s.r = {1.0};
  s.v = {Vec3{0, 0, 0}};
  const DeviceGrainSet d = to_device(s);
  cfd::Field3<> solid = cell_field(g, "hdz::test::solid");
  deposit_volume(g, sp, d.x, d.r, d.n, solid);
  auto h = Kokkos::create_mirror_view_and_copy(HostSpace(), solid);
  const double V = 4.0 / 3.0 * M_PI;
  const double pc[3] = {p.x, p.y, p.z};
  Moments m;
  for (int i = 0; i < g.n[0]; ++i)
    for (int j = 0; j < g.n[1]; ++j)
      for (int k = 0; k < g.n[2]; ++k) {
        const double w = h(i, j, k) / V;
        const int idx[3] = {i, j, k};
        m.m0 += w;
        for (int e = 0; e < 3; ++e) {
          const double dx = (idx[e] + 0.5) * g.h[e] - pc[e];
          m.m1[e] += w * dx;
          m.m2[e] += w * dx * dx;
        }
      }
  return m;
}

/// What walk_kernel_window hands its functor for one grain: the cells visited, the sum of the
/// products (w_x w_y) w_z, a hash of the order of the cells, and the row calls.
struct WalkRecord {
  int cells = 0, rows = 0, ends = 0;
  double wsum = 0.0, wxy = 0.0;
  std::uint64_t order = 0;
  KOKKOS_INLINE_FUNCTION void row(double wx, double wy) {
    wxy = wx * wy;
    ++rows;
  }
  KOKKOS_INLINE_FUNCTION void cell(int i, int j, int k, double wz) {
    ++cells;
    wsum += wxy * wz;
    order = order * 1000003u + static_cast<std::uint64_t>((i * 64 + j) * 64 + k);
  }
  KOKKOS_INLINE_FUNCTION void end_row() { ++ends; }
};

struct WalkRecords {
  Kokkos::View<int* [3], MemSpace> calls;  // cells, rows, end_rows
  ScalarView<> wsum;
  Kokkos::View<std::uint64_t*, MemSpace> order;
};

/// The walk of every grain of t, recorded; with `skip`, the cells solid(i, j, k) != 0 skipped.
WalkRecords record_walks(const KernelTable& t, const cfd::Flag3<>& solid, bool skip) {
  WalkRecords r{Kokkos::View<int* [3], MemSpace>("hdz::test::walk_calls", t.n),
                ScalarView<>("hdz::test::walk_wsum", t.n),
                Kokkos::View<std::uint64_t*, MemSpace>("hdz::test::walk_order", t.n)};
  const KernelWindows win = t.windows();
  const FluidCells fluid{skip, solid};
  const WalkRecords out = r;
  Kokkos::parallel_for(
      "hdz::test::walk", Kokkos::RangePolicy<ExecSpace>(0, t.n), KOKKOS_LAMBDA(int p) {
        WalkRecord q;
        walk_kernel_window(win, p, fluid, q);
        out.calls(p, 0) = q.cells;
        out.calls(p, 1) = q.rows;
        out.calls(p, 2) = q.ends;
        out.wsum(p) = q.wsum;
        out.order(p) = q.order;
      });
  return r;
}
}  // namespace

TEST(CouplingKernel, AxisWeightsArePositivePartitionOfUnityWithExactCentroid) {
  // Unbounded lattice (a periodic axis much longer than the window), b / h from 0.05 to 5 and
  // positions across a cell: sum w = 1 and sum w d = 0 to round-off (1e-14 relative to h), w >= 0.
  const double h = 1.0;
  for (double bh : {0.05, 0.1, 0.25, 0.5, 0.6, 0.65, 0.75, 1.0, 1.5, 2.0, 3.0, 5.0}) {
    for (int t = 0; t <= 400; ++t) {
      const double x = 500.0 + t / 400.0;
      AxisWeights aw;
      axis_weights(x, h, 1000, true, bh * h, 3.0, aw);
      double s0 = 0.0, s1 = 0.0, wmin = 1.0;
      for (int k = 0; k < aw.count; ++k) {
        const double d = (aw.i0 + k + 0.5) * h - x;
        s0 += aw.w[k];
        s1 += aw.w[k] * d;
        wmin = std::min(wmin, aw.w[k]);
      }
      EXPECT_NEAR(s0, 1.0, 1e-14) << bh << " " << x;
      EXPECT_NEAR(s1, 0.0, 1e-13) << bh << " " << x;
      EXPECT_GE(wmin, 0.0) << bh << " " << x;
      EXPECT_LE(aw.count, max_kernel_cells);
    }
  }
}

TEST(CouplingKernel, FoldReflectsAtTheWallsAndWrapsPeriodic) {
  // Walls at the faces 0 and n: ghost -1 is cell 0's mirror, n is cell n-1's, n+1 is n-2's.
  EXPECT_EQ(fold_cell_index(-1, 5, false), 0);
  EXPECT_EQ(fold_cell_index(-2, 5, false), 1);
  EXPECT_EQ(fold_cell_index(5, 5, false), 4);
  EXPECT_EQ(fold_cell_index(6, 5, false), 3);
  EXPECT_EQ(fold_cell_index(10, 5, false), 0);  // reflected twice
  EXPECT_EQ(fold_cell_index(3, 5, false), 3);
  EXPECT_EQ(fold_cell_index(-1, 5, true), 4);
  EXPECT_EQ(fold_cell_index(7, 5, true), 2);
}

TEST(CouplingVoidFraction, TotalSolidVolumeIsConservedWithWalls) {
  const cfd::MacGrid g = box_grid();
  HostGrainSet s = random_grains(g, 2000, 11);
  // Grains up to 1 cm outside the grid (above the top, beyond a side): reflection folds their
  // window into the domain, so their volume is counted in the cells next to that face.
  for (Vec3 p : {Vec3{0.1, 0.05, 0.125}, Vec3{-0.008, 0.06, 0.05}, Vec3{0.2, 0.13, 0.03}}) {
    s.x.push_back(p);
    s.r.push_back(8e-3);
    s.v.push_back(Vec3{0, 0, 0});
  }
  const DeviceGrainSet d = to_device(s);
  double vtot = 0.0;
  for (double r : s.r) vtot += 4.0 / 3.0 * M_PI * r * r * r;
  cfd::Field3<> solid = cell_field(g, "hdz::test::solid");
  // Bandwidths below, at and above the cell size (the smallest h is 1.5 cm); the widest reaches
  // across the whole y extent (12.5 cm) and folds several times.
  for (double b : {0.005, 0.015, 0.03, 0.06}) {
    SmoothingParams sp;
    sp.bandwidth = b;
    deposit_volume(g, sp, d.x, d.r, d.n, solid);
    const double dev = field_sum(solid), ser = host_sum(solid);
    // Each grain deposits V (sum of weights 1 to ~1e-16) in ~10^3 additions: relative 1e-13.
    EXPECT_NEAR(dev / vtot, 1.0, 1e-13) << b;
    // parallel_reduce against the serial sum: order of additions only.
    EXPECT_NEAR(dev, ser, 1e-14 * vtot) << b;
  }
}

/// Relative spread (max - min) / mean, over positions across one cell, of a grain's deposit's
/// second moment along x; checks mass and centroid on the way.
double spread_variation(const cfd::MacGrid& g, double b, bool print) {
  SmoothingParams sp;
  sp.bandwidth = b;
  double lo = 1e300, hi = 0.0, sum = 0.0;
  const int np = 10;
  for (int t = 0; t <= np; ++t) {
    const double f = t / double(np);
    const Vec3 p{0.08 + f * 0.01, 0.075 + 0.3 * f * 0.01, 0.081 - 0.7 * f * 0.01};
    const Moments m = deposit_moments(g, sp, p);
    EXPECT_NEAR(m.m0, 1.0, 1e-13) << b << " " << f;  // the whole volume, to round-off
    for (int e = 0; e < 3; ++e) EXPECT_NEAR(m.m1[e], 0.0, 1e-12 * 0.01) << b << " " << f << " " << e;
    lo = std::min(lo, m.m2[0]);
    hi = std::max(hi, m.m2[0]);
    sum += m.m2[0];
    if (print && t == 0)
      std::printf("kernel b/h %.2f: spread %.6f of b^2/2\n", b / g.h[0], m.m2[0] / (0.5 * b * b));
  }
  return (hi - lo) / (sum / (np + 1));
}

TEST(CouplingVoidFraction, DepositIsIndependentOfThePositionInTheCell) {
  // A grain moved across a cell (interior): its deposit keeps its mass and its centroid (the
  // grain) exactly, and with b >= h its spread too. The discrete second moment of a Gaussian
  // sampled at spacing h varies with the sub-cell position by the aliasing term (Poisson
  // summation) 4 (2 pi^2 b^2/h^2 - 1) exp(-pi^2 b^2/h^2) peak to peak: 3.9e-3 at b = h, 1e-15 at
  // b = 2h, where the truncation of the tail at 3 b dominates (measured 4e-5). Tolerances: 5e-3
  // at b = h, 1e-4 at b = 2h. The narrow kernel b = h/4 (cloud-in-cell
  // branch) does not have the property: its spread goes from 0 at a cell centre to h^2/4 on a face.
  cfd::MacGrid g;
  for (int e = 0; e < 3; ++e) {
    g.n[e] = 16;
    g.h[e] = 0.01;
  }
  const double v1 = spread_variation(g, 0.01, true), v2 = spread_variation(g, 0.02, true);
  const double v_narrow = spread_variation(g, 0.0025, false);
  std::printf("spread variation across a cell: b = h %.3g, b = 2h %.3g, b = h/4 %.3g\n", v1, v2, v_narrow);
  EXPECT_LT(v1, 5e-3);
  EXPECT_LT(v2, 1e-4);
  EXPECT_GT(v_narrow, 1.0);
}

TEST(CouplingVoidFraction, InterpolationIsExactForLinearFieldsInTheInterior) {
  const cfd::MacGrid g = box_grid();
  SmoothingParams sp;
  sp.bandwidth = 0.02;
  // A cell vector field linear in each coordinate on the box grid, and 1.
  cfd::Field3<> one = cell_field(g, "hdz::test::one");
  CellVec3<> fv("hdz::test::fv", g.n[0], g.n[1], g.n[2]);
  auto hv = Kokkos::create_mirror_view(fv);
  for (int i = 0; i < g.n[0]; ++i)
    for (int j = 0; j < g.n[1]; ++j)
      for (int k = 0; k < g.n[2]; ++k) {
        const double x = (i + 0.5) * g.h[0], y = (j + 0.5) * g.h[1], z = (k + 0.5) * g.h[2];
        hv(i, j, k, 0) = x;
        hv(i, j, k, 1) = -2.0 * y;
        hv(i, j, k, 2) = 1.0 + z;
      }
  Kokkos::deep_copy(fv, hv);
  Kokkos::deep_copy(one, 1.0);
  // Interior points need the window (3 b = 6 cm) clear of every wall; the box grid's y and z are
  // shorter than 2 x 3 b, so f = 3 + 10 x - 4 y + 7 z is tested on a grid long in every direction.
  cfd::MacGrid big;
  for (int e = 0; e < 3; ++e) {
    big.n[e] = 14;
    big.h[e] = g.h[e];
  }
  cfd::Field3<> fb = cell_field(big, "hdz::test::fb");
  auto hb = Kokkos::create_mirror_view(fb);
  for (int i = 0; i < big.n[0]; ++i)
    for (int j = 0; j < big.n[1]; ++j)
      for (int k = 0; k < big.n[2]; ++k)
        hb(i, j, k) =
            3.0 + 10.0 * (i + 0.5) * big.h[0] - 4.0 * (j + 0.5) * big.h[1] + 7.0 * (k + 0.5) * big.h[2];
  Kokkos::deep_copy(fb, hb);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  HostGrainSet s;
  for (int i = 0; i < 200; ++i) {
    double p[3];
    for (int e = 0; e < 3; ++e) {
      const double L = big.n[e] * big.h[e], m = 3.0 * sp.bandwidth + big.h[e];
      p[e] = m + U(rng) * (L - 2.0 * m);
    }
    s.x.push_back(Vec3{p[0], p[1], p[2]});
    s.r.push_back(1e-3);
    s.v.push_back(Vec3{0, 0, 0});
  }
  const DeviceGrainSet d = to_device(s);
  ScalarView<> out("hdz::test::out", d.n);
  interpolate_scalar(big, sp, d.x, d.n, fb, out);
  auto ho = Kokkos::create_mirror_view_and_copy(HostSpace(), out);
  for (int i = 0; i < d.n; ++i) {
    const double ref = 3.0 + 10.0 * s.x[i].x - 4.0 * s.x[i].y + 7.0 * s.x[i].z;
    EXPECT_NEAR(ho(i), ref, 1e-12 * std::fabs(ref)) << i;  // round-off of ~10^3 weighted terms
  }
  // Near walls (the box grid, random grains including on the walls) a constant is still exact
  // (partition of unity), and a linear field's vector components where its window is interior.
  const HostGrainSet sw = random_grains(g, 300, 3);
  const DeviceGrainSet dw = to_device(sw);
  ScalarView<> c("hdz::test::c", dw.n);
  Vec3View<> vo("hdz::test::vo", dw.n);
  interpolate_scalar(g, sp, dw.x, dw.n, one, c);
  interpolate_vector(g, sp, dw.x, dw.n, fv, vo);
  auto hc = Kokkos::create_mirror_view_and_copy(HostSpace(), c);
  auto hvo = Kokkos::create_mirror_view_and_copy(HostSpace(), vo);
  int interior_x = 0;
  for (int i = 0; i < dw.n; ++i) {
    EXPECT_NEAR(hc(i), 1.0, 1e-14) << i;
    const double L = g.n[0] * g.h[0], m = 3.0 * sp.bandwidth + g.h[0];
    if (sw.x[i].x > m && sw.x[i].x < L - m) {
      ++interior_x;
      EXPECT_NEAR(hvo(i, 0), sw.x[i].x, 1e-13) << i;
    }
  }
  EXPECT_GT(interior_x, 0);
}

TEST(CouplingVoidFraction, VoidFractionAndClip) {
  const cfd::MacGrid g = box_grid();
  SmoothingParams sp;
  sp.bandwidth = 0.01;
  sp.eps_min = 0.2;
  // A dense cluster (many large grains in a few cells) next to a dilute region.
  HostGrainSet s;
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  for (int i = 0; i < 400; ++i) {
    s.x.push_back(Vec3{0.1 + 0.02 * U(rng), 0.06 + 0.02 * U(rng), 0.05 + 0.02 * U(rng)});
    s.r.push_back(6e-3);
    s.v.push_back(Vec3{0, 0, 0});
  }
  const DeviceGrainSet d = to_device(s);
  cfd::Field3<> solid = cell_field(g, "hdz::test::solid"), eps = cell_field(g, "hdz::test::eps");
  deposit_volume(g, sp, d.x, d.r, d.n, solid);
  const int nclip = void_fraction(g, sp, solid, eps);
  auto hs = Kokkos::create_mirror_view_and_copy(HostSpace(), solid);
  auto he = Kokkos::create_mirror_view_and_copy(HostSpace(), eps);
  int serial_clip = 0;
  for (int i = 0; i < g.n[0]; ++i)
    for (int j = 0; j < g.n[1]; ++j)
      for (int k = 0; k < g.n[2]; ++k) {
        const double e = 1.0 - hs(i, j, k) / g.cell_volume();
        if (e < sp.eps_min) ++serial_clip;
        EXPECT_NEAR(he(i, j, k), std::max(e, sp.eps_min), 1e-15);
      }
  EXPECT_GT(serial_clip, 0);  // the cluster is denser than any packing: the clip acts
  EXPECT_EQ(nclip, serial_clip);
}

TEST(CouplingVoidFraction, MomentumExchangeIsEqualAndOpposite) {
  // The reaction -F_i deposited on the cells sums to -sum F_i per component (round-off: 1e-13 of
  // sum |F|), near walls included; and deposit and interpolation are transposes of each other:
  // sum_cells deposit(F) . u = sum_i F_i . u(x_i) (the exchange does no spurious work).
  const cfd::MacGrid g = box_grid();
  const HostGrainSet s = random_grains(g, 1500, 21);
  const DeviceGrainSet d = to_device(s);
  SmoothingParams sp;
  sp.bandwidth = 0.02;
  CellVec3<> fc("hdz::test::fc", g.n[0], g.n[1], g.n[2]);
  deposit_vector(g, sp, d.x, d.v, d.n, -1.0, fc);
  double sum_f[3] = {0, 0, 0}, sum_abs = 0.0;
  for (const Vec3& v : s.v) {
    sum_f[0] += v.x;
    sum_f[1] += v.y;
    sum_f[2] += v.z;
    sum_abs += std::fabs(v.x) + std::fabs(v.y) + std::fabs(v.z);
  }
  for (int e = 0; e < 3; ++e) EXPECT_NEAR(field_sum(fc, e), -sum_f[e], 1e-13 * sum_abs) << e;
  // Transpose: a non-trivial cell field u.
  CellVec3<> u("hdz::test::u", g.n[0], g.n[1], g.n[2]);
  auto hu = Kokkos::create_mirror_view(u);
  for (int i = 0; i < g.n[0]; ++i)
    for (int j = 0; j < g.n[1]; ++j)
      for (int k = 0; k < g.n[2]; ++k) {
        hu(i, j, k, 0) = std::sin(0.7 * i) + 0.1 * k;
        hu(i, j, k, 1) = std::cos(1.3 * j + 0.2 * i);
        hu(i, j, k, 2) = 0.05 * i * j - 0.3 * k;
      }
  Kokkos::deep_copy(u, hu);
  Vec3View<> up("hdz::test::up", d.n);
  interpolate_vector(g, sp, d.x, d.n, u, up);
  auto hup = Kokkos::create_mirror_view_and_copy(HostSpace(), up);
  auto hfc = Kokkos::create_mirror_view_and_copy(HostSpace(), fc);
  double grid_side = 0.0, grain_side = 0.0, scale = 0.0;
  for (int i = 0; i < g.n[0]; ++i)
    for (int j = 0; j < g.n[1]; ++j)
      for (int k = 0; k < g.n[2]; ++k)
        for (int e = 0; e < 3; ++e) grid_side += hfc(i, j, k, e) * hu(i, j, k, e);
  for (int i = 0; i < d.n; ++i) {
    grain_side -= dot(s.v[i], load3(hup, i));
    scale += norm(s.v[i]) * norm(load3(hup, i));
  }
  EXPECT_NEAR(grid_side, grain_side, 1e-13 * scale);
}

TEST(CouplingVoidFraction, WindowWiderThanTheKernelArrayIsRejected) {
  cfd::MacGrid g = box_grid();
  SmoothingParams sp;
  sp.bandwidth = 0.1;  // 3 b = 30 cm > 15 cells of 1.5 cm along z
  EXPECT_THROW(check_smoothing(g, sp), std::invalid_argument);
  sp.bandwidth = 0.07;  // 21 cm <= 15 x 1.5 cm = 22.5 cm on every axis
  EXPECT_NO_THROW(check_smoothing(g, sp));
  sp.bandwidth = 0.0;
  EXPECT_THROW(check_smoothing(g, sp), std::invalid_argument);
  // A flat (one periodic cell) axis never limits the bandwidth.
  g.periodic[1] = true;
  g.n[1] = 1;
  sp.bandwidth = 0.07;
  EXPECT_NO_THROW(check_smoothing(g, sp));
}

// A barrier: a block of solid cells in the box. With the mask every grain next to it puts all its
// volume into the fluid cells (none into the block), a constant field reads back as that constant
// at every grain, and deposit and interpolation stay transposes (sum_i v_i . F(x_i) =
// sum_c F_c . D_c), which the exchange's exact momentum and the fluid-mass shares rely on.
TEST(CouplingVoidFraction, BarrierCellsAreKeptOutOfEveryTransfer) {
  const cfd::MacGrid g = box_grid();
  HostGrainSet s = random_grains(g, 600, 5);
  // The block: cells 7..8 along x, every y, 0..3 along z (a barrier 6 cm high at x = 14..18 cm).
  cfd::Flag3<> solid("hdz::test::barrier", g.n[0], g.n[1], g.n[2]);
  auto hs = Kokkos::create_mirror_view(solid);
  for (int i = 0; i < g.n[0]; ++i)
    for (int j = 0; j < g.n[1]; ++j)
      for (int k = 0; k < g.n[2]; ++k) hs(i, j, k) = (i >= 7 && i <= 8 && k <= 3) ? 1 : 0;
  Kokkos::deep_copy(solid, hs);
  // Keep the grains out of the block itself (their centres), as the DEM's barrier does.
  HostGrainSet t;
  for (size_t q = 0; q < s.x.size(); ++q) {
    const Vec3 p = s.x[q];
    if (p.x > 0.14 - s.r[q] && p.x < 0.18 + s.r[q] && p.z < 0.06 + s.r[q]) continue;
    t.x.push_back(p);
    t.r.push_back(s.r[q]);
    t.v.push_back(s.v[q]);
  }
  const DeviceGrainSet d = to_device(t);
  double vtot = 0.0;
  for (double r : t.r) vtot += 4.0 / 3.0 * M_PI * r * r * r;
  SmoothingParams sp;
  sp.bandwidth = 0.015;
  ScalarView<> iw;
  const CellMask mask = fluid_weights(g, sp, d.x, d.n, solid, iw);
  ASSERT_TRUE(mask.on);  // some grains reach the block
  cfd::Field3<> vol = cell_field(g, "hdz::test::vol");
  deposit_volume(g, sp, d.x, d.r, d.n, vol, mask);
  auto hv = Kokkos::create_mirror_view_and_copy(HostSpace(), vol);
  double in_block = 0.0;
  for (int i = 0; i < g.n[0]; ++i)
    for (int j = 0; j < g.n[1]; ++j)
      for (int k = 0; k < g.n[2]; ++k)
        if (hs(i, j, k)) in_block += std::fabs(hv(i, j, k));
  EXPECT_EQ(in_block, 0.0);
  EXPECT_NEAR(field_sum(vol) / vtot, 1.0, 1e-13);
  // Without the mask the block takes a share (the defect the mask removes).
  deposit_volume(g, sp, d.x, d.r, d.n, vol);
  auto hu = Kokkos::create_mirror_view_and_copy(HostSpace(), vol);
  double unmasked = 0.0;
  for (int i = 0; i < g.n[0]; ++i)
    for (int j = 0; j < g.n[1]; ++j)
      for (int k = 0; k < g.n[2]; ++k)
        if (hs(i, j, k)) unmasked += hu(i, j, k);
  std::printf("solid volume put into the barrier's cells: %.3e of %.3e m^3 without the mask, 0 with it\n",
              unmasked, vtot);
  EXPECT_GT(unmasked, 1e-3 * vtot);
  // A constant field (set to garbage inside the block) reads back as the constant.
  cfd::Field3<> c = cell_field(g, "hdz::test::const");
  auto hc = Kokkos::create_mirror_view(c);
  for (int i = 0; i < g.n[0]; ++i)
    for (int j = 0; j < g.n[1]; ++j)
      for (int k = 0; k < g.n[2]; ++k) hc(i, j, k) = hs(i, j, k) ? 1e6 : 2.5;
  Kokkos::deep_copy(c, hc);
  ScalarView<> at("hdz::test::at", d.n);
  interpolate_scalar(g, sp, d.x, d.n, c, at, mask);
  auto ha = Kokkos::create_mirror_view_and_copy(HostSpace(), at);
  double worst = 0.0;
  for (int p = 0; p < d.n; ++p) worst = std::max(worst, std::fabs(ha(p) - 2.5));
  EXPECT_LT(worst, 1e-12);
  // Transposes: deposit v_i, dot with a field F; interpolate F, dot with v_i.
  CellVec3<> D("hdz::test::D", g.n[0], g.n[1], g.n[2]), F("hdz::test::F", g.n[0], g.n[1], g.n[2]);
  auto hF = Kokkos::create_mirror_view(F);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (int i = 0; i < g.n[0]; ++i)
    for (int j = 0; j < g.n[1]; ++j)
      for (int k = 0; k < g.n[2]; ++k)
        for (int e = 0; e < 3; ++e) hF(i, j, k, e) = U(rng);
  Kokkos::deep_copy(F, hF);
  deposit_vector(g, sp, d.x, d.v, d.n, 1.0, D, mask);
  Vec3View<> Fi("hdz::test::Fi", d.n);
  interpolate_vector(g, sp, d.x, d.n, F, Fi, mask);
  auto hD = Kokkos::create_mirror_view_and_copy(HostSpace(), D);
  auto hFi = Kokkos::create_mirror_view_and_copy(HostSpace(), Fi);
  double lhs = 0.0, rhs = 0.0, scale = 0.0;
  for (int p = 0; p < d.n; ++p) {
    const double vp[3] = {t.v[p].x, t.v[p].y, t.v[p].z};
    for (int e = 0; e < 3; ++e) {
      lhs += vp[e] * hFi(p, e);
      scale += std::fabs(vp[e] * hFi(p, e));
    }
  }
  for (int i = 0; i < g.n[0]; ++i)
    for (int j = 0; j < g.n[1]; ++j)
      for (int k = 0; k < g.n[2]; ++k)
        for (int e = 0; e < 3; ++e) rhs += hF(i, j, k, e) * hD(i, j, k, e);
  EXPECT_NEAR(lhs, rhs, 1e-12 * scale);
}

TEST(CouplingVoidFraction, KernelTableHoldsEachGrainsFoldedWeights) {
  // The table every transfer of an exchange reads: for each grain and axis, the cells of
  // axis_weights folded as fold_cell_index folds them, each cell once with the sum of the weights
  // folded onto it (in window order, so equal to the bit); within the columns kernel_axis_width
  // reserves and at most the axis' cells; for a narrow kernel (the cloud-in-cell branch), one of a
  // cell and a wide one (wider than the 5-cell periodic axis), with walls; and a table refilled
  // after the grains moved equals a new one.
  cfd::MacGrid g = box_grid();
  g.periodic[1] = true;
  HostGrainSet s = random_grains(g, 800, 5);
  for (const double bw : {0.008, 0.02, 0.05}) {
    SmoothingParams sp;
    sp.bandwidth = bw;
    KernelTable t;
    DeviceGrainSet d = to_device(random_grains(g, 300, 9));
    build_kernel_table(g, sp, d.x, d.n, t);  // filled once at other positions, then refilled
    d = to_device(s);
    build_kernel_table(g, sp, d.x, d.n, t);
    ASSERT_EQ(t.n, d.n);
    auto cell = Kokkos::create_mirror_view_and_copy(HostSpace(), t.cell);
    auto w = Kokkos::create_mirror_view_and_copy(HostSpace(), t.w);
    auto cnt = Kokkos::create_mirror_view_and_copy(HostSpace(), t.count);
    int merged = 0;
    for (int p = 0; p < d.n; ++p) {
      KernelWeights kw;
      kernel_weights(g, s.x[p], sp.bandwidth, sp.support, kw);
      for (int e = 0; e < 3; ++e) {
        const AxisWeights& a = kw.ax[e];
        std::vector<int> ec;
        std::vector<double> ew;
        for (int c = 0; c < a.count; ++c) {
          const int ic = fold_cell_index(a.i0 + c, g.n[e], g.periodic[e]);
          std::size_t q = 0;
          while (q < ec.size() && ec[q] != ic) ++q;
          if (q < ec.size()) {
            ew[q] += a.w[c];
          } else {
            ec.push_back(ic);
            ew.push_back(a.w[c]);
          }
        }
        merged += a.count - static_cast<int>(ec.size());
        ASSERT_EQ(cnt(p, e), static_cast<int>(ec.size())) << bw << " " << p << " " << e;
        ASSERT_LE(a.count, t.width[e]) << bw << " " << e;
        ASSERT_LE(cnt(p, e), g.n[e]);
        for (std::size_t c = 0; c < ec.size(); ++c) {
          ASSERT_EQ(cell(p, t.offset[e] + c), ec[c]);
          ASSERT_EQ(w(p, t.offset[e] + c), ew[c]);
        }
      }
    }
    if (bw > 0.04) EXPECT_GT(merged, 0);  // the wide kernel folds onto the walls and wraps
    // deposit_scalar is deposit_vector's first component, bit for bit.
    ScalarView<> q("hdz::test::q", d.n);
    Vec3View<> qv("hdz::test::qv", d.n);
    {
      auto hq = Kokkos::create_mirror_view(q);
      auto hqv = Kokkos::create_mirror_view(qv);
      for (int i = 0; i < d.n; ++i) {
        hq(i) = 1.0 + 0.37 * i;
        hqv(i, 0) = hq(i);
        hqv(i, 1) = hqv(i, 2) = 0.0;
      }
      Kokkos::deep_copy(q, hq);
      Kokkos::deep_copy(qv, hqv);
    }
    cfd::Field3<> fs = cell_field(g, "hdz::test::fs");
    CellVec3<> fv("hdz::test::fv", g.n[0], g.n[1], g.n[2]);
    deposit_scalar(t, q, 0.5, fs);
    deposit_vector(t, qv, 0.5, fv);
    auto hs = Kokkos::create_mirror_view_and_copy(HostSpace(), fs);
    auto hv = Kokkos::create_mirror_view_and_copy(HostSpace(), fv);
    for (int i = 0; i < g.n[0]; ++i)
      for (int j = 0; j < g.n[1]; ++j)
        for (int k = 0; k < g.n[2]; ++k) ASSERT_EQ(hs(i, j, k), hv(i, j, k, 0));
  }
}

TEST(CouplingVoidFraction, KernelWindowWalkVisitsEachTableCellOnceInOrder) {
  // The one walk every transfer uses: for each grain, one row call per (x, y) pair of its table
  // row, then its z cells in table order (x outermost), the solid ones skipped only with the mask,
  // each handed its z weight; the products (w_x w_y) w_z summed in that order equal a host walk of
  // the same table to the bit, and over the whole window they are the grain's partition of unity.
  cfd::MacGrid g = box_grid();
  g.periodic[1] = true;
  const DeviceGrainSet d = to_device(random_grains(g, 500, 23));
  cfd::Flag3<> solid("hdz::test::walk_solid", g.n[0], g.n[1], g.n[2]);
  auto hsol = Kokkos::create_mirror_view(solid);
  for (int i = 0; i < g.n[0]; ++i)
    for (int j = 0; j < g.n[1]; ++j)
      for (int k = 0; k < g.n[2]; ++k) hsol(i, j, k) = ((i * 7 + j * 3 + k * 5) % 4 == 0) ? 1 : 0;
  Kokkos::deep_copy(solid, hsol);
  for (const double bw : {0.008, 0.025}) {
    SmoothingParams sp;
    sp.bandwidth = bw;
    KernelTable t;
    build_kernel_table(g, sp, d.x, d.n, t);
    auto cell = Kokkos::create_mirror_view_and_copy(HostSpace(), t.cell);
    auto w = Kokkos::create_mirror_view_and_copy(HostSpace(), t.w);
    auto cnt = Kokkos::create_mirror_view_and_copy(HostSpace(), t.count);
    for (const bool skip : {false, true}) {
      const WalkRecords r = record_walks(t, solid, skip);
      auto calls = Kokkos::create_mirror_view_and_copy(HostSpace(), r.calls);
      auto wsum = Kokkos::create_mirror_view_and_copy(HostSpace(), r.wsum);
      auto order = Kokkos::create_mirror_view_and_copy(HostSpace(), r.order);
      int skipped = 0;
      for (int p = 0; p < d.n; ++p) {
        int cells = 0;
        double ws = 0.0;
        std::uint64_t ord = 0;
        for (int a = 0; a < cnt(p, 0); ++a)
          for (int c = 0; c < cnt(p, 1); ++c) {
            const double wxy = w(p, t.offset[0] + a) * w(p, t.offset[1] + c);
            for (int e = 0; e < cnt(p, 2); ++e) {
              const int i = cell(p, t.offset[0] + a), j = cell(p, t.offset[1] + c),
                        k = cell(p, t.offset[2] + e);
              if (skip && hsol(i, j, k)) {
                ++skipped;
                continue;
              }
              ++cells;
              ws += wxy * w(p, t.offset[2] + e);
              ord = ord * 1000003u + static_cast<std::uint64_t>((i * 64 + j) * 64 + k);
            }
          }
        ASSERT_EQ(calls(p, 0), cells) << bw << " " << p;
        ASSERT_EQ(calls(p, 1), cnt(p, 0) * cnt(p, 1)) << bw << " " << p;
        ASSERT_EQ(calls(p, 2), cnt(p, 0) * cnt(p, 1)) << bw << " " << p;
        ASSERT_EQ(wsum(p), ws) << bw << " " << p;
        ASSERT_EQ(order(p), ord) << bw << " " << p;
        // Each axis' weights sum to 1 to round-off, so the whole window's products do too.
        if (!skip) {
          ASSERT_NEAR(wsum(p), 1.0, 1e-14) << bw << " " << p;
        }
      }
      if (skip) {
        EXPECT_GT(skipped, 0);
      }
    }
  }
}

TEST(CouplingVoidFraction, OnePassReadsEqualTheSeparateInterpolations) {
  // interpolate_many reads two vector and three scalar fields in one pass: each output equal to
  // the bit to its own interpolate_vector / interpolate_scalar, with the barrier's mask on; a
  // field left out is not written.
  cfd::MacGrid g = box_grid();
  const HostGrainSet s = random_grains(g, 600, 17);
  const DeviceGrainSet d = to_device(s);
  SmoothingParams sp;
  sp.bandwidth = 0.025;
  KernelTable t;
  build_kernel_table(g, sp, d.x, d.n, t);
  cfd::Flag3<> solid("hdz::test::solid_flags", g.n[0], g.n[1], g.n[2]);
  {
    auto hs = Kokkos::create_mirror_view(solid);
    for (int i = 0; i < g.n[0]; ++i)
      for (int j = 0; j < g.n[1]; ++j)
        for (int k = 0; k < g.n[2]; ++k) hs(i, j, k) = (i >= 9 && i <= 10 && k <= 2) ? 1 : 0;
    Kokkos::deep_copy(solid, hs);
  }
  ScalarView<> inv_w;
  const CellMask mask = fluid_weights(t, solid, inv_w);
  ASSERT_TRUE(mask.on);
  CellVec3<> u("hdz::test::u", g.n[0], g.n[1], g.n[2]), tau("hdz::test::tau", g.n[0], g.n[1], g.n[2]);
  cfd::Field3<> f[3] = {cell_field(g, "hdz::test::f0"), cell_field(g, "hdz::test::f1"),
                        cell_field(g, "hdz::test::f2")};
  {
    auto hu = Kokkos::create_mirror_view(u);
    auto ht = Kokkos::create_mirror_view(tau);
    auto h0 = Kokkos::create_mirror_view(f[0]);
    auto h1 = Kokkos::create_mirror_view(f[1]);
    auto h2 = Kokkos::create_mirror_view(f[2]);
    for (int i = 0; i < g.n[0]; ++i)
      for (int j = 0; j < g.n[1]; ++j)
        for (int k = 0; k < g.n[2]; ++k) {
          for (int e = 0; e < 3; ++e) {
            hu(i, j, k, e) = std::sin(0.3 * i + e) + 0.1 * j * k;
            ht(i, j, k, e) = std::cos(0.7 * k - e) * (1.0 + i);
          }
          h0(i, j, k) = 0.4 + 0.01 * i * j;
          h1(i, j, k) = std::exp(-0.1 * k) * (j + 1);
          h2(i, j, k) = 3.0 * i - 2.0 * k + 0.5 * j;
        }
    Kokkos::deep_copy(u, hu);
    Kokkos::deep_copy(tau, ht);
    Kokkos::deep_copy(f[0], h0);
    Kokkos::deep_copy(f[1], h1);
    Kokkos::deep_copy(f[2], h2);
  }
  GrainReads r;
  r.vec_in[0] = u;
  r.vec_in[1] = tau;
  for (int q = 0; q < 3; ++q) {
    r.sca_in[q] = f[q];
    r.sca_out[q] = ScalarView<>("hdz::test::many_s", d.n);
  }
  r.vec_out[0] = Vec3View<>("hdz::test::many_u", d.n);
  r.vec_out[1] = Vec3View<>("hdz::test::many_t", d.n);
  interpolate_many(t, r, mask);
  Vec3View<> ru("hdz::test::one_u", d.n), rt("hdz::test::one_t", d.n);
  interpolate_vector(t, u, ru, mask);
  interpolate_vector(t, tau, rt, mask);
  auto hu = Kokkos::create_mirror_view_and_copy(HostSpace(), ru);
  auto ht = Kokkos::create_mirror_view_and_copy(HostSpace(), rt);
  auto mu = Kokkos::create_mirror_view_and_copy(HostSpace(), r.vec_out[0]);
  auto mt = Kokkos::create_mirror_view_and_copy(HostSpace(), r.vec_out[1]);
  for (int p = 0; p < d.n; ++p)
    for (int e = 0; e < 3; ++e) {
      ASSERT_EQ(mu(p, e), hu(p, e));
      ASSERT_EQ(mt(p, e), ht(p, e));
    }
  for (int q = 0; q < 3; ++q) {
    ScalarView<> one("hdz::test::one_s", d.n);
    interpolate_scalar(t, f[q], one, mask);
    auto h1 = Kokkos::create_mirror_view_and_copy(HostSpace(), one);
    auto hm = Kokkos::create_mirror_view_and_copy(HostSpace(), r.sca_out[q]);
    for (int p = 0; p < d.n; ++p) ASSERT_EQ(hm(p), h1(p)) << q;
  }
  // Left out: the second vector and the last scalar keep what they held.
  GrainReads partial = r;
  partial.vec_in[1] = CellVec3<>();
  partial.sca_in[2] = cfd::Field3<>();
  Kokkos::deep_copy(partial.vec_out[1], -7.0);
  Kokkos::deep_copy(partial.sca_out[2], -7.0);
  interpolate_many(t, partial, mask);
  auto pt = Kokkos::create_mirror_view_and_copy(HostSpace(), partial.vec_out[1]);
  auto ps = Kokkos::create_mirror_view_and_copy(HostSpace(), partial.sca_out[2]);
  for (int p = 0; p < d.n; ++p) {
    ASSERT_EQ(pt(p, 0), -7.0);
    ASSERT_EQ(ps(p), -7.0);
  }
}
