// DemSolver: the grain solver the run loop drives stage by stage (LIGGGHTS nve/sphere
// velocity Verlet, Hertz-Mindlin contacts, walls, neighbour list, outflow, checkpoints).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "src/core_base/scatter_reduce.hpp"
#include "src/dem/contact_list.hpp"
#include "src/dem/decomposition.hpp"
#include "src/dem/dem_params.hpp"
#include "src/dem/grains.hpp"
#include "src/dem/half_kick.hpp"
#include "src/dem/neighbor_list.hpp"

namespace hdz {
namespace dem {

struct Energies {
  double kinetic_translational = 0;  ///< sum m v^2 / 2 [J]
  double kinetic_rotational = 0;     ///< sum I w^2 / 2 [J]
  double potential = 0;              ///< -sum m g.x [J] (zero at the origin)
};

struct OutflowStats {
  std::int64_t grains_removed = 0;
  double mass_removed = 0;  ///< [kg]
};

/// The complete state on the host, enough to resume bit for bit.
struct DemCheckpoint {
  HostGrains grains;
  Kokkos::View<int*, HostSpace> offsets, neighbors;
  Kokkos::View<double*[3], HostSpace> shear, roll;
  Kokkos::View<double*, HostSpace> overlap;
  Kokkos::View<double**, HostSpace> wall_history;  ///< n x (6 n_walls): shear(3), roll(3)
  Kokkos::View<int*, HostSpace> wall_touch;        ///< bit w: in contact with wall w
  Kokkos::View<double* [3], HostSpace> x_ref;      ///< positions at the last list build
  std::int64_t step = 0;
  std::int64_t last_sort_step = 0;
  double dissipated[3] = {0, 0, 0};           ///< normal damping, sliding, rolling [J]
  double dissipation_pending[3] = {0, 0, 0};  ///< counted at the next half kick [J]
  OutflowStats outflow;
  /// A decomposed domain's state on this rank (Decomposition::save_state); empty otherwise.
  std::vector<double> decomposition;
  int n_interior = -1;  ///< decomposed: the owned grains without a ghost partner come first
};

class DemSolver {
 public:
  /// Takes the grains (host), checks dt against the Rayleigh time (throws above
  /// dt_refuse * dt_R unless params.force_dt), builds the list and the initial forces.
  DemSolver(const DemParams& params, const HostGrains& grains);

  // --- stages of one step, in order (what `step()` does) ---
  /// v += dt/2 f/m, x += dt v, w += dt/2 t/I; records the largest displacement since the
  /// last list build. Reads f, t; writes x, v, w.
  void integrate_initial();
  /// Removes the gate when its time has come; when a grain moved more than skin/2 or left
  /// past x_end: removes outflow grains, re-sorts (every sort_interval steps), rebuilds the
  /// list and carries the history. Reads x; may re-order all grain arrays.
  void neighbour_update();
  /// f = m g + f_fluid + contacts (grains, walls); t likewise. Reads x, v, w, f_fluid;
  /// writes f, t, the history and (if tracked) the dissipation.
  void compute_forces();
  /// v += dt/2 f/m, w += dt/2 t/I; advances the step counter.
  void integrate_final();
  void step();
  void run(int n_steps);

  /// Rebuild at the next neighbour_update regardless of displacement.
  void request_rebuild() { rebuild_requested_ = true; }

  // --- reductions (each a device reduction; fences) ---
  Energies energies() const;
  double max_overlap_ratio() const;  ///< largest delta / min(r_i, r_j) over pairs and walls
  int n_contacts() const;            ///< grain-grain contacts
  int n_wall_contacts() const;
  Dissipation dissipated() const;  ///< accumulated since the start [J]
  /// Elastic energy stored now in the grain-grain and grain-wall contacts [J]: Hertz normal
  /// springs, tangential springs, EPSD2 rolling springs (kernels/dem/hertz_mindlin.hpp).
  ElasticEnergy elastic_energy() const;
  OutflowStats outflow() const { return outflow_; }
  Vec3 momentum() const;

  ContactList contacts() const;
  DemCheckpoint save() const;
  /// Resume from c. A checkpoint of a decomposed run needs the same rank's decomposition (the
  /// same rank count), which takes back its cuts and halo; without one the result is this rank's
  /// part alone.
  void restore(const DemCheckpoint& c, std::shared_ptr<Decomposition> d = nullptr);

  Grains& grains() { return g_; }
  const Grains& grains() const { return g_; }
  int n_grains() const { return g_.n_owned; }
  double time() const { return static_cast<double>(step_) * params_.dt; }
  std::int64_t step_count() const { return step_; }
  int n_rebuilds() const { return n_rebuilds_; }
  const DemParams& params() const { return params_; }
  const NeighborList& neighbor_list() const { return list_; }
  double rayleigh_time() const { return dt_rayleigh_; }
  bool wall_active(int w) const { return (wall_mask_ >> w) & 1u; }

  /// Hand the translational velocity half kicks to another component (the fluid coupling's
  /// implicit drag, src/coupling/drag_state.hpp); null gives them back. set_grains() and restore()
  /// detach it: its per-grain state belonged to the grains before.
  void set_half_kick(std::shared_ptr<HalfKick> kick) { kick_ = std::move(kick); }
  HalfKick* half_kick() const { return kick_.get(); }

  /// Replace the grains (e.g. after a scene edit); rebuilds everything, history lost.
  void set_grains(const HostGrains& grains);

  /// Decompose the domain over ranks (src/dem/decomposition.hpp), before the first step: every
  /// rank built the same solver on all the grains; each keeps those of its box, takes the ghosts
  /// of its halo and recomputes the initial forces. The reductions (energies(), momentum(),
  /// outflow(), n_grains(), n_contacts(), elastic_energy(), max_overlap_ratio()) are then this
  /// rank's; Decomposition::sum_over_ranks (max_over_ranks for the overlap) reduces them. A pair
  /// that spans two ranks is counted by the rank owning its lower id. A half-kick hook set after
  /// it has its per-grain state carried with the grains across ranks (HalfKick::columns).
  void set_decomposition(std::shared_ptr<Decomposition> d);
  const Decomposition* decomposition() const { return decomp_.get(); }
  int n_ghosts() const { return g_.n_ghost; }

  // Implementation steps. Public only because nvcc refuses a KOKKOS_LAMBDA inside a private or
  // protected member function; not part of the interface.
  void setup_tables();
  void check_time_step();
  void rebuild(bool allow_sort);
  void rebuild_decomposed(bool allow_sort, bool initial);
  void carry_kick_state(const std::vector<double>& rows, int nc, const std::vector<std::int64_t>& gid_old,
                        const std::unordered_map<std::int64_t, int>& old_pos, const HostGrains& now,
                        bool initial);
  void ensure_capacity(int n);
  void apply_order(const IntView<>& old_index, int n_new);  // gather grains + wall history
  void update_wall_mask();
  void take_half_kick();  // the hook's velocity half kick, its dissipation counted
  void compute_forces_impl(bool update_history);
  enum class DissCount { none, half_step, end_of_step };
  template <DissCount Count>
  void contact_kernel(bool update_history);
  void count_dissipative_work(bool setup);  // the work of diss_force_ over its half kicks
  void allocate_dissipation(int capacity);
  void update_wall_candidates();

 private:
  DemParams params_;
  Grains g_, g_tmp_;
  NeighborList list_;
  CellBins bins_;
  Kokkos::View<PairCoeff**, MemSpace> coeff_;
  Kokkos::View<WallGeom*, MemSpace> walls_;
  IntView<> wall_mat_;
  IntView<> wall_touch_, wall_touch_tmp_;
  IntView<> wall_cand_;  // bit w: wall w within r + skin at the last build
  Kokkos::View<double**, MemSpace> wall_hist_, wall_hist_tmp_;
  std::shared_ptr<HalfKick> kick_;         // the velocity half kicks, when another component takes them
  std::shared_ptr<Decomposition> decomp_;  // the ranks, when the domain is decomposed
  int n_interior_ = -1;                    // decomposed: owned grains [0, n_interior_) have no ghost partner
  bool forward_pending_ = false;           // the ghosts' exchange is posted, not yet completed
  Vec3View<> x_ref_;
  Vec3View<> f_pair_, t_pair_;  // scatter targets of the j-side contributions
  using Scatter3 = ScatterOf<Vec3View<>>;
  Scatter3 f_scatter_, t_scatter_;
  // Per grain, the rate-dissipative forces and torques of the last compute_forces (DissView):
  // their work with the end-of-step velocities is counted in integrate_final.
  using Scatter12 = ScatterOf<DissView>;
  DissView diss_force_, diss_pair_;
  Scatter12 diss_scatter_;
  bool diss_ready_ = false;             // diss_force_ holds the forces of this step, not yet counted
  double diss_pending_[3] = {0, 0, 0};  // the second half kick of the last step's rate forces [J]
  std::uint32_t wall_mask_ = 0;
  double max_disp2_ = 0;
  bool rebuild_requested_ = true;
  std::int64_t step_ = 0, last_sort_step_ = 0;
  int n_rebuilds_ = 0;
  double dissipated_[3] = {0, 0, 0};
  OutflowStats outflow_;
  double dt_rayleigh_ = 0;
};

}  // namespace dem
}  // namespace hdz
