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

#include <array>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "kernels/coupling/fluid_forces.hpp"
#include "src/cfd/fluid_solver.hpp"
#include "src/core_base/rank_reduction.hpp"
#include "src/coupling/drag_state.hpp"
#include "src/coupling/void_fraction.hpp"
#include "src/dem/dem_solver.hpp"
#include "src/io/h5file.hpp"

namespace hdz {
namespace coupling {

/// Which numerical method couples grains and fluid (docs/coupling_schemes.md).
enum class CouplingScheme {
  /// hdz's own: the drag taken implicitly per half kick against each grain's share of the fluid
  /// mass, the impulses returned exactly, the mixture inertia (coupled_fluid.cpp).
  converged,
  /// The reference stack's (CFDEMcoupling with LIGGGHTS): the drag coefficient from the fluid's
  /// cell fields at the exchange, the particle side held or re-evaluated per step against the
  /// held fluid velocity, the fluid side implicit in the exchange coefficient (cfdem_scheme.cpp).
  cfdem
};
/// cfdem scheme, particle side.
enum class ParticleDrag {
  held,     ///< the drag force computed at the exchange and held for the N_c steps
  per_step  ///< beta and u_f held, the grain's current velocity in every half kick
};
/// cfdem scheme, fluid side.
enum class FluidDrag {
  semi_implicit,    ///< -K_sl (u - U_s) implicit in u, U_s the cells' beta-weighted grain velocity
  explicit_impulse  ///< the grains' drag impulses returned as a force (momentum exact)
};

struct CfdemParams {
  ParticleDrag particle = ParticleDrag::held;
  FluidDrag fluid = FluidDrag::semi_implicit;
  /// per_step: implicitness theta of each half kick's drag against the held fluid velocity
  /// (0: explicit, the current velocity; 0.5: Crank–Nicolson; 1: backward Euler).
  double theta = 0.0;
  /// Drag form: model B, SPEC's eps^(1 - chi) (true), or model A, eps^(2 - chi) (false).
  bool model_b = true;
  /// Read u_f, eps, alpha and the viscosity at the grain's cell centre (false, the reference
  /// stack's default) or interpolated with the smoothing kernel (true).
  bool interpolate = false;
  /// A grain faster than this after an interval [m/s] stops the run as diverged (with the grains'
  /// K = beta T / m and cells in the message). The flows of SPEC move at a few m/s.
  double divergence_speed = 100.0;
};

/// Thrown by the cfdem scheme's exchange when the interval just ended left a grain non-finite or
/// faster than CfdemParams::divergence_speed: what() is the diagnosis; the fields name the worst
/// grains (global ids), their cells and K = beta T / m (the run reports it as a blow-up).
class Diverged : public std::runtime_error {
 public:
  Diverged(const std::string& what, long long count, double K_max)
      : std::runtime_error(what), count(count), K_max(K_max) {}
  long long count;  ///< grains non-finite or too fast
  double K_max;     ///< the largest K of the interval
  std::vector<std::int64_t> grains;
  std::vector<std::array<int, 3>> cells;
  std::vector<double> K;
};

struct CouplingParams {
  int interval = 100;  ///< N_c: DEM steps per exchange
  CouplingScheme scheme = CouplingScheme::converged;
  CfdemParams cfdem;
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
  /// The drag's stiffness over the interval, K = beta T / m, over the grains in fluid: largest,
  /// and the shares of grains above 1 (a held drag overshoots) and above 2 (it diverges).
  double K_max = 0, K_over1 = 0, K_over2 = 0;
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

/// The phases of one exchange. The run declares each as a stage of its task graph
/// (docs/run_loop.md); exchange() runs them all in order.
///   to_grid     the grains' kernel table and void fraction, and the reaction of the interval
///               just ended deposited on the fluid;
///   fluid_step  the fluid's sub-steps over the interval, then the outflow's drain;
///   to_grains   the fluid forces on the grains for the next interval (converged: also the
///               mixture inertia's share; cfdem: also the fluid side's exchange coefficient).
enum class ExchangePhase { to_grid, fluid_step, to_grains };
/// The phase's stage name: coupling.to_grid, fluid.step, coupling.to_grains.
const char* phase_stage_name(ExchangePhase ph);

class CoupledFluid {
 public:
  CoupledFluid(const cfd::FluidParams& fp, const CouplingParams& cp);

  cfd::FluidSolver& fluid() { return *fluid_; }
  const cfd::FluidSolver& fluid() const { return *fluid_; }
  const CouplingParams& params() const { return cp_; }
  bool cfdem() const { return cp_.scheme == CouplingScheme::cfdem; }

  /// Start of a run: the void fraction from the grains, the coupled mode on, and the forces for
  /// the first interval (from the fluid as it is). Hands the DEM's half kicks to the drag state.
  void start(dem::DemSolver& dem);
  /// The exchange at the end of an interval of T = N_c dt (the DEM has just finished its step):
  /// every phase, in order.
  ExchangeStats exchange(dem::DemSolver& dem, double T);
  /// The phases in the order this scheme runs them. Converged: to_grid, fluid_step, to_grains
  /// (the forces from the fluid after its step). Cfdem: to_grid, to_grains, fluid_step (the
  /// forces from the fluid before its step, as the reference stack does).
  std::vector<ExchangePhase> phases() const;
  /// One phase of the exchange; st gathers the exchange's statistics over its phases. The last
  /// phase counts the exchange. Run the phases in the order of phases(), with no DEM step between.
  void run_phase(ExchangePhase ph, dem::DemSolver& dem, double T, ExchangeStats& st);

  /// A run whose grains are decomposed over ranks (each rank its own, the fluid whole on every
  /// rank): every deposit on the grid is summed over the ranks, so that each rank's fluid is the
  /// fluid of all the grains; the exchange's statistics too. The converged scheme only.
  void set_rank_reduction(const RankReduction* r);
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
  /// The fluid's T in as many sub-steps as its stability asks (eps moved linearly from the old to
  /// the new deposit across them), then the outflow's drain.
  void advance_fluid(double T, ExchangeStats& st);
  /// The virtual mass's stability limit: vs_i = the scale of grain i's virtual mass (see .cpp);
  /// returns how many grains were scaled down. Needs cell_mass_ of the fluid as it is.
  int virtual_mass_scale(dem::DemSolver& dem, double T, const Vec3View<>& uf, const ScalarView<>& ag,
                         const ScalarView<>& vs);
  /// The phases' bodies (exchange_phases.cpp).
  void transfer_to_grid(dem::DemSolver& dem, double T, ExchangeStats& st);
  void step_fluid(ExchangeStats& st, double T);
  void transfer_to_grains(dem::DemSolver& dem, double T, ExchangeStats& st);
  // The cfdem scheme (cfdem_scheme.cpp).
  /// The grains' forces for the next interval from the fluid as it is now (eps: the void fraction
  /// at the grains' positions now); fills st's K statistics.
  int evaluate_cfdem_forces(dem::DemSolver& dem, double T, bool first, const cfd::Field3<>& eps,
                            ExchangeStats* st);
  /// st's K = beta T / m statistics from the drag state's column `column` of beta (over the owned
  /// grains: the largest, the shares above 1 and 2).
  void drag_stiffness(dem::DemSolver& dem, double T, int column, ExchangeStats& st) const;
  /// The fluid's implicit drag fields K_sl / eps and K_sl U_s / eps from the held coefficients.
  void deposit_exchange_coefficient(dem::DemSolver& dem, const cfd::Field3<>& eps);
  /// Throws a diagnosis when a grain left the interval non-finite or faster than
  /// CfdemParams::divergence_speed.
  void check_divergence(dem::DemSolver& dem, double T);

 private:
  const RankReduction* ranks_ = nullptr;
  /// The sum over the ranks of a deposit on the grid (nothing on one rank).
  template <class V>
  void sum_cells(const V& f) const {
    if (!ranks_) return;
    auto h = Kokkos::create_mirror_view_and_copy(HostSpace(), f);  // f itself on a host backend
    ranks_->sum(h.data(), static_cast<int>(h.span()));
    Kokkos::deep_copy(f, h);
  }
  cfd::FluidParams fp_;
  CouplingParams cp_;
  std::unique_ptr<cfd::FluidSolver> fluid_;
  std::shared_ptr<DragState> drag_;  // the DEM's half kick while coupled
  std::shared_ptr<DragState> make_drag_state(int capacity) const;
  cfd::Field3<> solid_, eps_old_, eps_new_, scalar_, cell_mass_, lam_, phth_;
  cfd::Field3<> cell_k_;  // a deposited per-grain scalar (drag coefficients, added or held mass)
  CellVec3<> cell_u_, cell_div_tau_, cell_delta_;
  KernelTable table_;  // the grains' kernel weights at the positions of the last start() or exchange()
  ScalarView<> kernel_mass_, held_;  // N_i = sum_c w_ic M_c, and theta_i (mixture inertia)
  CellMask mask_;                    // the barrier's cells, kept out of every transfer (void_fraction.hpp)
  ScalarView<> inv_w_;
  cfd::Field3<> ksl_;  // cfdem: K_sl / eps per cell [kg/(m^3 s)]
  CellVec3<> ksl_u_;   // cfdem: K_sl U_s / eps per cell
  std::int64_t exchanges_ = 0;
  double drained_ = 0;
};

void write_fluid_checkpoint(io::H5File& f, const CoupledState& s);
CoupledState read_fluid_checkpoint(const io::H5File& f);

}  // namespace coupling
}  // namespace hdz
