// Scenes the fluid's tests share (tests/cfd and tests/parallel): the water tank of the
// free-surface cases and the 2-D hbDamBreak3D slurry column.
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include "src/cfd/fluid_solver.hpp"

namespace hdz::cfd::test_scenes {

/// Water (the Newtonian limit of the Herschel–Bulkley law) in a closed-sided tank, gravity along
/// -z, one periodic cell across; lx x lz metres on nx x nz cells.
inline FluidParams water_tank(double lx, double lz, int nx, int nz) {
  FluidParams p;
  p.n[0] = nx;
  p.n[1] = 1;
  p.n[2] = nz;
  p.length[0] = lx;
  p.length[1] = lx / nx;
  p.length[2] = lz;
  p.periodic_y = true;
  p.gravity[0] = p.gravity[1] = 0.0;
  p.gravity[2] = -9.81;
  p.rho_slurry = 1000.0;
  p.slurry.tau0 = 0.0;
  p.slurry.kappa = 1e-3;
  p.slurry.n = 1.0;
  p.slurry.mu_max = 1e30;
  return p;
}

/// The hbDamBreak3D scene in 2-D at 2 cm: 1.6 m x 0.6 m, 18° slope, the slurry of SPEC §3 capped
/// at nu0 = 10 m^2/s, fixed step 5e-4 s.
inline FluidParams slurry_dam_break_2d() {
  FluidParams p;
  p.n[0] = 80;
  p.n[1] = 1;
  p.n[2] = 30;
  p.length[0] = 1.6;
  p.length[1] = 0.02;
  p.length[2] = 0.6;
  p.periodic_y = true;
  p.set_capped_cap_from_nu0(10.0);
  p.dt_fixed = 5e-4;
  return p;
}

/// The column of hbDamBreak3D: 0.4 m long and 0.5628 m high at the back wall.
inline void fill_slurry_column(FluidSolver& s) {
  Box col;
  col.lo[0] = col.lo[1] = col.lo[2] = -1.0;
  col.hi[0] = 0.4;
  col.hi[1] = 1.0;
  col.hi[2] = 0.5628;
  s.set_slurry_box(col);
}

/// Steps of dt until the cell-centred x velocity changes in a step by less than 1e-11 of its
/// largest value (after at least five steps): the steady states of the Poiseuille tests. Returns
/// the steps taken (max_steps + 1 if never steady); the last profile in u, the viscous
/// iterations summed into its.
inline int step_to_steady(FluidSolver& s, double dt, int max_steps, std::vector<double>& u, long& its) {
  std::vector<double> prev;
  int n = 1;
  for (; n <= max_steps; ++n) {
    its += s.step(dt).viscous_iterations;
    u = s.host_cell_velocity(0);
    double change = 0.0, top = 0.0;
    for (std::size_t q = 0; q < u.size(); ++q) {
      if (!prev.empty()) change = std::max(change, std::fabs(u[q] - prev[q]));
      top = std::max(top, std::fabs(u[q]));
    }
    prev = u;
    if (n > 5 && change < 1e-11 * top) break;
  }
  return n;
}

}  // namespace hdz::cfd::test_scenes
