// The cfdem coupling scheme (CouplingScheme::cfdem): the exchange as the reference stack makes it
// (CFDEMcoupling's Di Felice drag with LIGGGHTS' couple/cfd/force or couple/cfd/force/implicit;
// docs/coupling_schemes.md). Per exchange, in the reference stack's order:
//  1. the fluid takes the reaction of what the grains received over the interval just ended: the
//     held forces (buoyancy, virtual mass) and, with FluidDrag::explicit_impulse, the drag impulses;
//  2. the grains' forces for the next interval are computed from the fluid as it is now: the drag
//     coefficient beta from u_f, eps, alpha and the viscosity at the grain's cell (or interpolated),
//     in model B (eps^(1 - chi), SPEC §4) or model A (eps^(2 - chi)) form;
//     ParticleDrag::held: F_d = beta (u_f - v) held for the N_c steps, an explicit force
//     (stable for K = beta T / m < 2, exact relaxation factor 1 - K per interval in a fluid at rest);
//     ParticleDrag::per_step: beta and u_f held, every half kick uses the grain's current
//     velocity (DragState's kick with m_f infinite and implicitness theta);
//  3. with FluidDrag::semi_implicit the fluid's step takes -K_sl (u - U_s) implicitly in u, with
//     K_sl = sum_i w_ic beta_i / V_c and U_s the cells' beta-weighted grain velocity;
//  4. the fluid advances T.
// No fluid partner and no mixture inertia: the drag ties a grain to a fluid velocity that stays
// fixed over the interval.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "kernels/coupling/fluid_forces.hpp"
#include "src/coupling/coupled_fluid.hpp"

namespace hdz {
namespace coupling {

using dem::DemSolver;

namespace {

/// Cell (i, j, k) of a point, clamped to the grid (grains above the top read the top cells; the
/// clamp is made in floating point, so a diverged grain's position cannot overflow the cast).
KOKKOS_INLINE_FUNCTION void cell_of(const cfd::MacGrid& g, const Vec3& x, int* c) {
  const double p[3] = {x.x, x.y, x.z};
  for (int d = 0; d < 3; ++d) {
    double q = math::floor(p[d] / g.h[d]);
    const double n = g.n[d];
    if (g.periodic[d] && q == q && math::fabs(q) < 1e15) q -= n * math::floor(q / n);
    q = q == q ? q : 0.0;  // NaN
    c[d] = static_cast<int>(q < 0.0 ? 0.0 : (q > n - 1.0 ? n - 1.0 : q));
  }
}

}  // namespace

int CoupledFluid::evaluate_cfdem_forces(DemSolver& dem, double T, bool first, const cfd::Field3<>& eps,
                                        ExchangeStats* st) {
  auto& gr = dem.grains();
  const int n = gr.n_owned;
  const auto& g = fluid_->grid();
  Vec3View<> uf("hdz::coupling::uf", n), dtau("hdz::coupling::div_tau", n);
  ScalarView<> eg("hdz::coupling::eps_at_grain", n), ag("hdz::coupling::alpha_at_grain", n),
      gg("hdz::coupling::shear_rate_at_grain", n);
  fluid_->cell_velocity(cell_u_);
  const bool visc = cp_.viscous_force;
  if (visc) fluid_->viscous_stress_divergence(cell_div_tau_);  // updates the viscosity first
  const DragShearRate gmode = cp_.drag_shear_rate;
  if (gmode != DragShearRate::slip) fluid_->ensure_viscosity();
  const auto& fl = std::as_const(*fluid_);
  if (cp_.cfdem.interpolate) {
    GrainReads rd;
    rd.vec_in[0] = cell_u_;
    rd.vec_out[0] = uf;
    if (visc) {
      rd.vec_in[1] = cell_div_tau_;
      rd.vec_out[1] = dtau;
    }
    if (gmode != DragShearRate::slip) {
      rd.sca_in[2] = fl.shear_rate();
      rd.sca_out[2] = gg;
    }
    rd.sca_in[0] = eps;
    rd.sca_out[0] = eg;
    rd.sca_in[1] = fl.alpha();
    rd.sca_out[1] = ag;
    interpolate_many(table_, rd, mask_);
  } else {
    // The reference stack's default: the values of the cell that holds the grain's centre.
    auto x = gr.x;
    auto U = cell_u_;
    auto DT = cell_div_tau_;
    auto E = eps;
    auto A = fl.alpha();
    auto G = fl.shear_rate();
    const bool rg = gmode != DragShearRate::slip;
    Kokkos::parallel_for(
        "hdz::coupling::cfdem_cell_reads", Kokkos::RangePolicy<ExecSpace>(0, n), KOKKOS_LAMBDA(int i) {
          int c[3];
          cell_of(g, load3(x, i), c);
          for (int d = 0; d < 3; ++d) {
            uf(i, d) = U(c[0], c[1], c[2], d);
            dtau(i, d) = visc ? DT(c[0], c[1], c[2], d) : 0.0;
          }
          eg(i) = E(c[0], c[1], c[2]);
          ag(i) = A(c[0], c[1], c[2]);
          gg(i) = rg ? G(c[0], c[1], c[2]) : 0.0;
        });
  }
  const double rs = fp_.rho_slurry, ra = fp_.rho_air, mua = fp_.mu_air;
  const cfd::HerschelBulkley hb = fp_.slurry;
  auto v = gr.v;
  auto r = gr.r;
  auto m = gr.m;
  auto S = drag_->view();
  const bool model_b = cp_.cfdem.model_b;
  ScalarView<> bv("hdz::coupling::beta", n);
  Kokkos::parallel_for(
      "hdz::coupling::cfdem_drag_coefficient", Kokkos::RangePolicy<ExecSpace>(0, n), KOKKOS_LAMBDA(int i) {
        const double a = ag(i) < 0.0 ? 0.0 : (ag(i) > 1.0 ? 1.0 : ag(i));
        const double rho_f = a * rs + (1.0 - a) * ra;
        const double slip = norm(load3(uf, i) - load3(v, i));
        const double gcell = gmode == DragShearRate::slip ? 0.0 : gg(i);
        const double mu =
            a * slurry_viscosity(hb, drag_shear_rate(gmode, slip, r(i), gcell)) + (1.0 - a) * mua;
        // Model B is SPEC's eps^(1 - chi); model A carries one more eps.
        const double beta = di_felice_beta(eg(i), rho_f, mu, r(i), slip) * (model_b ? 1.0 : eg(i));
        bv(i) = beta;
      });
  // The virtual mass's stability limit needs each cell's fluid mass (no mixture here).
  const bool vm = cp_.virtual_mass && !first;
  ScalarView<> vs("hdz::coupling::vm_scale", n);
  int vm_limited = 0;
  if (vm) {
    cell_fluid_mass(eps, cell_mass_);
    vm_limited = virtual_mass_scale(dem, T, uf, ag, vs);
  }
  auto f = gr.f;
  auto ff = gr.f_fluid;
  const bool held = cp_.cfdem.particle == ParticleDrag::held;
  const double iT = 1.0 / T;
  const Vec3 grav{fp_.gravity[0], fp_.gravity[1], fp_.gravity[2]};
  Kokkos::parallel_for(
      "hdz::coupling::cfdem_held_forces", Kokkos::RangePolicy<ExecSpace>(0, n), KOKKOS_LAMBDA(int i) {
        const double a = ag(i) < 0.0 ? 0.0 : (ag(i) > 1.0 ? 1.0 : ag(i));
        const double rho_f = a * rs + (1.0 - a) * ra;
        const double vol = (4.0 / 3.0) * M_PI * r(i) * r(i) * r(i);
        const double beta = bv(i);
        Vec3 F = buoyancy(rho_f, vol, grav);
        const Vec3 up = load3(v, i), uu = load3(uf, i);
        if (vm) {
          const Vec3 vp{S(i, DragState::v_prev), S(i, DragState::v_prev + 1), S(i, DragState::v_prev + 2)};
          const Vec3 fp{S(i, DragState::uf_prev), S(i, DragState::uf_prev + 1), S(i, DragState::uf_prev + 2)};
          F = F + vs(i) * virtual_mass_force(up, uu, iT * (up - vp), iT * (uu - fp), rho_f, vol, r(i));
        }
        const Vec3 Fv = visc ? vol * load3(dtau, i) : Vec3{0.0, 0.0, 0.0};
        F = F + Fv;
        // Held: the drag force itself, explicit for the interval. Per step: its coefficient.
        const Vec3 Fd = held ? beta * (uu - up) : Vec3{0.0, 0.0, 0.0};
        const double Ft[3] = {F.x + Fd.x, F.y + Fd.y, F.z + Fd.z}, fd[3] = {Fd.x, Fd.y, Fd.z},
                     ud[3] = {uu.x, uu.y, uu.z}, vd[3] = {up.x, up.y, up.z}, fv[3] = {Fv.x, Fv.y, Fv.z};
        S(i, DragState::beta) = held ? 0.0 : beta;
        S(i, DragState::inv_mf) = 0.0;
        S(i, DragState::beta_x) = beta;
        for (int d = 0; d < 3; ++d) {
          f(i, d) += Ft[d] - ff(i, d);
          ff(i, d) = Ft[d];
          S(i, DragState::up + d) = ud[d];
          S(i, DragState::impulse + d) = 0.0;
          S(i, DragState::v_prev + d) = vd[d];
          S(i, DragState::uf_prev + d) = ud[d];
          S(i, DragState::visc + d) = fv[d];
          S(i, DragState::drag_held + d) = fd[d];
        }
        (void)m;
      });
  if (st) drag_stiffness(dem, T, DragState::beta_x, *st);
  return vm_limited;
}

void CoupledFluid::drag_stiffness(DemSolver& dem, double T, int column, ExchangeStats& st) const {
  // K = beta T / m: the relaxation of a held drag per interval (its stability bound is 2).
  auto& gr = dem.grains();
  const int n = gr.n_owned;
  auto m = gr.m;
  auto S = drag_->view();
  const int col = column;
  double kmax = 0.0;
  int over1 = 0, over2 = 0;
  Kokkos::parallel_reduce(
      "hdz::coupling::drag_stiffness_max", Kokkos::RangePolicy<ExecSpace>(0, n),
      KOKKOS_LAMBDA(int i, double& acc) {
        const double K = S(i, col) * T / m(i);
        acc = K > acc ? K : acc;
      },
      Kokkos::Max<double>(kmax));
  Kokkos::parallel_reduce(
      "hdz::coupling::drag_stiffness_count", Kokkos::RangePolicy<ExecSpace>(0, n),
      KOKKOS_LAMBDA(int i, int& c1, int& c2) {
        const double K = S(i, col) * T / m(i);
        c1 += K > 1.0 ? 1 : 0;
        c2 += K > 2.0 ? 1 : 0;
      },
      over1, over2);
  double c[3] = {static_cast<double>(over1), static_cast<double>(over2), static_cast<double>(n)};
  if (ranks_) {  // over every rank's grains
    ranks_->max(&kmax, 1);
    ranks_->sum(c, 3);
  }
  st.K_max = kmax;
  st.K_over1 = c[2] > 0 ? c[0] / c[2] : 0.0;
  st.K_over2 = c[2] > 0 ? c[1] / c[2] : 0.0;
}

void CoupledFluid::deposit_exchange_coefficient(DemSolver& dem, const cfd::Field3<>& eps) {
  auto& gr = dem.grains();
  const int n = gr.n_owned;
  const auto& g = fluid_->grid();
  if (ksl_.extent(0) == 0) {
    ksl_ = cfd::Field3<>("hdz::coupling::exchange_coefficient", g.n[0], g.n[1], g.n[2]);
    ksl_u_ = CellVec3<>("hdz::coupling::exchange_momentum", g.n[0], g.n[1], g.n[2]);
  }
  auto S = drag_->view();
  auto v = gr.v;
  ScalarView<> b("hdz::coupling::beta_x", n);
  Vec3View<> bv("hdz::coupling::beta_v", n);
  Kokkos::parallel_for(
      "hdz::coupling::cfdem_beta_v", Kokkos::RangePolicy<ExecSpace>(0, n), KOKKOS_LAMBDA(int i) {
        const double beta = S(i, DragState::beta_x);
        b(i) = beta;
        for (int d = 0; d < 3; ++d) bv(i, d) = beta * v(i, d);
      });
  const double ivc = 1.0 / g.cell_volume();
  deposit_scalar(table_, b, ivc, ksl_, mask_);
  deposit_vector(table_, bv, ivc, ksl_u_, mask_);
  // Per unit fluid volume (the fluid's equation is per eps V_c): k = K_sl / eps, k U_s = K_sl U_s / eps.
  auto K = ksl_;
  auto KU = ksl_u_;
  auto e = eps;
  auto solid = fluid_->solid();
  Kokkos::parallel_for(
      "hdz::coupling::cfdem_exchange_coefficient",
      Kokkos::MDRangePolicy<ExecSpace, Kokkos::Rank<3>>({0, 0, 0}, {g.n[0], g.n[1], g.n[2]}),
      KOKKOS_LAMBDA(int i, int j, int k) {
        const double ie = solid(i, j, k) ? 0.0 : 1.0 / e(i, j, k);
        K(i, j, k) *= ie;
        for (int d = 0; d < 3; ++d) KU(i, j, k, d) *= ie;
      });
  fluid_->set_implicit_drag(ksl_, ksl_u_);
}

void CoupledFluid::check_divergence(DemSolver& dem, double T) {
  auto& gr = dem.grains();
  const int n = gr.n_owned;
  auto v = gr.v;
  const double vmax = cp_.cfdem.divergence_speed;
  int bad = 0;
  Kokkos::parallel_reduce(
      "hdz::coupling::cfdem_divergence", Kokkos::RangePolicy<ExecSpace>(0, n),
      KOKKOS_LAMBDA(int i, int& c) {
        const double s = norm(load3(v, i));
        c += (s == s && s <= vmax) ? 0 : 1;  // NaN fails the first test
      },
      bad);
  if (bad == 0) return;
  // The diagnosis: the worst grains, their cells and their K of the interval.
  HostGrains h(gr.capacity(), "hdz::coupling::diverged");
  deep_copy_grains(h, gr);
  auto S = Kokkos::create_mirror_view_and_copy(HostSpace(), drag_->view());
  std::vector<std::pair<double, int>> worst;
  for (int i = 0; i < n; ++i) {
    const double s = norm(load3(h.v, i));
    worst.emplace_back(s == s ? s : 1e308, i);
  }
  std::partial_sort(worst.begin(), worst.begin() + std::min<std::size_t>(5, worst.size()), worst.end(),
                    [](const auto& a, const auto& b) { return a.first > b.first; });
  const auto& g = fluid_->grid();
  double kmax = 0;
  for (int i = 0; i < n; ++i) kmax = std::max(kmax, S(i, DragState::beta_x) * T / h.m(i));
  std::string msg = "hdz::coupling: the cfdem coupling diverged after exchange " +
                    std::to_string(exchanges_) + ": " + std::to_string(bad) +
                    " grain(s) non-finite or faster than ";
  char buf[300];
  std::snprintf(buf, sizeof buf, "%g m/s;", vmax);
  msg += buf;
  std::vector<std::int64_t> ids;
  std::vector<std::array<int, 3>> cells;
  std::vector<double> Ks;
  for (std::size_t q = 0; q < std::min<std::size_t>(5, worst.size()); ++q) {
    const int i = worst[q].second;
    int c[3];
    cell_of(g, load3(h.x, i), c);
    ids.push_back(h.gid(i));
    cells.push_back({c[0], c[1], c[2]});
    Ks.push_back(S(i, DragState::beta_x) * T / h.m(i));
    std::snprintf(buf, sizeof buf,
                  " grain %lld at (%.4g, %.4g, %.4g) m in cell (%d, %d, %d): |v| = %.3g m/s, K = %.3g;",
                  static_cast<long long>(h.gid(i)), h.x(i, 0), h.x(i, 1), h.x(i, 2), c[0], c[1], c[2],
                  worst[q].first, S(i, DragState::beta_x) * T / h.m(i));
    msg += buf;
  }
  // The advice fits the particle side: a held drag diverges by its own kick above K = 2, an explicit
  // per-step kick above beta dt / (2m) = 2; a per-step kick with theta >= 1/2 is stable for any K,
  // so there the divergence is the fluid side's lagged reaction (docs/coupling_schemes.md).
  const auto& cf = cp_.cfdem;
  if (cf.particle == ParticleDrag::held)
    std::snprintf(buf, sizeof buf,
                  " largest K = beta T / m of the interval %.3g: a held drag is unstable above K = 2 "
                  "(shorten fluid.coupling_interval, or fluid.cfdem_particle_drag = \"per_step\")",
                  kmax);
  else if (cf.theta < 0.5)
    std::snprintf(
        buf, sizeof buf,
        " largest K = beta T / m of the interval %.3g: the per-step kick with theta = %g is unstable "
        "above beta dt / (2m) = 2 (fluid.cfdem_theta >= 0.5, or a lower cap fluid.nu0)",
        kmax, cf.theta);
  else
    std::snprintf(
        buf, sizeof buf,
        " largest K = beta T / m of the interval %.3g: the per-step kicks (theta = %g) are stable, so "
        "the fluid's lagged reaction diverged (shorten fluid.coupling_interval, lower the cap "
        "fluid.nu0, or fluid.coupling_scheme = \"converged\")",
        kmax, cf.theta);
  msg += buf;
  Diverged d(msg, bad, kmax);
  d.grains = std::move(ids);
  d.cells = std::move(cells);
  d.K = std::move(Ks);
  throw d;
}

}  // namespace coupling
}  // namespace hdz
