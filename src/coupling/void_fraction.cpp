// Kernel-smoothed deposit of grain volume and force on the fluid's cell centres, the void
// fraction, and the interpolation back to the grains (see void_fraction.hpp).
#include "src/coupling/void_fraction.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "kernels/coupling/kernel_window.hpp"
#include "kernels/coupling/smoothing_kernel.hpp"
#include "kernels/coupling/transfer_quantities.hpp"
#include "src/core_base/scatter_reduce.hpp"

namespace hdz {
namespace coupling {

namespace {
using Scatter1 = ScatterOf<cfd::Field3<>>;
using Scatter3 = ScatterOf<CellVec3<>>;
}  // namespace

void check_smoothing(const cfd::MacGrid& g, const SmoothingParams& sp) {
  if (!(sp.bandwidth > 0.0) || !(sp.support > 0.0))
    throw std::invalid_argument("hdz::coupling: smoothing bandwidth and support must be positive");
  for (int e = 0; e < 3; ++e) {
    if (g.periodic[e] && g.n[e] == 1) continue;
    const double rmax = (0.5 * max_kernel_cells - 1.0) * g.h[e];
    if (sp.support * sp.bandwidth > rmax)
      throw std::invalid_argument("hdz::coupling: smoothing radius " +
                                  std::to_string(sp.support * sp.bandwidth) + " m exceeds " +
                                  std::to_string(rmax) + " m (" + std::to_string(max_kernel_cells / 2 - 1) +
                                  " cells) along axis " + std::to_string(e));
  }
}

int void_fraction(const cfd::MacGrid& g, const SmoothingParams& sp, const cfd::Field3<>& solid,
                  const cfd::Field3<>& eps) {
  const double inv_vc = 1.0 / g.cell_volume(), eps_min = sp.eps_min;
  int clipped = 0;
  Kokkos::parallel_reduce(
      "hdz::coupling::void_fraction",
      Kokkos::MDRangePolicy<ExecSpace, Kokkos::Rank<3>>({0, 0, 0}, {g.n[0], g.n[1], g.n[2]}),
      KOKKOS_LAMBDA(int i, int j, int k, int& nclip) {
        const double e = 1.0 - solid(i, j, k) * inv_vc;
        if (e < eps_min) {
          eps(i, j, k) = eps_min;
          ++nclip;
        } else {
          eps(i, j, k) = e;
        }
      },
      clipped);
  return clipped;
}

int kernel_axis_width(const cfd::MacGrid& g, const SmoothingParams& sp, int e) {
  if (g.periodic[e] && g.n[e] == 1) return 1;
  const double h = g.h[e], b = sp.bandwidth;
  if (b < min_bandwidth_cells * h) return 2;
  // R as axis_weights takes it.
  const double rmax = (0.5 * max_kernel_cells - 1.0) * h;
  double R = sp.support * b > h ? sp.support * b : h;
  R = R < rmax ? R : rmax;
  const int w = static_cast<int>(std::floor(2.0 * R / h)) + 2;
  return w < max_kernel_cells ? w : max_kernel_cells;
}

void build_kernel_table(const cfd::MacGrid& g, const SmoothingParams& sp, const Vec3View<>& x, int n,
                        KernelTable& t) {
  check_smoothing(g, sp);
  int width[3], cols = 0;
  for (int e = 0; e < 3; ++e) {
    width[e] = kernel_axis_width(g, sp, e);
    t.offset[e] = cols;
    cols += width[e];
  }
  const bool grow = static_cast<int>(t.cell.extent(0)) < n || static_cast<int>(t.cell.extent(1)) != cols;
  if (grow) {
    const int cap = n > 0 ? n : 1;
    t.cell = Kokkos::View<int**, MemSpace>("hdz::coupling::kernel_cell", cap, cols);
    t.w = Kokkos::View<double**, MemSpace>("hdz::coupling::kernel_weight", cap, cols);
    t.count = Kokkos::View<int* [3], MemSpace>("hdz::coupling::kernel_count", cap);
  }
  t.grid = g;
  t.n = n;
  for (int e = 0; e < 3; ++e) t.width[e] = width[e];
  const double b = sp.bandwidth, support = sp.support;
  const int o0 = t.offset[0], o1 = t.offset[1], o2 = t.offset[2];
  const int w0 = width[0], w1 = width[1], w2 = width[2];
  auto cell = t.cell;
  auto wt = t.w;
  auto cnt = t.count;
  Kokkos::parallel_for(
      "hdz::coupling::kernel_table", Kokkos::RangePolicy<ExecSpace>(0, n), KOKKOS_LAMBDA(int p) {
        KernelWeights kw;
        kernel_weights(g, load3(x, p), b, support, kw);
        const int off[3] = {o0, o1, o2}, wid[3] = {w0, w1, w2};
        for (int e = 0; e < 3; ++e) {
          const AxisWeights& a = kw.ax[e];
          if (a.count > wid[e]) Kokkos::abort("hdz::coupling::kernel_table: a window exceeds its columns");
          // Cells the fold maps together (a window wider than a narrow axis, or reaching past a
          // wall) are merged, their weights summed in window order: each cell appears once.
          int m = 0;
          for (int c = 0; c < a.count; ++c) {
            const int ic = fold_cell_index(a.i0 + c, g.n[e], g.periodic[e]);
            int q = 0;
            while (q < m && cell(p, off[e] + q) != ic) ++q;
            if (q < m) {
              wt(p, off[e] + q) += a.w[c];
            } else {
              cell(p, off[e] + m) = ic;
              wt(p, off[e] + m) = a.w[c];
              ++m;
            }
          }
          cnt(p, e) = m;
        }
      });
}

namespace {
KernelTable table_of(const cfd::MacGrid& g, const SmoothingParams& sp, const Vec3View<>& x, int n) {
  KernelTable t;
  build_kernel_table(g, sp, x, n, t);
  return t;
}
}  // namespace

// Every transfer below is one parallel_for over the grains that walks each grain's window in the
// order (x, y, z), the weights' products formed as (w_x w_y) w_z: with walk_kernel_window
// (kernels/coupling/kernel_window.hpp) and the functor of its quantity
// (kernels/coupling/transfer_quantities.hpp).

namespace {
FluidCells fluid_cells(const CellMask& mask) {
  FluidCells f;
  f.on = mask.on;
  f.solid = mask.solid;
  return f;
}
}  // namespace

void deposit_volume(const KernelTable& t, const ScalarView<>& r, const cfd::Field3<>& out,
                    const CellMask& mask) {
  Kokkos::Profiling::pushRegion("hdz::coupling::deposit_volume");
  Kokkos::deep_copy(out, 0.0);
  Scatter1 sv(out);
  const bool masked = mask.on;
  const FluidCells skip = fluid_cells(mask);
  const ScalarView<> iw = mask.inv_w;
  const KernelWindows win = t.windows();
  Kokkos::parallel_for(
      "hdz::coupling::deposit_volume", Kokkos::RangePolicy<ExecSpace>(0, t.n), KOKKOS_LAMBDA(int p) {
        const double rp = r(p);
        const double vol = (4.0 / 3.0) * M_PI * rp * rp * rp * (masked ? iw(p) : 1.0);
        VolumeP2G<decltype(sv.access())> q{sv.access(), vol};
        walk_kernel_window(win, p, skip, q);
      });
  auto dst = out;  // contribute takes the View by non-const reference
  Kokkos::Experimental::contribute(dst, sv);
  Kokkos::Profiling::popRegion();
}

void deposit_vector(const KernelTable& t, const Vec3View<>& v, double scale, const CellVec3<>& out,
                    const CellMask& mask) {
  Kokkos::Profiling::pushRegion("hdz::coupling::deposit_vector");
  Kokkos::deep_copy(out, 0.0);
  Scatter3 sv(out);
  const bool masked = mask.on;
  const FluidCells skip = fluid_cells(mask);
  const ScalarView<> iw = mask.inv_w;
  const KernelWindows win = t.windows();
  Kokkos::parallel_for(
      "hdz::coupling::deposit_vector", Kokkos::RangePolicy<ExecSpace>(0, t.n), KOKKOS_LAMBDA(int p) {
        const Vec3 q = (scale * (masked ? iw(p) : 1.0)) * load3(v, p);
        VectorP2G<decltype(sv.access())> d{sv.access(), q.x, q.y, q.z};
        walk_kernel_window(win, p, skip, d);
      });
  auto dst = out;  // contribute takes the View by non-const reference
  Kokkos::Experimental::contribute(dst, sv);
  Kokkos::Profiling::popRegion();
}

void deposit_scalar(const KernelTable& t, const ScalarView<>& s, double scale, const cfd::Field3<>& out,
                    const CellMask& mask) {
  Kokkos::Profiling::pushRegion("hdz::coupling::deposit_scalar");
  Kokkos::deep_copy(out, 0.0);
  Scatter1 sv(out);
  const bool masked = mask.on;
  const FluidCells skip = fluid_cells(mask);
  const ScalarView<> iw = mask.inv_w;
  const KernelWindows win = t.windows();
  Kokkos::parallel_for(
      "hdz::coupling::deposit_scalar", Kokkos::RangePolicy<ExecSpace>(0, t.n), KOKKOS_LAMBDA(int p) {
        ScalarP2G<decltype(sv.access())> q{sv.access(), (scale * (masked ? iw(p) : 1.0)) * s(p)};
        walk_kernel_window(win, p, skip, q);
      });
  auto dst = out;  // contribute takes the View by non-const reference
  Kokkos::Experimental::contribute(dst, sv);
  Kokkos::Profiling::popRegion();
}

void interpolate_scalar(const KernelTable& t, const cfd::Field3<>& f, const ScalarView<>& out,
                        const CellMask& mask) {
  Kokkos::Profiling::pushRegion("hdz::coupling::interpolate_scalar");
  const bool masked = mask.on;
  const FluidCells skip = fluid_cells(mask);
  const ScalarView<> iw = mask.inv_w;
  const KernelWindows win = t.windows();
  Kokkos::parallel_for(
      "hdz::coupling::interpolate_scalar", Kokkos::RangePolicy<ExecSpace>(0, t.n), KOKKOS_LAMBDA(int p) {
        ScalarG2P<cfd::Field3<>> q{f};
        walk_kernel_window(win, p, skip, q);
        out(p) = masked ? q.s * iw(p) : q.s;
      });
  Kokkos::Profiling::popRegion();
}

void interpolate_vector(const KernelTable& t, const CellVec3<>& f, const Vec3View<>& out,
                        const CellMask& mask) {
  Kokkos::Profiling::pushRegion("hdz::coupling::interpolate_vector");
  const bool masked = mask.on;
  const FluidCells skip = fluid_cells(mask);
  const ScalarView<> iw = mask.inv_w;
  const KernelWindows win = t.windows();
  Kokkos::parallel_for(
      "hdz::coupling::interpolate_vector", Kokkos::RangePolicy<ExecSpace>(0, t.n), KOKKOS_LAMBDA(int p) {
        VectorG2P<CellVec3<>> q{f};
        walk_kernel_window(win, p, skip, q);
        const double c = masked ? iw(p) : 1.0;
        out(p, 0) = c * q.sx;
        out(p, 1) = c * q.sy;
        out(p, 2) = c * q.sz;
      });
  Kokkos::Profiling::popRegion();
}

void interpolate_many(const KernelTable& t, const GrainReads& r, const CellMask& mask) {
  Kokkos::Profiling::pushRegion("hdz::coupling::interpolate_many");
  const bool masked = mask.on;
  const FluidCells skip = fluid_cells(mask);
  const ScalarView<> iw = mask.inv_w;
  const KernelWindows win = t.windows();
  const CellVec3<> v0 = r.vec_in[0], v1 = r.vec_in[1];
  const Vec3View<> w0 = r.vec_out[0], w1 = r.vec_out[1];
  const cfd::Field3<> f0 = r.sca_in[0], f1 = r.sca_in[1], f2 = r.sca_in[2];
  const ScalarView<> g0 = r.sca_out[0], g1 = r.sca_out[1], g2 = r.sca_out[2];
  const bool hv0 = v0.data() != nullptr, hv1 = v1.data() != nullptr;
  const bool hs0 = f0.data() != nullptr, hs1 = f1.data() != nullptr, hs2 = f2.data() != nullptr;
  Kokkos::parallel_for(
      "hdz::coupling::interpolate_many", Kokkos::RangePolicy<ExecSpace>(0, t.n), KOKKOS_LAMBDA(int p) {
        ManyG2P<CellVec3<>, cfd::Field3<>> m{v0, v1, f0, f1, f2, hv0, hv1, hs0, hs1, hs2};
        walk_kernel_window(win, p, skip, m);
        const double q = masked ? iw(p) : 1.0;
        if (hv0)
          for (int e = 0; e < 3; ++e) w0(p, e) = q * m.a0[e];
        if (hv1)
          for (int e = 0; e < 3; ++e) w1(p, e) = q * m.a1[e];
        if (hs0) g0(p) = masked ? m.s0 * iw(p) : m.s0;
        if (hs1) g1(p) = masked ? m.s1 * iw(p) : m.s1;
        if (hs2) g2(p) = masked ? m.s2 * iw(p) : m.s2;
      });
  Kokkos::Profiling::popRegion();
}

CellMask fluid_weights(const KernelTable& t, const cfd::Flag3<>& solid, ScalarView<>& inv_w) {
  const int n = t.n;
  if (inv_w.extent(0) < static_cast<std::size_t>(n))
    inv_w = ScalarView<>("hdz::coupling::inv_fluid_weight", n);
  CellMask m;
  m.solid = solid;
  m.inv_w = inv_w;
  auto iw = inv_w;
  const KernelWindows win = t.windows();
  int touching = 0;
  Kokkos::parallel_reduce(
      "hdz::coupling::fluid_weights", Kokkos::RangePolicy<ExecSpace>(0, n),
      KOKKOS_LAMBDA(int p, int& tc) {
        FluidWeight<cfd::Flag3<>> q{solid};
        walk_kernel_window(win, p, AllCells{}, q);
        iw(p) = q.fluid > 0.0 ? 1.0 / q.fluid : 0.0;
        if (q.fluid < q.all) ++tc;
      },
      touching);
  m.on = touching > 0;
  return m;
}

// The forms that compute the weights for one transfer (tests, one-off transfers).

void deposit_volume(const cfd::MacGrid& g, const SmoothingParams& sp, const Vec3View<>& x,
                    const ScalarView<>& r, int n, const cfd::Field3<>& out, const CellMask& mask) {
  deposit_volume(table_of(g, sp, x, n), r, out, mask);
}

void deposit_vector(const cfd::MacGrid& g, const SmoothingParams& sp, const Vec3View<>& x,
                    const Vec3View<>& v, int n, double scale, const CellVec3<>& out, const CellMask& mask) {
  deposit_vector(table_of(g, sp, x, n), v, scale, out, mask);
}

void interpolate_scalar(const cfd::MacGrid& g, const SmoothingParams& sp, const Vec3View<>& x, int n,
                        const cfd::Field3<>& f, const ScalarView<>& out, const CellMask& mask) {
  interpolate_scalar(table_of(g, sp, x, n), f, out, mask);
}

void interpolate_vector(const cfd::MacGrid& g, const SmoothingParams& sp, const Vec3View<>& x, int n,
                        const CellVec3<>& f, const Vec3View<>& out, const CellMask& mask) {
  interpolate_vector(table_of(g, sp, x, n), f, out, mask);
}

CellMask fluid_weights(const cfd::MacGrid& g, const SmoothingParams& sp, const Vec3View<>& x, int n,
                       const cfd::Flag3<>& solid, ScalarView<>& inv_w) {
  return fluid_weights(table_of(g, sp, x, n), solid, inv_w);
}

double field_sum(const cfd::Field3<>& f) {
  double s = 0.0;
  Kokkos::parallel_reduce(
      "hdz::coupling::field_sum",
      Kokkos::MDRangePolicy<ExecSpace, Kokkos::Rank<3>>(
          {0, 0, 0}, {int(f.extent(0)), int(f.extent(1)), int(f.extent(2))}),
      KOKKOS_LAMBDA(int i, int j, int k, double& acc) { acc += f(i, j, k); }, s);
  return s;
}

double field_sum(const CellVec3<>& f, int d) {
  double s = 0.0;
  Kokkos::parallel_reduce(
      "hdz::coupling::field_sum",
      Kokkos::MDRangePolicy<ExecSpace, Kokkos::Rank<3>>(
          {0, 0, 0}, {int(f.extent(0)), int(f.extent(1)), int(f.extent(2))}),
      KOKKOS_LAMBDA(int i, int j, int k, double& acc) { acc += f(i, j, k, d); }, s);
  return s;
}

}  // namespace coupling
}  // namespace hdz
