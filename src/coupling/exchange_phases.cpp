// The exchange's phases, see coupled_fluid.hpp (ExchangePhase): what each does in each scheme,
// and the order the scheme runs them in. The run declares each phase as a stage
// (src/run/simulation.cpp); CoupledFluid::exchange runs them back to back (the tests' path).
#include <cmath>
#include <stdexcept>
#include <string>

#include "src/coupling/coupled_fluid.hpp"

namespace hdz {
namespace coupling {

using dem::DemSolver;

const char* phase_stage_name(ExchangePhase ph) {
  switch (ph) {
    case ExchangePhase::to_grid:
      return "coupling.to_grid";
    case ExchangePhase::fluid_step:
      return "fluid.step";
    case ExchangePhase::to_grains:
      return "coupling.to_grains";
  }
  return "coupling.unknown";
}

std::vector<ExchangePhase> CoupledFluid::phases() const {
  using P = ExchangePhase;
  if (cfdem()) return {P::to_grid, P::to_grains, P::fluid_step};
  return {P::to_grid, P::fluid_step, P::to_grains};
}

ExchangeStats CoupledFluid::exchange(DemSolver& dem, double T) {
  ExchangeStats st;
  for (ExchangePhase ph : phases()) run_phase(ph, dem, T, st);
  return st;
}

void CoupledFluid::run_phase(ExchangePhase ph, DemSolver& dem, double T, ExchangeStats& st) {
  Kokkos::Timer timer;
  switch (ph) {
    case ExchangePhase::to_grid:
      transfer_to_grid(dem, T, st);
      break;
    case ExchangePhase::fluid_step:
      step_fluid(st, T);
      break;
    case ExchangePhase::to_grains:
      transfer_to_grains(dem, T, st);
      break;
  }
  Kokkos::fence();
  (ph == ExchangePhase::fluid_step ? st.seconds_fluid : st.seconds_transfer) += timer.seconds();
  if (ph == phases().back()) ++exchanges_;
}

void CoupledFluid::transfer_to_grid(DemSolver& dem, double T, ExchangeStats& st) {
  // cfdem: a grain that left the interval just ended non-finite or too fast stops the run here,
  // before anything of it reaches the fluid.
  if (cfdem()) check_divergence(dem, T);
  auto& gr = dem.grains();
  const auto& g = fluid_->grid();
  Kokkos::deep_copy(eps_old_, fluid_->void_fraction());
  build_kernel_table(g, cp_.smoothing, gr.x, gr.n_owned, table_);
  mask_ = fluid_weights(table_, fluid_->solid(), inv_w_);
  deposit_volume(table_, gr.r, solid_, mask_);
  sum_cells(solid_);
  st.clipped_cells = void_fraction(g, cp_.smoothing, solid_, eps_new_);
  // The reaction of the interval just ended (held forces, and the drag's where it is explicit).
  deposit_impulse(dem, T, eps_new_);
}

void CoupledFluid::step_fluid(ExchangeStats& st, double T) { advance_fluid(T, st); }

void CoupledFluid::transfer_to_grains(DemSolver& dem, double T, ExchangeStats& st) {
  auto& gr = dem.grains();
  if (cfdem()) {
    // The forces of the next interval from the fluid before its step, and the fluid side's
    // exchange coefficient for that step.
    st.vm_limited = evaluate_cfdem_forces(dem, T, false, eps_new_, &st);
    if (cp_.cfdem.fluid == FluidDrag::semi_implicit) deposit_exchange_coefficient(dem, eps_new_);
    return;
  }
  if (cp_.mixture_inertia) {
    share_mixture_delta(dem);
    auto th = held_;
    auto m = gr.m;
    Kokkos::parallel_reduce(
        "hdz::coupling::held_mass_sum", Kokkos::RangePolicy<ExecSpace>(0, gr.n_owned),
        KOKKOS_LAMBDA(int i, double& s) { s += th(i) * m(i); }, st.held_mass);
    if (ranks_) ranks_->sum(&st.held_mass, 1);
  }
  st.vm_limited = evaluate_grain_forces(dem, T, false);
  drag_stiffness(dem, T, DragState::beta, st);
}

void CoupledFluid::advance_fluid(double T, ExchangeStats& st) {
  const auto& g = fluid_->grid();
  // Sub-steps: as many as the fluid's stability limit asks (the void fraction is moved linearly
  // from the old to the new deposit across them, so d eps/dt is spread evenly).
  const double dt_stable = fluid_->stable_dt();
  int nsub = static_cast<int>(std::ceil(T / dt_stable - 1e-9));
  nsub = nsub < 1 ? 1 : nsub;
  if (nsub > cp_.max_substeps)
    throw std::runtime_error("hdz::coupling: the fluid would need " + std::to_string(nsub) +
                             " sub-steps for one exchange (stable step " + std::to_string(dt_stable) +
                             " s): the flow has diverged or the coupling interval is far too long");
  const double dts = T / nsub;
  auto eps = fluid_->void_fraction();
  const auto e0 = eps_old_, e1 = eps_new_;
  for (int s = 0; s < nsub; ++s) {
    const double wgt = static_cast<double>(s + 1) / nsub;
    Kokkos::parallel_for(
        "hdz::coupling::eps_substep",
        Kokkos::MDRangePolicy<ExecSpace, Kokkos::Rank<3>>({0, 0, 0}, {g.n[0], g.n[1], g.n[2]}),
        KOKKOS_LAMBDA(int i, int j, int k) {
          eps(i, j, k) = s + 1 == nsub ? e1(i, j, k) : e0(i, j, k) + wgt * (e1(i, j, k) - e0(i, j, k));
        });
    fluid_->void_fraction_changed();
    st.last = fluid_->step(dts);
  }
  st.substeps = nsub;
  st.dt_fluid = dts;
  st.drained = fluid_->drain_beyond(cp_.drain_x);
  drained_ += st.drained;
}

}  // namespace coupling
}  // namespace hdz
