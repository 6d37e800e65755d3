// The scene schema: every key a scene file may hold, with type, default, range and unit.
// Defaults are those of the reference configuration (docs/physics.md), so a scene only states what
// differs from the reference.
#include "src/io/scene.hpp"

#include <cstdio>

namespace hdz {
namespace {
constexpr double inf = 1e300;
using K = KeyType;
}  // namespace

const std::vector<SchemaKey>& scene_schema() {
  static const std::vector<SchemaKey> schema = {
      // --- scene
      {"scene.name", K::string, "\"unnamed\"", 0, -1, {}, "", "name of the run (output file stem)"},
      {"scene.description", K::string, "\"\"", 0, -1, {}, "", "free text"},
      {"scene.seed",
       K::integer,
       "12345",
       0,
       9.2e18,
       {},
       "",
       "seed of every random choice (sample generation)"},
      // --- geometry (channel frame: x down-slope, y across, z normal to the bed)
      {"geometry.slope_deg", K::real, "18.0", 0, 60, {}, "deg", "channel inclination θ"},
      {"geometry.gravity", K::real, "9.81", 0, 100, {}, "m/s^2", "magnitude of gravity"},
      {"geometry.width", K::real, "0.1", 1e-3, 10, {}, "m", "channel width W (side walls y = 0, y = W)"},
      {"geometry.sample_length",
       K::real,
       "0.4",
       1e-3,
       100,
       {},
       "m",
       "sample box length L_p (gate at x = L_p)"},
      {"geometry.sample_height", K::real, "0.5628", 1e-3, 100, {}, "m", "sample fill height H_p"},
      {"geometry.gate_release_time", K::real, "0.0", -inf, inf, {}, "s", "time the gate is removed"},
      {"geometry.barrier", K::boolean, "true", 0, -1, {}, "", "whether there is a barrier"},
      {"geometry.barrier_x", K::real, "1.6", 1e-3, 100, {}, "m", "upstream face of the barrier x_B"},
      {"geometry.barrier_height", K::real, "0.12", 1e-3, 100, {}, "m", "barrier height H_B"},
      {"geometry.barrier_thickness", K::real, "0.045", 1e-3, 100, {}, "m", "streamwise thickness W_B"},
      {"geometry.outflow_length",
       K::real,
       "0.3",
       0,
       100,
       {},
       "m",
       "channel length downstream of the barrier; grains past its end are removed and counted"},
      {"geometry.end_wall",
       K::boolean,
       "false",
       0,
       -1,
       {},
       "",
       "close the channel end with a wall instead of an outflow"},
      {"geometry.top", K::real, "0.0", 0, 100, {}, "m", "height of the domain box (0: auto)"},
      // --- grains
      {"grains.density", K::real, "2650", 1, 1e5, {}, "kg/m^3", "grain density ρ_s"},
      {"grains.youngs_modulus", K::real, "70e9", 1e3, 1e13, {}, "Pa", "grain Young's modulus E_p"},
      {"grains.poisson_ratio", K::real, "0.3", 0, 0.5, {}, "", "grain Poisson's ratio"},
      {"grains.restitution", K::real, "0.4", 0.01, 1.0, {}, "", "grain–grain restitution e"},
      {"grains.friction", K::real, "0.7", 0, 10, {}, "", "grain–grain sliding friction μ_pp"},
      {"grains.rolling_friction", K::real, "0.15", 0, 10, {}, "", "grain–grain rolling friction μ_r"},
      {"grains.rolling_model",
       K::string,
       "\"cdt\"",
       0,
       -1,
       {"cdt", "epsd2", "none"},
       "",
       "rolling resistance model"},
      {"grains.radii", K::real_array, "[0.004]", 1e-5, 1.0, {}, "m", "grain radii of the size classes"},
      {"grains.mass_fractions", K::real_array, "[1.0]", 0, 1, {}, "", "mass fraction of each size class"},
      {"grains.solid_volume",
       K::real,
       "0.011820",
       0,
       1e3,
       {},
       "m^3",
       "total solid volume (sets the grain count per class; 44,088 grains of r = 4 mm)"},
      {"grains.count",
       K::integer,
       "0",
       0,
       2e9,
       {},
       "",
       "total number of grains (0: from solid_volume); overrides solid_volume"},
      // --- walls
      {"walls.youngs_modulus", K::real, "700e9", 1e3, 1e14, {}, "Pa", "wall Young's modulus E_w"},
      {"walls.poisson_ratio", K::real, "0.3", 0, 0.5, {}, "", "wall Poisson's ratio"},
      {"walls.restitution", K::real, "0.4", 0.01, 1.0, {}, "", "grain–wall restitution"},
      {"walls.friction", K::real, "0.5", 0, 10, {}, "", "grain–wall sliding friction μ_pw"},
      {"walls.rolling_friction", K::real, "0.15", 0, 10, {}, "", "grain–wall rolling friction"},
      // --- sample
      {"sample.method",
       K::string,
       "\"deposition\"",
       0,
       -1,
       {"deposition", "lattice", "import"},
       "",
       "how the initial grains are made"},
      {"sample.file",
       K::string,
       "\"\"",
       0,
       -1,
       {},
       "",
       "grain file for method = \"import\" (relative to the scene)"},
      {"sample.format",
       K::string,
       "\"auto\"",
       0,
       -1,
       {"auto", "data", "dump", "csv"},
       "",
       "format of sample.file"},
      {"sample.type_materials",
       K::real_array,
       "[0]",
       0,
       64,
       {},
       "",
       "hdz material index of each atom type 1, 2, … of an imported file"},
      {"sample.settle_time",
       K::real,
       "auto",
       0,
       100,
       {},
       "s",
       "settling time of the deposition (auto: from height)"},
      {"sample.settle_youngs_modulus",
       K::real,
       "auto",
       1e3,
       1e13,
       {},
       "Pa",
       "stiffness used while depositing (auto: min(E_p, 7e7))"},
      // --- dem
      {"dem.timestep", K::real, "5e-7", 1e-10, 1e-2, {}, "s", "DEM step Δt"},
      {"dem.force_timestep", K::boolean, "false", 0, -1, {}, "", "run even if Δt exceeds 0.5 Δt_R"},
      {"dem.skin", K::real, "auto", 0, 1, {}, "m", "Verlet skin (auto: 0.25 r_min)"},
      {"dem.sort_interval", K::integer, "1000", 0, 1e9, {}, "steps", "spatial re-sort interval (0: never)"},
      // --- fluid (the wet cases)
      {"fluid.enabled", K::boolean, "false", 0, -1, {}, "", "model the slurry and air"},
      {"fluid.slurry_density", K::real, "1600", 1, 1e5, {}, "kg/m^3", "slurry density"},
      {"fluid.air_density", K::real, "1.0", 1e-3, 1e5, {}, "kg/m^3", "air density"},
      {"fluid.air_viscosity", K::real, "1.48e-5", 0, 1e3, {}, "Pa s", "air dynamic viscosity"},
      {"fluid.yield_stress", K::real, "180", 0, 1e6, {}, "Pa", "Herschel–Bulkley τ₀"},
      {"fluid.consistency", K::real, "90", 0, 1e6, {}, "Pa s^n", "Herschel–Bulkley κ"},
      {"fluid.flow_index", K::real, "0.34", 0.05, 2, {}, "", "Herschel–Bulkley n"},
      {"fluid.regularization",
       K::string,
       "\"capped\"",
       0,
       -1,
       {"capped", "papanastasiou"},
       "",
       "viscoplastic regularization"},
      {"fluid.nu0",
       K::real,
       "10",
       1e-6,
       1e6,
       {},
       "m^2/s",
       "cap of the apparent kinematic viscosity (capped)"},
      {"fluid.papanastasiou_m", K::real, "1000", 1e-3, 1e9, {}, "s", "Papanastasiou exponent m"},
      {"fluid.cell_size", K::real, "0.01", 1e-4, 1, {}, "m", "fluid cell edge"},
      {"fluid.surface_tension", K::real, "0", 0, 10, {}, "N/m", "CSF surface tension (0: off)"},
      // --- run
      {"run.end_time", K::real, "10.0", 0, 1e6, {}, "s", "simulated time"},
      {"run.max_steps", K::integer, "0", 0, 9e18, {}, "", "stop after this many steps (0: no limit)"},
      {"run.thermo_interval",
       K::integer,
       "auto",
       1,
       1e12,
       {},
       "steps",
       "thermo log interval (auto: ~0.02 s)"},
      {"run.checkpoint_interval",
       K::real,
       "600",
       0,
       1e7,
       {},
       "s (wall)",
       "wall time between checkpoints (0: only at the end)"},
      {"run.output_dir",
       K::string,
       "\"runs\"",
       0,
       -1,
       {},
       "",
       "directory of the run's files (relative to the working directory)"},
      // --- analysis
      {"analysis.enabled", K::boolean, "true", 0, -1, {}, "", "in-situ HDZ analysis"},
      {"analysis.interval", K::integer, "10", 1, 1e9, {}, "steps", "N_a: analysis every N_a DEM steps"},
      {"analysis.window",
       K::real,
       "auto",
       1e-5,
       10,
       {},
       "m",
       "coarse-graining window Δx = Δz (auto: max 2r)"},
      {"analysis.stride", K::real, "auto", 1e-5, 10, {}, "m", "window-centre stride (auto: window/2)"},
      {"analysis.normalization",
       K::string,
       "\"spec\"",
       0,
       -1,
       {"spec", "per_mass"},
       "",
       "temperature normalization: 1/(D N_r Σm) (spec) or 1/(D Σm) (per_mass)"},
      {"analysis.hdz_threshold", K::real, "1e-3", 1e-12, 1, {}, "", "T_s^N below this is dead zone"},
      {"analysis.min_grains", K::integer, "3", 1, 1e6, {}, "", "fewer grains in a window: empty"},
      {"analysis.gauge_x", K::real, "auto", -inf, inf, {}, "m", "incoming-flow gauge (auto: x_B − 4 H_B)"},
      {"analysis.tracer_box",
       K::real_array,
       "[]",
       -1e3,
       1e3,
       {},
       "m",
       "tracked group: grains in the box [x0, y0, z0, x1, y1, z1] at analysis.tracer_time ([]: none)"},
      {"analysis.tracer_time", K::real, "auto", 0, 1e6, {}, "s", "t_sel of the tracked group"},
      {"analysis.tracer_history",
       K::real,
       "2.0",
       0,
       1e6,
       {},
       "s",
       "Δ: the group's past [t_sel − Δ, t_sel] is recorded by a deterministic replay from a snapshot"},
      {"analysis.tracer_count",
       K::integer,
       "0",
       0,
       1e9,
       {},
       "",
       "at most this many grains, lowest ids (0: all)"},
      {"analysis.tracer_radius",
       K::real_array,
       "[]",
       0,
       1,
       {},
       "m",
       "only grains of radius in [r_min, r_max] ([]: any)"},
      {"analysis.field_times", K::real_array, "[]", 0, 1e6, {}, "s", "times at which maps are written"},
  };
  return schema;
}

std::string schema_markdown() {
  std::string out =
      "# Scene keys\n\nGenerated by `hdz schema` from the schema the parser validates against. A scene file "
      "is "
      "TOML; every key lives in a section; keys not given take the default (the "
      "reference configuration of the dry and wet cases); `\"auto\"` means derived from other keys (`hdz "
      "check` prints the derived values).\n";
  std::string section;
  for (const auto& k : scene_schema()) {
    auto sec = k.key.substr(0, k.key.find('.'));
    if (sec != section) {
      out += "\n## [" + sec +
             "]\n\n| key | type | default | allowed | unit | meaning |\n|---|---|---|---|---|---|\n";
      section = sec;
    }
    const char* type = k.type == KeyType::real      ? "number"
                       : k.type == KeyType::integer ? "integer"
                       : k.type == KeyType::boolean ? "boolean"
                       : k.type == KeyType::string  ? "string"
                                                    : "array of numbers";
    std::string allowed;
    if (!k.choices.empty()) {
      for (size_t i = 0; i < k.choices.size(); ++i) allowed += (i ? ", " : "") + k.choices[i];
    } else if (k.min <= k.max) {
      char buf[96];
      std::snprintf(buf, sizeof buf, "[%g, %g]", k.min, k.max);
      allowed = buf;
    }
    out += "| `" + k.key.substr(k.key.find('.') + 1) + "` | " + type + " | `" + k.default_value + "` | " +
           allowed + " | " + k.unit + " | " + k.doc + " |\n";
  }
  return out;
}

}  // namespace hdz
