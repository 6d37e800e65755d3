// Verification of the DEM solver on grain assemblies: momentum, energy of an elastic gas, a pile
// at rest under both rolling models, determinism, history across rebuild and re-sort,
// checkpoint bit for bit, outflow, gate, Rayleigh-time check, reductions against serial sums.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <map>
#include <random>
#include <stdexcept>

#include "src/dem/deposition.hpp"
#include "tests/dem/dem_test_util.hpp"
#include "tests/dem/settled_pile.hpp"

namespace hdz {
namespace dem {
namespace {
using test::make_grains;
using test::Sphere;

// A cluster of 4 x 4 x 4 spheres of r = 4 mm, 0.5 mm apart, random velocities (1 m/s) and spins.
std::vector<Sphere> cluster(unsigned seed, double gap = 0.0005) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Sphere> s;
  const double R = 0.004, a = 2 * R + gap;
  for (int k = 0; k < 4; ++k)
    for (int j = 0; j < 4; ++j)
      for (int i = 0; i < 4; ++i)
        s.push_back(Sphere{{0.05 + i * a, 0.05 + j * a, 0.05 + k * a},
                           {u(rng), u(rng), u(rng)},
                           {200 * u(rng), 200 * u(rng), 200 * u(rng)},
                           R,
                           2650});
  return s;
}

DemParams box_params(double e, double mu, double mu_r) {
  auto p = test::two_material_params(70e9, 0.3, 2650, 700e9, 0.3, e, mu, mu_r, 5e-7);
  p.skin = 0.002;
  p.force_dt = false;
  p.dt_warn = 0.2;
  p.walls = {WallSpec::plane("z0", Vec3{0, 0, 0}, Vec3{0, 0, 1}),
             WallSpec::plane("z1", Vec3{0, 0, 0.1}, Vec3{0, 0, -1}),
             WallSpec::plane("x0", Vec3{0, 0, 0}, Vec3{1, 0, 0}),
             WallSpec::plane("x1", Vec3{0.1, 0, 0}, Vec3{-1, 0, 0}),
             WallSpec::plane("y0", Vec3{0, 0, 0}, Vec3{0, 1, 0}),
             WallSpec::plane("y1", Vec3{0, 0.1, 0}, Vec3{0, -1, 0})};
  return p;
}

// v(i, 0) = vx on the device (a free function: nvcc refuses a KOKKOS_LAMBDA in a TEST body).
void push_grain(const hdz::Vec3View<>& v, int i, double vx) {
  Kokkos::parallel_for(
      "test::push", Kokkos::RangePolicy<hdz::ExecSpace>(i, i + 1), KOKKOS_LAMBDA(int k) { v(k, 0) = vx; });
}

TEST(DemSolver, MomentumConservedInGrainCollisions) {
  auto p = box_params(0.4, 0.7, 0.15);
  p.walls.clear();
  DemSolver s(p, make_grains(cluster(7)));
  const Vec3 P0 = s.momentum();
  double scale = 0;  // sum m |v|: the round-off scale of the momentum sum
  {
    const auto h = test::host_state(s);
    for (std::size_t i = 0; i < h.v.size(); ++i) scale += 2650 * 4.0 / 3.0 * M_PI * 64e-9 * norm(h.v[i]);
  }
  int max_contacts = 0;
  for (int k = 0; k < 20; ++k) {
    s.run(100);
    max_contacts = std::max(max_contacts, s.n_contacts());
  }
  EXPECT_GT(max_contacts, 0);  // the grains did collide
  const Vec3 P = s.momentum();
  // Each pair force enters +F on i and -F on j: momentum changes only by round-off.
  EXPECT_LT(norm(P - P0), 1e-13 * scale * 2000);
}

// Elastic (e = 1), frictionless gas of 64 grains in a closed box, 1e5 steps of 5e-7 s. The
// velocity Verlet step leaves each Hertzian collision with a relative energy error of order
// (dt/t_c)^2 ~ (5e-7/1e-5)^2 = 2.5e-3 at most (t_c ~ 1e-5 s at 1 m/s), and errors of
// successive collisions have random signs; 1 % bounds the drift over the run.
TEST(DemSolver, ElasticFrictionlessGasConservesEnergy) {
  auto p = box_params(1.0, 0.0, 0.0);
  p.rolling = RollingModel::none;
  p.track_dissipation = true;
  auto c = cluster(3, 0.004);
  for (auto& g : c) g.w = Vec3{};
  DemSolver s(p, make_grains(c));
  const Energies e0 = s.energies();
  double worst = 0;
  for (int k = 0; k < 100; ++k) {
    s.run(1000);
    const Energies e = s.energies();
    worst =
        std::max(worst, std::fabs(e.kinetic_translational + e.kinetic_rotational - e0.kinetic_translational) /
                            e0.kinetic_translational);
  }
  EXPECT_LT(worst, 0.01);
  const Dissipation d = s.dissipated();
  EXPECT_EQ(d.normal, 0.0);
  EXPECT_EQ(d.sliding, 0.0);
  EXPECT_GT(s.n_rebuilds(), 1);
}

// A small pile: random insertion (no overlap) in a 4 x 4 cm box, settled by the solver that is
// then tested (soft grains, E = 5e7 Pa, so that a step is 2.4e-5 s).
HostGrains small_pile_insertion(std::uint64_t seed = 5) { return test::pile_insertion(seed); }

DemParams pile_params(RollingModel rm) {
  auto p = test::two_material_params(5e7, 0.3, 2650, 5e8, 0.3, 0.2, 0.5, 0.15, 0.0);
  p.dt = 0.3 * rayleigh_time(0.002, 2650, 5e7, 0.3);
  p.gravity = Vec3{0, 0, -9.81};
  p.skin = 0.001;
  p.rolling = rm;
  p.walls = test::pile_walls();
  return p;
}

// A settled pile stays at rest: after 0.48 s of settling, over 2000 further steps (0.048 s) no
// grain creeps by more than 1 % of the smallest radius (a grain that rolls or slides moves by
// radii; CDT chatter and the undamped EPSD2 rolling springs move them by micrometres), and the
// translational kinetic energy decays (no energy gain) up to a floor of 1e-12 J per grain.
TEST(DemSolver, SettledPileStaysAtRestBothRollingModels) {
  const HostGrains pile = small_pile_insertion();
  for (RollingModel rm : {RollingModel::cdt, RollingModel::epsd2}) {
    DemParams p = pile_params(rm);
    p.set_pair(0, 0, 0.1, 0.5, 0.15);
    p.set_pair(0, 1, 0.1, 0.5, 0.15);
    DemSolver s(p, pile);
    s.run(20000);
    const auto h0 = test::host_state(s);
    const Energies e0 = s.energies();
    double ke_max = 0, kr_max = 0;
    for (int k = 0; k < 10; ++k) {
      s.run(200);
      const Energies e = s.energies();
      ke_max = std::max(ke_max, e.kinetic_translational);
      kr_max = std::max(kr_max, e.kinetic_rotational);
    }
    const auto h1 = test::host_state(s);
    double dmax = 0;
    for (std::size_t i = 0; i < h0.x.size(); ++i) dmax = std::max(dmax, norm(h1.x[i] - h0.x[i]));
    const int rmi = static_cast<int>(rm);
    EXPECT_LT(dmax, 1e-2 * 0.002) << "rolling model " << rmi;
    EXPECT_LT(ke_max, e0.kinetic_translational + 1e-12 * s.n_grains()) << rmi;
    std::printf(
        "pile at rest, rolling %d: creep %.3e m, KE_t start %.3e J max %.3e J, KE_r start %.3e J max %.3e "
        "J\n",
        rmi, dmax, e0.kinetic_translational, ke_max, e0.kinetic_rotational, kr_max);
  }
}

bool same_bits(const test::HostState& a, const test::HostState& b) {
  if (a.x.size() != b.x.size()) return false;
  return std::memcmp(a.x.data(), b.x.data(), a.x.size() * sizeof(Vec3)) == 0 &&
         std::memcmp(a.v.data(), b.v.data(), a.v.size() * sizeof(Vec3)) == 0 &&
         std::memcmp(a.w.data(), b.w.data(), a.w.size() * sizeof(Vec3)) == 0;
}

TEST(DemSolver, IdenticalAcrossRuns) {
  auto p = box_params(0.4, 0.7, 0.15);
  p.gravity = Vec3{3, 0, -9};
  p.sort_interval = 100;
  test::HostState ref;
  for (int run = 0; run < 3; ++run) {
    DemSolver s(p, make_grains(cluster(11)));
    s.run(1500);
    const auto h = test::host_state(s);
    if (run == 0)
      ref = h;
    else
      EXPECT_TRUE(same_bits(ref, h)) << "run " << run;
  }
}

// History by grain ids: (gid_i, gid_j) -> spring of i relative to j.
std::map<std::pair<long, long>, Vec3> history_by_gid(const DemSolver& s) {
  const auto& L = s.neighbor_list();
  auto off = Kokkos::create_mirror_view_and_copy(HostSpace(), L.offsets);
  auto nb = Kokkos::create_mirror_view_and_copy(HostSpace(), L.neighbors);
  auto sh = Kokkos::create_mirror_view_and_copy(HostSpace(), L.shear);
  auto gid = Kokkos::create_mirror_view_and_copy(HostSpace(), s.grains().gid);
  std::map<std::pair<long, long>, Vec3> m;
  for (int i = 0; i < L.n; ++i)
    for (int q = off(i); q < off(i + 1); ++q) {
      const Vec3 v = load3(sh, q);
      if (norm(v) == 0) continue;
      const long a = gid(i), b = gid(nb(q));
      if (a < b)
        m[{a, b}] = v;
      else
        m[{b, a}] = -v;
    }
  return m;
}

TEST(DemSolver, HistoryCarriedAcrossRebuildAndResort) {
  // A pile sheared by a tilted gravity keeps loaded tangential springs.
  auto p = pile_params(RollingModel::epsd2);
  p.gravity = Vec3{2.0, 0, -9.6};
  p.sort_interval = 1;  // every rebuild re-sorts
  const HostGrains pile = small_pile_insertion(9);
  DemSolver s(p, pile);
  s.run(3000);
  const auto before = history_by_gid(s);
  auto gid0 = Kokkos::create_mirror_view_and_copy(HostSpace(), s.grains().gid);
  ASSERT_GT(before.size(), 20u);  // loaded springs to carry
  s.request_rebuild();
  s.neighbour_update();  // no motion: only the list and the order change
  auto gid1 = Kokkos::create_mirror_view_and_copy(HostSpace(), s.grains().gid);
  int moved = 0;
  for (int i = 0; i < s.n_grains(); ++i) moved += gid0(i) != gid1(i);
  EXPECT_GT(moved, 10);  // the re-sort did re-order the grains
  const auto after = history_by_gid(s);
  ASSERT_EQ(before.size(), after.size());
  for (const auto& kv : before) {
    auto it = after.find(kv.first);
    ASSERT_NE(it, after.end());
    EXPECT_EQ(std::memcmp(&kv.second, &it->second, sizeof(Vec3)), 0);
  }
  // And the trajectory with frequent rebuilds + re-sorts equals the one without, to round-off
  // (only the order of force sums differs): 1e-9 of a radius after 500 steps.
  auto p0 = p;
  p0.sort_interval = 0;
  DemSolver a(p0, pile), b(p, pile);
  for (int k = 0; k < 10; ++k) {
    a.run(50);
    b.run(50);
    b.request_rebuild();
  }
  HostGrains ha(a.grains().capacity()), hb(b.grains().capacity());
  deep_copy_grains(ha, a.grains());
  deep_copy_grains(hb, b.grains());
  std::map<long, Vec3> xa;
  for (int i = 0; i < ha.n_owned; ++i) xa[ha.gid(i)] = load3(ha.x, i);
  double worst = 0;
  for (int i = 0; i < hb.n_owned; ++i) worst = std::max(worst, norm(load3(hb.x, i) - xa[hb.gid(i)]));
  EXPECT_LT(worst, 1e-9 * 0.002);
}

TEST(DemSolver, CheckpointRestoreIsBitForBit) {
  // Both dissipation counts: the end-of-step count's pending half kick is part of the checkpoint.
  for (bool exact : {false, true}) {
    auto p = box_params(0.4, 0.7, 0.15);
    p.gravity = Vec3{3, 0, -9};
    p.sort_interval = 100;
    p.rolling = RollingModel::epsd2;
    p.exact_dissipation = exact;
    DemSolver a(p, make_grains(cluster(13)));
    a.run(1200);
    DemSolver b(p, make_grains(cluster(13)));
    b.run(600);
    const DemCheckpoint c = b.save();
    DemSolver r(p, make_grains(cluster(1)));  // any state: restore replaces it
    r.restore(c);
    r.run(600);
    EXPECT_EQ(r.step_count(), a.step_count());
    EXPECT_TRUE(same_bits(test::host_state(a), test::host_state(r))) << exact;
    EXPECT_EQ(a.dissipated().normal, r.dissipated().normal) << exact;
    EXPECT_EQ(a.dissipated().sliding, r.dissipated().sliding) << exact;
    EXPECT_EQ(a.dissipated().rolling, r.dissipated().rolling) << exact;
    EXPECT_GT(a.dissipated().normal, 0.0) << exact;
  }
}

TEST(DemSolver, OutflowRemovedAndCounted) {
  auto p = box_params(0.4, 0.7, 0.15);
  p.walls.clear();
  p.x_end = 0.2;
  std::vector<Sphere> g;
  for (int i = 0; i < 10; ++i)
    g.push_back(Sphere{{0.01 + 0.02 * i, 0.05, 0.05}, {i < 4 ? 40.0 : 0.0, 0, 0}, {}, 0.004, 2650});
  // x = 0.01 .. 0.19; grains 0..3 move at 40 m/s and cross x_end within 0.005 s.
  DemSolver s(p, make_grains(g));
  s.run(10000);
  const double m = 2650 * 4.0 / 3.0 * M_PI * 64e-9;
  EXPECT_GE(s.outflow().grains_removed, 1);
  EXPECT_EQ(s.outflow().grains_removed + s.n_grains(), 10);
  EXPECT_NEAR(s.outflow().mass_removed, s.outflow().grains_removed * m, 1e-12 * m);
  auto hx = Kokkos::create_mirror_view_and_copy(HostSpace(), s.grains().x);
  for (int i = 0; i < s.n_grains(); ++i) EXPECT_LE(hx(i, 0), 0.2);
}

// A grain rolling at 1 m/s towards the gate bounces off it; once the gate is removed (t = 0.03 s)
// the next grain passes its place. Soft grains (E = 7e8 Pa, dt = 1e-5 s): geometry, not stiffness.
TEST(DemSolver, GateHoldsThenIsRemoved) {
  auto p = test::two_material_params(7e8, 0.3, 2650, 7e9, 0.3, 0.4, 0.5, 0.0, 1e-5);
  p.walls = {WallSpec::plane("bed", Vec3{0, 0, 0}, Vec3{0, 0, 1}),
             WallSpec::box("gate", Vec3{0.05, 0, 0}, Vec3{0.055, 0.1, 0.1}, 1, 0.03)};
  p.gravity = Vec3{0, 0, -9.81};
  DemSolver s(p, make_grains({Sphere{{0.03, 0.05, 0.004}, {1, 0, 0}, {0, 0, 0}, 0.004, 2650},
                              Sphere{{0.03, 0.02, 0.004}, {0, 0, 0}, {}, 0.004, 2650}}));
  s.run(2900);  // t = 0.029 s: the first grain has hit the gate and bounced back
  EXPECT_TRUE(s.wall_active(1));
  auto hx = Kokkos::create_mirror_view_and_copy(HostSpace(), s.grains().x);
  EXPECT_LT(hx(0, 0), 0.046 + 1e-4);  // held (at most the contact overlap)
  s.run(200);
  EXPECT_FALSE(s.wall_active(1));
  // Send the second grain through the gate's place.
  push_grain(s.grains().v, 1, 2.0);
  s.run(3000);
  hx = Kokkos::create_mirror_view_and_copy(HostSpace(), s.grains().x);
  EXPECT_GT(hx(1, 0), 0.06);
}

TEST(DemSolver, RayleighTimeCheck) {
  auto p = box_params(0.4, 0.7, 0.15);
  const double tr = rayleigh_time(0.004, 2650, 70e9, 0.3);
  p.dt = 0.6 * tr;
  EXPECT_THROW(DemSolver(p, make_grains(cluster(1))), std::runtime_error);
  p.force_dt = true;
  EXPECT_NO_THROW(DemSolver(p, make_grains(cluster(1))));
  // SPEC value for r = 4 mm: pi r sqrt(rho/G) / (0.1631 nu + 0.8766), G = E / 2.6
  EXPECT_NEAR(tr, M_PI * 0.004 * std::sqrt(2650 / (70e9 / 2.6)) / (0.1631 * 0.3 + 0.8766), 1e-18);
}

TEST(DemSolver, ReductionsMatchSerialSums) {
  auto p = box_params(0.4, 0.7, 0.15);
  p.gravity = Vec3{3, 0, -9};
  // Touching grains (gap 0) whose lowest layer sits on the bed and first column on the back wall,
  // 20 steps in: about half of the 144 lattice neighbours and of the 32 wall neighbours pressed.
  auto grains = cluster(17, 0.0);
  for (auto& g : grains) g.x = g.x - Vec3{0.046, 0, 0.046};
  DemSolver s(p, make_grains(grains));
  s.run(20);
  HostGrains h(s.grains().capacity());
  deep_copy_grains(h, s.grains());
  double ke = 0, kr = 0, pe = 0;
  Vec3 P{};
  for (int i = 0; i < h.n_owned; ++i) {
    const Vec3 v = load3(h.v, i), w = load3(h.w, i);
    ke += 0.5 * h.m(i) * dot(v, v);
    kr += 0.5 * 0.4 * h.m(i) * h.r(i) * h.r(i) * dot(w, w);
    pe -= h.m(i) * dot(p.gravity, load3(h.x, i));
    P = P + h.m(i) * v;
  }
  const Energies e = s.energies();
  EXPECT_NEAR(e.kinetic_translational, ke, 1e-12 * ke);
  EXPECT_NEAR(e.kinetic_rotational, kr, 1e-12 * kr);
  EXPECT_NEAR(e.potential, pe, 1e-12 * std::fabs(pe));
  EXPECT_NEAR(norm(s.momentum() - P), 0.0, 1e-12 * norm(P) + 1e-18);
  // Contacts, at the state after the step: integrate_final moves only v and w, so x is the x the
  // forces (and the slots' overlaps) were computed from. The device reductions against serial
  // loops over the same stored values: a count and a maximum do not depend on the order, so they
  // must be equal exactly (the maximum is; the wall overlaps are recomputed here from x, which a
  // backend that fuses multiply-adds, CUDA, may round differently in the last bit: 4 ulps).
  const DemCheckpoint c = s.save();
  int n_slots = 0, n_wall = 0;
  double omax = 0;
  for (int i = 0; i < h.n_owned; ++i) {
    for (int q = c.offsets(i); q < c.offsets(i + 1); ++q)
      if (c.overlap(q) > 0) {
        ++n_slots;
        omax = std::max(omax, c.overlap(q) / std::min(h.r(i), h.r(c.neighbors(q))));
      }
    for (int b = c.wall_touch(i); b; b &= b - 1) ++n_wall;
    for (const WallSpec& w : p.walls) {
      Vec3 en;
      const double d = wall_overlap(w.geom, load3(h.x, i), h.r(i), en);
      if (d > 0) omax = std::max(omax, d / h.r(i));
    }
  }
  EXPECT_EQ(s.n_contacts(), n_slots);
  EXPECT_EQ(s.n_wall_contacts(), n_wall);
  EXPECT_DOUBLE_EQ(s.max_overlap_ratio(), omax);
  // And the stored contacts are the geometric ones: every pair of the 64 grains (not the list)
  // closer than r_i + r_j, with the overlap r_i + r_j - |x_i - x_j| (the contact kernel's
  // arithmetic: equal to the last bit on the host backend, a few ulps of r_i + r_j where the
  // device fuses multiply-adds), and every grain-wall overlap has its touch bit.
  int n_pairs = 0;
  double pair_max = 0;
  bool exact_bits = true;
  std::map<std::pair<int, int>, double> stored;
  for (int i = 0; i < h.n_owned; ++i)
    for (int q = c.offsets(i); q < c.offsets(i + 1); ++q)
      if (c.overlap(q) > 0) stored[{std::min(i, c.neighbors(q)), std::max(i, c.neighbors(q))}] = c.overlap(q);
  for (int i = 0; i < h.n_owned; ++i)
    for (int j = i + 1; j < h.n_owned; ++j) {
      const Vec3 d = load3(h.x, i) - load3(h.x, j);
      const double radsum = h.r(i) + h.r(j), rsq = dot(d, d);
      if (rsq >= radsum * radsum) continue;
      ++n_pairs;
      const double delta = radsum - std::sqrt(rsq);
      pair_max = std::max(pair_max, delta / std::min(h.r(i), h.r(j)));
      auto it = stored.find({i, j});
      ASSERT_NE(it, stored.end()) << i << " " << j;
      EXPECT_NEAR(it->second, delta, 4e-16 * radsum) << i << " " << j;
      exact_bits = exact_bits && it->second == delta;
    }
  int n_wall_geometric = 0;
  for (int i = 0; i < h.n_owned; ++i)
    for (std::size_t w = 0; w < p.walls.size(); ++w) {
      Vec3 en;
      const bool touch = wall_overlap(p.walls[w].geom, load3(h.x, i), h.r(i), en) > 0;
      n_wall_geometric += touch;
      EXPECT_EQ(touch, ((c.wall_touch(i) >> w) & 1) != 0) << i << " wall " << w;
    }
  EXPECT_EQ(n_pairs, n_slots);
  EXPECT_EQ(n_wall_geometric, n_wall);
  EXPECT_LE(pair_max, omax);
  // the state is one that tests something: grain and wall contacts, overlaps of Hertz size
  EXPECT_GT(n_pairs, 10);
  EXPECT_GT(n_wall, 0);
  EXPECT_GT(omax, 0.0);
  EXPECT_LT(omax, 0.05);
  std::printf("reductions: %d grain contacts, %d wall contacts, max overlap ratio %.6e (%s); overlaps %s\n",
              n_slots, n_wall, omax, s.max_overlap_ratio() == omax ? "equal" : "within 4 ulps",
              exact_bits ? "equal to the last bit" : "within 4 ulps");
}

// --- Energy: the stored elastic energy and the budget's closure ---

// The budget terms of a solver: kinetic (translational + rotational), potential, elastic
// (stored in the contacts now), dissipated (cumulative).
struct Budget {
  double kinetic = 0, potential = 0, elastic = 0, dissipated = 0;
  double total() const { return kinetic + potential + elastic + dissipated; }
};
Budget budget(const DemSolver& s) {
  const Energies e = s.energies();
  const Dissipation d = s.dissipated();
  Budget b;
  b.kinetic = e.kinetic_translational + e.kinetic_rotational;
  b.potential = e.potential;
  b.elastic = s.elastic_energy().total();
  b.dissipated = d.normal + d.sliding + d.rolling;
  return b;
}

// Largest |B(t) - B(0)| over `steps` steps, checked after every step, relative to `scale`; also
// the largest elastic energy seen (so that a test knows contacts were loaded).
struct ClosureRun {
  double worst = 0, elastic_max = 0;
  int contact_steps = 0;
};
ClosureRun closure_run(DemSolver& s, int steps, double scale) {
  ClosureRun r;
  const double b0 = budget(s).total();
  for (int k = 0; k < steps; ++k) {
    s.step();
    const Budget b = budget(s);
    r.worst = std::max(r.worst, std::fabs(b.total() - b0) / scale);
    r.elastic_max = std::max(r.elastic_max, b.elastic);
    if (b.elastic > 0) ++r.contact_steps;
  }
  return r;
}

// Hertz contact time of two equal spheres (SPEC 6): t_c = 2.8683 (m*^2 / (R* E*^2 v))^(1/5).
double hertz_contact_time(double E, double nu, double rho, double r, double v) {
  const double m = rho * 4.0 / 3.0 * M_PI * r * r * r;
  const double Es = mixed_E(E, nu, E, nu), ms = 0.5 * m, Rs = 0.5 * r;
  return 2.8683 * std::pow(ms * ms / (Rs * Es * Es * v), 0.2);
}

TEST(ContactEnergy, NormalEnergyIsThePotentialOfTheHertzForce) {
  // d/d(delta) of (8/15) E* sqrt(R*) delta^(5/2) must be the kernel's elastic normal force
  // k_n delta. Central difference with h = 1e-4 delta: truncation (h/delta)^2 / 8 ~ 1e-9,
  // round-off 1e-16 / 1e-4 = 1e-12 relative; 1e-7 bounds both with a wide margin.
  PairCoeff c;
  c.E_eff = mixed_E(70e9, 0.3, 700e9, 0.3);
  c.G_eff = mixed_G(70e9, 0.3, 700e9, 0.3);
  for (double delta : {1e-8, 1e-6, 1e-4}) {
    ContactState st;
    st.en = Vec3{0, 0, 1};
    st.delta = delta;
    st.reff = st.ri = 0.004;
    st.rj = 0.0;  // a wall
    st.meff = 1e-3;
    Vec3 sh{}, ro{};
    const ContactResult r = hertz_mindlin(c, st, 1e-7, RollingModel::none, sh, ro);
    const double h = 1e-4 * delta;
    const double dE = (hertz_normal_energy(c.E_eff, st.reff, delta + h) -
                       hertz_normal_energy(c.E_eff, st.reff, delta - h)) /
                      (2 * h);
    EXPECT_NEAR(dE, r.fn_elastic, 1e-7 * r.fn_elastic) << delta;
    // and the closed form (2/5) k_n delta^2
    const double kn = 4.0 / 3.0 * c.E_eff * std::sqrt(st.reff * delta);
    EXPECT_NEAR(hertz_normal_energy(c.E_eff, st.reff, delta), 0.4 * kn * delta * delta,
                1e-13 * kn * delta * delta);
  }
  EXPECT_EQ(hertz_normal_energy(c.E_eff, 0.004, 0.0), 0.0);
  EXPECT_EQ(hertz_normal_energy(c.E_eff, 0.004, -1e-6), 0.0);
}

TEST(ContactEnergy, SpringEnergiesAreTheWorkOfTheKernelsSprings) {
  // At a fixed overlap and e = 1 (no damping) the tangential and EPSD2 rolling springs are
  // linear: loading them by small steps through the kernel, the work sum_k F_k . u dt
  // (trapezoids: exact for a linear force) must equal the stored energy of the final spring.
  // Steps of 1e-4 of the range keep the springs below the Coulomb and rolling caps (no loss).
  PairCoeff c;
  c.E_eff = mixed_E(70e9, 0.3, 70e9, 0.3);
  c.G_eff = mixed_G(70e9, 0.3, 70e9, 0.3);
  c.beta = 0.0;
  c.mu = 0.7;
  c.mu_r = 0.15;
  ContactState st;
  st.en = Vec3{0, 0, 1};
  st.delta = 1e-6;
  st.ri = st.rj = 0.004;
  st.reff = 0.002;
  st.meff = 1e-3;
  const double dt = 1e-8;
  const int n = 1000;
  {  // tangential: i slides along x at u relative to j, up to half the Coulomb limit
    const double kt = 8 * c.G_eff * std::sqrt(st.reff * st.delta);
    const double fn = 4.0 / 3.0 * c.E_eff * std::sqrt(st.reff) * std::pow(st.delta, 1.5);
    const double u = 0.5 * c.mu * fn / kt / (n * dt);
    st.vi = Vec3{u, 0.3 * u, 0};
    Vec3 sh{}, ro{};
    double work = 0, f_prev = 0;
    for (int k = 0; k < n; ++k) {
      const ContactResult r = hertz_mindlin(c, st, dt, RollingModel::none, sh, ro);
      const double f = -dot(r.F, st.vi);  // power into the spring
      work += 0.5 * (f_prev + f) * dt;
      f_prev = f;
      EXPECT_EQ(r.diss.sliding, 0.0);
    }
    const double e = tangential_spring_energy(c.G_eff, st.reff, st.delta, sh);
    EXPECT_GT(e, 0.0);
    // the trapezoid rule starts from F = 0 one step before the first load: that half step is
    // the only difference, F_1 u dt / 2 = e / n relative.
    EXPECT_NEAR(work, e, 1.5 * e / n);
  }
  {  // EPSD2 rolling: i and j counter-rotate (no slip at the contact), relative rate 2 w
    const double kt = 8 * c.G_eff * std::sqrt(st.reff * st.delta);
    const double kr = kt * st.reff * st.reff;
    const double fn = 4.0 / 3.0 * c.E_eff * std::sqrt(st.reff) * std::pow(st.delta, 1.5);
    const double wrel = 0.5 * c.mu_r * fn * st.reff / kr / (n * dt);
    st.vi = Vec3{};
    st.wi = Vec3{0.5 * wrel, 0, 0};
    st.wj = Vec3{-0.5 * wrel, 0, 0};
    Vec3 sh{}, ro{};
    double work = 0, m_prev = 0;
    for (int k = 0; k < n; ++k) {
      const ContactResult r = hertz_mindlin(c, st, dt, RollingModel::epsd2, sh, ro);
      const double m = -dot(r.Ti, st.wi) - dot(r.Tj, st.wj);  // power into the spring
      work += 0.5 * (m_prev + m) * dt;
      m_prev = m;
      EXPECT_EQ(r.diss.rolling, 0.0);
    }
    const double e = rolling_spring_energy(c.G_eff, st.reff, st.delta, ro);
    EXPECT_GT(e, 0.0);
    EXPECT_NEAR(work, e, 1.5 * e / n);
    EXPECT_EQ(contact_elastic_energy(c, st.reff, st.delta, RollingModel::cdt, sh, ro).rolling, 0.0);
  }
}

// E* and G* of materials a and b of p (the solver's pair table, rebuilt on the host).
PairCoeff mixed_pair(const DemParams& p, int a, int b) {
  PairCoeff k;
  k.E_eff = mixed_E(p.materials[a].E, p.materials[a].nu, p.materials[b].E, p.materials[b].nu);
  k.G_eff = mixed_G(p.materials[a].E, p.materials[a].nu, p.materials[b].E, p.materials[b].nu);
  return k;
}

TEST(DemSolver, ElasticEnergyMatchesSerialSum) {
  // Pile under gravity against the bed and side walls, EPSD2: all three terms non-zero.
  auto p = pile_params(RollingModel::epsd2);
  p.gravity = Vec3{2.0, 0, -9.6};
  DemSolver s(p, small_pile_insertion(9));
  s.run(3000);
  const DemCheckpoint c = s.save();
  const auto& g = c.grains;
  double en = 0, et = 0, er = 0;
  for (int i = 0; i < g.n_owned; ++i) {
    for (int q = c.offsets(i); q < c.offsets(i + 1); ++q) {
      const int j = c.neighbors(q);
      const double d = g.r(i) + g.r(j) - norm(load3(g.x, i) - load3(g.x, j));
      if (d <= 0) continue;
      const double reff = g.r(i) * g.r(j) / (g.r(i) + g.r(j));
      const PairCoeff k = mixed_pair(p, g.mat(i), g.mat(j));
      en += hertz_normal_energy(k.E_eff, reff, d);
      et += tangential_spring_energy(k.G_eff, reff, d, load3(c.shear, q));
      er += rolling_spring_energy(k.G_eff, reff, d, load3(c.roll, q));
    }
    for (std::size_t w = 0; w < p.walls.size(); ++w) {
      Vec3 en_w;
      const double d = wall_overlap(p.walls[w].geom, load3(g.x, i), g.r(i), en_w);
      if (d <= 0) continue;
      const PairCoeff k = mixed_pair(p, g.mat(i), p.walls[w].mat);
      const Vec3 sh{c.wall_history(i, 6 * w), c.wall_history(i, 6 * w + 1), c.wall_history(i, 6 * w + 2)};
      const Vec3 ro{c.wall_history(i, 6 * w + 3), c.wall_history(i, 6 * w + 4), c.wall_history(i, 6 * w + 5)};
      en += hertz_normal_energy(k.E_eff, g.r(i), d);
      et += tangential_spring_energy(k.G_eff, g.r(i), d, sh);
      er += rolling_spring_energy(k.G_eff, g.r(i), d, ro);
    }
  }
  const ElasticEnergy e = s.elastic_energy();
  EXPECT_GT(en, 0.0);
  EXPECT_GT(et, 0.0);
  EXPECT_GT(er, 0.0);
  // Same terms summed in another order (and the overlap recomputed from x): round-off only.
  EXPECT_NEAR(e.normal, en, 1e-10 * en);
  EXPECT_NEAR(e.tangential, et, 1e-10 * et);
  EXPECT_NEAR(e.rolling, er, 1e-10 * er);
  std::printf("pile elastic energy: normal %.4e J, tangential %.4e J, rolling %.4e J\n", en, et, er);
}

TEST(DemSolver, ElasticFrictionlessBoxClosesBudget) {
  // 8 grains (r = 4 mm) with gravity in a 3 cm box: e = 1, mu = 0, no rolling resistance, so
  // E_kt + E_kr + E_p + E_elastic is conserved by the equations and the closure is the velocity
  // Verlet error alone. That error is bounded (symplectic: no drift) and of order (w dt)^2,
  // w ~ pi / t_c the contact's frequency: with dt = t_c / 1000, (pi / 1000)^2 = 1e-5 of the
  // energy in the contact. Checked after every step (mid-contact included).
  const double E = 7e7, rho = 2650, r = 0.004;
  const double tc = hertz_contact_time(E, 0.3, rho, r, 1.0);
  auto p = test::two_material_params(E, 0.3, rho, 10 * E, 0.3, 1.0, 0.0, 0.0, tc / 1000);
  p.rolling = RollingModel::none;
  p.gravity = Vec3{0, 0, -9.81};
  p.skin = 0.001;
  const double L = 0.03;
  p.walls = {WallSpec::plane("z0", Vec3{0, 0, 0}, Vec3{0, 0, 1}),
             WallSpec::plane("z1", Vec3{0, 0, L}, Vec3{0, 0, -1}),
             WallSpec::plane("x0", Vec3{0, 0, 0}, Vec3{1, 0, 0}),
             WallSpec::plane("x1", Vec3{L, 0, 0}, Vec3{-1, 0, 0}),
             WallSpec::plane("y0", Vec3{0, 0, 0}, Vec3{0, 1, 0}),
             WallSpec::plane("y1", Vec3{0, L, 0}, Vec3{0, -1, 0})};
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<Sphere> g;
  for (int k = 0; k < 8; ++k)
    g.push_back(Sphere{{0.009 + 0.012 * (k % 2), 0.009 + 0.012 * ((k / 2) % 2), 0.009 + 0.012 * (k / 4)},
                       {u(rng), u(rng), u(rng)},
                       {100 * u(rng), 100 * u(rng), 100 * u(rng)},
                       r,
                       rho});
  DemSolver s(p, make_grains(g));
  const double scale = budget(s).kinetic;
  const ClosureRun c = closure_run(s, 20000, scale);
  std::printf("elastic box: %d steps with stored energy, E_el max %.3e J (%.3f of E_k), closure max %.3e\n",
              c.contact_steps, c.elastic_max, c.elastic_max / scale, c.worst);
  EXPECT_GT(c.contact_steps, 1000);
  EXPECT_GT(c.elastic_max, 0.01 * scale);
  EXPECT_LT(c.worst, 1e-5);
  const Dissipation d = s.dissipated();
  EXPECT_EQ(d.normal + d.sliding + d.rolling, 0.0);
}

TEST(DemSolver, SettledPileBudgetDoesNotDriftWhileRollingTorqueChatters) {
  // In a pile at rest the CDT torque mu_r R* k_n delta w/|w| flips with the sign of the tiny
  // relative spin every step or so, and so does the sticking tangential damping force. Counted with
  // the half-step velocities (the default, exact_dissipation = false) each loss F . v dt is positive
  // at every step although these forces only shuffle a tiny, bounded kinetic energy: the counters
  // grow without bound in long runs (+21.8 J from 2 s to 10 s in the dry reference case, the
  // grains at rest). Counted per half kick with the end-of-step velocities they are the energy
  // really removed: over 2000 steps of a settled pile the budget must then move by less than the
  // kinetic energy the pile still has at the start, while the half-step count must show the drift
  // this test exists for (measured: 4.8e-11 J against 7.8e-6 J; bound: 100x apart).
  const HostGrains pile = small_pile_insertion();
  double drift[2], kinetic0 = 0;
  for (int exact = 0; exact < 2; ++exact) {
    DemParams p = pile_params(RollingModel::cdt);
    p.set_pair(0, 0, 0.1, 0.5, 0.15);
    p.set_pair(0, 1, 0.1, 0.5, 0.15);
    p.exact_dissipation = exact != 0;
    DemSolver s(p, pile);
    s.run(20000);
    const Budget b0 = budget(s);
    const Dissipation d0 = s.dissipated();
    double worst = 0;
    for (int k = 0; k < 20; ++k) {
      s.run(100);
      worst = std::max(worst, std::fabs(budget(s).total() - b0.total()));
    }
    const Dissipation d1 = s.dissipated();
    std::printf(
        "settled pile (CDT), 2000 steps, %s count: kinetic at start %.3e J, elastic %.3e J; budget drift max "
        "%.3e J; counters grew: normal %.3e, sliding %.3e, rolling %.3e J\n",
        exact ? "end-of-step" : "half-step", b0.kinetic, b0.elastic, worst, d1.normal - d0.normal,
        d1.sliding - d0.sliding, d1.rolling - d0.rolling);
    drift[exact] = worst;
    if (exact) kinetic0 = b0.kinetic;
  }
  EXPECT_LT(drift[1], std::max(kinetic0, 1e-12));
  EXPECT_GT(drift[0], 100 * drift[1]);
}

TEST(DemSolver, ElasticCollisionClosureIsSecondOrderInDt) {
  // Two grains colliding head-on at 1 m/s (e = 1): the largest closure error during the contact
  // is the Verlet energy error, which must fall as dt^2 (ratio 4 when dt is halved; [3, 5]
  // allows the error's phase within the contact to differ between the two step sizes).
  const double E = 7e7, rho = 2650, r = 0.004;
  const double tc = hertz_contact_time(E, 0.3, rho, r, 1.0);
  double worst[2];
  for (int k = 0; k < 2; ++k) {
    const double dt = tc / (200 * (1 << k));
    auto p = test::two_material_params(E, 0.3, rho, 10 * E, 0.3, 1.0, 0.0, 0.0, dt);
    p.rolling = RollingModel::none;
    DemSolver s(p, make_grains({Sphere{{0.0, 0, 0}, {0.5, 0, 0}, {}, r, rho},
                                Sphere{{2 * r + 1e-4, 0, 0}, {-0.5, 0, 0}, {}, r, rho}}));
    const double scale = budget(s).kinetic;
    const ClosureRun c = closure_run(s, static_cast<int>(1.5 * tc / dt + 1e-4 / dt), scale);
    EXPECT_GT(c.elastic_max, 0.9 * scale);  // the kinetic energy went into the contact and back
    worst[k] = c.worst;
  }
  std::printf("elastic collision closure: dt = t_c/200 %.3e, t_c/400 %.3e, ratio %.3f\n", worst[0], worst[1],
              worst[0] / worst[1]);
  EXPECT_LT(worst[0], (M_PI / 200) * (M_PI / 200));
  EXPECT_GT(worst[0] / worst[1], 3.0);
  EXPECT_LT(worst[0] / worst[1], 5.0);
}

// Two equal grains (r = 4 mm, E = 70 MPa) meeting at relative speed 2|v|, w the spin of the first.
DemSolver pair_collision(double e, double mu, double dt, const Vec3& v, const Vec3& w, bool exact = true) {
  const double E = 7e7, rho = 2650, r = 0.004;
  auto p = test::two_material_params(E, 0.3, rho, 10 * E, 0.3, e, mu, 0.0, dt);
  p.rolling = RollingModel::none;
  p.exact_dissipation = exact;
  return DemSolver(p, make_grains({Sphere{{0.0, 0, 0}, v, w, r, rho},
                                   Sphere{{2 * r + 1e-4, 0, 0}, -1.0 * v, {}, r, rho}}));
}

TEST(DemSolver, DampedCollisionBudgetClosesAtEveryStep) {
  // e = 0.4, head-on: kinetic + elastic + dissipated = initial at every step of the collision.
  // The damping force's loss is counted per half kick with the end-of-step velocity
  // (DemSolver::count_dissipative_work), which is exact for the kinetic energy it removes; what
  // remains is the Verlet error of the elastic part, second order: bound (pi dt / t_c)^2 as for
  // the elastic collision, and halving dt must divide the error by about 4 ([3, 5]). (The former
  // count with the half-step velocity, a rectangle rule, was first order: 1.9e-3 at t_c/600,
  // ratio 2.0; kept as the default for its cost, and tested below.)
  const double tc = hertz_contact_time(7e7, 0.3, 2650, 0.004, 1.0);
  double worst[2];
  for (int k = 0; k < 2; ++k) {
    const double dt = tc / (600 * (1 << k));
    DemSolver s = pair_collision(0.4, 0.5, dt, Vec3{0.5, 0, 0}, Vec3{}, true);
    const double scale = budget(s).kinetic;
    const ClosureRun c = closure_run(s, static_cast<int>(2 * tc / dt), scale);
    const Dissipation d = s.dissipated();
    EXPECT_GT(d.normal, 0.8 * scale);                // 1 - e^2 = 0.84 of the energy is damped
    EXPECT_LT(std::fabs(d.sliding), 1e-15 * scale);  // head-on: round-off only
    EXPECT_LT(c.worst, (M_PI * dt / tc) * (M_PI * dt / tc));
    worst[k] = c.worst;
  }
  std::printf("damped head-on collision: closure max %.3e (dt = t_c/600), %.3e (t_c/1200), ratio %.3f\n",
              worst[0], worst[1], worst[0] / worst[1]);
  EXPECT_GT(worst[0] / worst[1], 3.0);
  EXPECT_LT(worst[0] / worst[1], 5.0);
}

TEST(DemSolver, DampedCollisionHalfStepCountIsFirstOrder) {
  // The default count (exact_dissipation = false): gamma_n v_n^2 dt with v_n at the half step, a
  // rectangle rule whose error is about (dt / 4) |int gamma_n d(v_n^2)| ~ (dt / t_c) E_k0
  // mid-contact. Bound 2 dt / t_c, and halving dt must halve the error ([1.8, 2.2]).
  const double tc = hertz_contact_time(7e7, 0.3, 2650, 0.004, 1.0);
  double worst[2];
  for (int k = 0; k < 2; ++k) {
    const double dt = tc / (600 * (1 << k));
    DemSolver s = pair_collision(0.4, 0.5, dt, Vec3{0.5, 0, 0}, Vec3{}, false);
    const double scale = budget(s).kinetic;
    const ClosureRun c = closure_run(s, static_cast<int>(2 * tc / dt), scale);
    EXPECT_GT(s.dissipated().normal, 0.8 * scale);
    EXPECT_LT(c.worst, 2 * dt / tc);
    worst[k] = c.worst;
  }
  std::printf(
      "damped head-on collision, half-step count: closure max %.3e (t_c/600), %.3e (t_c/1200), ratio %.3f\n",
      worst[0], worst[1], worst[0] / worst[1]);
  EXPECT_GT(worst[0] / worst[1], 1.8);
  EXPECT_LT(worst[0] / worst[1], 2.2);
}

// The pair's slot (two grains: one slot) and their centres after a step.
struct PairSlot {
  Vec3 shear, en;
  double overlap = 0;
};
PairSlot pair_slot(const DemSolver& s) {
  const auto& L = s.neighbor_list();
  auto sh = Kokkos::create_mirror_view_and_copy(HostSpace(), L.shear);
  auto ov = Kokkos::create_mirror_view_and_copy(HostSpace(), L.overlap);
  auto x = Kokkos::create_mirror_view_and_copy(HostSpace(), s.grains().x);
  PairSlot p;
  p.shear = load3(sh, 0);
  p.overlap = ov(0);
  const Vec3 d = load3(x, 0) - load3(x, 1);
  p.en = (1.0 / norm(d)) * d;
  return p;
}

// Largest |(B(t) - B(0)) - N(t)| / E_k0 over a collision, N(t) the energy the history spring
// creates without work (below); also the largest |N| / E_k0 and the sliding loss / E_k0.
struct ObliqueClosure {
  double mismatch = 0, nonconservative = 0, sliding = 0;
};
ObliqueClosure oblique_closure(double dt_fraction) {
  const double tc = hertz_contact_time(7e7, 0.3, 2650, 0.004, 1.0);
  const double dt = tc * dt_fraction;
  DemSolver s = pair_collision(0.4, 0.5, dt, Vec3{0.5, 0.3, 0.1}, Vec3{0, 50, 200});
  EXPECT_EQ(s.neighbor_list().n_slots, 1);
  const double Gs = mixed_G(7e7, 0.3, 7e7, 0.3), Rs = 0.002;
  const auto kt = [&](double delta) { return delta > 0 ? 8 * Gs * std::sqrt(Rs * delta) : 0.0; };
  const double scale = budget(s).kinetic, b0 = budget(s).total();
  ObliqueClosure out;
  PairSlot prev = pair_slot(s);
  double created = 0;
  const int steps = static_cast<int>(2 * tc / dt);
  for (int k = 0; k < steps; ++k) {
    s.step();
    const PairSlot now = pair_slot(s);
    if (now.overlap > 0) {
      const Vec3 proj = prev.shear - dot(prev.shear, now.en) * now.en;
      const double k1 = kt(now.overlap), k0 = kt(prev.overlap);
      created += k1 * dot(now.shear, proj) - 0.5 * k1 * dot(now.shear, now.shear) -
                 0.5 * k0 * dot(prev.shear, prev.shear);
    }
    prev = now;
    out.mismatch = std::max(out.mismatch, std::fabs(budget(s).total() - b0 - created) / scale);
    out.nonconservative = std::max(out.nonconservative, std::fabs(created) / scale);
  }
  out.sliding = s.dissipated().sliding / scale;
  return out;
}

TEST(DemSolver, ObliqueFrictionalCollisionBudget) {
  // Oblique, spinning, e = 0.4, mu = 0.5: sliding, tangential damping and the tangential spring
  // enter. LIGGGHTS' history model is not conservative: its spring force k_t(delta) xi changes
  // with the overlap at a fixed xi, and the projection of xi on the rotating tangent plane drops its
  // normal part, so the budget does not close (4.7e-2 of E_k0 mid-contact, the same at half the
  // step). That part is computed here per step from the slot's springs: with k = k_t(delta_{n+1}),
  // k' = k_t(delta_n), P the projection on the new tangent plane, the step's spring energy change
  // k|xi_{n+1}|^2/2 - k'|xi_n|^2/2, minus the work k xi_{n+1}.(xi_{n+1} - P xi_n) the spring force
  // takes from the grains, plus the slip-cone loss counted as sliding (k|xi_trial| - k|xi_{n+1}|)
  // |xi_{n+1}|, sums (in stick and in slip alike) to N_n = k xi_{n+1}.P xi_n - k|xi_{n+1}|^2/2 -
  // k'|xi_n|^2/2 (4.6e-2 of E_k0 at most, at either step). What is left of B - B0 - N is the error
  // of taking the spring's work with the half-step contact velocity that loaded it: 1.50e-3 of E_k0
  // at dt = t_c/600, 7.5e-4 at t_c/1200 (ratio 2.00, first order). Bounds 2e-3 and 1e-3, halving dt
  // must halve it ([1.8, 2.2]); the sliding loss (0.34 of E_k0) counted 15 % wrong moves the
  // closure by 0.05.
  const ObliqueClosure c1 = oblique_closure(1.0 / 600), c2 = oblique_closure(1.0 / 1200);
  std::printf(
      "oblique collision: spring energy created without work max %.3e of E_k0 (dt = t_c/600), %.3e "
      "(t_c/1200); what the budget leaves beside it %.3e, %.3e (ratio %.3f); sliding %.4f\n",
      c1.nonconservative, c2.nonconservative, c1.mismatch, c2.mismatch, c1.mismatch / c2.mismatch,
      c1.sliding);
  EXPECT_GT(c1.sliding, 0.1);
  EXPECT_GT(c1.nonconservative, 0.02);  // the effect the test accounts for is there
  EXPECT_LT(c1.mismatch, 2e-3);
  EXPECT_LT(c2.mismatch, 1e-3);
  EXPECT_GT(c1.mismatch / c2.mismatch, 1.8);
  EXPECT_LT(c1.mismatch / c2.mismatch, 2.2);
}

TEST(DemSolver, SlidingDissipationIsTheWorkOfFriction) {
  // A sphere put at its static overlap on a plane (g normal to it), launched at v0 without spin:
  // it slides, the slip speed v - r w falling at 3.5 mu g (the Coulomb force mu m g decelerates
  // it and spins it up), until it rolls at t_s = 2 v0 / (7 mu g). The work of friction is
  // mu m g s(t), s(t) = v0 t - 1.75 mu g t^2, and m v0^2 / 7 in all. e = 1 (no damping), no
  // rolling resistance.
  // E = 70 MPa so that a step of 1e-5 s (0.07 of the Rayleigh time) keeps the run short.
  const double E = 7e7, rho = 2650, r = 0.004, mu = 0.5, v0 = 1.0, g = 9.81;
  auto p = test::two_material_params(E, 0.3, rho, 10 * E, 0.3, 1.0, mu, 0.0, 1e-5);
  p.rolling = RollingModel::none;
  p.gravity = Vec3{0, 0, -g};
  p.walls = {WallSpec::plane("bed", Vec3{0, 0, 0}, Vec3{0, 0, 1})};
  const double m = rho * 4.0 / 3.0 * M_PI * r * r * r;
  const double Es = mixed_E(E, 0.3, 10 * E, 0.3);
  const double delta = std::pow(m * g / (4.0 / 3.0 * Es * std::sqrt(r)), 2.0 / 3.0);
  DemSolver s(p, make_grains({Sphere{{0, 0, r - delta}, {v0, 0, 0}, {}, r, rho}}));
  const double ts = 2 * v0 / (7 * mu * g);
  const int n_slide = static_cast<int>(ts / p.dt);
  double worst = 0;
  for (int k = 1; k <= 10; ++k) {
    s.run(n_slide / 10 - (k == 10 ? 10 : 0));  // the last check just before the end of sliding
    const double t = s.time();
    const double work = mu * m * g * (v0 * t - 1.75 * mu * g * t * t);
    worst = std::max(worst, std::fabs(s.dissipated().sliding - work) / work);
  }
  s.run(2000);  // rolling: no more slip
  const double total = m * v0 * v0 / 7;
  std::printf("sliding sphere: worst relative error of D_sliding during sliding %.3e, at the end %.3e\n",
              worst, std::fabs(s.dissipated().sliding - total) / total);
  // Error sources: the spring builds up within one step (F_c / (k_t v0 dt) ~ 0.1), the
  // half-step phase of the velocities used for the slip (dt / t ~ 2e-3 at the first check, and
  // it cancels to first order in the integral), the normal force's oscillation about m g at the
  // static overlap (none: the sphere starts at the Hertz static overlap). 1e-3.
  EXPECT_LT(worst, 1e-3);
  EXPECT_NEAR(s.dissipated().sliding, total, 1e-3 * total);
  EXPECT_EQ(s.dissipated().normal, 0.0);
}

}  // namespace
}  // namespace dem
}  // namespace hdz
