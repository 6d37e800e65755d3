// Fixtures shared by the coupled-exchange tests (test_coupled.cpp, test_cfdem.cpp): a fluid box,
// the grains' momentum and speed, what the fluid received at an exchange, a random suspension.
#pragma once

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "src/coupling/coupled_fluid.hpp"
#include "tests/dem/dem_test_util.hpp"

namespace hdz {
namespace coupling {
namespace test {

inline cfd::FluidParams box_fluid(int n, double L, double mu, bool periodic, Vec3 g) {
  cfd::FluidParams p;
  p.n[0] = p.n[1] = p.n[2] = n;
  p.length[0] = p.length[1] = p.length[2] = L;
  p.periodic_x = p.periodic_y = periodic;
  p.top_open = false;
  p.gravity[0] = g.x;
  p.gravity[1] = g.y;
  p.gravity[2] = g.z;
  p.rho_slurry = 1000.0;
  p.slurry.tau0 = 0.0;
  p.slurry.kappa = mu;  // Newtonian: n = 1
  p.slurry.n = 1.0;
  p.mu_air = mu;
  p.viscous_rtol = 1e-12;
  p.poisson_rtol = 1e-12;
  return p;
}

inline Vec3 grain_momentum(const dem::DemSolver& s) {
  HostGrains h(s.grains().capacity(), "copy");
  deep_copy_grains(h, s.grains());
  double P[3] = {0, 0, 0};
  for (int i = 0; i < h.n_owned; ++i)
    for (int d = 0; d < 3; ++d) P[d] += h.m(i) * h.v(i, d);
  return Vec3{P[0], P[1], P[2]};
}

inline double max_speed(const dem::DemSolver& s) {
  HostGrains h(s.grains().capacity(), "copy");
  deep_copy_grains(h, s.grains());
  double m = 0;
  for (int i = 0; i < h.n_owned; ++i) m = std::max(m, norm(load3(h.v, i)));
  return m;
}

/// Sum over the grains of the held viscous force [N].
inline Vec3 held_viscous_force(const dem::DemSolver& s, const CoupledFluid& c) {
  auto S = Kokkos::create_mirror_view_and_copy(HostSpace(), c.drag()->view());
  double F[3] = {0, 0, 0};
  for (int i = 0; i < s.grains().n_owned; ++i)
    for (int d = 0; d < 3; ++d) F[d] += S(i, DragState::visc + d);
  return Vec3{F[0], F[1], F[2]};
}

/// Kinetic energy of the grains plus that of the fluid (eps rho |u|^2 / 2 over the cells) [J].
inline double total_kinetic_energy(const dem::DemSolver& s, CoupledFluid& c, double rho) {
  HostGrains h(s.grains().capacity(), "copy");
  deep_copy_grains(h, s.grains());
  double E = 0;
  for (int i = 0; i < h.n_owned; ++i) {
    const Vec3 v = load3(h.v, i), w = load3(h.w, i);
    E += 0.5 * h.m(i) * dot(v, v) + 0.2 * h.m(i) * h.r(i) * h.r(i) * dot(w, w);
  }
  const auto e = c.fluid().host_cell_field(c.fluid().void_fraction());
  const double vc = c.fluid().grid().cell_volume();
  for (int d = 0; d < 3; ++d) {
    const auto u = c.fluid().host_cell_velocity(d);
    for (std::size_t q = 0; q < u.size(); ++q) E += 0.5 * e[q] * rho * vc * u[q] * u[q];
  }
  return E;
}

/// The impulse the fluid received at the last exchange: -T V_c sum_c f_p (with the mixture
/// inertia on, f_p is split in two fields, the held forces' reaction and the drag's).
inline Vec3 fluid_received(CoupledFluid& c, double T) {
  const double vc = c.fluid().grid().cell_volume();
  double P[3] = {0, 0, 0};
  auto add = [&](const Kokkos::View<double*** [3], MemSpace>& f) {
    auto fp = Kokkos::create_mirror_view_and_copy(HostSpace(), f);
    for (size_t i = 0; i < fp.extent(0); ++i)
      for (size_t j = 0; j < fp.extent(1); ++j)
        for (size_t k = 0; k < fp.extent(2); ++k)
          for (int d = 0; d < 3; ++d) P[d] -= T * vc * fp(i, j, k, d);
  };
  add(c.fluid().particle_force_density());
  if (c.fluid().mixture_inertia()) add(c.fluid().drag_force_density());
  return Vec3{P[0], P[1], P[2]};
}

// A dense random suspension (solid fraction 0.3) of 3 mm grains in a viscous fluid, moving through
// it at up to 0.5 m/s: beta dt / m ~ 60 per DEM step and ~ 600 per exchange. Whatever the grains
// lose to the drag and the held forces the fluid receives, to round-off; nothing diverges.
inline std::vector<dem::test::Sphere> suspension(int n, double L, double r, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  std::vector<dem::test::Sphere> s;
  const int m = static_cast<int>(std::ceil(std::cbrt(double(n))));
  const double a = L / m;
  for (int q = 0; q < n; ++q) {
    const int i = q % m, j = (q / m) % m, k = q / (m * m);
    dem::test::Sphere sp;
    sp.x = Vec3{(i + 0.5) * a, (j + 0.5) * a, (k + 0.5) * a};
    sp.v = Vec3{0.5 * (U(rng) - 0.3), 0.5 * (U(rng) - 0.5), 0.2 * (U(rng) - 0.5)};
    sp.w = Vec3{0, 0, 0};
    sp.r = r;
    sp.rho = 2650;
    s.push_back(sp);
  }
  return s;
}

}  // namespace test
}  // namespace coupling
}  // namespace hdz
