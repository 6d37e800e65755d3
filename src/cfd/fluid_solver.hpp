// FluidSolver: the two-phase (air + Herschel–Bulkley slurry) incompressible VOF solver of hdz
// on a channel-aligned MAC grid, written in the locally averaged form of SPEC §3 so that the
// coupling can set a void fraction eps_f and a particle force density f_p per cell.
//
// One step(dt) runs the stages in this order (each a public method, so a task graph can call
// them one by one; the file in src/cfd/ that holds each in brackets):
//   update_viscosity()     mu from the shear rate of u^n and alpha^n (reads u, alpha; writes mu)
//                          [rheology.cpp]
//   advect_vof(dt)         alpha^n -> alpha^{n+1} (split THINC + Weymouth–Yue; reads u, eps_f)
//                          [vof_advection.cpp]
//   momentum_predictor(dt) u* = u^n - dt (u.grad)u + dt (g - grad p^n/(eps rho) - f_p/(eps rho))
//                          (limited second-order upwind advection; writes u*) [momentum_predictor.cpp]
//   viscous_solve(dt)      (rho/dt - div 2 mu D) u** = rho/dt u*  (implicit, CG; writes u*)
//                          [viscous_solve.cpp; the operator in viscous_operator.cpp]
//   pressure_projection(dt) solve -div(dt/rho grad dp) = -div(eps u**) (MG-PCG) [projection.cpp]
//   correct(dt)            u^{n+1} = u** - dt grad dp/(eps rho), p^{n+1} = p^n + dp [projection.cpp]
// step() and stable_dt() are in fluid_step.cpp; allocation, boundary masks, set-up, coupling
// fields and the checkpoint in fluid_state.cpp; the diagnostics in fluid_diagnostics.cpp.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "kernels/cfd/herschel_bulkley.hpp"
#include "kernels/cfd/mac_grid.hpp"
#include "src/cfd/fluid_decomposition.hpp"
#include "src/cfd/poisson_mg.hpp"
#include "src/core_base/slope.hpp"

namespace hdz::cfd {

/// An axis-aligned box [lo, hi) in metres.
struct Box {
  double lo[3] = {0, 0, 0};
  double hi[3] = {0, 0, 0};
};

/// What the scene parser fills. Defaults: the slurry and air of SPEC §3, 18° slope.
struct FluidParams {
  int n[3] = {32, 1, 32};
  double length[3] = {1.0, 0.1, 1.0};  // domain extents [m]
  bool periodic_x = false, periodic_y = false;
  bool top_open = true;                      // atmospheric top; else a wall moving with lid_velocity
  double lid_velocity[3] = {0.0, 0.0, 0.0};  // tangential (x, y) velocity of a top wall
  double gravity[3] = {kReferenceGravity[0], kReferenceGravity[1], kReferenceGravity[2]};  // 18°
  std::vector<Box> solids;  // rigid blocks (the barrier)

  double rho_slurry = 1600.0, rho_air = 1.0;
  double mu_air = 1.48e-5;
  HerschelBulkley slurry;  // tau0, kappa, n, regularization (capped nu0 = 10 m^2/s by default)

  // Time step: fixed when dt_fixed > 0, else adaptive (Kang, Fedkiw & Liu 2000 combination of
  // the convective and gravity limits, times cfl; the viscous term is implicit).
  double dt_fixed = 0.0;
  double cfl = 0.4;  // <= 0.5: the split VOF update stays bounded (Weymouth & Yue 2010)
  double dt_max = 1e-2;

  double thinc_beta = 3.5;  // interface steepness (Xiao et al. 2005)
  double poisson_rtol = 1e-9, poisson_atol = 1e-14;
  int poisson_max_iter = 200;
  double viscous_rtol = 1e-8;
  int viscous_max_iter = 1000;
  /// Start the viscous CG from u* plus the last step's viscous increment u** - u* (scaled by the
  /// ratio of the steps) instead of from u*: the same tolerance, from a closer guess.
  bool viscous_warm_start = true;
  /// Precondition the viscous CG with one multigrid V-cycle per velocity component on the
  /// operator's same-component part instead of Jacobi (the operator's diagonal). Off by default:
  /// it takes 2.4-3.5 times fewer iterations on hbDamBreak3D but each costs 4 times more, so it
  /// is slower there (docs/cfd.md, "Multigrid for the viscous step").
  bool viscous_multigrid = false;

  /// Set the slurry dynamic parameters from kinematic ones as OpenFOAM's transportProperties
  /// gives them (k, tau0 per unit density, nu0).
  void set_capped_cap_from_nu0(double nu0) { slurry.mu_max = rho_slurry * nu0; }
};

/// Counters of the last step, for the run's performance log.
struct FluidStepStats {
  double dt = 0.0;
  int poisson_iterations = 0;
  double poisson_residual = 0.0;
  int viscous_iterations = 0;
  double viscous_residual = 0.0;
  double vof_clipped = 0.0;  // |volume| removed by clipping alpha to [0,1] this step [m^3]
  /// Wall seconds of the stages: viscosity, VOF, predictor, viscous solve, projection, correct.
  double seconds[6] = {0, 0, 0, 0, 0, 0};
};

/// The full state as host arrays (checkpoint). Restoring it reproduces the run bit for bit.
struct FluidState {
  double time = 0.0;
  std::int64_t step = 0;
  std::vector<double> alpha, p, u[3];
  std::vector<double> eps;  ///< the void fraction of the last step (coupled runs; empty otherwise)
  /// The last viscous increment u** - u* on the faces of each component, and its step (the warm
  /// start of the next viscous solve; empty: none yet).
  std::vector<double> visc_inc[3];
  double visc_inc_dt = 0.0;
};

class FluidSolver {
 public:
  explicit FluidSolver(const FluidParams& prm);

  const FluidParams& params() const { return prm_; }
  const MacGrid& grid() const { return g_; }

  // --- set-up (host) ---
  /// alpha = 1 in the box, 0 elsewhere (cells whose centre lies inside).
  void set_slurry_box(const Box& b);
  /// Set alpha from host values (row-major nx*ny*nz, k fastest).
  void set_fraction(const std::vector<double>& a);
  /// Single-phase runs (cavity, Poiseuille): every cell slurry.
  void fill_slurry();

  // --- over ranks (src/cfd/fluid_decomposition.hpp; docs/parallel.md) ---
  /// Compute this rank's slab of cells along x in every stage of a step, exchange the halos
  /// the stencils read and sum the reductions over the ranks; nullptr (the default): the whole
  /// grid (so is a decomposition of one rank). Call after the set-up, which every rank makes the
  /// same, and before the first step.
  /// The pressure's multigrid is split with the grid down to the level whose cuts no longer fall
  /// on its cells, and solved whole below (PoissonMG::set_decomposition). Refused
  /// (std::invalid_argument, saying why): a coupled solver, the multigrid viscous
  /// preconditioner, a slab narrower than the halo.
  void set_decomposition(const FluidDecomposition* d);
  const FluidDecomposition* decomposition() const { return dec_; }
  /// The pressure multigrid's levels split over the ranks (0 without a decomposition) and all.
  int poisson_split_levels() const { return mg_.n_split_levels(); }
  int poisson_levels() const { return mg_.n_levels(); }
  /// This rank's cells along x, [first, last) (the whole axis without a decomposition).
  int x_first() const { return g_.xlo; }
  int x_last() const { return g_.xhi < g_.n[0] ? g_.xhi : g_.n[0]; }
  /// Make f whole and the same on every rank (a decomposed solver's fields hold their values on
  /// the rank's slab and halo only). host_cell_field and save_state gather what they read.
  void gather(const Field3<>& f) const;

  // --- optional coupling fields (cell-centred, device); eps_f defaults to 1, f_p to 0 ---
  Field3<>& void_fraction() { return eps_; }
  Kokkos::View<double*** [3], MemSpace>& particle_force_density() { return fp_; }
  /// FaceMaskValue of every face of component d (wall, unknown, boundary value).
  const Flag3<>& face_mask(int d) const {
    return mask_[d];
  }
  /// Call after writing eps_f (face averages are refreshed).
  void void_fraction_changed();
  /// Coupled mode (the grains move): f_p acts on the fluid; the projection enforces
  /// div(eps u) = -(eps - eps_prev)/dt with eps_prev the void fraction of the previous step, and the
  /// VOF step moves after the projection so that it advects eps alpha with that velocity (the slurry
  /// volume sum eps alpha V is then conserved exactly as the grains displace it). Standalone runs
  /// keep the order and results of the uncoupled solver.
  void set_coupled(bool on);
  bool coupled() const { return coupled_; }
  /// Take the current eps_f as the previous step's (no d eps/dt at the next step): after the first
  /// deposit of a coupled run, and after a restore.
  void reset_void_fraction_history();
  /// Cell-centred velocity (mean of the two faces of each axis; wall faces count as 0) into out.
  void cell_velocity(const Kokkos::View<double*** [3], MemSpace>& out);
  /// div(2 mu D(u)) of the current velocity at the cell centres (mean of the two faces of each
  /// axis; faces that are not unknowns count as 0) into out [N/m^3]. Updates the viscosity first.
  /// The stress alone: an implicit exchange drag (set_implicit_drag) is not part of it.
  void viscous_stress_divergence(const Kokkos::View<double*** [3], MemSpace>& out);
  /// Mixture inertia (coupled mode): the grains held to the fluid by their drag add their mass to
  /// the inertia the fluid's own forces act on (gravity, pressure, viscous stress and the reaction
  /// of the grains' held forces), and the velocity change those forces make is shared with them
  /// (docs/coupling.md, "Mixture inertia"). lam: the held grains' mass per fluid volume of each
  /// cell [kg/m^3] (0 outside). Turns on the split of f_p: particle_force_density() then carries
  /// the held forces' reaction and drag_force_density() the drag's, which acts on the fluid's mass
  /// alone. The velocity change of the fluid's own forces accumulates in mixture_delta() from
  /// reset_mixture_delta() on.
  /// phth: the held grains' volume fraction sum_i w_ic theta_i V_i / V_c: the projection counts
  /// the volume flux those grains will carry with the shared velocity change, so that grains and
  /// fluid together stay divergence-free (without it a divergent mode grows by (1 - eps) / eps per
  /// exchange).
  void set_mixture_inertia(const Field3<>& lam, const Field3<>& phth);
  bool mixture_inertia() const { return mixture_; }
  Kokkos::View<double*** [3], MemSpace>& drag_force_density() { return fpd_; } void reset_mixture_delta();
  /// An exchange drag implicit in the fluid velocity (the cfdem coupling scheme): the momentum
  /// equation gains -(K_sl / eps) (u - U_s) per unit fluid volume... in the viscous step's units,
  /// (rho/dt + k) u** - div(2 mu D u**) = (rho/dt) u* + k U_s with k = K_sl / eps [kg/(m^3 s)] and
  /// ku = k U_s, cell-centred (averaged to the faces as the density is). Stays until cleared.
  void set_implicit_drag(const Field3<>& k, const Kokkos::View<double*** [3], MemSpace>& ku);
  void clear_implicit_drag() { implicit_drag_ = false; }
  bool implicit_drag() const { return implicit_drag_; }
  /// The accumulated velocity change of the fluid's own forces at the cell centres (mean of the two
  /// faces of each axis; wall faces count as 0) into out.
  void mixture_delta(const Kokkos::View<double*** [3], MemSpace>& out);
  /// Remove the slurry of every cell whose centre lies beyond x (an outflow sink); returns the
  /// slurry volume removed [m^3].
  double drain_beyond(double x);

  // --- the stages of one step ---
  /// mu and the shear rate from u and alpha (always computed).
  void update_viscosity();
  /// update_viscosity() unless u and alpha are unchanged since it last ran (bit-identical: the
  /// coupled exchange computes them for the grains' forces after a step, and the next step would
  /// compute the same fields again).
  void ensure_viscosity();
  void advect_vof(double dt);
  void momentum_predictor(double dt);
  void viscous_solve(double dt);
  void pressure_projection(double dt);
  void correct(double dt);
  /// Hydrostatic initial pressure (called by the first step unless a state was restored).
  void initialise_pressure();
  /// All stages; returns the counters of the step.
  FluidStepStats step(double dt);
  /// The step the adaptive controller allows now (or dt_fixed).
  double stable_dt() const;

  // --- state and diagnostics ---
  double time() const { return time_; }
  std::int64_t step_count() const { return nstep_; }
  const FluidStepStats& last_stats() const { return stats_; }
  // The non-const accessors of alpha, u, mu and the shear rate count as a change of the fluid:
  // the next step recomputes the viscosity (which it otherwise skips when neither u nor alpha has
  // changed since it was computed). Read through the const ones.
  Field3<>& alpha() {
    ++version_;
    return alpha_;
  }
  const Field3<>& alpha() const { return alpha_; }
  Field3<>& pressure() { return p_; }
  Field3<>& viscosity() {
    ++version_;
    ++mu_stamp_;
    return mu_;
  }
  const Field3<>& viscosity() const { return mu_; }
  /// The resolved shear rate sqrt(2 D:D) of each cell [1/s], written with mu by update_viscosity().
  Field3<>& shear_rate() {
    ++version_;
    return gdot_;
  }
  const Field3<>& shear_rate() const { return gdot_; }
  Field3<>& velocity(int d) {
    ++version_;
    return u_.c[d];
  }
  const Field3<>& velocity(int d) const { return u_.c[d]; }
  Flag3<>& solid() { return solid_; }
  /// Slurry volume sum(eps alpha V) [m^3].
  double slurry_volume() const;
  double alpha_min() const;
  double alpha_max() const;
  /// Largest |u_d| over the faces (each component).
  double max_speed() const;
  /// Largest |div u| * h over fluid cells, relative to the largest face speed.
  double max_divergence() const;
  /// Down-slope position of the slurry front on the bed row (alpha = 0.5 crossing, max over y).
  double front_position() const;
  /// Slurry height at the back wall (sum alpha dz over the first column, mean over y).
  double column_height() const;
  /// Host copies (row-major, k fastest): alpha, the cell-centred velocity component d, p, mu.
  std::vector<double> host_cell_field(const Field3<>& f) const;
  std::vector<double> host_cell_velocity(int d) const;
  /// Cell-centred velocity component d at cell (i,j,k) on the host (tests).
  FluidState save_state() const;
  void restore_state(const FluidState& s);

  // Implementation steps. Public only because nvcc refuses a KOKKOS_LAMBDA inside a private or
  // protected member function; not part of the interface.
  void build_masks();
  void update_density();
  void apply_forcing(double dt);
  /// y = (rho/dt) x - div(2 mu D(x)) on the unknown faces (two passes: stresses, then their
  /// differences; needs update_edge_viscosity() after the viscosity changed). Returns x.y over
  /// the unknown faces (the CG's p.Ap).
  double apply_viscous(const FaceSet<>& x, const FaceSet<>& y, double dt, double bc);
  /// The same with the diagonal mass term (rho/dt plus the implicit drag) read from ro_face_,
  /// which viscous_solve fills once per solve with the values apply_viscous computes per face
  /// (bit-identical; the mass term was about a tenth of a wet run when formed every iteration).
  double apply_viscous_cached(const FaceSet<>& x, const FaceSet<>& y, double bc);
  /// The same operator face by face (the reference the two-pass form is tested against).
  void apply_viscous_facewise(const FaceSet<>& x, const FaceSet<>& y, double dt, double bc);
  void update_edge_viscosity();
  /// Coefficients of the viscous preconditioner's three V-cycles: for component d, the
  /// couplings of (rho/dt) u_d - div(2 mu grad-part of u_d) between its unknown faces, the wall,
  /// lid and boundary-value faces as Dirichlet faces, the cross terms d_e(mu d_d u_e) left out.
  void build_viscous_preconditioner(double dt);
  /// y_d = the preconditioner's operator applied to x_d (component d alone; tests).
  void apply_viscous_preconditioner_operator(int d, const Field3<>& x, const Field3<>& y);
  /// z = M^{-1} r with the preconditioner of the last viscous solve (tests).
  void precondition_viscous(const FaceSet<>& r, const FaceSet<>& z);
  void viscous_stresses(const FaceSet<>& x, double bc);
  double face_dot(const FaceSet<>& a, const FaceSet<>& b) const;

 private:
  FluidParams prm_;
  MacGrid g_;
  double time_ = 0.0;
  std::int64_t nstep_ = 0;
  FluidStepStats stats_;
  // version_ counts the changes of u and alpha (and the hand-outs of non-const references to
  // them, mu or the shear rate); visc_version_ is its value when mu and the shear rate were last
  // computed. mu_stamp_ counts the changes of mu; edge_stamp_ is its value when the edge
  // viscosities were last computed from it.
  std::uint64_t version_ = 1, visc_version_ = 0, mu_stamp_ = 1, edge_stamp_ = 0;

  Flag3<> solid_;
  Flag3<> mask_[3];      // FaceMaskValue per face
  Flag3<> interior_[3];  // 1 where the viscous stencil needs no boundary logic
  // Two-pass viscous operator: cell stresses 2 mu d_d u_d, edge stresses mu_e S_de, the edge
  // viscosities, and 1 on the edges whose shear needs no boundary logic (edge families xy, xz, yz).
  Field3<> tau_cell_[3], tau_edge_[3], mu_edge_[3];
  Flag3<> edge_inner_[3];
  Field3<> shear_edge_[3];  // update_viscosity's edge shear rates, each formed once (not per cell)
  // rho_: the density the momentum's inertia sees (the fluid's, plus the held grains' lam_ in
  // mixture mode); rhof_: the fluid's alone.
  Field3<> alpha_, alpha0_, wy_, rho_, rhof_, lam_, phth_, mu_, gdot_, p_, phi_, div_, eps_;
  Kokkos::View<double***[3], MemSpace> fp_, fpd_;
  FaceSet<> u_, us_, eps_face_, flux_, vflux_, u_pre_, mix_delta_;
  bool mixture_ = false;
  Field3<> kdrag_, kdrag_u_[3];  // the implicit exchange drag (set_implicit_drag)
  bool implicit_drag_ = false;
  FaceSet<> cg_r_, cg_z_, cg_p_, cg_q_, diag_;
  FaceSet<> ro_face_;       // the viscous step's mass term per unknown face (apply_viscous_cached)
  FaceSet<> visc_inc_;      // u** - u* of the last viscous solve (its warm start)
  double visc_inc_dt_ = 0;  // the step it was made with (0: none yet)
  PoissonMG mg_;
  PoissonMG visc_mg_[3];  // the viscous CG's preconditioner, one hierarchy per component
  bool visc_mg_ready_ = false;
  void allocate_viscous_preconditioner();
  bool use_fp_ = false;
  bool coupled_ = false;
  Field3<> eps_prev_;
  bool pressure_ready_ = false;
  // The decomposition over ranks (none: the whole grid) and its cuts along x.
  const FluidDecomposition* dec_ = nullptr;
  std::vector<int> xcuts_;
  /// The halo planes of f (or of each component) from the neighbouring ranks; nothing without a
  /// decomposition.
  void halo(const Field3<>& f) const;
  void halo(const FaceSet<>& f) const;
  /// Several fields' halos in one exchange (one wait for all).
  void halos(const std::vector<Field3<>>& fs) const;
  /// A rank's partial sum (maximum) over the ranks; itself without a decomposition.
  double rank_sum(double v) const;
  double rank_max(double v) const;
};

}  // namespace hdz::cfd
