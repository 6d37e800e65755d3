// The implicit viscous step's operator (rho/dt) u - div(2 mu D(u)): the edge viscosities, the
// two-pass stress form the solver applies, the face-by-face reference it is tested against, the
// stress divergence the coupling reads, and the dot product over the unknown faces.
#include "src/cfd/fluid_solver.hpp"
#include "src/cfd/fluid_solver_detail.hpp"

namespace hdz::cfd {

using namespace detail;

void FluidSolver::viscous_stress_divergence(const Kokkos::View<double*** [3], MemSpace>& out) {
  ensure_viscosity();
  if (edge_stamp_ != mu_stamp_) update_edge_viscosity();
  // apply_viscous with dt = 1 gives y = rho u - div(2 mu D u) on the unknown faces, and with an
  // implicit exchange drag set (the cfdem scheme's fluid side) y carries + k u as well: that is the
  // drag's diagonal, not a stress, so it is left out here. Read as part of div tau it handed every
  // grain a held force -V k u against the fluid's velocity, which grew without bound in the
  // polydisperse reduced cases (docs/coupling_schemes.md, "The cfdem scheme on polydisperse samples").
  const bool hk = implicit_drag_;
  implicit_drag_ = false;
  apply_viscous(u_, cg_q_, 1.0, 1.0);
  implicit_drag_ = hk;
  const MacGrid g = g_;
  const FaceSet<> U = u_, Y = cg_q_;
  const MaskSet M{{mask_[0], mask_[1], mask_[2]}};
  const Field3<> rho = rho_;
  const Flag3<> solid = solid_;
  for3(
      "hdz::cfd::viscous_divergence", cell_policy(g), KOKKOS_LAMBDA(int i, int j, int k) {
        for (int d = 0; d < 3; ++d) {
          double s = 0.0;
          if (!solid(i, j, k))
            for (int side = 0; side < 2; ++side) {
              int A[3] = {i, j, k};
              A[d] += side;
              if (face_resolve(g, M.c[d], d, A) != kind_active) continue;
              if (M.c[d](A[0], A[1], A[2]) != face_unknown) continue;
              s += face_density(g, rho, d, A) * U.c[d](A[0], A[1], A[2]) - Y.c[d](A[0], A[1], A[2]);
            }
          out(i, j, k, d) = 0.5 * s;
        }
      });
}

void FluidSolver::update_edge_viscosity() {
  const MacGrid g = g_;
  const Field3<> mu = mu_;
  const Flag3<> solid = solid_;
  std::vector<Field3<>> written;  // their halos, exchanged together
  for (int f = 0; f < 3; ++f) {
    int d, e, t;
    edge_axes(f, d, e, t);
    if (g.flat(d) && g.flat(e)) continue;  // no equation reads this family
    const Field3<> me = mu_edge_[f];
    written.push_back(me);
    for3(
        "hdz::cfd::edge_viscosity", edge_policy(g, f), KOKKOS_LAMBDA(int i, int j, int k) {
          const int I[3] = {i, j, k};
          me(i, j, k) = edge_viscosity(g, mu, solid, d, e, I, I[d], I[e]);
        });
  }
  halos(written);
  edge_stamp_ = mu_stamp_;
}

// The two-pass viscous operator, one instantiation per axis so that every stencil offset is a
// compile-time constant (runtime-indexed offsets cost about half the kernel's time).
namespace {

// 2 mu d_D u_D at the centres of the fluid cells.
template <int D>
void cell_stress(const MacGrid& g, const FaceSet<>& X, const MaskSet& M, const Field3<>& mu,
                 const Flag3<>& solid, const Field3<>& tc, double bc) {
  constexpr int ox = D == 0, oy = D == 1, oz = D == 2;
  const Field3<> q = X.c[D];
  const Flag3<> m = M.c[D];
  const int nf = g.nface(D, D);
  const double ih = 1.0 / g.h[D];
  for3(
      "hdz::cfd::viscous_cell_stress", cell_policy(g), KOKKOS_LAMBDA(int i, int j, int k) {
        if (solid(i, j, k)) {
          tc(i, j, k) = 0.0;
          return;
        }
        const int ib = i + ox, jb = j + oy, kb = k + oz;
        const int b = D == 0 ? ib : (D == 1 ? jb : kb);
        // Both faces in range and not walls: the plain difference (what face_gradient returns
        // there); otherwise its ghost rules.
        const double grad = (b < nf && m(i, j, k) != face_wall && m(ib, jb, kb) != face_wall)
                                ? (q(ib, jb, kb) - q(i, j, k)) * ih
                                : face_gradient(g, q, m, D, D, i, j, k, bc);
        tc(i, j, k) = 2.0 * mu(i, j, k) * grad;
      });
}

// mu_e S_de on the edges of family F.
template <int F>
void edge_stress(const MacGrid& g, const FaceSet<>& X, const MaskSet& M, const Field3<>& me,
                 const Flag3<>& inner, const Field3<>& te, double bc) {
  constexpr int d = F == 2 ? 1 : 0, e = F == 0 ? 1 : 2;
  constexpr int dx = d == 0, dy = d == 1, dz = d == 2;
  constexpr int ex = e == 0, ey = e == 1, ez = e == 2;
  const Field3<> qd = X.c[d], qe = X.c[e];
  const double ihd = 1.0 / g.h[d], ihe = 1.0 / g.h[e];
  for3(
      "hdz::cfd::viscous_edge_stress", edge_policy(g, F), KOKKOS_LAMBDA(int i, int j, int k) {
        double s;
        if (inner(i, j, k)) {  // edge_shear_inner with constant offsets
          s = (qd(i, j, k) - qd(i - ex, j - ey, k - ez)) * ihe +
              (qe(i, j, k) - qe(i - dx, j - dy, k - dz)) * ihd;
        } else {
          const int I[3] = {i, j, k};
          s = edge_shear(g, X, M, d, e, I, I[d], I[e], bc);
        }
        te(i, j, k) = me(i, j, k) * s;
      });
}

// f at the index (i,j,k) + s e_A (s = +1 or -1), wrapped on a periodic axis of n cells.
template <int A>
KOKKOS_INLINE_FUNCTION double shifted(const Field3<>& f, int i, int j, int k, int s, bool periodic, int n) {
  int I[3] = {i, j, k};
  I[A] += s;
  if (periodic) I[A] = I[A] < 0 ? I[A] + n : (I[A] >= n ? I[A] - n : I[A]);
  return f(I[0], I[1], I[2]);
}

// y = (rho/dt) x - div(2 mu D x) on the unknown faces of component D from the stored stresses;
// returns x.y over them.
template <int D>
double viscous_apply_dir(const MacGrid& g, const MaskSet& M, const Field3<>& rho, const FaceSet<>& X,
                         const Field3<>& tc, const Field3<>& te1, const Field3<>& te2, const Field3<>& y,
                         double idt, const Field3<>& kd, const Flag3<>& solid, const Field3<>& roc) {
  constexpr int E1 = (D + 1) % 3, E2 = (D + 2) % 3;
  const Field3<> q = X.c[D];
  const Flag3<> m = M.c[D];
  const bool fD = g.flat(D), f1 = g.flat(E1), f2 = g.flat(E2);
  const bool pD = g.periodic[D], p1 = g.periodic[E1], p2 = g.periodic[E2];
  const int nD = g.n[D], n1 = g.n[E1], n2 = g.n[E2];
  const double ihD = 1.0 / g.h[D], ih1 = 1.0 / g.h[E1], ih2 = 1.0 / g.h[E2];
  const bool hk = kd.extent(0) > 0;       // the implicit exchange drag (FluidSolver::set_implicit_drag)
  const bool cached = roc.extent(0) > 0;  // the mass term of each face, formed once per solve
  double xy = 0.0;
  reduce3(
      "hdz::cfd::viscous_apply", face_policy(g, D),
      KOKKOS_LAMBDA(int i, int j, int k, double& acc) {
        if (m(i, j, k) != face_unknown) {
          y(i, j, k) = 0.0;
          return;
        }
        const int I[3] = {i, j, k};
        double div = 0.0;
        // Cells I and I - e_D; edges at nodes I[E] and I[E] + 1 (wrapped on a periodic axis).
        if (!fD) div += (tc(i, j, k) - shifted<D>(tc, i, j, k, -1, pD, nD)) * ihD;
        if (!f1) div += (shifted<E1>(te1, i, j, k, 1, p1, n1) - te1(i, j, k)) * ih1;
        if (!f2) div += (shifted<E2>(te2, i, j, k, 1, p2, n2) - te2(i, j, k)) * ih2;
        const double xv = q(i, j, k);
        const double ro = cached ? roc(i, j, k)
                          : hk   ? face_density(g, rho, D, I) * idt + face_fluid_mean(g, solid, kd, D, I)
                                 : face_density(g, rho, D, I) * idt;
        const double yv = ro * xv - div;
        y(i, j, k) = yv;
        acc += xv * yv;
      },
      xy);
  return xy;
}

}  // namespace

void FluidSolver::viscous_stresses(const FaceSet<>& x, double bc) {
  const MacGrid g = g_;
  const MaskSet M{{mask_[0], mask_[1], mask_[2]}};
  // g with the x window [a, b) (b beyond n_x: to the end of each array).
  auto window = [&g](int a, int b) {
    MacGrid w = g;
    w.xlo = a;
    w.xhi = b;
    return w;
  };
  // 2 mu d_x u_x on the cells of gc, the xy and xz edge stresses on the x nodes of ge, and (all)
  // the stresses that read one x plane only: 2 mu d_y u_y, 2 mu d_z u_z, the yz edges.
  auto stresses = [&](const MacGrid& gc, const MacGrid& ge, bool all) {
    if (all) {
      if (!g.flat(1)) cell_stress<1>(g, x, M, mu_, solid_, tau_cell_[1], bc);
      if (!g.flat(2)) cell_stress<2>(g, x, M, mu_, solid_, tau_cell_[2], bc);
      if (!(g.flat(1) && g.flat(2))) edge_stress<2>(g, x, M, mu_edge_[2], edge_inner_[2], tau_edge_[2], bc);
    }
    if (!g.flat(0) && gc.xlo < gc.xhi) cell_stress<0>(gc, x, M, mu_, solid_, tau_cell_[0], bc);
    if (ge.xlo < ge.xhi) {
      if (!(g.flat(0) && g.flat(1))) edge_stress<0>(ge, x, M, mu_edge_[0], edge_inner_[0], tau_edge_[0], bc);
      if (!(g.flat(0) && g.flat(2))) edge_stress<1>(ge, x, M, mu_edge_[1], edge_inner_[1], tau_edge_[1], bc);
    }
  };
  if (dec_ == nullptr || g.periodic[0]) {
    // One rank; or a periodic x, whose stresses beside the slab wrap round: x's halo, the slab's
    // stresses, their halos.
    halo(x);
    stresses(g, g, true);
    if (dec_) {
      std::vector<Field3<>> fs;
      for (int d = 0; d < 3; ++d) {
        if (tau_cell_[d].extent(0)) fs.push_back(tau_cell_[d]);
        if (tau_edge_[d].extent(0)) fs.push_back(tau_edge_[d]);
      }
      halos(fs);
    }
    return;
  }
  // Over ranks on a bounded x axis. The slab's faces read, beyond it, the cell plane before it of
  // 2 mu d_x u_x and the x node after it of the xy and xz edges; each rank computes those from
  // x's halo (and the viscosities') instead of exchanging them, so the CG waits once per
  // iteration. And x's halo travels while the stresses that do not read it are computed: every
  // one but those of the cells lo - 1 and hi - 1 and of the nodes lo and hi, which read a plane
  // of x beyond the slab (none at the walls x = 0 and x = L).
  const int lo = g.xlo, hi = x_last(), end = 1 << 30;
  const bool first = lo == 0, last = g.xhi >= g.n[0];
  std::vector<Field3<>> xs;
  for (int d = 0; d < 3; ++d)
    if (x.c[d].extent(0)) xs.push_back(x.c[d]);
  const MacGrid none = window(0, 0);
  dec_->begin_halos(xs, xcuts_, false);
  stresses(none, none, true);  // between the kernels, the messages move (progress_halos)
  dec_->progress_halos();
  stresses(window(lo, last ? hi : hi - 1), none, false);
  dec_->progress_halos();
  stresses(none, window(first ? lo : lo + 1, last ? end : hi), false);
  dec_->end_halos();
  if (!first) stresses(window(lo - 1, lo), window(lo, lo + 1), false);
  if (!last) stresses(window(hi - 1, hi), window(hi, hi + 1), false);
}

double FluidSolver::apply_viscous(const FaceSet<>& x, const FaceSet<>& y, double dt, double bc) {
  viscous_stresses(x, bc);
  const MacGrid g = g_;
  const MaskSet M{{mask_[0], mask_[1], mask_[2]}};
  const double idt = 1.0 / dt;
  const Field3<> kd = implicit_drag_ ? kdrag_ : Field3<>();
  // Families: xy = 0, xz = 1, yz = 2; component D reads the families (D, D+1) and (D, D+2).
  const Field3<> none;
  return rank_sum(viscous_apply_dir<0>(g, M, rho_, x, tau_cell_[0], tau_edge_[0], tau_edge_[1], y.c[0], idt,
                                       kd, solid_, none) +
                  viscous_apply_dir<1>(g, M, rho_, x, tau_cell_[1], tau_edge_[2], tau_edge_[0], y.c[1], idt,
                                       kd, solid_, none) +
                  viscous_apply_dir<2>(g, M, rho_, x, tau_cell_[2], tau_edge_[1], tau_edge_[2], y.c[2], idt,
                                       kd, solid_, none));
}

double FluidSolver::apply_viscous_cached(const FaceSet<>& x, const FaceSet<>& y, double bc) {
  viscous_stresses(x, bc);
  const MacGrid g = g_;
  const MaskSet M{{mask_[0], mask_[1], mask_[2]}};
  const Field3<> kd;
  const FaceSet<>& R = ro_face_;
  return rank_sum(viscous_apply_dir<0>(g, M, rho_, x, tau_cell_[0], tau_edge_[0], tau_edge_[1], y.c[0], 0.0,
                                       kd, solid_, R.c[0]) +
                  viscous_apply_dir<1>(g, M, rho_, x, tau_cell_[1], tau_edge_[2], tau_edge_[0], y.c[1], 0.0,
                                       kd, solid_, R.c[1]) +
                  viscous_apply_dir<2>(g, M, rho_, x, tau_cell_[2], tau_edge_[1], tau_edge_[2], y.c[2], 0.0,
                                       kd, solid_, R.c[2]));
}

void FluidSolver::apply_viscous_facewise(const FaceSet<>& x, const FaceSet<>& y, double dt, double bc) {
  const MacGrid g = g_;
  const MaskSet M{{mask_[0], mask_[1], mask_[2]}};
  const Field3<> mu = mu_, rho = rho_;
  const Flag3<> solid = solid_;
  const FaceSet<> X = x;
  const MaskSet S{{interior_[0], interior_[1], interior_[2]}};
  const double idt = 1.0 / dt;
  const bool hk = implicit_drag_;
  const Field3<> kd = kdrag_;
  for (int d = 0; d < 3; ++d) {
    const int D = d;
    const Field3<> yd = y.c[d];
    for3(
        "hdz::cfd::viscous_apply_facewise", face_policy(g, d), KOKKOS_LAMBDA(int i, int j, int k) {
          if (M.c[D](i, j, k) != face_unknown) {
            yd(i, j, k) = 0.0;
            return;
          }
          const int I[3] = {i, j, k};
          const double div = S.c[D](i, j, k) ? viscous_divergence_interior(g, X, mu, D, i, j, k)
                                             : viscous_divergence(g, X, M, mu, solid, D, I, bc);
          const double ro = hk ? face_density(g, rho, D, I) * idt + face_fluid_mean(g, solid, kd, D, I)
                               : face_density(g, rho, D, I) * idt;
          yd(i, j, k) = ro * X.c[D](i, j, k) - div;
        });
  }
}

double FluidSolver::face_dot(const FaceSet<>& a, const FaceSet<>& b) const {
  double total = 0.0;
  for (int d = 0; d < 3; ++d) {
    const Field3<> ad = a.c[d], bd = b.c[d];
    const Flag3<> m = mask_[d];
    double s = 0.0;
    reduce3(
        "hdz::cfd::face_dot", face_policy(g_, d),
        KOKKOS_LAMBDA(int i, int j, int k, double& acc) {
          if (m(i, j, k) == face_unknown) acc += ad(i, j, k) * bd(i, j, k);
        },
        s);
    total += s;
  }
  return rank_sum(total);
}

}  // namespace hdz::cfd
