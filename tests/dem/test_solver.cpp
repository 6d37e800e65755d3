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
HostGrains small_pile_insertion(std::uint64_t seed = 5) {
  DepositionParams dp;
  dp.lo = Vec3{0, 0, 0};
  dp.hi = Vec3{0.04, 0.04, 0.04};
  dp.radii = {0.002, 0.003};
  dp.mass_fractions = {0.3, 0.7};
  dp.n_grains = 150;
  dp.seed = seed;
  return random_insertion(dp, 0.05);
}

DemParams pile_params(RollingModel rm) {
  auto p = test::two_material_params(5e7, 0.3, 2650, 5e8, 0.3, 0.2, 0.5, 0.15, 0.0);
  p.dt = 0.3 * rayleigh_time(0.002, 2650, 5e7, 0.3);
  p.gravity = Vec3{0, 0, -9.81};
  p.skin = 0.001;
  p.rolling = rm;
  p.walls = {WallSpec::plane("bed", Vec3{0, 0, 0}, Vec3{0, 0, 1}),
             WallSpec::plane("x0", Vec3{0, 0, 0}, Vec3{1, 0, 0}),
             WallSpec::plane("x1", Vec3{0.04, 0, 0}, Vec3{-1, 0, 0}),
             WallSpec::plane("y0", Vec3{0, 0, 0}, Vec3{0, 1, 0}),
             WallSpec::plane("y1", Vec3{0, 0.04, 0}, Vec3{0, -1, 0})};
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
  auto p = box_params(0.4, 0.7, 0.15);
  p.gravity = Vec3{3, 0, -9};
  p.sort_interval = 100;
  p.rolling = RollingModel::epsd2;
  DemSolver a(p, make_grains(cluster(13)));
  a.run(1200);
  DemSolver b(p, make_grains(cluster(13)));
  b.run(600);
  const DemCheckpoint c = b.save();
  DemSolver r(p, make_grains(cluster(1)));  // any state: restore replaces it
  r.restore(c);
  r.run(600);
  EXPECT_EQ(r.step_count(), a.step_count());
  EXPECT_TRUE(same_bits(test::host_state(a), test::host_state(r)));
  EXPECT_EQ(a.dissipated().sliding, r.dissipated().sliding);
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
  DemSolver s(p, make_grains(cluster(17, 0.0)));
  s.run(300);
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
  // contacts: slots with overlap > 0 are exactly the pairs closer than r_i + r_j
  const auto c = s.contacts();
  auto off = Kokkos::create_mirror_view_and_copy(HostSpace(), c.offsets);
  auto nb = Kokkos::create_mirror_view_and_copy(HostSpace(), c.neighbors);
  int n = 0;
  double omax = 0;
  for (int i = 0; i < h.n_owned; ++i)
    for (int q = off(i); q < off(i + 1); ++q) {
      const int j = nb(q);
      const double d = norm(load3(h.x, i) - load3(h.x, j));
      if (d < h.r(i) + h.r(j)) {
        ++n;
        omax = std::max(omax, (h.r(i) + h.r(j) - d) / std::min(h.r(i), h.r(j)));
      }
    }
  EXPECT_GT(n, 0);
  // positions moved in the final half step after the forces: compare with the list's state
  EXPECT_NEAR(s.n_contacts(), n, 2);
  EXPECT_GT(s.max_overlap_ratio(), 0.0);
  EXPECT_LT(s.max_overlap_ratio(), 0.05);
}

}  // namespace
}  // namespace dem
}  // namespace hdz
