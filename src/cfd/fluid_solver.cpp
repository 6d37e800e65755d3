// FluidSolver: stages of the two-phase VOF step (see header for the algorithm).
#include "src/cfd/fluid_solver.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "kernels/cfd/thinc.hpp"
#include "kernels/cfd/upwind_tvd.hpp"
#include "kernels/cfd/viscous_stress.hpp"
#include "src/cfd/launch.hpp"
#include "src/core_base/scatter_reduce.hpp"

namespace hdz::cfd {

namespace {

Ext3 face_policy(const MacGrid& g, int d) { return Ext3{{g.nface(d, 0), g.nface(d, 1), g.nface(d, 2)}}; }
Ext3 cell_policy(const MacGrid& g) { return Ext3{{g.n[0], g.n[1], g.n[2]}}; }
// Edges of family f (edge_family): nodes along its two axes, cells along the third.
Ext3 edge_policy(const MacGrid& g, int f) {
  int d, e, t;
  edge_axes(f, d, e, t);
  Ext3 x;
  x.n[d] = g.nface(d, d);
  x.n[e] = g.nface(e, e);
  x.n[t] = g.n[t];
  return x;
}

// Density of the face (D; I): mean of the two cells (the open top face: the cell below).
KOKKOS_INLINE_FUNCTION double face_density(const MacGrid& g, const Field3<>& rho, int D, const int* I) {
  int L[3] = {I[0], I[1], I[2]};
  L[D] -= 1;
  const double rl = cell_value(g, rho, L[0], L[1], L[2], -1.0);
  const double rr = cell_value(g, rho, I[0], I[1], I[2], -1.0);
  if (rr < 0.0) return rl;
  if (rl < 0.0) return rr;
  return 0.5 * (rl + rr);
}

// Component D of a cell-centred vector field on the face (D; I) between cells L and I: the mean
// over those of the two that are fluid cells (0 if neither is).
KOKKOS_INLINE_FUNCTION double face_cell_mean(const MacGrid& g, const Flag3<>& solid,
                                             const Kokkos::View<double*** [3], MemSpace>& f, int D,
                                             const int* I, const int* L) {
  double s = 0.0;
  int c = 0;
  const int* C[2] = {I, L};
  for (int q = 0; q < 2; ++q) {
    if (!cell_fluid(g, solid, C[q][0], C[q][1], C[q][2])) continue;
    int W[3] = {C[q][0], C[q][1], C[q][2]};
    for (int e = 0; e < 3; ++e)
      if (g.periodic[e]) W[e] = wrap_index(W[e], g.n[e]);
    s += f(W[0], W[1], W[2], D);
    ++c;
  }
  return c ? s / c : 0.0;
}

// A face field at the cell centres: the mean of the two faces of each axis (faces that are not
// active count as 0), into out.
void face_to_cell(const MacGrid& g, const FaceSet<>& U, const MaskSet& M,
                  const Kokkos::View<double*** [3], MemSpace>& out) {
  for3(
      "hdz::cfd::face_to_cell", cell_policy(g), KOKKOS_LAMBDA(int i, int j, int k) {
        for (int d = 0; d < 3; ++d) {
          int P[3] = {i, j, k};
          P[d] += 1;
          out(i, j, k, d) = 0.5 * (face_value(g, U.c[d], M.c[d], d, i, j, k) +
                                   face_value(g, U.c[d], M.c[d], d, P[0], P[1], P[2]));
        }
      });
}

}  // namespace

FluidSolver::FluidSolver(const FluidParams& prm) : prm_(prm) {
  for (int d = 0; d < 3; ++d) {
    if (prm.n[d] < 1) throw std::invalid_argument("hdz::cfd::FluidSolver: cell counts must be positive");
    g_.n[d] = prm.n[d];
    g_.h[d] = prm.length[d] / prm.n[d];
  }
  g_.periodic[0] = prm.periodic_x;
  g_.periodic[1] = prm.periodic_y;
  g_.top_open = prm.top_open;
  for (int d = 0; d < 3; ++d) g_.lid[d] = prm.top_open ? 0.0 : prm.lid_velocity[d];
  g_.lid[2] = 0.0;
  const int nx = g_.n[0], ny = g_.n[1], nz = g_.n[2];
  solid_ = Flag3<>("hdz::cfd::solid", nx, ny, nz);
  alpha_ = Field3<>("hdz::cfd::alpha", nx, ny, nz);
  alpha0_ = Field3<>("hdz::cfd::vof_q", nx, ny, nz);
  wy_ = Field3<>("hdz::cfd::vof_wy", nx, ny, nz);
  rho_ = Field3<>("hdz::cfd::rho", nx, ny, nz);
  rhof_ = Field3<>("hdz::cfd::rho_fluid", nx, ny, nz);
  lam_ = Field3<>("hdz::cfd::held_grain_density", nx, ny, nz);
  mu_ = Field3<>("hdz::cfd::mu", nx, ny, nz);
  gdot_ = Field3<>("hdz::cfd::shear_rate", nx, ny, nz);
  p_ = Field3<>("hdz::cfd::p", nx, ny, nz);
  phi_ = Field3<>("hdz::cfd::phi", nx, ny, nz);
  div_ = Field3<>("hdz::cfd::div", nx, ny, nz);
  eps_ = Field3<>("hdz::cfd::eps_f", nx, ny, nz);
  fp_ = Kokkos::View<double*** [3], MemSpace>("hdz::cfd::f_p", nx, ny, nz);
  Kokkos::deep_copy(eps_, 1.0);
  const char* names[3] = {"x", "y", "z"};
  for (int d = 0; d < 3; ++d) {
    const int e0 = g_.nface(d, 0), e1 = g_.nface(d, 1), e2 = g_.nface(d, 2);
    const std::string s(names[d]);
    mask_[d] = Flag3<>("hdz::cfd::mask_" + s, e0, e1, e2);
    u_.c[d] = Field3<>("hdz::cfd::u_" + s, e0, e1, e2);
    us_.c[d] = Field3<>("hdz::cfd::ustar_" + s, e0, e1, e2);
    eps_face_.c[d] = Field3<>("hdz::cfd::eps_face_" + s, e0, e1, e2);
    flux_.c[d] = Field3<>("hdz::cfd::vof_flux_" + s, e0, e1, e2);
    vflux_.c[d] = Field3<>("hdz::cfd::vof_volume_flux_" + s, e0, e1, e2);
    cg_r_.c[d] = Field3<>("hdz::cfd::cg_r_" + s, e0, e1, e2);
    cg_z_.c[d] = Field3<>("hdz::cfd::cg_z_" + s, e0, e1, e2);
    cg_p_.c[d] = Field3<>("hdz::cfd::cg_p_" + s, e0, e1, e2);
    cg_q_.c[d] = Field3<>("hdz::cfd::cg_q_" + s, e0, e1, e2);
    diag_.c[d] = Field3<>("hdz::cfd::cg_diag_" + s, e0, e1, e2);
    visc_inc_.c[d] = Field3<>("hdz::cfd::viscous_increment_" + s, e0, e1, e2);
  }
  for (int f = 0; f < 3; ++f) {
    const Ext3 x = edge_policy(g_, f);
    const char* fam[3] = {"xy", "xz", "yz"};
    const std::string s(fam[f]);
    tau_cell_[f] = Field3<>("hdz::cfd::tau_cell_" + std::string(names[f]), nx, ny, nz);
    tau_edge_[f] = Field3<>("hdz::cfd::tau_edge_" + s, x.n[0], x.n[1], x.n[2]);
    mu_edge_[f] = Field3<>("hdz::cfd::mu_edge_" + s, x.n[0], x.n[1], x.n[2]);
    edge_inner_[f] = Flag3<>("hdz::cfd::edge_inner_" + s, x.n[0], x.n[1], x.n[2]);
  }
  // Solid blocks: cells whose centre lies inside a box.
  auto hs = Kokkos::create_mirror_view(solid_);
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j)
      for (int k = 0; k < nz; ++k) {
        const double c[3] = {(i + 0.5) * g_.h[0], (j + 0.5) * g_.h[1], (k + 0.5) * g_.h[2]};
        int s = 0;
        for (const Box& b : prm_.solids) {
          bool in = true;
          for (int d = 0; d < 3; ++d) in = in && c[d] >= b.lo[d] && c[d] < b.hi[d];
          s = s || in;
        }
        hs(i, j, k) = s;
      }
  Kokkos::deep_copy(solid_, hs);
  build_masks();
  void_fraction_changed();
  mg_.allocate(g_, g_.top_open);
  if (prm_.viscous_multigrid) allocate_viscous_preconditioner();
  update_density();
}

void FluidSolver::build_masks() {
  const MacGrid g = g_;
  const Flag3<> solid = solid_;
  for (int d = 0; d < 3; ++d) {
    const Flag3<> m = mask_[d];
    interior_[d] = Flag3<>("hdz::cfd::viscous_interior", m.extent(0), m.extent(1), m.extent(2));
    const Flag3<> interior = interior_[d];
    const int D = d;
    // A component along a flat axis (one periodic cell) with no forcing along it stays zero:
    // its equation decouples (every derivative along d vanishes), so it is not solved for.
    const bool dead = g.flat(d) && prm_.gravity[d] == 0.0 && g.lid[d] == 0.0;
    for3(
        "hdz::cfd::build_masks", face_policy(g, d), KOKKOS_LAMBDA(int i, int j, int k) {
          int L[3] = {i, j, k};
          L[D] -= 1;
          const int I[3] = {i, j, k};
          const bool fr = cell_fluid(g, solid, i, j, k);
          const bool fl = cell_fluid(g, solid, L[0], L[1], L[2]);
          int v = face_wall;
          if (dead) {
            v = face_wall;
          } else if (D == 2 && I[2] == g.n[2]) {
            v = (g.top_open && fl) ? face_known : face_wall;
          } else if (fl && fr) {
            v = face_unknown;
          }
          m(i, j, k) = v;
          interior(i, j, k) = (v == face_unknown && viscous_interior(g, solid, D, I)) ? 1 : 0;
        });
  }
  for (int f = 0; f < 3; ++f) {
    int d, e, t;
    edge_axes(f, d, e, t);
    const Flag3<> inner = edge_inner_[f];
    const bool top = g.top_open;
    for3(
        "hdz::cfd::build_edge_flags", edge_policy(g, f), KOKKOS_LAMBDA(int i, int j, int k) {
          const int I[3] = {i, j, k};
          // The free-surface edges (node n_z along z of an open top) take edge_shear's rule.
          const bool surface = top && ((e == 2 && I[e] == g.n[2]) || (d == 2 && I[d] == g.n[2]));
          inner(i, j, k) = (!surface && edge_inner(g, solid, d, e, I, I[d], I[e])) ? 1 : 0;
        });
  }
}

void FluidSolver::void_fraction_changed() {
  const MacGrid g = g_;
  const Field3<> eps = eps_;
  for (int d = 0; d < 3; ++d) {
    const Field3<> ef = eps_face_.c[d];
    const int D = d;
    for3(
        "hdz::cfd::eps_face", face_policy(g, d), KOKKOS_LAMBDA(int i, int j, int k) {
          const int I[3] = {i, j, k};
          ef(i, j, k) = face_density(g, eps, D, I);  // the same two-cell mean as the density
        });
  }
}

void FluidSolver::set_coupled(bool on) {
  coupled_ = on;
  use_fp_ = on;
  if (on && eps_prev_.extent(0) == 0) {
    eps_prev_ = Field3<>("hdz::cfd::eps_prev", g_.n[0], g_.n[1], g_.n[2]);
    Kokkos::deep_copy(eps_prev_, eps_);
  }
}

void FluidSolver::reset_void_fraction_history() {
  if (coupled_) Kokkos::deep_copy(eps_prev_, eps_);
}

void FluidSolver::cell_velocity(const Kokkos::View<double*** [3], MemSpace>& out) {
  face_to_cell(g_, u_, MaskSet{{mask_[0], mask_[1], mask_[2]}}, out);
}

void FluidSolver::viscous_stress_divergence(const Kokkos::View<double*** [3], MemSpace>& out) {
  ensure_viscosity();
  if (edge_stamp_ != mu_stamp_) update_edge_viscosity();
  // apply_viscous with dt = 1 gives y = rho u - div(2 mu D u) on the unknown faces.
  apply_viscous(u_, cg_q_, 1.0, 1.0);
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

double FluidSolver::drain_beyond(double x) {
  ++version_;
  const MacGrid g = g_;
  const Field3<> a = alpha_, eps = eps_;
  const Flag3<> solid = solid_;
  const double vol = g.cell_volume();
  if (!(x < g.n[0] * g.h[0])) return 0.0;
  const int i0 = x < 0.0 ? 0 : static_cast<int>(std::ceil(x / g.h[0] - 0.5));  // first cell centred beyond x
  double removed = 0.0;
  reduce3(
      "hdz::cfd::drain", cell_policy(g),
      KOKKOS_LAMBDA(int i, int j, int k, double& acc) {
        if (i < i0 || solid(i, j, k)) return;
        acc += eps(i, j, k) * a(i, j, k) * vol;
        a(i, j, k) = 0.0;
      },
      removed);
  if (removed > 0.0) update_density();
  return removed;
}

void FluidSolver::set_slurry_box(const Box& b) {
  ++version_;
  auto h = Kokkos::create_mirror_view(alpha_);
  for (int i = 0; i < g_.n[0]; ++i)
    for (int j = 0; j < g_.n[1]; ++j)
      for (int k = 0; k < g_.n[2]; ++k) {
        const double c[3] = {(i + 0.5) * g_.h[0], (j + 0.5) * g_.h[1], (k + 0.5) * g_.h[2]};
        bool in = true;
        for (int d = 0; d < 3; ++d) in = in && c[d] >= b.lo[d] && c[d] < b.hi[d];
        h(i, j, k) = in ? 1.0 : 0.0;
      }
  Kokkos::deep_copy(alpha_, h);
  update_density();
}

void FluidSolver::set_fraction(const std::vector<double>& a) {
  ++version_;
  if (a.size() != g_.n_cells()) throw std::invalid_argument("hdz::cfd::FluidSolver::set_fraction: size");
  auto h = Kokkos::create_mirror_view(alpha_);
  std::size_t q = 0;
  for (int i = 0; i < g_.n[0]; ++i)
    for (int j = 0; j < g_.n[1]; ++j)
      for (int k = 0; k < g_.n[2]; ++k) h(i, j, k) = a[q++];
  Kokkos::deep_copy(alpha_, h);
  update_density();
}

void FluidSolver::fill_slurry() {
  ++version_;
  Kokkos::deep_copy(alpha_, 1.0);
  update_density();
}

void FluidSolver::update_density() {
  const Field3<> a = alpha_, rho = rho_, rf = rhof_, lam = lam_;
  const double rl = prm_.rho_slurry, rg = prm_.rho_air;
  const bool mix = mixture_;
  for3(
      "hdz::cfd::density", cell_policy(g_), KOKKOS_LAMBDA(int i, int j, int k) {
        const double r = a(i, j, k) * rl + (1.0 - a(i, j, k)) * rg;
        rf(i, j, k) = r;
        rho(i, j, k) = mix ? r + lam(i, j, k) : r;
      });
}

void FluidSolver::set_mixture_inertia(const Field3<>& lam, const Field3<>& phth) {
  if (!mixture_) {
    mixture_ = true;
    phth_ = Field3<>("hdz::cfd::held_grain_fraction", g_.n[0], g_.n[1], g_.n[2]);
    const int nx = g_.n[0], ny = g_.n[1], nz = g_.n[2];
    fpd_ = Kokkos::View<double*** [3], MemSpace>("hdz::cfd::f_p_drag", nx, ny, nz);
    const char* names[3] = {"x", "y", "z"};
    for (int d = 0; d < 3; ++d) {
      const int e0 = g_.nface(d, 0), e1 = g_.nface(d, 1), e2 = g_.nface(d, 2);
      u_pre_.c[d] = Field3<>("hdz::cfd::u_pre_" + std::string(names[d]), e0, e1, e2);
      mix_delta_.c[d] = Field3<>("hdz::cfd::mix_delta_" + std::string(names[d]), e0, e1, e2);
    }
  }
  Kokkos::deep_copy(lam_, lam);
  Kokkos::deep_copy(phth_, phth);
  update_density();
}

void FluidSolver::reset_mixture_delta() {
  for (int d = 0; d < 3; ++d)
    if (mix_delta_.c[d].extent(0)) Kokkos::deep_copy(mix_delta_.c[d], 0.0);
}

void FluidSolver::mixture_delta(const Kokkos::View<double*** [3], MemSpace>& out) {
  if (!mixture_) {
    Kokkos::deep_copy(out, 0.0);
    return;
  }
  face_to_cell(g_, mix_delta_, MaskSet{{mask_[0], mask_[1], mask_[2]}}, out);
}

void FluidSolver::update_viscosity() {
  Kokkos::Profiling::pushRegion("hdz::cfd::viscosity");
  const MacGrid g = g_;
  const FaceSet<> U = u_;
  const MaskSet M{{mask_[0], mask_[1], mask_[2]}};
  const Field3<> a = alpha_, mu = mu_, gd = gdot_;
  const Flag3<> solid = solid_;
  const HerschelBulkley hb = prm_.slurry;
  const double mu_air = prm_.mu_air;
  for3(
      "hdz::cfd::viscosity", cell_policy(g), KOKKOS_LAMBDA(int i, int j, int k) {
        if (solid(i, j, k)) {
          mu(i, j, k) = 0.0;
          gd(i, j, k) = 0.0;
          return;
        }
        const int I[3] = {i, j, k};
        // gdot^2 = 2 D:D = 2 sum_d D_dd^2 + sum_{d<e} S_de^2, S_de = 2 D_de taken as the mean
        // of its square over the four edges around the cell.
        double g2 = 0.0;
        for (int d = 0; d < 3; ++d) {
          const double Ddd = face_gradient(g, U.c[d], M.c[d], d, d, i, j, k, 1.0);
          g2 += 2.0 * Ddd * Ddd;
        }
        for (int d = 0; d < 3; ++d)
          for (int e = d + 1; e < 3; ++e) {
            if (g.flat(d) && g.flat(e)) continue;
            double s2 = 0.0;
            for (int p = 0; p <= 1; ++p)
              for (int q = 0; q <= 1; ++q) {
                const double s = edge_shear(g, U, M, d, e, I, I[d] + p, I[e] + q, 1.0);
                s2 += s * s;
              }
            g2 += 0.25 * s2;
          }
        const double gdot = math::sqrt(g2);
        gd(i, j, k) = gdot;
        const double al = a(i, j, k);
        // Mixture viscosity: volume-fraction weighted, as interFoam's mixture.mu().
        mu(i, j, k) = al * apparent_viscosity(hb, gdot) + (1.0 - al) * mu_air;
      });
  visc_version_ = version_;
  ++mu_stamp_;
  Kokkos::Profiling::popRegion();
}

void FluidSolver::ensure_viscosity() {
  if (visc_version_ != version_) update_viscosity();
}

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
  }
  // Weymouth & Yue (2010): the divergence term of each split sweep is weighted by the fixed
  // indicator H(alpha^n - 1/2), so the three sweeps together conserve volume exactly when
  // div(eps u) = 0, and full / empty cells stay exactly full / empty.
  for3(
      "hdz::cfd::vof_init", cell_policy(g), KOKKOS_LAMBDA(int i, int j, int k) {
        wy(i, j, k) = a(i, j, k) > 0.5 ? 1.0 : 0.0;
        q(i, j, k) = ep(i, j, k) * a(i, j, k);
      });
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
  stats_.vof_clipped = clipped;
  Kokkos::Profiling::popRegion();
}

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
            const double s = use_fp ? face_cell_mean(g, solid, fpd, D, I, L) : 0.0;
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
            f -= face_cell_mean(g, solid, fp, D, I, L) / (ef * rf);
          }
          us(i, j, k) += dt * f;
        });
  }
}

void FluidSolver::initialise_pressure() {
  // Hydrostatic start: project the body force alone, p^0 solves div(grad p / rho) = div(g).
  Kokkos::deep_copy(p_, 0.0);
  for (int d = 0; d < 3; ++d) Kokkos::deep_copy(us_.c[d], 0.0);
  apply_forcing(1.0);
  pressure_projection(1.0);
  Kokkos::deep_copy(p_, phi_);
  pressure_ready_ = true;
}

void FluidSolver::update_edge_viscosity() {
  const MacGrid g = g_;
  const Field3<> mu = mu_;
  const Flag3<> solid = solid_;
  for (int f = 0; f < 3; ++f) {
    int d, e, t;
    edge_axes(f, d, e, t);
    if (g.flat(d) && g.flat(e)) continue;  // no equation reads this family
    const Field3<> me = mu_edge_[f];
    for3(
        "hdz::cfd::edge_viscosity", edge_policy(g, f), KOKKOS_LAMBDA(int i, int j, int k) {
          const int I[3] = {i, j, k};
          me(i, j, k) = edge_viscosity(g, mu, solid, d, e, I, I[d], I[e]);
        });
  }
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
                         double idt) {
  constexpr int E1 = (D + 1) % 3, E2 = (D + 2) % 3;
  const Field3<> q = X.c[D];
  const Flag3<> m = M.c[D];
  const bool fD = g.flat(D), f1 = g.flat(E1), f2 = g.flat(E2);
  const bool pD = g.periodic[D], p1 = g.periodic[E1], p2 = g.periodic[E2];
  const int nD = g.n[D], n1 = g.n[E1], n2 = g.n[E2];
  const double ihD = 1.0 / g.h[D], ih1 = 1.0 / g.h[E1], ih2 = 1.0 / g.h[E2];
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
        const double yv = face_density(g, rho, D, I) * idt * xv - div;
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
  if (!g.flat(0)) cell_stress<0>(g, x, M, mu_, solid_, tau_cell_[0], bc);
  if (!g.flat(1)) cell_stress<1>(g, x, M, mu_, solid_, tau_cell_[1], bc);
  if (!g.flat(2)) cell_stress<2>(g, x, M, mu_, solid_, tau_cell_[2], bc);
  if (!(g.flat(0) && g.flat(1))) edge_stress<0>(g, x, M, mu_edge_[0], edge_inner_[0], tau_edge_[0], bc);
  if (!(g.flat(0) && g.flat(2))) edge_stress<1>(g, x, M, mu_edge_[1], edge_inner_[1], tau_edge_[1], bc);
  if (!(g.flat(1) && g.flat(2))) edge_stress<2>(g, x, M, mu_edge_[2], edge_inner_[2], tau_edge_[2], bc);
}

double FluidSolver::apply_viscous(const FaceSet<>& x, const FaceSet<>& y, double dt, double bc) {
  viscous_stresses(x, bc);
  const MacGrid g = g_;
  const MaskSet M{{mask_[0], mask_[1], mask_[2]}};
  const double idt = 1.0 / dt;
  // Families: xy = 0, xz = 1, yz = 2; component D reads the families (D, D+1) and (D, D+2).
  return viscous_apply_dir<0>(g, M, rho_, x, tau_cell_[0], tau_edge_[0], tau_edge_[1], y.c[0], idt) +
         viscous_apply_dir<1>(g, M, rho_, x, tau_cell_[1], tau_edge_[2], tau_edge_[0], y.c[1], idt) +
         viscous_apply_dir<2>(g, M, rho_, x, tau_cell_[2], tau_edge_[1], tau_edge_[2], y.c[2], idt);
}

void FluidSolver::apply_viscous_facewise(const FaceSet<>& x, const FaceSet<>& y, double dt, double bc) {
  const MacGrid g = g_;
  const MaskSet M{{mask_[0], mask_[1], mask_[2]}};
  const Field3<> mu = mu_, rho = rho_;
  const Flag3<> solid = solid_;
  const FaceSet<> X = x;
  const MaskSet S{{interior_[0], interior_[1], interior_[2]}};
  const double idt = 1.0 / dt;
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
          yd(i, j, k) = face_density(g, rho, D, I) * idt * X.c[D](i, j, k) - div;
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
  return total;
}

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
  // Initial residual r = (rho/dt) u* - A(x0), the lid and the open-top velocities included (bc=1).
  apply_viscous(warm ? cg_z_ : us_, cg_q_, dt, 1.0);
  double bnorm2 = 0.0;
  for (int d = 0; d < 3; ++d) {
    const int D = d;
    const Field3<> x = us_.c[d], q = cg_q_.c[d], r = cg_r_.c[d], z = cg_z_.c[d], p = cg_p_.c[d],
                   dg = diag_.c[d];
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
          const double ro = face_density(g, rho, D, I) * idt;
          const double b = ro * x(i, j, k);
          acc += b * b;
          if (warm) x(i, j, k) = z(i, j, k);
          r(i, j, k) = b - q(i, j, k);
          dg(i, j, k) = viscous_diagonal(g, mu, solid, D, I, ro);
          z(i, j, k) = r(i, j, k) / dg(i, j, k);
          p(i, j, k) = z(i, j, k);
        },
        s);
    bnorm2 += s;
  }
  const bool mgp = prm_.viscous_multigrid;
  if (mgp) {
    build_viscous_preconditioner(dt);
    precondition_viscous(cg_r_, cg_z_);
    for (int d = 0; d < 3; ++d) Kokkos::deep_copy(cg_p_.c[d], cg_z_.c[d]);
  }
  double rz = face_dot(cg_r_, cg_z_);
  double rn = std::sqrt(face_dot(cg_r_, cg_r_));
  // Relative to the larger of |b| and |r0|: a fluid at rest set in motion by a lid has b = 0.
  const double target = prm_.viscous_rtol * std::max(std::sqrt(bnorm2), rn);
  int it = 0;
  while (rn > target && it < prm_.viscous_max_iter) {
    ++it;
    // q = A p and p.q in one pass; the update returns r.r and r.z (faces that are not unknowns
    // hold r = z = p = 0 and add nothing).
    const double pq = apply_viscous(cg_p_, cg_q_, dt, 0.0);
    if (!(pq > 0.0)) break;
    const double al = rz / pq;
    double rr = 0.0, rz_new = 0.0;
    for (int d = 0; d < 3; ++d) {
      const Field3<> x = us_.c[d], q = cg_q_.c[d], r = cg_r_.c[d], z = cg_z_.c[d], p = cg_p_.c[d],
                     dg = diag_.c[d];
      Sum2 part;
      if (mgp) {  // z comes from the V-cycles below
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
    rn = std::sqrt(rr);
    if (mgp) {
      if (rn <= target) break;  // converged: no new direction needed
      precondition_viscous(cg_r_, cg_z_);
      rz_new = face_dot(cg_r_, cg_z_);
    }
    const double bt = rz_new / rz;
    rz = rz_new;
    for (int d = 0; d < 3; ++d) {
      const Field3<> z = cg_z_.c[d], p = cg_p_.c[d];
      for3(
          "hdz::cfd::viscous_cg_direction", face_policy(g, d),
          KOKKOS_LAMBDA(int i, int j, int k) { p(i, j, k) = z(i, j, k) + bt * p(i, j, k); });
    }
  }
  stats_.viscous_iterations = it;
  stats_.viscous_residual = rn;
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
          sh(i, j, k) = m(i, j, k) == face_unknown ? face_density(g, rho, D, I) * idt : 0.0;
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
  // Coefficients beta = 1/rho on the faces (zero on walls), periodic duplicates included.
  for (int d = 0; d < 3; ++d) {
    const int D = d;
    const Field3<> b = mg_.beta(d);
    for3(
        "hdz::cfd::poisson_beta", Ext3{{int(b.extent(0)), int(b.extent(1)), int(b.extent(2))}},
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
        double s = 0.0;
        for (int d = 0; d < 3; ++d) {
          if (g.flat(d)) continue;
          int P[3] = {i, j, k};
          P[d] += 1;
          s += (face_value(g, US.c[d], M.c[d], d, P[0], P[1], P[2]) *
                    face_value(g, EF.c[d], M.c[d], d, P[0], P[1], P[2]) -
                face_value(g, US.c[d], M.c[d], d, i, j, k) * face_value(g, EF.c[d], M.c[d], d, i, j, k)) /
               g.h[d];
        }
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
  const double idt = 1.0 / dt;
  for3(
      "hdz::cfd::pressure_store", cell_policy(g),
      KOKKOS_LAMBDA(int i, int j, int k) { p(i, j, k) += phi(i, j, k) * idt; });
  Kokkos::Profiling::popRegion();
}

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
    C += m / g_.h[d];
    G2 += std::fabs(prm_.gravity[d]) / g_.h[d];
  }
  const double dt = prm_.cfl * 2.0 / (C + std::sqrt(C * C + 4.0 * G2));
  return std::min(dt, prm_.dt_max);
}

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
  return s;
}

double FluidSolver::alpha_min() const {
  const Field3<> a = alpha_;
  double m = 0.0;
  reduce3(
      "hdz::cfd::alpha_min", cell_policy(g_),
      KOKKOS_LAMBDA(int i, int j, int k, double& acc) { acc = math::fmin(acc, a(i, j, k)); },
      Kokkos::Min<double>(m));
  return m;
}

double FluidSolver::alpha_max() const {
  const Field3<> a = alpha_;
  double m = 0.0;
  reduce3(
      "hdz::cfd::alpha_max", cell_policy(g_),
      KOKKOS_LAMBDA(int i, int j, int k, double& acc) { acc = math::fmax(acc, a(i, j, k)); },
      Kokkos::Max<double>(m));
  return m;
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
  return best;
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
        double s = 0.0;
        for (int d = 0; d < 3; ++d) {
          if (g.flat(d)) continue;
          int P[3] = {i, j, k};
          P[d] += 1;
          s += (face_value(g, U.c[d], M.c[d], d, P[0], P[1], P[2]) *
                    face_value(g, EF.c[d], M.c[d], d, P[0], P[1], P[2]) -
                face_value(g, U.c[d], M.c[d], d, i, j, k) * face_value(g, EF.c[d], M.c[d], d, i, j, k)) /
               g.h[d];
        }
        acc = math::fmax(acc, math::fabs(s));
      },
      Kokkos::Max<double>(m));
  return m;
}

std::vector<double> FluidSolver::host_cell_field(const Field3<>& f) const {
  auto h = Kokkos::create_mirror_view(f);
  Kokkos::deep_copy(h, f);
  std::vector<double> out;
  out.reserve(h.size());
  for (std::size_t i = 0; i < h.extent(0); ++i)
    for (std::size_t j = 0; j < h.extent(1); ++j)
      for (std::size_t k = 0; k < h.extent(2); ++k) out.push_back(h(i, j, k));
  return out;
}

std::vector<double> FluidSolver::host_cell_velocity(int d) const {
  const auto u = host_cell_field(u_.c[d]);
  auto m = Kokkos::create_mirror_view(mask_[d]);
  Kokkos::deep_copy(m, mask_[d]);
  const int e0 = g_.nface(d, 0), e1 = g_.nface(d, 1), e2 = g_.nface(d, 2);
  auto at = [&](int i, int j, int k) -> double {
    int I[3] = {i, j, k};
    if (g_.periodic[d]) I[d] = wrap_index(I[d], g_.n[d]);
    if (I[0] >= e0 || I[1] >= e1 || I[2] >= e2) return 0.0;
    return m(I[0], I[1], I[2]) == face_wall ? 0.0 : u[(std::size_t(I[0]) * e1 + I[1]) * e2 + I[2]];
  };
  std::vector<double> out;
  out.reserve(g_.n_cells());
  for (int i = 0; i < g_.n[0]; ++i)
    for (int j = 0; j < g_.n[1]; ++j)
      for (int k = 0; k < g_.n[2]; ++k) {
        int P[3] = {i, j, k};
        P[d] += 1;
        out.push_back(0.5 * (at(i, j, k) + at(P[0], P[1], P[2])));
      }
  return out;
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

FluidState FluidSolver::save_state() const {
  FluidState s;
  s.time = time_;
  s.step = nstep_;
  s.alpha = host_cell_field(alpha_);
  s.p = host_cell_field(p_);
  for (int d = 0; d < 3; ++d) s.u[d] = host_cell_field(u_.c[d]);
  if (coupled_) s.eps = host_cell_field(eps_);
  if (visc_inc_dt_ > 0.0) {
    for (int d = 0; d < 3; ++d) s.visc_inc[d] = host_cell_field(visc_inc_.c[d]);
    s.visc_inc_dt = visc_inc_dt_;
  }
  return s;
}

namespace {
void fill_from(Field3<>& f, const std::vector<double>& v) {
  auto h = Kokkos::create_mirror_view(f);
  if (v.size() != h.size())
    throw std::invalid_argument("hdz::cfd::FluidSolver::restore_state: size mismatch");
  std::size_t q = 0;
  for (std::size_t i = 0; i < h.extent(0); ++i)
    for (std::size_t j = 0; j < h.extent(1); ++j)
      for (std::size_t k = 0; k < h.extent(2); ++k) h(i, j, k) = v[q++];
  Kokkos::deep_copy(f, h);
}
}  // namespace

void FluidSolver::restore_state(const FluidState& s) {
  ++version_;
  time_ = s.time;
  nstep_ = s.step;
  pressure_ready_ = true;
  fill_from(alpha_, s.alpha);
  fill_from(p_, s.p);
  for (int d = 0; d < 3; ++d) fill_from(u_.c[d], s.u[d]);
  if (!s.eps.empty()) {
    fill_from(eps_, s.eps);
    void_fraction_changed();
    reset_void_fraction_history();
  }
  if (s.visc_inc_dt > 0.0) {
    for (int d = 0; d < 3; ++d) fill_from(visc_inc_.c[d], s.visc_inc[d]);
    visc_inc_dt_ = s.visc_inc_dt;
  } else {  // a state saved before the warm start existed: none yet
    for (int d = 0; d < 3; ++d) Kokkos::deep_copy(visc_inc_.c[d], 0.0);
    visc_inc_dt_ = 0.0;
  }
  update_density();
}

}  // namespace hdz::cfd
