// Sample generation (SPEC §2): random loose packing by deposition under gravity inside a box,
// with the size distribution given by mass fractions, reproducible from a seed.
#pragma once

#include <cstdint>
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
  double dt_fraction = 0.3;   ///< dt = dt_fraction * Rayleigh time of the smallest grain (settling
                              ///< needs stability, not accuracy)
  double max_time = 1.5;      ///< [s] of settling at most
  double ke_stop = 1e-6;      ///< stop when the mean kinetic energy per grain [J] falls below
  Vec3 gravity{0, 0, -9.81};  ///< in the box frame (the sample is generated on a level bed)
};

struct DepositionReport {
  int n_grains = 0;
  std::vector<int> count_per_radius;
  double settle_time = 0;  ///< simulated [s]
  int steps = 0;
  double height = 0;          ///< top of the settled sample [m]
  double solid_fraction = 0;  ///< below 90 % of the height
  double max_overlap = 0;     ///< at the end, fraction of radius
  double wall_seconds = 0;
};

/// Generate the sample; grains carry gid 0..n-1, the given material, zero velocity.
HostGrains generate_deposition(const DepositionParams& p, DepositionReport* report = nullptr);

/// The random sequential insertion alone (no settling), for tests.
HostGrains random_insertion(const DepositionParams& p, double z_top);

}  // namespace dem
}  // namespace hdz
