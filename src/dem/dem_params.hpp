// Plain parameters of the DEM (SPEC §2): materials, pair table inputs, walls, step, neighbour
// skin, sorting. Filled by the scene parser; `DemParams::reference()` gives SPEC's values.
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "kernels/dem/hertz_mindlin.hpp"
#include "kernels/dem/wall_geometry.hpp"
#include "src/core_base/slope.hpp"

namespace hdz {
namespace dem {

struct Material {
  double E = 70e9;    ///< Young's modulus [Pa]
  double nu = 0.3;    ///< Poisson's ratio
  double rho = 2650;  ///< density [kg/m^3] (used for the Rayleigh time; walls: unused)
  bool is_wall = false;
};

/// A rigid wall, its material and (for the gate) the time it is removed (< 0: never).
struct WallSpec {
  std::string name;
  WallGeom geom;
  int mat = 1;
  double t_remove = -1;

  static WallSpec plane(const std::string& name, Vec3 p, Vec3 n, int mat = 1) {
    WallSpec w;
    w.name = name;
    w.geom.kind = WallKind::plane;
    w.geom.p = p;
    w.geom.n = (1.0 / norm(n)) * n;
    w.mat = mat;
    return w;
  }
  static WallSpec box(const std::string& name, Vec3 lo, Vec3 hi, int mat = 1, double t_remove = -1) {
    WallSpec w;
    w.name = name;
    w.geom.kind = WallKind::box;
    w.geom.lo = lo;
    w.geom.hi = hi;
    w.mat = mat;
    w.t_remove = t_remove;
    return w;
  }
};

/// Fractions of the Rayleigh time (of the smallest grain) above which a step is refused (unless
/// forced: its Hertzian contacts are resolved by < ~10 steps; see docs/dem.md) or warned about.
constexpr double kRayleighRefuse = 0.5;
constexpr double kRayleighWarn = 0.2;

struct DemParams {
  std::vector<Material> materials;       ///< grain and wall materials
  std::vector<double> restitution;       ///< n_mat x n_mat, row-major
  std::vector<double> friction;          ///< n_mat x n_mat
  std::vector<double> rolling_friction;  ///< n_mat x n_mat
  double dt = 5e-7;
  Vec3 gravity{kReferenceGravity[0], kReferenceGravity[1], kReferenceGravity[2]};  ///< 18° slope
  RollingModel rolling = RollingModel::cdt;
  double skin = 0.002;       ///< Verlet skin [m]; rebuild when a grain moved more than skin/2
  int sort_interval = 2000;  ///< re-sort grains in cell order at the first rebuild after this
                             ///< many steps (0: never)
  double x_end = std::numeric_limits<double>::infinity();  ///< outflow plane, grains x > x_end removed
  std::vector<WallSpec> walls;
  bool track_dissipation = true;  ///< accumulate the dissipated energies every step
  /// How the rate losses (damping, CDT rolling) are counted. false: with the velocities the
  /// contact law sees (half step; first order in dt, and a torque chattering about rest adds a
  /// positive count every step). true: per half kick with the end-of-step velocities (exact for
  /// the kinetic energy they remove), at the cost of a per-grain sum of 12 force and torque
  /// components in the contact kernel (measured: about as much again as the DEM step; docs/dem.md).
  bool exact_dissipation = false;
  bool force_dt = false;               ///< accept dt above dt_refuse * Rayleigh time
  double dt_warn = kRayleighWarn;      ///< warn above this fraction of the Rayleigh time
  double dt_refuse = kRayleighRefuse;  ///< refuse above this fraction

  int n_materials() const { return static_cast<int>(materials.size()); }
  void set_pair(int a, int b, double e, double mu, double mu_r) {
    const int n = n_materials();
    restitution.resize(n * n, 0.4);
    friction.resize(n * n, 0.5);
    rolling_friction.resize(n * n, 0.0);
    restitution[a * n + b] = restitution[b * n + a] = e;
    friction[a * n + b] = friction[b * n + a] = mu;
    rolling_friction[a * n + b] = rolling_friction[b * n + a] = mu_r;
  }

  /// SPEC §2: material 0 = grains (70 GPa), material 1 = walls (700 GPa); e = 0.4,
  /// mu_pp = 0.7, mu_pw = 0.5, mu_r = 0.15, no walls.
  static DemParams reference() {
    DemParams p;
    p.materials = {Material{70e9, 0.3, 2650, false}, Material{700e9, 0.3, 2650, true}};
    p.set_pair(0, 0, 0.4, 0.7, 0.15);
    p.set_pair(0, 1, 0.4, 0.5, 0.15);
    p.set_pair(1, 1, 0.4, 0.5, 0.15);
    return p;
  }
};

/// Rayleigh time of a sphere of radius r (SPEC §2).
inline double rayleigh_time(double r, double rho, double E, double nu) {
  const double G = E / (2 * (1 + nu));
  return M_PI * r * std::sqrt(rho / G) / (0.1631 * nu + 0.8766);
}

enum class TimeStepVerdict { ok, warn, refuse };

/// The step's verdict from its fraction of the Rayleigh time: refused above `refuse` unless forced,
/// else warned about above `warn` (a forced step above `refuse` is warned about).
inline TimeStepVerdict time_step_verdict(double fraction, bool force, double warn = kRayleighWarn,
                                         double refuse = kRayleighRefuse) {
  if (fraction > refuse && !force) return TimeStepVerdict::refuse;
  if (fraction > warn) return TimeStepVerdict::warn;
  return TimeStepVerdict::ok;
}

}  // namespace dem
}  // namespace hdz
