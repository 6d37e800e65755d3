// FluidSolver::viscous_solve: conjugate gradients (pcg.hpp) on the implicit viscous step,
// preconditioned by the operator's diagonal or by one multigrid V-cycle per velocity component
// (built here), with the warm start from the last step's increment.
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "src/cfd/fluid_solver.hpp"
#include "src/cfd/fluid_solver_detail.hpp"
#include "src/cfd/pcg.hpp"
#include "src/core_base/scatter_reduce.hpp"

namespace hdz::cfd {

using namespace detail;

namespace {

// The viscous step's vectors on the faces of the three components as pcg() works on them: x is
// u (us_), faces that are not unknowns hold r = z = p = 0 and add nothing. mgp: the V-cycles
// precondition; else the diagonal, z = r / diag formed in the update's pass with r.z.
struct ViscousCgSystem {
  FluidSolver* fs;
  MacGrid g;
  FaceSet<> xs, rs, zs, ps, qs, dgs;
  bool mgp;
  double rz_update = 0.0;  // r.z of the last update (diagonal preconditioner)

  double first_direction() {  // the diagonal's z and p = z come with the initial residual
    if (mgp) {
      fs->precondition_viscous(rs, zs);
      for (int d = 0; d < 3; ++d) Kokkos::deep_copy(ps.c[d], zs.c[d]);
    }
    return fs->face_dot(rs, zs);
  }
  // q = A p and p.q in one pass.
  double apply() { return fs->apply_viscous_cached(ps, qs, 0.0); }
  double update(double al) {
    double rr = 0.0, rz_new = 0.0;
    for (int d = 0; d < 3; ++d) {
      const Field3<> x = xs.c[d], q = qs.c[d], r = rs.c[d], z = zs.c[d], p = ps.c[d], dg = dgs.c[d];
      Sum2 part;
      if (mgp) {  // z comes from the V-cycles (precondition)
        reduce3(
            "hdz::cfd::viscous_cg_update_mg", face_policy(g, d),
            KOKKOS_LAMBDA(int i, int j, int k, double& acc) {
              x(i, j, k) += al * p(i, j, k);
              const double rv = r(i, j, k) - al * q(i, j, k);
              r(i, j, k) = rv;
              acc += rv * rv;
            },
            part.v[0]);
      } else {
        reduce3(
            "hdz::cfd::viscous_cg_update", face_policy(g, d),
            KOKKOS_LAMBDA(int i, int j, int k, Sum2& acc) {
              x(i, j, k) += al * p(i, j, k);
              const double rv = r(i, j, k) - al * q(i, j, k);
              const double zv = rv / dg(i, j, k);
              r(i, j, k) = rv;
              z(i, j, k) = zv;
              acc.v[0] += rv * rv;
              acc.v[1] += rv * zv;
            },
            Kokkos::Sum<Sum2>(part));
      }
      rr += part.v[0];
      rz_new += part.v[1];
    }
    if (const FluidDecomposition* dec = fs->decomposition()) {
      double v[2] = {rr, rz_new};
      dec->sum(v, 2);
      rr = v[0];
      rz_new = v[1];
    }
    rz_update = rz_new;
    return rr;
  }
  double precondition() {
    if (!mgp) return rz_update;
    fs->precondition_viscous(rs, zs);
    return fs->face_dot(rs, zs);
  }
  void direction(double bt) {
    for (int d = 0; d < 3; ++d) {
      const Field3<> z = zs.c[d], p = ps.c[d];
      for3(
          "hdz::cfd::viscous_cg_direction", face_policy(g, d),
          KOKKOS_LAMBDA(int i, int j, int k) { p(i, j, k) = z(i, j, k) + bt * p(i, j, k); });
    }
  }
};

}  // namespace

void FluidSolver::viscous_solve(double dt) {
  Kokkos::Profiling::pushRegion("hdz::cfd::viscous_solve");
  const MacGrid g = g_;
  const MaskSet M{{mask_[0], mask_[1], mask_[2]}};
  const Field3<> mu = mu_, rho = rho_;
  const Flag3<> solid = solid_;
  const double idt = 1.0 / dt;
  if (edge_stamp_ != mu_stamp_) update_edge_viscosity();
  // The initial guess x0: u*, or (warm start) u* plus the last increment u** - u* scaled to this
  // step, held in cg_z_; visc_inc_ keeps u* until the solve ends.
  const bool warm = prm_.viscous_warm_start;
  if (warm) {
    const double sc = visc_inc_dt_ > 0.0 ? dt / visc_inc_dt_ : 0.0;
    for (int d = 0; d < 3; ++d) {
      const int D = d;
      const Field3<> x = us_.c[d], z = cg_z_.c[d], V = visc_inc_.c[d];
      for3(
          "hdz::cfd::viscous_guess", face_policy(g, d), KOKKOS_LAMBDA(int i, int j, int k) {
            const double inc = M.c[D](i, j, k) == face_unknown ? sc * V(i, j, k) : 0.0;
            V(i, j, k) = x(i, j, k);
            z(i, j, k) = x(i, j, k) + inc;
          });
    }
  }
  // The implicit exchange drag (set_implicit_drag): k on the diagonal, k U_s on the right.
  const bool hk = implicit_drag_;
  const Field3<> kd = kdrag_, ku0 = kdrag_u_[0], ku1 = kdrag_u_[1], ku2 = kdrag_u_[2];
  // Initial residual r = (rho/dt) u* - A(x0), the lid and the open-top velocities included (bc=1).
  apply_viscous(warm ? cg_z_ : us_, cg_q_, dt, 1.0);
  double bnorm2 = 0.0;
  for (int d = 0; d < 3; ++d) {
    const int D = d;
    const Field3<> x = us_.c[d], q = cg_q_.c[d], r = cg_r_.c[d], z = cg_z_.c[d], p = cg_p_.c[d],
                   dg = diag_.c[d], roc = ro_face_.c[d];
    double s = 0.0;
    reduce3(
        "hdz::cfd::viscous_init", face_policy(g, d),
        KOKKOS_LAMBDA(int i, int j, int k, double& acc) {
          if (M.c[D](i, j, k) != face_unknown) {
            r(i, j, k) = z(i, j, k) = p(i, j, k) = 0.0;
            dg(i, j, k) = 1.0;
            return;
          }
          const int I[3] = {i, j, k};
          double ro = face_density(g, rho, D, I) * idt;
          double b = ro * x(i, j, k);
          if (hk) {
            const Field3<>& kuD = D == 0 ? ku0 : (D == 1 ? ku1 : ku2);
            b += face_fluid_mean(g, solid, kuD, D, I);
            ro += face_fluid_mean(g, solid, kd, D, I);
          }
          acc += b * b;
          roc(i, j, k) = ro;  // the operator's mass term for the iterations (apply_viscous_cached)
          if (warm) x(i, j, k) = z(i, j, k);
          r(i, j, k) = b - q(i, j, k);
          dg(i, j, k) = viscous_diagonal(g, mu, solid, D, I, ro);
          z(i, j, k) = r(i, j, k) / dg(i, j, k);
          p(i, j, k) = z(i, j, k);
        },
        s);
    bnorm2 += s;
  }
  bnorm2 = rank_sum(bnorm2);
  const bool mgp = prm_.viscous_multigrid;
  if (mgp) build_viscous_preconditioner(dt);
  const double rn = std::sqrt(face_dot(cg_r_, cg_r_));
  // Relative to the larger of |b| and |r0|: a fluid at rest set in motion by a lid has b = 0.
  const double target = prm_.viscous_rtol * std::max(std::sqrt(bnorm2), rn);
  ViscousCgSystem sys{this, g, us_, cg_r_, cg_z_, cg_p_, cg_q_, diag_, mgp};
  const PcgResult res = pcg(sys, rn, target, prm_.viscous_max_iter);
  halo(us_);  // the divergence of the projection reads the faces beyond the slab
  stats_.viscous_iterations = res.iterations;
  stats_.viscous_residual = res.residual;
  if (warm) {
    for (int d = 0; d < 3; ++d) {
      const Field3<> x = us_.c[d], V = visc_inc_.c[d];
      for3(
          "hdz::cfd::viscous_increment", face_policy(g, d),
          KOKKOS_LAMBDA(int i, int j, int k) { V(i, j, k) = x(i, j, k) - V(i, j, k); });
    }
    visc_inc_dt_ = dt;
  }
  Kokkos::Profiling::popRegion();
}

void FluidSolver::allocate_viscous_preconditioner() {
  // Each component's faces as a cell grid of their own (extents nface(d, .)), its V-cycle in the
  // shifted mode: rho/dt on the unknown faces makes it regular, walls are Dirichlet faces.
  for (int d = 0; d < 3; ++d) {
    MacGrid gd = g_;
    for (int e = 0; e < 3; ++e) gd.n[e] = g_.nface(d, e);
    visc_mg_[d].allocate(gd, false, true);
  }
}

void FluidSolver::build_viscous_preconditioner(double dt) {
  if (visc_mg_[0].n_levels() == 0) allocate_viscous_preconditioner();  // first use
  const MacGrid g = g_;
  const Field3<> mu = mu_, rho = rho_;
  const Flag3<> solid = solid_;
  const double idt = 1.0 / dt;
  const bool hk = implicit_drag_;
  const Field3<> kd = kdrag_;
  for (int d = 0; d < 3; ++d) {
    const int D = d;
    const Flag3<> m = mask_[d];
    PoissonMG& mg = visc_mg_[d];
    for (int e = 0; e < 3; ++e) {
      const int E = e;
      const Field3<> b = mg.beta(e);
      for3(
          "hdz::cfd::viscous_mg_beta", Ext3{{int(b.extent(0)), int(b.extent(1)), int(b.extent(2))}},
          KOKKOS_LAMBDA(int i, int j, int k) {
            // The coupling between the faces A = J - e_E and B = J of component D.
            const int J[3] = {i, j, k};
            if (g.flat(E)) {
              b(i, j, k) = 0.0;
              return;
            }
            int A[3] = {i, j, k}, B[3] = {i, j, k};
            A[E] -= 1;
            const int ka = face_resolve(g, m, D, A), kb = face_resolve(g, m, D, B);
            const bool ua = ka == kind_active && m(A[0], A[1], A[2]) == face_unknown;
            const bool ub = kb == kind_active && m(B[0], B[1], B[2]) == face_unknown;
            if (!ua && !ub) {
              b(i, j, k) = 0.0;
              return;
            }
            double c;
            if (E == D) {  // 2 mu of the cell between the two faces
              c = 2.0 * cell_value(g, mu, J[0] - (D == 0), J[1] - (D == 1), J[2] - (D == 2), 0.0);
            } else if (g.top_open && ((E == 2 && J[2] == g.n[2]) || (D == 2 && J[2] == g.n[2]))) {
              c = 0.0;  // a free-surface edge carries no shear
            } else {
              c = edge_viscosity(g, mu, solid, D, E, J, J[D], J[E]);
            }
            if (ua && ub) {
              b(i, j, k) = c;
              return;
            }
            // One unknown: the other face is a Dirichlet value. A boundary value (the open top's
            // faces) and a wall along the component's own axis enter once; a wall, the lid or a
            // solid across it by the mirror ghost 2 U_wall - u, twice; behind the open top the
            // gradient vanishes.
            const int ko = ua ? kb : ka;
            double f = 1.0;
            if (ko == kind_open) {
              f = 0.0;
            } else if (ko != kind_active && E != D) {
              f = 2.0;
            }
            b(i, j, k) = f * c;
          });
    }
    const Field3<> sh = mg.shift();
    for3(
        "hdz::cfd::viscous_mg_shift", face_policy(g, d), KOKKOS_LAMBDA(int i, int j, int k) {
          const int I[3] = {i, j, k};
          const double kf = hk ? face_fluid_mean(g, solid, kd, D, I) : 0.0;
          sh(i, j, k) = m(i, j, k) == face_unknown
                            ? (hk ? face_density(g, rho, D, I) * idt + kf : face_density(g, rho, D, I) * idt)
                            : 0.0;
        });
    mg.update_coefficients();
  }
  visc_mg_ready_ = true;
}

void FluidSolver::apply_viscous_preconditioner_operator(int d, const Field3<>& x, const Field3<>& y) {
  visc_mg_[d].apply(x, y);
}

void FluidSolver::precondition_viscous(const FaceSet<>& r, const FaceSet<>& z) {
  if (!visc_mg_ready_) throw std::logic_error("hdz::cfd::FluidSolver: no viscous preconditioner built");
  for (int d = 0; d < 3; ++d) visc_mg_[d].precondition(r.c[d], z.c[d]);
}

}  // namespace hdz::cfd
