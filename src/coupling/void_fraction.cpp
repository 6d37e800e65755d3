// Kernel-smoothed deposit of grain volume and force on the fluid's cell centres, the void
// fraction, and the interpolation back to the grains (see void_fraction.hpp).
#include "src/coupling/void_fraction.hpp"

#include <Kokkos_ScatterView.hpp>
#include <stdexcept>
#include <string>

#include "kernels/coupling/smoothing_kernel.hpp"

namespace hdz {
namespace coupling {

namespace {
using Scatter1 =
    Kokkos::Experimental::ScatterView<double***, typename cfd::Field3<>::array_layout, ExecSpace>;
using Scatter3 =
    Kokkos::Experimental::ScatterView<double*** [3], typename CellVec3<>::array_layout, ExecSpace>;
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

void deposit_volume(const cfd::MacGrid& g, const SmoothingParams& sp, const Vec3View<>& x,
                    const ScalarView<>& r, int n, const cfd::Field3<>& out, const CellMask& mask) {
  Kokkos::Profiling::pushRegion("hdz::coupling::deposit_volume");
  check_smoothing(g, sp);
  Kokkos::deep_copy(out, 0.0);
  Scatter1 sv(out);
  const double b = sp.bandwidth, support = sp.support;
  const bool masked = mask.on;
  const cfd::Flag3<> solid = mask.solid;
  const ScalarView<> iw = mask.inv_w;
  Kokkos::parallel_for(
      "hdz::coupling::deposit_volume", Kokkos::RangePolicy<ExecSpace>(0, n), KOKKOS_LAMBDA(int p) {
        KernelWeights kw;
        kernel_weights(g, load3(x, p), b, support, kw);
        const double rp = r(p);
        const double vol = (4.0 / 3.0) * M_PI * rp * rp * rp * (masked ? iw(p) : 1.0);
        auto acc = sv.access();
        const AxisWeights &wx = kw.ax[0], &wy = kw.ax[1], &wz = kw.ax[2];
        for (int a = 0; a < wx.count; ++a) {
          const int i = fold_cell_index(wx.i0 + a, g.n[0], g.periodic[0]);
          for (int c = 0; c < wy.count; ++c) {
            const int j = fold_cell_index(wy.i0 + c, g.n[1], g.periodic[1]);
            const double vxy = vol * wx.w[a] * wy.w[c];
            for (int d = 0; d < wz.count; ++d) {
              const int k = fold_cell_index(wz.i0 + d, g.n[2], g.periodic[2]);
              if (masked && solid(i, j, k)) continue;
              acc(i, j, k) += vxy * wz.w[d];
            }
          }
        }
      });
  auto dst = out;  // contribute takes the View by non-const reference
  Kokkos::Experimental::contribute(dst, sv);
  Kokkos::Profiling::popRegion();
}

void deposit_vector(const cfd::MacGrid& g, const SmoothingParams& sp, const Vec3View<>& x,
                    const Vec3View<>& v, int n, double scale, const CellVec3<>& out, const CellMask& mask) {
  Kokkos::Profiling::pushRegion("hdz::coupling::deposit_vector");
  check_smoothing(g, sp);
  Kokkos::deep_copy(out, 0.0);
  Scatter3 sv(out);
  const double b = sp.bandwidth, support = sp.support;
  const bool masked = mask.on;
  const cfd::Flag3<> solid = mask.solid;
  const ScalarView<> iw = mask.inv_w;
  Kokkos::parallel_for(
      "hdz::coupling::deposit_vector", Kokkos::RangePolicy<ExecSpace>(0, n), KOKKOS_LAMBDA(int p) {
        KernelWeights kw;
        kernel_weights(g, load3(x, p), b, support, kw);
        const Vec3 q = (scale * (masked ? iw(p) : 1.0)) * load3(v, p);
        auto acc = sv.access();
        const AxisWeights &wx = kw.ax[0], &wy = kw.ax[1], &wz = kw.ax[2];
        for (int a = 0; a < wx.count; ++a) {
          const int i = fold_cell_index(wx.i0 + a, g.n[0], g.periodic[0]);
          for (int c = 0; c < wy.count; ++c) {
            const int j = fold_cell_index(wy.i0 + c, g.n[1], g.periodic[1]);
            const double wxy = wx.w[a] * wy.w[c];
            for (int d = 0; d < wz.count; ++d) {
              const int k = fold_cell_index(wz.i0 + d, g.n[2], g.periodic[2]);
              if (masked && solid(i, j, k)) continue;
              const double w = wxy * wz.w[d];
              acc(i, j, k, 0) += w * q.x;
              acc(i, j, k, 1) += w * q.y;
              acc(i, j, k, 2) += w * q.z;
            }
          }
        }
      });
  auto dst = out;  // contribute takes the View by non-const reference
  Kokkos::Experimental::contribute(dst, sv);
  Kokkos::Profiling::popRegion();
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

void interpolate_scalar(const cfd::MacGrid& g, const SmoothingParams& sp, const Vec3View<>& x, int n,
                        const cfd::Field3<>& f, const ScalarView<>& out, const CellMask& mask) {
  Kokkos::Profiling::pushRegion("hdz::coupling::interpolate_scalar");
  check_smoothing(g, sp);
  const double b = sp.bandwidth, support = sp.support;
  const bool masked = mask.on;
  const cfd::Flag3<> solid = mask.solid;
  const ScalarView<> iw = mask.inv_w;
  Kokkos::parallel_for(
      "hdz::coupling::interpolate_scalar", Kokkos::RangePolicy<ExecSpace>(0, n), KOKKOS_LAMBDA(int p) {
        KernelWeights kw;
        kernel_weights(g, load3(x, p), b, support, kw);
        const AxisWeights &wx = kw.ax[0], &wy = kw.ax[1], &wz = kw.ax[2];
        double s = 0.0;
        for (int a = 0; a < wx.count; ++a) {
          const int i = fold_cell_index(wx.i0 + a, g.n[0], g.periodic[0]);
          for (int c = 0; c < wy.count; ++c) {
            const int j = fold_cell_index(wy.i0 + c, g.n[1], g.periodic[1]);
            double sz = 0.0;
            for (int d = 0; d < wz.count; ++d) {
              const int k = fold_cell_index(wz.i0 + d, g.n[2], g.periodic[2]);
              if (masked && solid(i, j, k)) continue;
              sz += wz.w[d] * f(i, j, k);
            }
            s += wx.w[a] * wy.w[c] * sz;
          }
        }
        out(p) = masked ? s * iw(p) : s;
      });
  Kokkos::Profiling::popRegion();
}

void interpolate_vector(const cfd::MacGrid& g, const SmoothingParams& sp, const Vec3View<>& x, int n,
                        const CellVec3<>& f, const Vec3View<>& out, const CellMask& mask) {
  Kokkos::Profiling::pushRegion("hdz::coupling::interpolate_vector");
  check_smoothing(g, sp);
  const double b = sp.bandwidth, support = sp.support;
  const bool masked = mask.on;
  const cfd::Flag3<> solid = mask.solid;
  const ScalarView<> iw = mask.inv_w;
  Kokkos::parallel_for(
      "hdz::coupling::interpolate_vector", Kokkos::RangePolicy<ExecSpace>(0, n), KOKKOS_LAMBDA(int p) {
        KernelWeights kw;
        kernel_weights(g, load3(x, p), b, support, kw);
        const AxisWeights &wx = kw.ax[0], &wy = kw.ax[1], &wz = kw.ax[2];
        double s[3] = {0.0, 0.0, 0.0};
        for (int a = 0; a < wx.count; ++a) {
          const int i = fold_cell_index(wx.i0 + a, g.n[0], g.periodic[0]);
          for (int c = 0; c < wy.count; ++c) {
            const int j = fold_cell_index(wy.i0 + c, g.n[1], g.periodic[1]);
            const double wxy = wx.w[a] * wy.w[c];
            for (int d = 0; d < wz.count; ++d) {
              const int k = fold_cell_index(wz.i0 + d, g.n[2], g.periodic[2]);
              if (masked && solid(i, j, k)) continue;
              const double w = wxy * wz.w[d];
              for (int e = 0; e < 3; ++e) s[e] += w * f(i, j, k, e);
            }
          }
        }
        const double q = masked ? iw(p) : 1.0;
        for (int e = 0; e < 3; ++e) out(p, e) = q * s[e];
      });
  Kokkos::Profiling::popRegion();
}

CellMask fluid_weights(const cfd::MacGrid& g, const SmoothingParams& sp, const Vec3View<>& x, int n,
                       const cfd::Flag3<>& solid, ScalarView<>& inv_w) {
  if (inv_w.extent(0) < static_cast<std::size_t>(n))
    inv_w = ScalarView<>("hdz::coupling::inv_fluid_weight", n);
  CellMask m;
  m.solid = solid;
  m.inv_w = inv_w;
  check_smoothing(g, sp);
  const double b = sp.bandwidth, support = sp.support;
  auto iw = inv_w;
  int touching = 0;
  Kokkos::parallel_reduce(
      "hdz::coupling::fluid_weights", Kokkos::RangePolicy<ExecSpace>(0, n),
      KOKKOS_LAMBDA(int p, int& cnt) {
        KernelWeights kw;
        kernel_weights(g, load3(x, p), b, support, kw);
        const AxisWeights &wx = kw.ax[0], &wy = kw.ax[1], &wz = kw.ax[2];
        double s = 0.0, all = 0.0;
        for (int a = 0; a < wx.count; ++a) {
          const int i = fold_cell_index(wx.i0 + a, g.n[0], g.periodic[0]);
          for (int c = 0; c < wy.count; ++c) {
            const int j = fold_cell_index(wy.i0 + c, g.n[1], g.periodic[1]);
            for (int d = 0; d < wz.count; ++d) {
              const int k = fold_cell_index(wz.i0 + d, g.n[2], g.periodic[2]);
              const double w = wx.w[a] * wy.w[c] * wz.w[d];
              all += w;
              if (!solid(i, j, k)) s += w;
            }
          }
        }
        iw(p) = s > 0.0 ? 1.0 / s : 0.0;
        if (s < all) ++cnt;
      },
      touching);
  m.on = touching > 0;
  return m;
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
