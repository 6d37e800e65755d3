// The scene resolved once into typed parameters. resolve() is the one place that reads the scene's
// keys: it fills the solvers' own parameter structs (dem::DemParams, cfd::FluidParams,
// coupling::CouplingParams, analysis::AnalysisGeometry/AnalysisParams, dem::DepositionParams) and
// the run's (geometry, sample, run control), and computes every derived value once: grain counts
// per size class, Rayleigh time and the step's fraction of it, gravity in the channel frame,
// domain extents, the exchange interval's duration, the analysis window, the memory estimate.
// Nothing below the driver reads a scene string; the Scene itself is kept only for its text (the
// echo into the output, the hashes a checkpoint is matched by). "hdz check" prints these structs.
//
// They live here, in run/, because run/ is the first layer that sees every component: each
// component keeps its own struct (usable without a scene, as the tests do), and only the
// translation from the scene's keys to them belongs to the run.
#pragma once

#include <optional>
#include <set>
#include <string>
#include <vector>

#include "src/analysis/analysis_types.hpp"
#include "src/cfd/fluid_solver.hpp"
#include "src/coupling/coupled_fluid.hpp"
#include "src/dem/dem_params.hpp"
#include "src/dem/deposition.hpp"
#include "src/io/scene.hpp"

namespace hdz {

/// The channel ([geometry]) and what follows from it.
struct GeometryParams {
  double slope_deg = 18.0;  ///< θ [deg]
  double g = 9.81;          ///< |g| [m/s^2]
  Vec3 gravity;             ///< g in the channel frame (x down-slope, z bed-normal) [m/s^2]
  double width = 0;         ///< W [m]
  double sample_length = 0, sample_height = 0;  ///< L_p, H_p [m]
  double gate_release_time = 0;                 ///< [s]
  bool barrier = true;
  double barrier_x = 0, barrier_height = 0, barrier_thickness = 0;  ///< x_B, H_B, W_B [m]
  double outflow_length = 0;                                        ///< [m]
  bool end_wall = false;
  double x_end = 0;  ///< outflow plane (or end wall) [m]
  double top = 0;    ///< domain top [m]
};

/// The grains' size classes ([grains]) and the counts they give.
struct GrainParams {
  std::vector<double> radii;           ///< [m]
  std::vector<double> mass_fractions;  ///< (= volume fractions: one density)
  std::vector<long long> counts;       ///< grains per size class
  long long n_grains = 0;
  double r_min = 0, r_max = 0;  ///< [m]
  double solid_volume = 0;      ///< of the counted grains [m^3]
  double density = 0;           ///< [kg/m^3]
};

/// The DEM ([grains], [walls], [dem]): the solver's parameters and the step's check.
struct DemSetup {
  dem::DemParams params;      ///< materials (0 grains, 1 walls), pair table, dt, gravity, walls
  std::string rolling_model;  ///< as the scene names it
  double t_rayleigh = 0;      ///< Rayleigh time of the smallest grain [s]
  double dt_fraction = 0;     ///< dt / t_rayleigh
};

enum class SampleMethod { lattice, deposition, import };

/// The initial grains ([sample]).
struct SampleParams {
  SampleMethod method = SampleMethod::deposition;
  long long seed = 0;  ///< scene.seed
  // import
  std::string format;                  ///< sample.format
  std::string file;                    ///< sample.file, relative paths taken from the scene's folder
  std::vector<double> type_materials;  ///< sample.type_materials
  // deposition (its callbacks are the run's, set where it runs)
  // TODO: the deposition settles with its own Poisson ratio (0.3) and walls ten times the
  // settling stiffness (dem/deposition.cpp), not grains.poisson_ratio and walls.*: giving it the
  // scene's would change the settled samples (and their cache keys).
  dem::DepositionParams deposition;
  bool cache = true;             ///< sample.cache
  std::string cache_dir;         ///< the settled-sample cache lives in cache_dir/samples (run.output_dir)
  double loose_fill_height = 0;  ///< height the grains fill at a loose packing of 0.58 [m]
};

/// The fluid of a wet scene ([fluid]).
struct FluidSetup {
  bool enabled = false;
  cfd::FluidParams params;     ///< grid over the channel, barrier as solid cells, slurry and air
  std::string regularization;  ///< as the scene names it
  double cell_size = 0;        ///< [m]
  /// The slurry fills [0, L_p] x [0, W] x [0, fill_height] at t = 0; none: the sample's top, the
  /// 99th percentile of z + r over the grains in the sample box (fill_height_of()).
  std::optional<double> fill_height;
  std::vector<double> field_times;  ///< analysis.field_times, sorted: fluid snapshots [s]
};

/// The grain-fluid exchange ([fluid], SPEC §4).
struct CouplingSetup {
  coupling::CouplingParams params;  ///< N_c, smoothing, forces, drain at the outflow
  double exchange_duration = 0;     ///< N_c x dt: what the held forces and the frozen fluid see [s]
};

/// The in-situ analysis ([analysis]).
struct AnalysisSetup {
  bool enabled = true;
  analysis::AnalysisGeometry geometry;
  analysis::AnalysisParams params;
  double window = 0, stride = 0;       ///< coarse-graining window and stride [m]
  long long interval = 10;             ///< DEM steps per frame
  std::string normalization;           ///< as the scene names it
  std::string dissipation_count;       ///< as the scene names it (dem.exact_dissipation follows)
  std::vector<double> field_times;     ///< [s], as given (the fluid's and the grains' fields)
  std::vector<double> tracer_box;      ///< [x0, y0, z0, x1, y1, z1] [m]; empty: no tracked group
  std::vector<double> tracer_radius;   ///< [r_min, r_max] [m]; empty: any
  long long tracer_count = 0;          ///< at most this many grains (0: all)
  double tracer_time = 0;              ///< t_sel [s]
  double tracer_history = 0;           ///< Δ [s]
  std::set<long long> field_steps;     ///< the frames (steps) nearest the field times
  long long tracer_select_step = 0;    ///< t_sel / dt
  long long tracer_snapshot_step = 0;  ///< (t_sel - Δ) / dt: where the replay starts
  bool tracer() const { return !tracer_box.empty(); }
};

/// Run control ([scene], [run]).
struct RunControl {
  std::string scene_file;     ///< the scene's file (or its name), for messages
  std::string name;           ///< scene.name (output file stem)
  std::string configuration;  ///< scene.configuration: reference, or reduced and how (for the summary)
  std::string output_dir;     ///< run.output_dir
  double end_time = 0;        ///< [s]
  long long max_steps = 0;
  long long n_steps = 0;           ///< DEM steps to end_time (or max_steps)
  long long thermo_interval = 1;   ///< steps
  double checkpoint_interval = 0;  ///< [s] of wall time
  /// Largest contact overlap / smaller radius before the run stops as blown up (health_check.hpp)
  double blowup_overlap = 0.3;
  double memory_bytes = 0;  ///< estimate of the device memory
};

struct RunParams {
  GeometryParams geometry;
  GrainParams grains;
  DemSetup dem;
  SampleParams sample;
  FluidSetup fluid;
  CouplingSetup coupling;
  AnalysisSetup analysis;
  RunControl run;
  std::vector<std::string> warnings;
};

/// Resolve; throws SceneError for a scene that cannot run (e.g. Δt above the refusal bound).
RunParams resolve(const Scene& scene);

/// The resolved scene and its parameters, grouped, with units, as "hdz check" prints them.
std::string describe(const Scene& scene, const RunParams& p);

/// The slurry's fill height of a fresh start: the given one, else the 99th percentile of z + r
/// over the grains in the sample box.
double fill_height_of(const RunParams& p, const HostGrains& grains);

}  // namespace hdz
