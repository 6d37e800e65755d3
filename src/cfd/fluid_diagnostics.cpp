// FluidSolver diagnostics: the slurry volume, the bounds of alpha, the largest speed and
// divergence, the front position and column height the run's log and the tests read.
#include <algorithm>
#include <vector>

#include "src/cfd/fluid_solver.hpp"
#include "src/cfd/fluid_solver_detail.hpp"

namespace hdz::cfd {

using namespace detail;

double FluidSolver::slurry_volume() const {
  const Field3<> a = alpha_, eps = eps_;
  const Flag3<> solid = solid_;
  const double vol = g_.cell_volume();
  double s = 0.0;
  reduce3(
      "hdz::cfd::slurry_volume", cell_policy(g_),
      KOKKOS_LAMBDA(int i, int j, int k, double& acc) {
        if (!solid(i, j, k)) acc += eps(i, j, k) * a(i, j, k) * vol;
      },
      s);
  return rank_sum(s);
}

double FluidSolver::alpha_min() const {
  const Field3<> a = alpha_;
  double m = 0.0;
  reduce3(
      "hdz::cfd::alpha_min", cell_policy(g_),
      KOKKOS_LAMBDA(int i, int j, int k, double& acc) { acc = math::fmin(acc, a(i, j, k)); },
      Kokkos::Min<double>(m));
  return -rank_max(-m);
}

double FluidSolver::alpha_max() const {
  const Field3<> a = alpha_;
  double m = 0.0;
  reduce3(
      "hdz::cfd::alpha_max", cell_policy(g_),
      KOKKOS_LAMBDA(int i, int j, int k, double& acc) { acc = math::fmax(acc, a(i, j, k)); },
      Kokkos::Max<double>(m));
  return rank_max(m);
}

double FluidSolver::max_speed() const {
  double best = 0.0;
  for (int d = 0; d < 3; ++d) {
    const Field3<> u = u_.c[d];
    double m = 0.0;
    reduce3(
        "hdz::cfd::max_speed", face_policy(g_, d),
        KOKKOS_LAMBDA(int i, int j, int k, double& acc) { acc = math::fmax(acc, math::fabs(u(i, j, k))); },
        Kokkos::Max<double>(m));
    best = std::max(best, m);
  }
  return rank_max(best);
}

double FluidSolver::max_divergence() const {
  const MacGrid g = g_;
  const MaskSet M{{mask_[0], mask_[1], mask_[2]}};
  const FaceSet<> U = u_, EF = eps_face_;
  const Flag3<> solid = solid_;
  double m = 0.0;
  reduce3(
      "hdz::cfd::max_divergence", cell_policy(g),
      KOKKOS_LAMBDA(int i, int j, int k, double& acc) {
        if (solid(i, j, k)) return;
        double s = volume_flux_divergence(g, U, EF, M, i, j, k);
        acc = math::fmax(acc, math::fabs(s));
      },
      Kokkos::Max<double>(m));
  return rank_max(m);
}

double FluidSolver::front_position() const {
  const auto a = host_cell_field(alpha_);
  const int nx = g_.n[0], ny = g_.n[1], nz = g_.n[2];
  double best = 0.0;
  for (int j = 0; j < ny; ++j) {
    auto A = [&](int i) { return a[(std::size_t(i) * ny + j) * nz + 0]; };
    int last = -1;
    for (int i = 0; i < nx; ++i)
      if (A(i) >= 0.5) last = i;
    if (last < 0) continue;
    double x = (last + 0.5) * g_.h[0];
    if (last + 1 < nx) {
      const double a0 = A(last), a1 = A(last + 1);
      x += (a0 - 0.5) / (a0 - a1) * g_.h[0];
    } else {
      x = nx * g_.h[0];
    }
    best = std::max(best, x);
  }
  return best;
}

double FluidSolver::column_height() const {
  const auto a = host_cell_field(alpha_);
  const int ny = g_.n[1], nz = g_.n[2];
  double s = 0.0;
  for (int j = 0; j < ny; ++j)
    for (int k = 0; k < nz; ++k) s += a[(std::size_t(0) * ny + j) * nz + k] * g_.h[2];
  return s / ny;
}

}  // namespace hdz::cfd
