// Values derived from a scene before any work starts: grain counts per size class, Rayleigh
// time and the step's fraction of it, domain extents, analysis window, memory estimate.
// "hdz check" prints them; the run refuses a scene whose derived values make no sense.
#pragma once

#include <string>
#include <vector>

#include "src/io/scene.hpp"

namespace hdz {

struct SceneDerived {
  std::vector<double> radii;
  std::vector<long long> counts;  ///< grains per size class
  long long n_grains = 0;
  double r_min = 0, r_max = 0;
  double solid_volume = 0;        ///< of the counted grains [m^3]
  double t_rayleigh = 0;          ///< Rayleigh time of the smallest grain [s]
  double dt_fraction = 0;         ///< dem.timestep / t_rayleigh
  double skin = 0;                ///< Verlet skin [m]
  double x_end = 0;               ///< outflow plane [m]
  double top = 0;                 ///< domain top [m]
  double window = 0, stride = 0;  ///< analysis coarse-graining window and stride [m]
  double gauge_x = 0;             ///< incoming-flow gauge [m]
  long long n_steps = 0;          ///< DEM steps to run.end_time (or run.max_steps)
  double sample_fill_height = 0;  ///< height the sample would fill at a loose packing of 0.58 [m]
  double memory_bytes = 0;        ///< estimate of the device memory
  double kernel_width = 0;        ///< coupling smoothing bandwidth b [m] (wet scenes)
  std::vector<std::string> warnings;
};

/// Derive; throws SceneError for a scene that cannot run (e.g. Δt above the refusal bound).
SceneDerived derive(const Scene& scene);

/// The resolved scene and the derived values, as "hdz check" prints them.
std::string describe(const Scene& scene, const SceneDerived& d);

/// Fraction of the Rayleigh time above which a run is refused unless dem.force_timestep.
constexpr double kRayleighRefuse = 0.5;
/// Fraction above which a warning is printed.
constexpr double kRayleighWarn = 0.2;

}  // namespace hdz
