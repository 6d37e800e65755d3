// The coupled exchange, see coupled_fluid.hpp.
#include "src/coupling/coupled_fluid.hpp"

#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include "kernels/coupling/fluid_forces.hpp"

namespace hdz {
namespace coupling {

using dem::DemSolver;

CoupledFluid::CoupledFluid(const cfd::FluidParams& fp, const CouplingParams& cp)
    : fp_(fp), cp_(cp), fluid_(std::make_unique<cfd::FluidSolver>(fp)) {
  if (cp_.interval < 1) throw std::invalid_argument("hdz::coupling: the coupling interval must be >= 1 step");
  // The cfdem scheme has no fluid partner, so nothing for the mixture inertia to share.
  if (cfdem()) cp_.mixture_inertia = false;
  const auto& g = fluid_->grid();
  check_smoothing(g, cp_.smoothing);
  solid_ = cfd::Field3<>("hdz::coupling::solid_volume", g.n[0], g.n[1], g.n[2]);
  eps_old_ = cfd::Field3<>("hdz::coupling::eps_old", g.n[0], g.n[1], g.n[2]);
  eps_new_ = cfd::Field3<>("hdz::coupling::eps_new", g.n[0], g.n[1], g.n[2]);
  scalar_ = cfd::Field3<>("hdz::coupling::scalar", g.n[0], g.n[1], g.n[2]);
  cell_mass_ = cfd::Field3<>("hdz::coupling::cell_mass", g.n[0], g.n[1], g.n[2]);
  cell_u_ = CellVec3<>("hdz::coupling::cell_u", g.n[0], g.n[1], g.n[2]);
  cell_div_tau_ = CellVec3<>("hdz::coupling::cell_div_tau", g.n[0], g.n[1], g.n[2]);
  cell_k_ = cfd::Field3<>("hdz::coupling::cell_k", g.n[0], g.n[1], g.n[2]);
  cell_delta_ = CellVec3<>("hdz::coupling::cell_delta", g.n[0], g.n[1], g.n[2]);
  lam_ = cfd::Field3<>("hdz::coupling::held_grain_density", g.n[0], g.n[1], g.n[2]);
  phth_ = cfd::Field3<>("hdz::coupling::held_grain_fraction", g.n[0], g.n[1], g.n[2]);
}

void CoupledFluid::start(DemSolver& dem) {
  auto& gr = dem.grains();
  const auto& g = fluid_->grid();
  if (!drag_ || dem.half_kick() != drag_.get()) {
    drag_ = make_drag_state(dem.grains().capacity());
    dem.set_half_kick(drag_);
  }
  build_kernel_table(g, cp_.smoothing, gr.x, gr.n_owned, table_);
  mask_ = fluid_weights(table_, fluid_->solid(), inv_w_);
  deposit_volume(table_, gr.r, solid_, mask_);
  sum_cells(solid_);
  void_fraction(g, cp_.smoothing, solid_, fluid_->void_fraction());
  fluid_->void_fraction_changed();
  fluid_->set_coupled(true);
  fluid_->reset_void_fraction_history();
  const double T = static_cast<double>(cp_.interval) * dem.params().dt;
  if (cfdem()) {
    evaluate_cfdem_forces(dem, T, true, fluid_->void_fraction(), nullptr);
    return;
  }
  evaluate_grain_forces(dem, T, true);
}

void CoupledFluid::set_rank_reduction(const RankReduction* r) {
  if (r && cfdem())
    throw std::invalid_argument(
        "hdz::coupling: the cfdem scheme is not decomposed over ranks (its exchange coefficient and "
        "divergence check are one rank's): use coupling.scheme = \"converged\" or one rank");
  ranks_ = r;
}

std::shared_ptr<DragState> CoupledFluid::make_drag_state(int capacity) const {
  auto d = std::make_shared<DragState>(capacity, cfdem() ? DragState::n_cols_cfdem : DragState::n_cols);
  if (cfdem()) d->set_theta(cp_.cfdem.particle == ParticleDrag::per_step ? cp_.cfdem.theta : 1.0);
  return d;
}

void CoupledFluid::cell_fluid_mass(const cfd::Field3<>& eps, const cfd::Field3<>& out) {
  // M_c = rho_c eps_c V_c, the mixture density from alpha; zero in the barrier's cells.
  const auto& g = fluid_->grid();
  auto M = out;
  auto al = std::as_const(*fluid_).alpha();
  auto solid = fluid_->solid();
  const double rs = fp_.rho_slurry, ra = fp_.rho_air, vc = g.cell_volume();
  Kokkos::parallel_for(
      "hdz::coupling::fluid_mass",
      Kokkos::MDRangePolicy<ExecSpace, Kokkos::Rank<3>>({0, 0, 0}, {g.n[0], g.n[1], g.n[2]}),
      KOKKOS_LAMBDA(int i, int j, int k) {
        M(i, j, k) = solid(i, j, k) ? 0.0 : (al(i, j, k) * rs + (1.0 - al(i, j, k)) * ra) * eps(i, j, k) * vc;
      });
}

void CoupledFluid::deposit_impulse(DemSolver& dem, double T, const cfd::Field3<>& eps) {
  auto& gr = dem.grains();
  const int n = gr.n_owned;
  const auto& g = fluid_->grid();
  // Fluid mass per cell M_c = rho eps V_c, and the mass each grain's kernel covers, N_i = sum_c w M.
  cell_fluid_mass(eps, cell_mass_);
  kernel_mass_ = ScalarView<>("hdz::coupling::kernel_mass", n);
  auto N = kernel_mass_;
  interpolate_scalar(table_, cell_mass_, N, mask_);
  Vec3View<> P("hdz::coupling::impulse", n);
  auto ff = gr.f_fluid;
  auto S = drag_->view();
  const bool mix = cp_.mixture_inertia;
  if (mix) {
    // Mixture inertia. The drag holds a grain to its fluid partner at the rate k = beta (1/m +
    // 1/m_f); over the interval T it follows the fraction theta = 1 - (1 - e^{-kT}) / (kT) of a
    // velocity change the fluid makes at a steady rate. Those grains' mass theta_i m_i is added to
    // the inertia of the fluid's own forces, deposited with the weights w_ic M_c / N_i of the
    // reaction (so it goes where the fluid's mass is, and the velocity change is read back with
    // the transpose, share_mixture_delta).
    held_ = ScalarView<>("hdz::coupling::held_fraction", n);
    auto th = held_;
    auto m = gr.m;
    ScalarView<> H("hdz::coupling::held_mass", n);
    Kokkos::parallel_for(
        "hdz::coupling::held_fraction", Kokkos::RangePolicy<ExecSpace>(0, n), KOKKOS_LAMBDA(int i) {
          const double kT = S(i, DragState::beta) * (1.0 / m(i) + S(i, DragState::inv_mf)) * T;
          double t = 0.0;
          if (kT > 1e-4)
            t = 1.0 - (1.0 - math::exp(-kT)) / kT;
          else if (kT > 0.0)
            t = 0.5 * kT;
          th(i) = N(i) > 0.0 ? t : 0.0;
          H(i) = N(i) > 0.0 ? t * m(i) / N(i) : 0.0;
        });
    deposit_scalar(table_, H, 1.0, cell_k_, mask_);
    sum_cells(cell_k_);
    auto K = cell_k_;
    auto M = cell_mass_;
    auto L = lam_;
    auto e = eps;
    const double ivc = 1.0 / g.cell_volume();
    Kokkos::parallel_for(
        "hdz::coupling::held_density",
        Kokkos::MDRangePolicy<ExecSpace, Kokkos::Rank<3>>({0, 0, 0}, {g.n[0], g.n[1], g.n[2]}),
        KOKKOS_LAMBDA(int i, int j, int k) {
          // lam = L_c / (eps V_c), L_c = M_c sum_i w_ic theta_i m_i / N_i: per fluid volume, as rho.
          const double mc = M(i, j, k);
          L(i, j, k) = mc > 0.0 ? mc * K(i, j, k) * ivc / e(i, j, k) : 0.0;
        });
    // The held grains' volume fraction, sum_i w_ic theta_i V_i / V_c (the plain volume weights of
    // the void fraction): the projection counts the flux they will carry with the shared change.
    auto r = gr.r;
    Kokkos::parallel_for(
        "hdz::coupling::held_volume", Kokkos::RangePolicy<ExecSpace>(0, n),
        KOKKOS_LAMBDA(int i) { H(i) = th(i) * (4.0 / 3.0) * M_PI * r(i) * r(i) * r(i); });
    deposit_scalar(table_, H, 1.0 / g.cell_volume(), cell_k_, mask_);
    sum_cells(cell_k_);
    {
      auto F = phth_;
      auto K2 = cell_k_;
      Kokkos::parallel_for(
          "hdz::coupling::held_fraction_cells",
          Kokkos::MDRangePolicy<ExecSpace, Kokkos::Rank<3>>({0, 0, 0}, {g.n[0], g.n[1], g.n[2]}),
          KOKKOS_LAMBDA(int i, int j, int k) { F(i, j, k) = K2(i, j, k); });
    }
    fluid_->set_mixture_inertia(lam_, phth_);
    fluid_->reset_mixture_delta();
  }
  // The fluid's impulse on grain i over the interval: the held forces for T, plus the drag
  // impulses the half kicks summed; divided by the kernel's fluid mass. The viscous force is not
  // returned: the fluid's momentum equation carries eps div(tau) (SPEC §3), the stress on its own
  // volume fraction, and the grains' V div(tau) is the remaining (1 - eps) share of the same stress.
  // Returned as well, the fluid would feel (2 eps - 1) div(tau): a negative viscosity in a bed
  // denser than eps = 1/2, which is how the first wet runs diverged.
  // With mixture inertia the drag's part (the impulses of the half kicks) goes to its own field: it
  // acts on the fluid's mass alone, the held forces' reaction on the mixture's inertia.
  Vec3View<> PD("hdz::coupling::drag_impulse", mix ? n : 0);
  // The cfdem scheme with the semi-implicit fluid side: the drag reaches the fluid through its
  // exchange coefficient (cfdem_scheme.cpp), so only the held forces other than drag return here.
  const bool no_drag = cfdem() && cp_.cfdem.fluid == FluidDrag::semi_implicit;
  Kokkos::parallel_for(
      "hdz::coupling::grain_impulse", Kokkos::RangePolicy<ExecSpace>(0, n), KOKKOS_LAMBDA(int i) {
        const double iN = N(i) > 0.0 ? 1.0 / N(i) : 0.0;
        for (int d = 0; d < 3; ++d) {
          if (mix) {
            P(i, d) = T * (ff(i, d) - S(i, DragState::visc + d)) * iN;
            PD(i, d) = S(i, DragState::impulse + d) * iN;
          } else if (no_drag) {
            P(i, d) = T * (ff(i, d) - S(i, DragState::visc + d) - S(i, DragState::drag_held + d)) * iN;
          } else {
            P(i, d) = (T * (ff(i, d) - S(i, DragState::visc + d)) + S(i, DragState::impulse + d)) * iN;
          }
        }
      });
  // The reaction is spread in proportion to w_ic M_c, not to w_ic alone: every cell of a grain's
  // kernel gets the same acceleration from it. Spread by volume, a slurry grain near the free
  // surface pushed its buoyancy's reaction into the air cells above (1600 times lighter), which
  // then accelerated without bound. The weights w_ic M_c / N_i of each grain sum to 1: the total
  // is still exactly sum_i P_i.
  auto fpd = fluid_->particle_force_density();
  deposit_vector(table_, P, 1.0 / T, fpd, mask_);
  sum_cells(fpd);
  CellVec3<> fdd;
  if (mix) {
    fdd = fluid_->drag_force_density();
    deposit_vector(table_, PD, 1.0 / T, fdd, mask_);
    sum_cells(fdd);
  }
  {
    auto M = cell_mass_;
    const double ivc = 1.0 / g.cell_volume();
    // f_p = + M_c sum_i w_ic P_i / (N_i T V_c): the fluid solver applies -f_p (the reaction).
    Kokkos::parallel_for(
        "hdz::coupling::force_density",
        Kokkos::MDRangePolicy<ExecSpace, Kokkos::Rank<3>>({0, 0, 0}, {g.n[0], g.n[1], g.n[2]}),
        KOKKOS_LAMBDA(int i, int j, int k) {
          for (int d = 0; d < 3; ++d) {
            fpd(i, j, k, d) *= M(i, j, k) * ivc;
            if (mix) fdd(i, j, k, d) *= M(i, j, k) * ivc;
          }
        });
  }
}

double CoupledFluid::share_mixture_delta(DemSolver& dem) {
  // delta_i = sum_c w_ic M_c delta_c / N_i: the transpose of the held mass's deposit, so the grains
  // gain sum_i theta_i m_i delta_i = sum_c L_c delta_c, exactly the momentum the fluid's own
  // forces gave the held mass in the fluid's step.
  auto& gr = dem.grains();
  const int n = gr.n_owned;
  const auto& g = fluid_->grid();
  fluid_->mixture_delta(cell_delta_);
  {
    auto D = cell_delta_;
    auto M = cell_mass_;
    Kokkos::parallel_for(
        "hdz::coupling::mass_delta",
        Kokkos::MDRangePolicy<ExecSpace, Kokkos::Rank<3>>({0, 0, 0}, {g.n[0], g.n[1], g.n[2]}),
        KOKKOS_LAMBDA(int i, int j, int k) {
          for (int d = 0; d < 3; ++d) D(i, j, k, d) *= M(i, j, k);
        });
  }
  Vec3View<> dv("hdz::coupling::grain_delta", n);
  interpolate_vector(table_, cell_delta_, dv, mask_);
  auto v = gr.v;
  auto m = gr.m;
  auto N = kernel_mass_;
  auto th = held_;
  double work = 0.0;
  Kokkos::parallel_reduce(
      "hdz::coupling::share_delta", Kokkos::RangePolicy<ExecSpace>(0, n),
      KOKKOS_LAMBDA(int i, double& w) {
        const double s = N(i) > 0.0 ? th(i) / N(i) : 0.0;
        double e = 0.0;
        for (int d = 0; d < 3; ++d) {
          const double dvd = s * dv(i, d);
          const double v0 = v(i, d);
          v(i, d) = v0 + dvd;
          e += m(i) * dvd * (v0 + 0.5 * dvd);  // m (v'^2 - v^2) / 2
        }
        w += e;
      },
      work);
  drag_->add_fluid_work(work);
  return work;
}

int CoupledFluid::evaluate_grain_forces(DemSolver& dem, double T, bool first) {
  auto& gr = dem.grains();
  const int n = gr.n_owned;
  const auto& g = fluid_->grid();
  Vec3View<> uf("hdz::coupling::uf", n), dtau("hdz::coupling::div_tau", n);
  ScalarView<> kv("hdz::coupling::beta", n);
  ScalarView<> eg("hdz::coupling::eps_at_grain", n), ag("hdz::coupling::alpha_at_grain", n),
      rg("hdz::coupling::share_at_grain", n), gg("hdz::coupling::shear_rate_at_grain", n);
  fluid_->cell_velocity(cell_u_);
  // What the grains read of the fluid, in one pass: its velocity, the divergence of its viscous
  // stress, its void fraction and slurry fraction, and the resolved shear rate of the velocity the
  // grains see now (the viscosity field the fluid's next step uses is computed from the same
  // velocity).
  GrainReads rd;
  rd.vec_in[0] = cell_u_;
  rd.vec_out[0] = uf;
  if (cp_.viscous_force) {  // updates the fluid's viscosity (and shear rate) first
    fluid_->viscous_stress_divergence(cell_div_tau_);
    rd.vec_in[1] = cell_div_tau_;
    rd.vec_out[1] = dtau;
  }
  const DragShearRate gmode = cp_.drag_shear_rate;
  if (gmode != DragShearRate::slip) {
    fluid_->ensure_viscosity();
    rd.sca_in[2] = std::as_const(*fluid_).shear_rate();
    rd.sca_out[2] = gg;
  }
  rd.sca_in[0] = fluid_->void_fraction();
  rd.sca_out[0] = eg;
  rd.sca_in[1] = std::as_const(*fluid_).alpha();
  rd.sca_out[1] = ag;
  interpolate_many(table_, rd, mask_);
  const double rs = fp_.rho_slurry, ra = fp_.rho_air, mua = fp_.mu_air;
  const cfd::HerschelBulkley hb = fp_.slurry;
  auto x = gr.x;
  auto v = gr.v;
  auto r = gr.r;
  auto S = drag_->view();
  // 1. The drag coefficient of every grain, and its sum per cell K = sum_i w beta_i.
  Kokkos::parallel_for(
      "hdz::coupling::drag_coefficient", Kokkos::RangePolicy<ExecSpace>(0, n), KOKKOS_LAMBDA(int i) {
        const double a = ag(i) < 0.0 ? 0.0 : (ag(i) > 1.0 ? 1.0 : ag(i));
        const double rho_f = a * rs + (1.0 - a) * ra;
        const Vec3 u = load3(uf, i) - load3(v, i);
        const double slip = norm(u);
        const double gcell = gmode == DragShearRate::slip ? 0.0 : gg(i);
        const double mu =
            a * slurry_viscosity(hb, drag_shear_rate(gmode, slip, r(i), gcell)) + (1.0 - a) * mua;
        const double beta = di_felice_beta(eg(i), rho_f, mu, r(i), slip);
        S(i, DragState::beta) = beta;
        kv(i) = beta;
      });
  deposit_scalar(table_, kv, 1.0, cell_k_, mask_);
  sum_cells(cell_k_);
  // 2. Each grain's share of the fluid mass: m_f = beta_i sum_c w_ic M_c / K_c. The shares of all
  // the grains sum to the fluid mass of the cells they touch (deposit and interpolation are
  // transposes), so the fluid never gives more than it holds.
  cell_fluid_mass(fluid_->void_fraction(), cell_mass_);
  {
    auto R = scalar_;
    auto K = cell_k_;
    auto M = cell_mass_;
    Kokkos::parallel_for(
        "hdz::coupling::fluid_share",
        Kokkos::MDRangePolicy<ExecSpace, Kokkos::Rank<3>>({0, 0, 0}, {g.n[0], g.n[1], g.n[2]}),
        KOKKOS_LAMBDA(int i, int j, int k) {
          const double kc = K(i, j, k);
          R(i, j, k) = kc > 0.0 ? M(i, j, k) / kc : 0.0;
        });
  }
  interpolate_scalar(table_, scalar_, rg, mask_);
  const bool vm = cp_.virtual_mass && !first, visc = cp_.viscous_force;
  const double iT = 1.0 / T;
  // 3. The virtual mass's stability limit. Its accelerations are the last interval's, so the
  // fluid takes the reaction explicitly: a cell whose grains carry an added mass A = sum_i w_ic
  // C_vm rho_f V_i / 2 sees its own acceleration fed back with the factor -A / M_c per exchange,
  // which grows without bound once A > M_c. In a bed at eps = 0.4, A / M_c = (1 - eps) / eps
  // C_vm / 2 reaches 1.6: the wet runs diverged within an exchange or two of the bed's shearing.
  // The grains' virtual mass is scaled by s_c = min(1, vm_mass_limit M_c / A) (interpolated at the
  // grain), so that the feedback factor stays at most vm_mass_limit (0.5 by default: the error
  // halves every exchange). Where it acts it is reported (ExchangeStats::vm_limited).
  ScalarView<> vs("hdz::coupling::vm_scale", n);
  const int vm_limited = vm ? virtual_mass_scale(dem, T, uf, ag, vs) : 0;
  // 4. Held forces (buoyancy, virtual mass, viscous) and the drag state of the next interval.
  auto f = gr.f;
  auto ff = gr.f_fluid;
  auto m = gr.m;
  const Vec3 grav{fp_.gravity[0], fp_.gravity[1], fp_.gravity[2]};
  Kokkos::parallel_for(
      "hdz::coupling::held_forces", Kokkos::RangePolicy<ExecSpace>(0, n), KOKKOS_LAMBDA(int i) {
        const double a = ag(i) < 0.0 ? 0.0 : (ag(i) > 1.0 ? 1.0 : ag(i));
        const double rho_f = a * rs + (1.0 - a) * ra;
        const double vol = (4.0 / 3.0) * M_PI * r(i) * r(i) * r(i);
        double beta = S(i, DragState::beta);
        const double mf = beta * rg(i);
        double imf = mf > 0.0 ? 1.0 / mf : 0.0;
        if (!(mf > 0.0)) beta = 0.0;  // no fluid around to exchange with
        Vec3 F = buoyancy(rho_f, vol, grav);
        const Vec3 up = load3(v, i), uu = load3(uf, i);
        if (vm) {
          const Vec3 vp{S(i, DragState::v_prev), S(i, DragState::v_prev + 1), S(i, DragState::v_prev + 2)};
          const Vec3 fp{S(i, DragState::uf_prev), S(i, DragState::uf_prev + 1), S(i, DragState::uf_prev + 2)};
          const Vec3 ap = iT * (up - vp), af = iT * (uu - fp);
          F = F + vs(i) * virtual_mass_force(up, uu, ap, af, rho_f, vol, r(i));
        }
        // The stress field's force on the displaced volume, +V div(tau) (SPEC §4's "-(div tau) V"
        // with div tau in the momentum-flux sign of CFD-DEM codes; docs/coupling.md). Held, but
        // not returned to the fluid (grain_impulse above).
        const Vec3 Fv = visc ? vol * load3(dtau, i) : Vec3{0.0, 0.0, 0.0};
        F = F + Fv;
        S(i, DragState::beta) = beta;
        S(i, DragState::inv_mf) = imf;
        const double Fd[3] = {F.x, F.y, F.z}, ud[3] = {uu.x, uu.y, uu.z}, vd[3] = {up.x, up.y, up.z},
                     fv[3] = {Fv.x, Fv.y, Fv.z};
        for (int d = 0; d < 3; ++d) {
          // The step's force array already holds the old held force: swap it for the new one so
          // that every half kick of the interval sees the same held force (T F exactly).
          f(i, d) += Fd[d] - ff(i, d);
          ff(i, d) = Fd[d];
          S(i, DragState::up + d) = ud[d];
          S(i, DragState::impulse + d) = 0.0;
          S(i, DragState::v_prev + d) = vd[d];
          S(i, DragState::uf_prev + d) = ud[d];
          S(i, DragState::visc + d) = fv[d];
        }
        (void)m;
      });
  return vm_limited;
}

int CoupledFluid::virtual_mass_scale(DemSolver& dem, double T, const Vec3View<>& uf, const ScalarView<>& ag,
                                     const ScalarView<>& vs) {
  auto& gr = dem.grains();
  const int n = gr.n_owned;
  const auto& g = fluid_->grid();
  const double rs = fp_.rho_slurry, ra = fp_.rho_air;
  const double iT = 1.0 / T;
  auto v = gr.v;
  auto r = gr.r;
  auto S = drag_->view();
  ScalarView<> kv("hdz::coupling::added_mass", n);
  int vm_limited = 0;
  Kokkos::parallel_for(
      "hdz::coupling::added_mass", Kokkos::RangePolicy<ExecSpace>(0, n), KOKKOS_LAMBDA(int i) {
        const double a = ag(i) < 0.0 ? 0.0 : (ag(i) > 1.0 ? 1.0 : ag(i));
        const double rho_f = a * rs + (1.0 - a) * ra;
        const double vol = (4.0 / 3.0) * M_PI * r(i) * r(i) * r(i);
        const Vec3 up = load3(v, i), uu = load3(uf, i);
        const Vec3 vp{S(i, DragState::v_prev), S(i, DragState::v_prev + 1), S(i, DragState::v_prev + 2)};
        const Vec3 fq{S(i, DragState::uf_prev), S(i, DragState::uf_prev + 1), S(i, DragState::uf_prev + 2)};
        const Vec3 arel = iT * (up - vp) - iT * (uu - fq);
        kv(i) = 0.5 * virtual_mass_coefficient(norm(up - uu), norm(arel), r(i)) * rho_f * vol;
      });
  deposit_scalar(table_, kv, 1.0, cell_k_, mask_);
  sum_cells(cell_k_);
  auto R = scalar_;
  auto A = cell_k_;
  auto M = cell_mass_;
  auto solid = fluid_->solid();
  const double lim = cp_.vm_mass_limit;
  // With the mixture inertia the reaction acts on the fluid plus its held grains, M_c + L_c
  // (L_c = lam eps V_c of the exchange just made), so the feedback factor is A / (M_c + L_c).
  const bool mix = cp_.mixture_inertia && fluid_->mixture_inertia();
  auto lam = lam_;
  auto ef = fluid_->void_fraction();
  const double vcell = g.cell_volume();
  Kokkos::parallel_for(
      "hdz::coupling::vm_scale_cells",
      Kokkos::MDRangePolicy<ExecSpace, Kokkos::Rank<3>>({0, 0, 0}, {g.n[0], g.n[1], g.n[2]}),
      KOKKOS_LAMBDA(int i, int j, int k) {
        const double ac = A(i, j, k);
        const double mc = M(i, j, k) + (mix && !solid(i, j, k) ? lam(i, j, k) * ef(i, j, k) * vcell : 0.0);
        R(i, j, k) = (ac > lim * mc && !solid(i, j, k)) ? lim * mc / ac : 1.0;
      });
  interpolate_scalar(table_, scalar_, vs, mask_);
  Kokkos::parallel_reduce(
      "hdz::coupling::vm_limited", Kokkos::RangePolicy<ExecSpace>(0, n),
      KOKKOS_LAMBDA(int i, int& c) { c += vs(i) < 1.0 - 1e-12 ? 1 : 0; }, vm_limited);
  if (ranks_) {
    double c = vm_limited;
    ranks_->sum(&c, 1);
    vm_limited = static_cast<int>(c);
  }
  return vm_limited;
}

CoupledState CoupledFluid::save() const {
  CoupledState s;
  s.fluid = fluid_->save_state();
  s.exchanges = exchanges_;
  s.drained = drained_;
  if (drag_) {
    s.drag = drag_->save();
    s.fluid_work = drag_->fluid_work();
  }
  return s;
}

void CoupledFluid::restore(DemSolver& dem, const CoupledState& s) {
  fluid_->set_coupled(true);
  fluid_->restore_state(s.fluid);
  exchanges_ = s.exchanges;
  drained_ = s.drained;
  // The DEM's restore has detached the half kick of the grains before; this state is theirs now.
  drag_.reset();
  if (s.drag.extent(1) > 0) {
    drag_ = make_drag_state(dem.grains().capacity());
    drag_->restore(s.drag, s.fluid_work);
    dem.set_half_kick(drag_);
  }
}

Vec3 CoupledFluid::fluid_momentum() const {
  const auto& g = fluid_->grid();
  auto& fl = const_cast<cfd::FluidSolver&>(*fluid_);
  const auto a = fl.host_cell_field(fl.alpha());
  const auto e = fl.host_cell_field(fl.void_fraction());
  double P[3] = {0, 0, 0};
  const double rs = fp_.rho_slurry, ra = fp_.rho_air;
  for (int d = 0; d < 3; ++d) {
    const auto uc = fl.host_cell_velocity(d);
    for (std::size_t c = 0; c < uc.size(); ++c) {
      const double rho = a[c] * rs + (1.0 - a[c]) * ra;
      P[d] += e[c] * rho * uc[c] * g.cell_volume();
    }
  }
  return Vec3{P[0], P[1], P[2]};
}

void write_fluid_checkpoint(io::H5File& f, const CoupledState& s) {
  const auto& st = s.fluid;
  auto put = [&](const std::string& name, const std::vector<double>& v) {
    f.write_array("/fluid/" + name, v, {std::uint64_t(v.size())});
  };
  put("alpha", st.alpha);
  put("p", st.p);
  put("u_x", st.u[0]);
  put("u_y", st.u[1]);
  put("u_z", st.u[2]);
  put("eps", st.eps);
  if (st.visc_inc_dt > 0.0) {  // the viscous solve's warm start (a resumed run repeats it exactly)
    put("viscous_increment_x", st.visc_inc[0]);
    put("viscous_increment_y", st.visc_inc[1]);
    put("viscous_increment_z", st.visc_inc[2]);
    f.write_array("/fluid/viscous_increment_dt", std::vector<double>{st.visc_inc_dt}, {1});
  }
  f.write_array("/fluid/time", std::vector<double>{st.time}, {1});
  f.write_array("/fluid/step", std::vector<std::int64_t>{st.step}, {1});
  f.write_array("/fluid/exchanges", std::vector<std::int64_t>{s.exchanges}, {1});
  f.write_array("/fluid/drained", std::vector<double>{s.drained}, {1});
  if (s.drag.extent(1) > 0) {
    // Under /dem, where checkpoints have always kept it: it is per grain and follows their order.
    const std::size_t n0 = s.drag.extent(0), n1 = s.drag.extent(1);
    std::vector<double> buf(n0 * n1);
    for (std::size_t i = 0; i < n0; ++i)
      for (std::size_t k = 0; k < n1; ++k) buf[i * n1 + k] = s.drag(i, k);
    f.write_array("/dem/drag", buf, {n0, n1});
    f.write_attr("/dem", "fluid_work", s.fluid_work);
  }
}

CoupledState read_fluid_checkpoint(const io::H5File& f) {
  CoupledState s;
  auto& st = s.fluid;
  st.alpha = f.read_doubles("/fluid/alpha");
  st.p = f.read_doubles("/fluid/p");
  st.u[0] = f.read_doubles("/fluid/u_x");
  st.u[1] = f.read_doubles("/fluid/u_y");
  st.u[2] = f.read_doubles("/fluid/u_z");
  st.eps = f.read_doubles("/fluid/eps");
  if (f.exists("/fluid/viscous_increment_dt")) {
    st.visc_inc[0] = f.read_doubles("/fluid/viscous_increment_x");
    st.visc_inc[1] = f.read_doubles("/fluid/viscous_increment_y");
    st.visc_inc[2] = f.read_doubles("/fluid/viscous_increment_z");
    st.visc_inc_dt = f.read_doubles("/fluid/viscous_increment_dt").at(0);
  }
  st.time = f.read_doubles("/fluid/time").at(0);
  st.step = f.read_ints("/fluid/step").at(0);
  s.exchanges = f.read_ints("/fluid/exchanges").at(0);
  s.drained = f.read_doubles("/fluid/drained").at(0);
  if (f.exists("/dem/drag")) {
    const auto dims = f.dims("/dem/drag");
    const std::size_t n0 = dims.at(0), n1 = dims.size() > 1 ? dims[1] : 1;
    const auto buf = f.read_doubles("/dem/drag");
    s.drag = DragState::HostView("/dem/drag", n0, n1);
    for (std::size_t i = 0; i < n0; ++i)
      for (std::size_t k = 0; k < n1; ++k) s.drag(i, k) = buf[i * n1 + k];
    s.fluid_work = f.read_attr_double("/dem", "fluid_work");
  }
  return s;
}

}  // namespace coupling
}  // namespace hdz
