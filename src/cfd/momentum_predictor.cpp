// FluidSolver::momentum_predictor: the limited upwind advection of the face velocities and the
// explicit forcing (gravity, the old pressure gradient, the grains' force density) that give u*.
#include "kernels/cfd/upwind_tvd.hpp"
#include "src/cfd/fluid_solver.hpp"
#include "src/cfd/fluid_solver_detail.hpp"

namespace hdz::cfd {

using namespace detail;

void FluidSolver::momentum_predictor(double dt) {
  Kokkos::Profiling::pushRegion("hdz::cfd::momentum_predictor");
  const MacGrid g = g_;
  const FaceSet<> U = u_;
  const MaskSet M{{mask_[0], mask_[1], mask_[2]}};
  for (int d = 0; d < 3; ++d) {
    const int D = d;
    const Field3<> out = us_.c[d];
    for3(
        "hdz::cfd::momentum_advection", face_policy(g, d), KOKKOS_LAMBDA(int i, int j, int k) {
          if (M.c[D](i, j, k) == face_wall) {
            out(i, j, k) = 0.0;
            return;
          }
          const int I[3] = {i, j, k};
          const double q0 = U.c[D](i, j, k);
          double adv = 0.0;
          for (int E = 0; E < 3; ++E) {
            if (g.flat(E)) continue;
            double aE = q0;
            if (E != D) {  // advecting velocity: mean of the four E-faces around this face
              aE = 0.0;
              for (int p = -1; p <= 0; ++p)
                for (int r = 0; r <= 1; ++r) {
                  int J[3] = {I[0], I[1], I[2]};
                  J[D] += p;
                  J[E] += r;
                  aE += face_value(g, U.c[E], M.c[E], E, J[0], J[1], J[2]);
                }
              aE *= 0.25;
            }
            if (aE == 0.0) continue;
            const double qm1 = face_neighbor(g, U.c[D], M.c[D], D, E, i, j, k, -1, q0);
            const double qp1 = face_neighbor(g, U.c[D], M.c[D], D, E, i, j, k, +1, q0);
            // The second neighbours take the mirror ghosts of the walls too: with the first
            // neighbour in their place the limited slope vanished in the first cell off every
            // wall, a first-order upwind step across the steepest part of each boundary layer.
            const double qm2 = face_neighbor2(g, U.c[D], M.c[D], D, E, i, j, k, -1, q0);
            const double qp2 = face_neighbor2(g, U.c[D], M.c[D], D, E, i, j, k, +1, q0);
            adv += aE * upwind_derivative(aE, qm2, qm1, q0, qp1, qp2, g.h[E]);
          }
          out(i, j, k) = q0 - dt * adv;
        });
  }
  apply_forcing(dt);
  Kokkos::Profiling::popRegion();
}

void FluidSolver::apply_forcing(double dt) {
  // Incremental pressure correction (van Kan 1986): the old pressure gradient and the body forces
  // enter the predictor together, so a fluid at rest under gravity stays at rest exactly (the
  // viscous step sees g - grad p^n / rho = 0), and a steady body-force-driven flow is the
  // steady state of the implicit viscous step whatever dt.
  const MacGrid g = g_;
  const MaskSet M{{mask_[0], mask_[1], mask_[2]}};
  const Field3<> rho = rho_, rhof = rhof_, p = p_;
  const Flag3<> solid = solid_;
  const FaceSet<> US = us_, EF = eps_face_, UP = u_pre_;
  const auto fp = fp_, fpd = fpd_;
  const bool use_fp = use_fp_, mix = mixture_;
  for (int d = 0; d < 3; ++d) {
    const int D = d;
    const double gd = prm_.gravity[d];
    const Field3<> us = US.c[d];
    for3(
        "hdz::cfd::forcing", face_policy(g, d), KOKKOS_LAMBDA(int i, int j, int k) {
          if (M.c[D](i, j, k) == face_wall) return;
          const int I[3] = {i, j, k};
          int L[3] = {i, j, k};
          L[D] -= 1;
          const double rf = face_density(g, rho, D, I);
          const double ef = EF.c[D](i, j, k);
          // Mixture inertia: the fluid's weight acts on the fluid plus its held grains (rf is then
          // that inertia's density), and the drag's reaction on the fluid alone, first: the
          // velocity it gives is the one the fluid's own forces then change (u_pre).
          double f = mix ? gd * (face_density(g, rhof, D, I) / rf) : gd;
          if (mix) {
            const double s = use_fp ? face_fluid_mean(g, solid, fpd, D, I) : 0.0;
            us(i, j, k) -= dt * s / (ef * face_density(g, rhof, D, I));
            UP.c[D](i, j, k) = us(i, j, k);
          }
          if (!g.flat(D)) {
            const double pl = cell_value(g, p, L[0], L[1], L[2], 0.0);
            const double pr = (D == 2 && k == g.n[2]) ? -pl : cell_value(g, p, i, j, k, 0.0);
            f -= (pr - pl) / (g.h[D] * rf * ef);
          }
          if (use_fp) {
            // -f_p / (eps rho): the particle force density on the fluid, SPEC §3.
            f -= face_fluid_mean(g, solid, fp, D, I) / (ef * rf);
          }
          us(i, j, k) += dt * f;
        });
  }
  halo(us_);
}

}  // namespace hdz::cfd
