// FluidSolver::advect_vof: the split THINC volume-of-fluid transport of the slurry fraction with
// the Weymouth & Yue (2010) divergence correction, in the coupled form that advects eps alpha.
#include <utility>

#include "kernels/cfd/thinc.hpp"
#include "src/cfd/fluid_solver.hpp"
#include "src/cfd/fluid_solver_detail.hpp"

namespace hdz::cfd {

using namespace detail;

void FluidSolver::advect_vof(double dt) {
  ++version_;
  Kokkos::Profiling::pushRegion("hdz::cfd::advect_vof");
  const MacGrid g = g_;
  const Field3<> a = alpha_, q = alpha0_, wy = wy_, eps = eps_;
  // Coupled: the slurry volume at the start of the step is eps_prev alpha (the grains have moved
  // since, and the velocity satisfies div(eps u) = -(eps - eps_prev)/dt).
  const bool cpl = coupled_;
  const Field3<> ep = coupled_ ? eps_prev_ : eps_;
  const Flag3<> solid = solid_;
  const FaceSet<> U = vflux_, F = flux_;
  const MaskSet M{{mask_[0], mask_[1], mask_[2]}};
  const double beta = prm_.thinc_beta;
  {
    // The volume flux per face area: eps u, and with the mixture inertia also the held grains'
    // share of the velocity change, phth D, which the projection counted (pressure_projection):
    // then div(flux) = -(eps - eps_prev)/dt holds for what the VOF transports, and a full cell stays
    // exactly full.
    const FaceSet<> UU = u_, EF = eps_face_, DL = mix_delta_;
    const Field3<> pt = phth_;
    const bool mix = mixture_;
    for (int d = 0; d < 3; ++d) {
      const int D = d;
      const Field3<> out = vflux_.c[d];
      for3(
          "hdz::cfd::vof_volume_flux", face_policy(g, d), KOKKOS_LAMBDA(int i, int j, int k) {
            double f = UU.c[D](i, j, k) * EF.c[D](i, j, k);
            if (mix) {
              const int I[3] = {i, j, k};
              f += face_density(g, pt, D, I) * DL.c[D](i, j, k);
            }
            out(i, j, k) = f;
          });
    }
    halo(vflux_);
  }
  // Weymouth & Yue (2010): the divergence term of each split sweep is weighted by the fixed
  // indicator H(alpha^n - 1/2), so the three sweeps together conserve volume exactly when
  // div(eps u) = 0, and full / empty cells stay exactly full / empty.
  for3(
      "hdz::cfd::vof_init", cell_policy(g), KOKKOS_LAMBDA(int i, int j, int k) {
        wy(i, j, k) = a(i, j, k) > 0.5 ? 1.0 : 0.0;
        q(i, j, k) = ep(i, j, k) * a(i, j, k);
      });
  halos({wy_, alpha0_});
  int order[3] = {0, 1, 2};
  if (nstep_ % 2) std::swap(order[0], order[2]);  // alternate the sweep order (Strang-like)
  for (int s = 0; s < 3; ++s) {
    const int D = order[s];
    if (g.flat(D)) continue;
    const Field3<> Fd = F.c[D];
    for3(
        "hdz::cfd::vof_flux", face_policy(g, D), KOKKOS_LAMBDA(int i, int j, int k) {
          if (M.c[D](i, j, k) == face_wall) {
            Fd(i, j, k) = 0.0;
            return;
          }
          const double vel = U.c[D](i, j, k);
          int C[3] = {i, j, k};
          if (vel > 0.0) C[D] -= 1;                       // upwind cell
          if (!cell_fluid(g, solid, C[0], C[1], C[2])) {  // inflow through the open top: air
            Fd(i, j, k) = 0.0;
            return;
          }
          const double ec = cell_value(g, eps, C[0], C[1], C[2], 1.0);
          const double ac = cell_value(g, q, C[0], C[1], C[2], 0.0) / ec;
          int Cm[3] = {C[0], C[1], C[2]}, Cp[3] = {C[0], C[1], C[2]};
          Cm[D] -= 1;
          Cp[D] += 1;
          const double am =
              cell_fluid(g, solid, Cm[0], Cm[1], Cm[2])
                  ? cell_value(g, q, Cm[0], Cm[1], Cm[2], 0.0) / cell_value(g, eps, Cm[0], Cm[1], Cm[2], 1.0)
                  : ac;
          const double ap =
              cell_fluid(g, solid, Cp[0], Cp[1], Cp[2])
                  ? cell_value(g, q, Cp[0], Cp[1], Cp[2], 0.0) / cell_value(g, eps, Cp[0], Cp[1], Cp[2], 1.0)
                  : ac;
          double c = math::fabs(vel) * dt / (ec * g.h[D]);
          c = c < 1.0 ? c : 1.0;
          const double frac = thinc_flux(am, ac, ap, c, vel > 0.0, beta);
          // Slurry volume per face area crossing in +D direction.
          Fd(i, j, k) = (vel > 0.0 ? 1.0 : -1.0) * ec * g.h[D] * frac;
        });
    halo(Fd);
    for3(
        "hdz::cfd::vof_update", cell_policy(g), KOKKOS_LAMBDA(int i, int j, int k) {
          if (solid(i, j, k)) return;
          int P[3] = {i, j, k};
          P[D] += 1;
          const double fm = face_value(g, Fd, M.c[D], D, i, j, k);
          const double fp = face_value(g, Fd, M.c[D], D, P[0], P[1], P[2]);
          const double um = face_value(g, U.c[D], M.c[D], D, i, j, k);
          const double up = face_value(g, U.c[D], M.c[D], D, P[0], P[1], P[2]);
          q(i, j, k) += (-(fp - fm) + wy(i, j, k) * dt * (up - um)) / g.h[D];
        });
    halo(q);
  }
  double clipped = 0.0;
  const double vol = g.cell_volume();
  reduce3(
      "hdz::cfd::vof_finish", cell_policy(g),
      KOKKOS_LAMBDA(int i, int j, int k, double& acc) {
        if (solid(i, j, k)) return;
        const double e = eps(i, j, k);
        // The split sweeps' divergence terms sum to H dt div(eps u) = -H (eps - eps_prev): adding
        // H (eps - eps_prev) back makes their net exactly zero (volume conserved), and a full cell
        // ends at q = eps, alpha = 1.
        if (cpl) q(i, j, k) += wy(i, j, k) * (e - ep(i, j, k));
        double v = q(i, j, k) / e;
        const double c = v < 0.0 ? 0.0 : (v > 1.0 ? 1.0 : v);
        acc += math::fabs(c - v) * e * vol;
        a(i, j, k) = c;
      },
      clipped);
  halo(alpha_);
  stats_.vof_clipped = rank_sum(clipped);
  Kokkos::Profiling::popRegion();
}

}  // namespace hdz::cfd
