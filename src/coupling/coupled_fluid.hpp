// The coupled CFD-DEM exchange of SPEC §4: the DEM advances N_c steps, the grains' volume and
// their fluid impulse are deposited on the fluid's grid, the fluid advances N_c dt (in as many
// sub-steps as its stability needs), and the fluid forces on every grain are evaluated and held
// for the next N_c DEM steps.
//
// The held forces split in two (docs/coupling.md, "The coupled step"):
//  - buoyancy, virtual mass and the viscous force: constant forces in grains.f_fluid;
//  - the Di Felice drag: its coefficient beta is held, not the force. beta dt / m is 10^2 - 10^5
//    in the slurry, so a held drag force (explicit) diverges in one interval. Every DEM half kick
//    takes it implicitly against the grain's share m_f of the fluid mass (DragState::half_kick,
//    drag_state.hpp): grain and share exchange exactly opposite impulses, and the impulses summed
//    over the interval are what the fluid receives at the next exchange. Total momentum of grains
//    plus fluid is therefore exchanged exactly (to round-off), and neither side can overshoot.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "kernels/coupling/fluid_forces.hpp"
#include "src/cfd/fluid_solver.hpp"
#include "src/coupling/drag_state.hpp"
#include "src/coupling/void_fraction.hpp"
#include "src/dem/dem_solver.hpp"
#include "src/io/h5file.hpp"

namespace hdz {
namespace coupling {

struct CouplingParams {
  int interval = 100;  ///< N_c: DEM steps per exchange
  SmoothingParams smoothing;
  bool virtual_mass = true;
  bool viscous_force = true;
  double drain_x = 1e300;    ///< slurry in cells whose centre lies beyond this x is removed (outflow)
  int max_substeps = 10000;  ///< refuse an exchange that would need more fluid sub-steps
  /// Largest added mass, as a fraction of the fluid mass of a cell, whose reaction the fluid takes
  /// explicitly (the virtual mass is scaled down where the grains' sum exceeds it; see .cpp).
  double vm_mass_limit = 0.5;
  /// The shear rate at which the drag reads the slurry's apparent viscosity.
  DragShearRate drag_shear_rate = DragShearRate::combined;
  /// Mixture inertia: the grains the drag holds to the fluid share the fluid's own forces
  /// (gravity, pressure, viscous stress) in its step (docs/coupling.md, "Mixture inertia").
  bool mixture_inertia = true;
};

/// What one exchange did (for the run's log and series).
struct ExchangeStats {
  int substeps = 0;
  double dt_fluid = 0;    ///< the fluid sub-step [s]
  int clipped_cells = 0;  ///< cells whose eps was clipped at eps_min
  int vm_limited = 0;     ///< grains whose virtual mass was scaled down by vm_mass_limit
  double held_mass = 0;   ///< mixture inertia: the grains' mass held to the fluid, sum theta_i m_i [kg]
  double drained = 0;     ///< slurry removed at the outflow in this exchange [m^3]
  double seconds_transfer = 0, seconds_fluid = 0;
  cfd::FluidStepStats last;  ///< counters of the last fluid sub-step
};

/// The checkpointed part of the exchange.
struct CoupledState {
  cfd::FluidState fluid;
  std::int64_t exchanges = 0;
  double drained = 0;        ///< slurry removed at the outflow since the start [m^3]
  DragState::HostView drag;  ///< the per-grain drag state, in the grains' order (0 columns: none)
  double fluid_work = 0;     ///< work of the fluid forces on the grains [J]
};

class CoupledFluid {
 public:
  CoupledFluid(const cfd::FluidParams& fp, const CouplingParams& cp);

  cfd::FluidSolver& fluid() { return *fluid_; }
  const cfd::FluidSolver& fluid() const { return *fluid_; }
  const CouplingParams& params() const { return cp_; }

  /// Start of a run: the void fraction from the grains, the coupled mode on, and the forces for
  /// the first interval (from the fluid as it is). Hands the DEM's half kicks to the drag state.
  void start(dem::DemSolver& dem);
  /// The exchange at the end of an interval of T = N_c dt (the DEM has just finished its step).
  ExchangeStats exchange(dem::DemSolver& dem, double T);

  CoupledState save() const;
  /// Restore the fluid, the counters and the drag state, which takes the DEM's half kicks again
  /// (after dem.restore() of the same checkpoint, which detached the old one).
  void restore(dem::DemSolver& dem, const CoupledState& s);

  /// The per-grain drag state (null before start() or restore()).
  const DragState* drag() const { return drag_.get(); }
  /// Work done on the grains by the fluid forces since the start [J] (DragState::fluid_work).
  double fluid_work() const { return drag_ ? drag_->fluid_work() : 0.0; }

  std::int64_t exchanges() const { return exchanges_; }
  double drained_volume() const { return drained_; }
  /// Momentum of the fluid from the cell-centred velocities, sum eps rho u V_c [kg m/s] (tests).
  Vec3 fluid_momentum() const;

  // Implementation steps (public for nvcc's lambdas). They transfer with the kernel table of the
  // last start() or exchange(), so they belong to those calls: the grains must not have moved.
  /// Returns how many grains had their virtual mass scaled down (CouplingParams::vm_mass_limit).
  int evaluate_grain_forces(dem::DemSolver& dem, double T, bool first);
  void deposit_impulse(dem::DemSolver& dem, double T, const cfd::Field3<>& eps);
  /// Mixture inertia: give each held grain theta_i of the velocity change the fluid's own forces
  /// made over the exchange (same weights as the held mass's deposit); returns its work [J].
  double share_mixture_delta(dem::DemSolver& dem);
  /// The fluid mass of every cell, rho eps V_c (zero in solid cells), into out.
  void cell_fluid_mass(const cfd::Field3<>& eps, const cfd::Field3<>& out);

 private:
  cfd::FluidParams fp_;
  CouplingParams cp_;
  std::unique_ptr<cfd::FluidSolver> fluid_;
  std::shared_ptr<DragState> drag_;  // the DEM's half kick while coupled
  cfd::Field3<> solid_, eps_old_, eps_new_, scalar_, cell_mass_, lam_, phth_;
  cfd::Field3<> cell_k_;  // a deposited per-grain scalar (drag coefficients, added or held mass)
  CellVec3<> cell_u_, cell_div_tau_, cell_delta_;
  KernelTable table_;  // the grains' kernel weights at the positions of the last start() or exchange()
  ScalarView<> kernel_mass_, held_;  // N_i = sum_c w_ic M_c, and theta_i (mixture inertia)
  CellMask mask_;                    // the barrier's cells, kept out of every transfer (void_fraction.hpp)
  ScalarView<> inv_w_;
  std::int64_t exchanges_ = 0;
  double drained_ = 0;
};

void write_fluid_checkpoint(io::H5File& f, const CoupledState& s);
CoupledState read_fluid_checkpoint(const io::H5File& f);

}  // namespace coupling
}  // namespace hdz
