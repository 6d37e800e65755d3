// Sample generation (SPEC §2): random loose packing by deposition under gravity inside a box,
// with the size distribution given by mass fractions, reproducible from a seed.
#pragma once

#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "src/dem/dem_params.hpp"
#include "src/dem/grains.hpp"

namespace hdz {
namespace dem {

struct DepositionParams {
  Vec3 lo{0, 0, 0};           ///< sample box (bed at lo.z), open above
  Vec3 hi{0.4, 0.1, 0.5628};  ///< hi.z: nominal fill height (used only for the report)
  std::vector<double> radii{0.004};
  std::vector<double> mass_fractions{1.0};
  double solid_volume = 0.01182;  ///< total solid volume to place [m^3]
  int n_grains = -1;              ///< if > 0, the total count instead of solid_volume
  double density = 2650;
  int material = 0;
  std::uint64_t seed = 1;
  /// Random sequential insertion (no overlap) at this solid fraction, layer by layer from the
  /// bed up; the column then collapses under gravity to a loose packing (~0.55-0.6).
  double phi_insert = 0.30;
  /// Settling with the DEM itself at reduced stiffness (overlaps scale as (p/E)^(2/3), ~1 %
  /// at the bed of a 0.56 m column for 5e7 Pa); the run relaxes to full stiffness behind the gate.
  double E_settle = 5e7;
  double restitution = 0.2;  ///< strong damping to settle fast
  double friction = 0.5;
  double rolling_friction = 0.15;
  double dt_fraction = 0.3;  ///< dt = dt_fraction * Rayleigh time of the smallest grain (settling
                             ///< needs stability, not accuracy)
  double skin = 0.5;         ///< Verlet skin of the settling runs, fraction of the smallest radius
  double max_time = 1.5;     ///< [s] of settling at most
  double ke_stop = 1e-6;     ///< stop when the mean kinetic energy per grain [J] falls below
  /// Relaxation to the run's stiffness: when E_final > E_settle the settled sample is stiffened
  /// in equal geometric steps of at most stiffen_factor, and at each stiffness it
  /// expands out of the overlaps the softer grains had and comes to rest again (same damping,
  /// same stopping rule), so that the run starts from overlaps that suit its own grains.
  double E_final = 0;
  double stiffen_factor = 10;
  /// Relative narrowing (x and y) of the box the sample settles in when it is relaxed afterwards
  /// (< 0: auto, the Hertz estimate of the soft packing's lateral overlap strain; 0 without relaxation).
  double settle_shrink = -1;
  double relax_min_time = 2e-3;  ///< [s] simulated per stage at least (a few wave transits)
  double relax_max_time = 0.01;  ///< [s] per stage at most
  Vec3 gravity{0, 0, -9.81};     ///< in the box frame (the sample is generated on a level bed)
  /// Called about every progress_seconds of wall time with a one-line status (empty: silent).
  std::function<void(const std::string&)> progress;
  double progress_seconds = 5.0;
  /// Cache of the settled sample (before the relaxation): when load_settled fills the grains
  /// and returns true, insertion and settling are skipped; otherwise the settled grains are
  /// handed to save_settled. The caller keys the cache on everything that shapes the settling.
  std::function<bool(HostGrains&)> load_settled;
  std::function<void(const HostGrains&)> save_settled;
  /// Polled every 200 steps; when it returns true the generation stops with DepositionCancelled.
  std::function<bool()> cancelled;
};

/// Thrown when DepositionParams::cancelled asked the generation to stop (e.g. on SIGINT).
struct DepositionCancelled : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct DepositionReport {
  int n_grains = 0;
  std::vector<int> count_per_radius;
  double settle_time = 0;  ///< simulated [s]
  int steps = 0;
  double height = 0;               ///< top of the settled sample [m]
  double solid_fraction = 0;       ///< below 90 % of the height
  double max_overlap = 0;          ///< at the end, fraction of radius
  double max_overlap_settled = 0;  ///< after the settling at E_settle, before the relaxation
  bool from_cache = false;         ///< the settled sample came from load_settled
  double shrink = 0;               ///< relative narrowing of the settling box
  int relax_stages = 0;            ///< stiffness steps after the settling
  bool relax_converged = true;     ///< every stage came to rest before relax_max_time
  int relax_steps = 0;
  double relax_time = 0;    ///< simulated [s] of all relaxation stages
  double ke_per_grain = 0;  ///< mean kinetic energy per grain at the end [J]
  double wall_seconds = 0;
  double settle_wall_seconds = 0;  ///< of wall_seconds: insertion and settling
  int settle_rebuilds = 0;         ///< neighbour-list builds while settling
  int relax_rebuilds = 0;          ///< and in all relaxation stages
};

/// Generate the sample; grains carry gid 0..n-1, the given material, zero velocity.
HostGrains generate_deposition(const DepositionParams& p, DepositionReport* report = nullptr);

/// The narrowing of the settling box that generate_deposition uses (see settle_shrink).
double settle_shrink(const DepositionParams& p);

/// The random sequential insertion alone (no settling), for tests.
HostGrains random_insertion(const DepositionParams& p, double z_top);

}  // namespace dem
}  // namespace hdz
