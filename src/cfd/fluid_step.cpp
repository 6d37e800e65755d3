// FluidSolver::step and the time-step control: the order of the stages of one step (header) and
// the adaptive step of Kang, Fedkiw & Liu (2000).
#include <algorithm>
#include <cmath>

#include "src/cfd/fluid_solver.hpp"
#include "src/cfd/fluid_solver_detail.hpp"

namespace hdz::cfd {

using namespace detail;

FluidStepStats FluidSolver::step(double dt) {
  Kokkos::Profiling::pushRegion("hdz::cfd::step");
  stats_ = FluidStepStats{};
  stats_.dt = dt;
  if (!pressure_ready_) initialise_pressure();
  // Stage wall times (fenced) for the performance log; the fences cost nothing on the host.
  Kokkos::Timer timer;
  auto lap = [&timer](double& t) {
    Kokkos::fence();
    t = timer.seconds();
    timer.reset();
  };
  ensure_viscosity();
  lap(stats_.seconds[0]);
  if (!coupled_) {
    advect_vof(dt);
    update_density();
    lap(stats_.seconds[1]);
  }
  momentum_predictor(dt);
  lap(stats_.seconds[2]);
  viscous_solve(dt);
  lap(stats_.seconds[3]);
  pressure_projection(dt);
  lap(stats_.seconds[4]);
  correct(dt);
  lap(stats_.seconds[5]);
  if (coupled_) {  // the fraction moves with the projected velocity, then eps_prev = eps
    advect_vof(dt);
    update_density();
    Kokkos::deep_copy(eps_prev_, eps_);
    lap(stats_.seconds[1]);
  }
  time_ += dt;
  ++nstep_;
  Kokkos::Profiling::popRegion();
  return stats_;
}

double FluidSolver::stable_dt() const {
  if (prm_.dt_fixed > 0.0) return prm_.dt_fixed;
  // Kang, Fedkiw & Liu (2000), J. Sci. Comput. 15:323, eq. (the convective C and body-force G
  // terms): dt (C + sqrt(C^2 + 4 G^2)) / 2 <= 1, here times cfl.
  double C = 0.0, G2 = 0.0;
  for (int d = 0; d < 3; ++d) {
    if (g_.flat(d)) continue;
    const Field3<> u = u_.c[d];
    double m = 0.0;
    reduce3(
        "hdz::cfd::max_speed", face_policy(g_, d),
        KOKKOS_LAMBDA(int i, int j, int k, double& acc) { acc = math::fmax(acc, math::fabs(u(i, j, k))); },
        Kokkos::Max<double>(m));
    C += rank_max(m) / g_.h[d];
    G2 += std::fabs(prm_.gravity[d]) / g_.h[d];
  }
  const double dt = prm_.cfl * 2.0 / (C + std::sqrt(C * C + 4.0 * G2));
  return std::min(dt, prm_.dt_max);
}

}  // namespace hdz::cfd
