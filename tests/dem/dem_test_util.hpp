// Helpers of the DEM tests: small grain sets and single-impact drivers.
#pragma once

#include <cmath>
#include <vector>

#include "src/dem/dem_solver.hpp"

namespace hdz {
namespace dem {
namespace test {

struct Sphere {
  Vec3 x, v, w;
  double r;
  double rho;
  int mat = 0;
};

inline HostGrains make_grains(const std::vector<Sphere>& s) {
  const int n = static_cast<int>(s.size());
  HostGrains g(n, "test");
  g.n_owned = n;
  for (int i = 0; i < n; ++i) {
    store3(g.x, i, s[i].x);
    store3(g.v, i, s[i].v);
    store3(g.w, i, s[i].w);
    g.r(i) = s[i].r;
    g.m(i) = s[i].rho * 4.0 / 3.0 * M_PI * s[i].r * s[i].r * s[i].r;
    g.mat(i) = s[i].mat;
    g.gid(i) = i;
  }
  return g;
}

/// Two materials (grain, wall) with one pair law for every pair, no gravity, no walls.
inline DemParams two_material_params(double E, double nu, double rho, double Ew, double nuw, double e,
                                     double mu, double mu_r, double dt) {
  DemParams p;
  p.materials = {Material{E, nu, rho, false}, Material{Ew, nuw, rho, true}};
  p.set_pair(0, 0, e, mu, mu_r);
  p.set_pair(0, 1, e, mu, mu_r);
  p.set_pair(1, 1, e, mu, mu_r);
  p.dt = dt;
  p.gravity = Vec3{0, 0, 0};
  p.force_dt = true;
  p.dt_warn = 1e9;
  p.skin = 1e-3;
  return p;
}

struct HostState {
  std::vector<Vec3> x, v, w;
};
inline HostState host_state(const DemSolver& s) {
  HostGrains h(s.grains().capacity(), "copy");
  deep_copy_grains(h, s.grains());
  HostState o;
  for (int i = 0; i < h.n_owned; ++i) {
    o.x.push_back(load3(h.x, i));
    o.v.push_back(load3(h.v, i));
    o.w.push_back(load3(h.w, i));
  }
  return o;
}

/// Run one collision until contact is lost (grain-grain: n_contacts, wall: n_wall_contacts);
/// returns contact duration and largest overlap [m] sampled every step.
struct ImpactResult {
  double duration = 0;
  double max_overlap = 0;
  int steps = 0;
};
inline ImpactResult run_impact(DemSolver& s, bool wall, int max_steps) {
  ImpactResult r;
  bool started = false;
  int first = -1, last = -1;
  for (int k = 0; k < max_steps; ++k) {
    s.step();
    const int c = wall ? s.n_wall_contacts() : s.n_contacts();
    if (c > 0) {
      if (!started) first = k;
      started = true;
      last = k;
      r.max_overlap = std::fmax(r.max_overlap, s.max_overlap_ratio());
    } else if (started) {
      break;
    }
  }
  r.steps = last - first + 1;
  r.duration = r.steps * s.params().dt;
  return r;
}

}  // namespace test
}  // namespace dem
}  // namespace hdz
