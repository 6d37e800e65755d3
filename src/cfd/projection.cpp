// FluidSolver pressure projection: the hydrostatic start, the variable-coefficient Poisson
// problem of the pressure increment (solved by PoissonMG) and the velocity and pressure correction.
#include "src/cfd/fluid_solver.hpp"
#include "src/cfd/fluid_solver_detail.hpp"

namespace hdz::cfd {

using namespace detail;

void FluidSolver::initialise_pressure() {
  // Hydrostatic start: project the body force alone, p^0 solves div(grad p / rho) = div(g).
  Kokkos::deep_copy(p_, 0.0);
  for (int d = 0; d < 3; ++d) Kokkos::deep_copy(us_.c[d], 0.0);
  apply_forcing(1.0);
  pressure_projection(1.0);
  Kokkos::deep_copy(p_, phi_);
  pressure_ready_ = true;
}

void FluidSolver::pressure_projection(double dt /* the increment is solved as dt p */) {
  Kokkos::Profiling::pushRegion("hdz::cfd::pressure_projection");
  const MacGrid g = g_;
  const MaskSet M{{mask_[0], mask_[1], mask_[2]}};
  const Field3<> rho = rho_, div = div_, phi = phi_, pt = phth_;
  const Flag3<> solid = solid_;
  const FaceSet<> US = us_, EF = eps_face_, UP = u_pre_, DL = mix_delta_;
  const bool cpl = coupled_, mix = mixture_;
  const Field3<> eps = eps_, ep = coupled_ ? eps_prev_ : eps_;
  const double idt = 1.0 / dt;
  // Coefficients beta = 1/rho on the faces (zero on walls), periodic duplicates included; over
  // ranks the slab's faces (the multigrid is split with the grid: PoissonMG::set_decomposition).
  for (int d = 0; d < 3; ++d) {
    const int D = d;
    const Field3<> b = mg_.beta(d);
    for3(
        "hdz::cfd::poisson_beta", x_window(g, Ext3{{int(b.extent(0)), int(b.extent(1)), int(b.extent(2))}}),
        KOKKOS_LAMBDA(int i, int j, int k) {
          int I[3] = {i, j, k};
          if (g.flat(D)) {
            b(i, j, k) = 0.0;
            return;
          }
          if (g.periodic[D]) I[D] = wrap_index(I[D], g.n[D]);
          if (M.c[D](I[0], I[1], I[2]) == face_wall) {
            b(i, j, k) = 0.0;
          } else if (mix) {
            // The correction -grad(phi) / (rho eps) moves the fluid and, shared, the held grains
            // (volume fraction phth): their flux (eps + phth) of it enters the balance.
            b(i, j, k) =
                (1.0 + face_density(g, pt, D, I) / face_density(g, eps, D, I)) / face_density(g, rho, D, I);
          } else {
            b(i, j, k) = 1.0 / face_density(g, rho, D, I);
          }
        });
  }
  mg_.update_coefficients();
  // Right-hand side -div(eps u**) (the coupling's d eps/dt source would enter here).
  for3(
      "hdz::cfd::divergence", cell_policy(g), KOKKOS_LAMBDA(int i, int j, int k) {
        if (solid(i, j, k)) {
          div(i, j, k) = 0.0;
          phi(i, j, k) = 0.0;
          return;
        }
        double s = volume_flux_divergence(g, US, EF, M, i, j, k);
        // Mixture inertia: the held grains will also carry the velocity change shared so far
        // (DL + u** - u_pre), phth times it, which the realized d eps/dt does not contain yet.
        const int C[3] = {i, j, k};
        if (mix)
          for (int d = 0; d < 3; ++d) {
            if (g.flat(d)) continue;
            int P[3] = {i, j, k};
            P[d] += 1;
            const double wp = face_value(g, DL.c[d], M.c[d], d, P[0], P[1], P[2]) +
                              face_value(g, US.c[d], M.c[d], d, P[0], P[1], P[2]) -
                              face_value(g, UP.c[d], M.c[d], d, P[0], P[1], P[2]);
            const double wm = face_value(g, DL.c[d], M.c[d], d, i, j, k) +
                              face_value(g, US.c[d], M.c[d], d, i, j, k) -
                              face_value(g, UP.c[d], M.c[d], d, i, j, k);
            s += (face_density(g, pt, d, P) * wp - face_density(g, pt, d, C) * wm) / g.h[d];
          }
        // Coupled: div(eps u) = -d eps/dt, the fluid the moving grains displace.
        div(i, j, k) = cpl ? -s - (eps(i, j, k) - ep(i, j, k)) * idt : -s;
        phi(i, j, k) = 0.0;  // the increment of an incremental projection starts from zero
      });
  const PoissonStats st = mg_.solve(phi_, div_, prm_.poisson_rtol, prm_.poisson_atol, prm_.poisson_max_iter);
  stats_.poisson_iterations = st.iterations;
  stats_.poisson_residual = st.residual;
  Kokkos::Profiling::popRegion();
}

void FluidSolver::correct(double dt) {
  ++version_;
  Kokkos::Profiling::pushRegion("hdz::cfd::correct");
  const MacGrid g = g_;
  const MaskSet M{{mask_[0], mask_[1], mask_[2]}};
  const Field3<> rho = rho_, phi = phi_, p = p_;
  const FaceSet<> U = u_, US = us_, EF = eps_face_, UP = u_pre_, DL = mix_delta_;
  const bool mix = mixture_;
  for (int d = 0; d < 3; ++d) {
    const int D = d;
    for3(
        "hdz::cfd::velocity_correction", face_policy(g, d), KOKKOS_LAMBDA(int i, int j, int k) {
          if (M.c[D](i, j, k) == face_wall) {
            U.c[D](i, j, k) = 0.0;
            return;
          }
          const int I[3] = {i, j, k};
          int L[3] = {i, j, k};
          L[D] -= 1;
          double grad = 0.0;
          if (!g.flat(D)) {
            const double pl = cell_value(g, phi, L[0], L[1], L[2], 0.0);
            // The open top face: Dirichlet phi = 0 on the face, half a cell above the node.
            const double pr = (D == 2 && k == g.n[2]) ? -pl : cell_value(g, phi, i, j, k, 0.0);
            grad = (pr - pl) / g.h[D];
          }
          U.c[D](i, j, k) = US.c[D](i, j, k) - grad / (face_density(g, rho, D, I) * EF.c[D](i, j, k));
          if (mix) DL.c[D](i, j, k) += U.c[D](i, j, k) - UP.c[D](i, j, k);
        });
  }
  halo(u_);
  const double idt = 1.0 / dt;
  for3(
      "hdz::cfd::pressure_store", cell_policy(g),
      KOKKOS_LAMBDA(int i, int j, int k) { p(i, j, k) += phi(i, j, k) * idt; });
  halo(p_);
  Kokkos::Profiling::popRegion();
}

}  // namespace hdz::cfd
