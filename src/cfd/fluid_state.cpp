// FluidSolver state: allocation of the fields, the solid cells and face masks (the boundary
// conditions), the set-up of the slurry fraction, the coupling's fields (void fraction, mixture
// inertia), the outflow sink, host copies and the checkpoint's save and restore.
// The stages of a step live in their own files: rheology.cpp, vof_advection.cpp,
// momentum_predictor.cpp, viscous_operator.cpp, viscous_solve.cpp, projection.cpp; their order
// in fluid_step.cpp.
#include "src/cfd/fluid_solver.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "kernels/cfd/viscous_stress.hpp"
#include "src/cfd/fluid_solver_detail.hpp"

namespace hdz::cfd {

using namespace detail;

namespace {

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
    ro_face_.c[d] = Field3<>("hdz::cfd::viscous_mass_term_" + s, e0, e1, e2);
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
    shear_edge_[f] = Field3<>("hdz::cfd::shear_edge_" + s, x.n[0], x.n[1], x.n[2]);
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
  MacGrid g = g_;  // the masks are whole on every rank (the gathered pressure solve reads them)
  g.xlo = 0;
  g.xhi = 1 << 30;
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
  halo(eps_face_);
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
  halo(alpha_);
  removed = rank_sum(removed);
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
  halos({rho_, rhof_});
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

void FluidSolver::set_implicit_drag(const Field3<>& k, const Kokkos::View<double*** [3], MemSpace>& ku) {
  const int nx = g_.n[0], ny = g_.n[1], nz = g_.n[2];
  if (kdrag_.extent(0) == 0) {
    kdrag_ = Field3<>("hdz::cfd::exchange_drag", nx, ny, nz);
    const char* names[3] = {"x", "y", "z"};
    for (int d = 0; d < 3; ++d)
      kdrag_u_[d] = Field3<>("hdz::cfd::exchange_drag_u" + std::string(names[d]), nx, ny, nz);
  }
  Kokkos::deep_copy(kdrag_, k);
  const Field3<> u0 = kdrag_u_[0], u1 = kdrag_u_[1], u2 = kdrag_u_[2];
  const auto src = ku;
  Kokkos::parallel_for(
      "hdz::cfd::exchange_drag_velocity",
      Kokkos::MDRangePolicy<ExecSpace, Kokkos::Rank<3>>({0, 0, 0}, {nx, ny, nz}),
      KOKKOS_LAMBDA(int i, int j, int k) {
        u0(i, j, k) = src(i, j, k, 0);
        u1(i, j, k) = src(i, j, k, 1);
        u2(i, j, k) = src(i, j, k, 2);
      });
  implicit_drag_ = true;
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

std::vector<double> FluidSolver::host_cell_field(const Field3<>& f) const {
  gather(f);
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
