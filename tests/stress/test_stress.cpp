// Hard cases (the fast versions; scripts/stress_long.sh runs the long ones, docs/stress.md gives
// their results): a settled pile held with no drift under both rolling models and several seeds;
// a size ratio of 6 and 700 GPa walls against 70 GPa grains at the reference stiffness and step;
// slurry at rest in a closed box stays at rest; grains conserved to the grain through an outflow.
// Every case is also checked by the run's blow-up check (src/run/health_check.hpp), and counts
// its grains (in = out + inside). The bounds and their reasons are with each test.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <set>

#include "src/cfd/fluid_solver.hpp"
#include "src/coupling/coupled_fluid.hpp"
#include "src/dem/deposition.hpp"
#include "src/dem/grains_from_import.hpp"
#include "src/io/grain_import.hpp"
#include "src/io/h5file.hpp"
#include "src/run/checkpoint.hpp"
#include "src/run/health_check.hpp"
#include "src/run/simulation.hpp"
#include "tests/dem/dem_test_util.hpp"
#include "tests/dem/settled_pile.hpp"
#include "tests/test_files.hpp"

namespace fs = std::filesystem;
using namespace hdz;
using namespace hdz::dem;

namespace {

// HDZ_STRESS_SCALE=k lengthens the held phases k times (scripts/stress_long.sh).
long long scaled(long long n) {
  const char* e = std::getenv("HDZ_STRESS_SCALE");
  return e ? n * std::max(1LL, std::atoll(e)) : n;
}

bool healthy(const DemSolver& s, std::string* why = nullptr) {
  auto r = HealthCheck(HealthLimits{}).run(HealthCheck::Phase::grains, s, nullptr, 0, s.step_count());
  if (why && !r.ok()) *why = r.message();
  return r.ok();
}

std::vector<Vec3> positions(const DemSolver& s) {
  auto x = Kokkos::create_mirror_view_and_copy(HostSpace(), s.grains().x);
  std::vector<Vec3> v;
  for (int i = 0; i < s.n_grains(); ++i) v.push_back(load3(x, i));
  return v;
}
// Positions by global id (the list's re-sorts permute the grains).
std::map<std::int64_t, Vec3> by_gid(const DemSolver& s) {
  auto g = Kokkos::create_mirror_view_and_copy(HostSpace(), s.grains().gid);
  const auto x = positions(s);
  std::map<std::int64_t, Vec3> m;
  for (int i = 0; i < s.n_grains(); ++i) m[g(i)] = x[i];
  return m;
}

// The pile: tests/dem/settled_pile.hpp (as the DEM tests' pile).
using test::pile_params;

// What a hold measured: the largest displacement of any grain from its position at the start of
// the hold (at the end of the hold), the grains displaced by more than 20 um, the translational
// kinetic energy at the start and its largest value (sampled every 1000 steps).
struct HoldResult {
  double drift = 0;
  int beyond = 0;
  double ke0 = 0, ke_max = 0;
};

constexpr double kDriftBound = 0.01 * 0.002;  // 1 % of the small radius [m]

// Hold for `hold` steps: every grain is kept, the state stays healthy.
void hold(DemSolver& s, long long hold_steps, HoldResult* r) {
  const int n0 = s.n_grains();
  const auto x0 = by_gid(s);
  r->ke0 = s.energies().kinetic_translational;
  r->ke_max = 0;
  std::string why;
  for (long long k = 0; k < hold_steps; k += 1000) {
    s.run(1000);
    r->ke_max = std::max(r->ke_max, s.energies().kinetic_translational);
    ASSERT_TRUE(healthy(s, &why)) << why;
  }
  const auto x1 = by_gid(s);
  ASSERT_EQ(static_cast<int>(x1.size()), n0) << "grains lost from a closed box";
  r->drift = 0;
  r->beyond = 0;
  for (auto& [id, x] : x1) {
    ASSERT_EQ(x0.count(id), 1u) << "grain " << id << " appeared";
    r->drift = std::max(r->drift, norm(x - x0.at(id)));
    r->beyond += norm(x - x0.at(id)) > kDriftBound ? 1 : 0;
  }
}

void print_hold(RollingModel rm, const std::string& seed, double t, const HoldResult& r) {
  std::printf(
      "pile rolling %d seed %s: held %.3g s, largest drift %.3e m (%d grains beyond 20 um), KE_t %.3e -> max "
      "%.3e J\n",
      static_cast<int>(rm), seed.c_str(), t, r.drift, r.beyond, r.ke0, r.ke_max);
}

// Insert, settle, hold (perf/compare_liggghts/hdz_pile.cpp runs the same pile, for LIGGGHTS).
void settle_and_hold(RollingModel rm, std::uint64_t seed, long long settle_steps, long long hold_steps,
                     HoldResult* r) {
  DemSolver s(pile_params(rm), test::pile_insertion(seed));
  s.run(static_cast<int>(settle_steps));
  hold(s, hold_steps, r);
  print_hold(rm, std::to_string(seed), hold_steps * s.params().dt, *r);
}

// A pile that holds: no grain moves by more than 1 % of the small radius (20 um; a grain that
// slides or rolls moves by radii, the creep of the contact springs by micrometres), and the
// kinetic energy does not grow beyond a floor of 1e-12 J per grain.
void expect_holds(RollingModel rm, std::uint64_t seed, const HoldResult& r) {
  EXPECT_LT(r.drift, kDriftBound) << "rolling " << static_cast<int>(rm) << " seed " << seed;
  EXPECT_LT(r.ke_max, r.ke0 + 1e-12 * 150) << "rolling " << static_cast<int>(rm) << " seed " << seed;
}

bool long_run() { return std::getenv("HDZ_STRESS_SCALE") != nullptr; }

}  // namespace

// The CI version: one seed other than the DEM suite's (5, held 2000 steps there), held twice as
// long. The long version below holds both models and three seeds for 0.48 s.
TEST(Stress, SettledPileHoldsWithoutDriftEpsd2) {
  HoldResult r;
  settle_and_hold(RollingModel::epsd2, 23, 20000, scaled(4000), &r);  // 0.48 s settled, 0.096 s held
  expect_holds(RollingModel::epsd2, 23, r);
}

// CDT as SPEC defines it (LIGGGHTS' cdt: a constant torque mu_r R* k_n delta against the relative
// spin) does not hold a pile at rest: the torque flips with the sign of the tiny relative spin and
// the pile creeps. LIGGGHTS creeps the same (docs/stress.md, "CDT against LIGGGHTS"): this test holds
// the state hdz's seed-5 pile had at the start of its hold (written with hdz's LIGGGHTS data-file
// writer, tests/stress/data/cdt_pile) for 20000 steps, as LIGGGHTS held the same file (read_data;
// contact history empty in both), and compares the creep with LIGGGHTS'. LIGGGHTS (3.8.0, one
// process): largest drift 8.443e-5 m, 26 grains beyond 20 um. hdz measured 8.500e-5 m and 26 at one
// and at two threads, 0.7 % apart (over 21 seeds, each from its own hold-start file, the two codes
// agree within 2.0 %, median 0.08 %: their rounding, and LIGGGHTS' lever arm r - delta/2 at the
// walls). Bound 3 %: 1.5 times the worst of the 21, four times this one's. A rolling friction 5 % off
// moves this drift by 4 %, 10 % off by 7-15 % (measured), so a torque 5 % off fails.
TEST(Stress, CdtPileCreepsAsLiggghtsFromTheSameState) {
  io::GrainImportOptions opt;
  opt.format = io::GrainFileFormat::lammps_data;
  opt.type_to_material = {{1, 0}};
  DemSolver s(pile_params(RollingModel::cdt),
              to_host_grains(
                  io::import_grains(std::string(HDZ_STRESS_TEST_DATA) + "/cdt_pile/hold_start.data", opt)));
  ASSERT_EQ(s.n_grains(), 150);
  HoldResult r;
  hold(s, 20000, &r);
  print_hold(RollingModel::cdt, "5 (LIGGGHTS: 8.443e-05 m, 26)", 20000 * s.params().dt, r);
  constexpr double lig_drift = 8.443e-5;
  constexpr int lig_beyond = 26;
  EXPECT_NEAR(r.drift, lig_drift, 0.03 * lig_drift);
  EXPECT_NEAR(r.beyond, lig_beyond, 2);  // 26 in both; 25-28 with mu_r changed by up to 10 %
}

// The long version (scripts/stress_long.sh; skipped unless HDZ_STRESS_SCALE is set: 4 s at one
// thread, 7 s at two on a quiet machine, 29 s on a loaded one): 0.48 s settled, 0.48 s held, both rolling
// models, seeds 5, 11, 23. EPSD2 holds every pile to the 20 um bound (measured 1e-10 - 5e-8 m).
// CDT creeps as LIGGGHTS' CDT does (docs/stress.md, perf/compare_liggghts/run_pile.sh): the piles
// that LIGGGHTS settles from the same inserted grains and holds as long creep by 5.4e-5 - 4.3e-3 m
// over seeds 1-20 and 23, geometric mean 3.4e-4 m, every one beyond 20 um; hdz's, the same seeds at
// one thread, by 6.3e-5 - 2.1e-3 m, geometric mean 2.8e-4 m. The settling is chaotic (the two
// codes, and hdz at one and at two threads, settle different piles from the same grains), so what
// can be compared is the spread over seeds: each of the three creeps beyond the bound (as all 21 of
// LIGGGHTS'), and their geometric mean lies within a factor 10 of LIGGGHTS' (the seed-to-seed
// scatter of log10 drift is 0.5-0.6 in both codes, 0.35 for a mean of three: 10 is 2.8 of that).
// A CDT that held, or a pile that rolled away, fails.
TEST(Stress, SettledPilesHeldLongBothRollingModelsThreeSeeds) {
  if (!long_run()) GTEST_SKIP() << "long test: scripts/stress_long.sh (HDZ_STRESS_SCALE)";
  for (std::uint64_t seed : {5u, 11u, 23u}) {
    HoldResult r;
    settle_and_hold(RollingModel::epsd2, seed, 20000, 20000, &r);
    expect_holds(RollingModel::epsd2, seed, r);
  }
  constexpr double lig_geomean = 3.41e-4;  // LIGGGHTS' CDT piles, seeds 1-20 and 23 [m]
  double log_sum = 0;
  for (std::uint64_t seed : {5u, 11u, 23u}) {
    HoldResult r;
    settle_and_hold(RollingModel::cdt, seed, 20000, 20000, &r);
    EXPECT_GT(r.drift, kDriftBound) << "CDT held seed " << seed << ": LIGGGHTS' CDT creeps in every seed";
    log_sum += std::log(r.drift);
  }
  const double geomean = std::exp(log_sum / 3);
  std::printf("pile rolling 1: geometric mean of the largest drifts %.3e m (LIGGGHTS %.3e m)\n", geomean,
              lig_geomean);
  EXPECT_GT(geomean, lig_geomean / 10);
  EXPECT_LT(geomean, lig_geomean * 10);
}

namespace {
// The reference materials (70 GPa grains, 700 GPa walls, e = 0.4) at the reference step 5e-7 s,
// no gravity, a bed at z = 0.
DemParams reference_params() {
  DemParams p = DemParams::reference();
  p.dt = 5e-7;
  p.gravity = Vec3{0, 0, 0};
  p.skin = 0.002;
  p.walls = {WallSpec::plane("bed", {0, 0, 0}, {0, 0, 1})};
  return p;
}
HostGrains spheres(const std::vector<std::pair<Vec3, double>>& xr, const std::vector<Vec3>& v) {
  const int n = static_cast<int>(xr.size());
  HostGrains g(n, "stress");
  g.n_owned = n;
  for (int i = 0; i < n; ++i) {
    store3(g.x, i, xr[i].first);
    store3(g.v, i, v[i]);
    g.r(i) = xr[i].second;
    g.m(i) = 2650 * 4.0 / 3.0 * M_PI * std::pow(xr[i].second, 3);
    g.gid(i) = i;
  }
  return g;
}
}  // namespace

// Size ratio 6: a 12 mm grain hits a 2 mm grain resting on the bed at 1 m/s, at the reference
// stiffness and step (0.23 of the small grain's Rayleigh time). The small grain is squeezed
// between the big one and the 700 GPa bed: it must stay above the bed (its centre never behind
// it), the contacts stay within the overlap bound, the pair is found by the list across the size
// ratio (the big grain rebounds: its velocity reverses), and no energy is gained.
TEST(Stress, SizeRatioSixAtTheReferenceStiffnessAndStep) {
  const double rs = 0.002, rb = 0.012;
  DemSolver s(reference_params(), spheres({{{0.05, 0.05, rs}, rs}, {{0.05, 0.05, 2 * rs + rb + 1e-5}, rb}},
                                          {{0, 0, 0}, {0, 0, -1.0}}));
  const double e0 = s.energies().kinetic_translational;
  double ovl = 0;
  std::string why;
  for (int k = 0; k < 400; ++k) {  // 2 ms: the impact lasts about 0.1 ms
    s.run(10);
    ovl = std::max(ovl, s.max_overlap_ratio());
    ASSERT_TRUE(healthy(s, &why)) << "step " << s.step_count() << ": " << why;
  }
  auto v = Kokkos::create_mirror_view_and_copy(HostSpace(), s.grains().v);
  auto gid = Kokkos::create_mirror_view_and_copy(HostSpace(), s.grains().gid);
  const int big = gid(0) == 1 ? 0 : 1;
  const double e1 = s.energies().kinetic_translational + s.energies().kinetic_rotational;
  std::printf("size ratio 6: largest overlap %.3g r, big grain rebounds at %.3g m/s, KE %.3e -> %.3e J\n",
              ovl, v(big, 2), e0, e1);
  EXPECT_GT(v(big, 2), 0.0) << "the big grain went through the small one";
  EXPECT_LE(e1, e0 * (1 + 1e-9));
  EXPECT_EQ(s.n_grains(), 2);
}

namespace {
// A grain of radius r dropped at v0 on the bed: the restitution and the largest overlap / r.
std::pair<double, double> wall_impact(double r, double v0, double dt) {
  DemParams p = reference_params();
  p.dt = dt;
  DemSolver s(p, spheres({{{0.05, 0.05, r + 1e-6}, r}}, {{0, 0, -v0}}));
  double ovl = 0;
  for (int k = 0; k < 200000; ++k) {
    s.step();
    ovl = std::max(ovl, s.max_overlap_ratio());
    auto v = Kokkos::create_mirror_view_and_copy(HostSpace(), s.grains().v);
    if (v(0, 2) > 0 && s.n_wall_contacts() == 0) break;
  }
  EXPECT_TRUE(healthy(s));
  auto v = Kokkos::create_mirror_view_and_copy(HostSpace(), s.grains().v);
  return {v(0, 2) / v0, ovl};
}
}  // namespace

// 700 GPa walls against 70 GPa grains at the reference step: a 2 mm grain (the stiffest contact of
// the reference PSD) on the bed at 0.1, 1 and 5 m/s, resolved by 17-58 steps of 5e-7 s. The
// restitution is the set e = 0.4 within 3 %, and restitution and largest overlap are those of a
// step 20 times finer within 3 % (the reference step's own error; the sampled overlap misses the
// peak by at most (omega dt)^2 / 8 ~ 1 %).
TEST(Stress, StiffWallsAgainstGrainsAtTheReferenceStep) {
  for (double v0 : {0.1, 1.0, 5.0}) {
    const auto [e, ovl] = wall_impact(0.002, v0, 5e-7);
    const auto [e_fine, ovl_fine] = wall_impact(0.002, v0, 2.5e-8);
    std::printf("wall impact at %.1f m/s: e = %.4f (fine step %.4f), overlap %.4g r (fine step %.4g r)\n", v0,
                e, e_fine, ovl, ovl_fine);
    EXPECT_NEAR(e, 0.4, 0.4 * 0.03) << v0;
    EXPECT_NEAR(e, e_fine, 0.03 * e_fine) << v0;
    EXPECT_NEAR(ovl, ovl_fine, 0.03 * ovl_fine) << v0;
  }
}

// Slurry at rest in a closed box (a lid at the top), under vertical gravity: the hydrostatic state
// is exact, so any velocity is a spurious current of the discretisation (the density jump at the
// interface, the projection's tolerance). Bound: 1e-4 m/s, at which the slurry would move 1 % of a
// cell (1 cm) in one second; measured far below it (printed). Over 2000 fluid steps at the
// stable step (10^4 and more in the long script).
TEST(Stress, SlurryAtRestInAClosedBoxStaysAtRest) {
  cfd::FluidParams fp;
  fp.n[0] = 16, fp.n[1] = 1, fp.n[2] = 16;
  fp.length[0] = 0.16, fp.length[1] = 0.01, fp.length[2] = 0.16;
  fp.periodic_y = true;
  fp.top_open = false;
  fp.gravity[0] = 0, fp.gravity[1] = 0, fp.gravity[2] = -9.81;
  cfd::FluidSolver fl(fp);
  cfd::Box box;
  box.hi[0] = 0.16, box.hi[1] = 0.01, box.hi[2] = 0.08;
  fl.set_slurry_box(box);
  const double v0 = fl.slurry_volume();
  const long long n = scaled(2000);
  double umax = 0;
  for (long long k = 0; k < n; ++k) {
    fl.step(fl.stable_dt());
    if (k % 100 == 99) umax = std::max(umax, fl.max_speed());
  }
  umax = std::max(umax, fl.max_speed());
  std::printf("slurry at rest: %lld steps (%.3g s), largest speed %.3e m/s, volume change %.2e\n", n,
              fl.time(), umax, fl.slurry_volume() / v0 - 1);
  EXPECT_LT(umax, 1e-4);
  EXPECT_NEAR(fl.slurry_volume(), v0, 1e-9 * v0);  // the VOF conserves the slurry (round-off)
}

namespace {
std::string tmpdir(const std::string& name) { return hdz::test_files::scratch_dir("hdz_stress_", name); }
}  // namespace

// Grains conserved to the grain: 60 grains fired down the channel at 3-5 m/s over the barrier-less
// bed run out past the outflow plane; at every thermo row, grains inside + grains removed = 60 (no
// grain lost, none counted twice), and at the end the survivors' ids are distinct and from the
// start's. The run's own health check runs throughout (a blow-up fails the run).
TEST(Stress, GrainsConservedToTheGrainThroughTheOutflow) {
  const std::string dir = tmpdir("outflow");
  {
    std::ofstream csv(dir + "/grains.csv");
    csv << "id, type, x, y, z, vx, vy, vz, wx, wy, wz, radius, density\n";
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(0, 1);
    int id = 1;
    for (int k = 0; k < 3; ++k)
      for (int j = 0; j < 4; ++j)
        for (int i = 0; i < 5; ++i)
          csv << id++ << ", 1, " << 0.01 + 0.01 * i << ", " << 0.01 + 0.01 * j << ", " << 0.005 + 0.01 * k
              << ", " << 3 + 2 * u(rng) << ", 0, 0, 0, 0, 0, 0.004, 2650\n";
  }
  std::ofstream(dir + "/outflow.toml") << R"(
[scene]
name = "outflow"
[sample]
method = "import"
file = "grains.csv"
type_materials = [0]
[grains]
youngs_modulus = 7e7
[geometry]
sample_length = 0.06
width = 0.05
sample_height = 0.04
barrier = false
barrier_x = 0.2
outflow_length = 0.05
[dem]
timestep = 4e-5
[analysis]
enabled = false
[run]
end_time = 0.1
thermo_interval = 100
checkpoint_interval = 0
)";
  RunOptions o;
  o.progress = 0;
  o.quiet = true;
  o.output_dir = dir + "/out";
  auto res = Simulation(Scene::from_file(dir + "/outflow.toml"), o).run();
  ASSERT_EQ(res.exit_code, 0) << res.blowup;
  io::H5File f(res.output_file, io::H5File::Mode::read);
  const auto inside = f.read_doubles("/thermo/grains"), removed = f.read_doubles("/thermo/grains_removed");
  ASSERT_EQ(inside.size(), removed.size());
  ASSERT_GT(inside.size(), 10u);
  for (size_t k = 0; k < inside.size(); ++k) EXPECT_EQ(inside[k] + removed[k], 60) << "row " << k;
  EXPECT_GT(removed.back(), 30) << "the grains did not run out: the test would not test the outflow";
  const auto c = read_checkpoint(res.checkpoint_file);
  std::set<std::int64_t> ids;
  for (int i = 0; i < c.dem.grains.n_owned; ++i) {
    const auto id = c.dem.grains.gid(i);
    EXPECT_TRUE(id >= 1 && id <= 60) << id;
    EXPECT_TRUE(ids.insert(id).second) << "grain " << id << " twice";
  }
  EXPECT_EQ(static_cast<double>(ids.size()) + removed.back(), 60);
  std::printf("outflow: %zu rows, %g inside and %g removed at the end\n", inside.size(), inside.back(),
              removed.back());
}

namespace {
// Eight 4 mm grains (2650 kg/m^3) at rest, 2 cm apart, in the middle of a closed 10 cm box of
// fluid (1 cm cells) under vertical gravity, coupled every 10 DEM steps of 1e-4 s for `t` seconds;
// returns the largest drop of a grain [m] and checks the state at every exchange.
double suspended_drop(const cfd::FluidParams& fp, double t) {
  auto prm = dem::test::two_material_params(7e7, 0.3, 2650, 7e8, 0.3, 0.4, 0.5, 0.0, 1e-4);
  prm.gravity = Vec3{0, 0, -9.81};
  std::vector<dem::test::Sphere> sp;
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 2; ++i)
        sp.push_back({Vec3{0.04 + 0.02 * i, 0.04 + 0.02 * j, 0.04 + 0.02 * k}, Vec3{}, Vec3{}, 0.004, 2650});
  dem::DemSolver dem(prm, dem::test::make_grains(sp));
  coupling::CouplingParams cp;
  cp.interval = 10;
  coupling::CoupledFluid cf(fp, cp);
  cf.fluid().fill_slurry();
  cf.start(dem);
  const double T = cp.interval * prm.dt;
  const HealthCheck check{HealthLimits{}};
  const auto z0 = by_gid(dem);
  const int n_ex = static_cast<int>(std::llround(t / T));
  for (int e = 0; e < n_ex; ++e) {
    for (int s = 0; s < cp.interval; ++s) dem.step();
    cf.exchange(dem, T);
    EXPECT_TRUE(check.run(HealthCheck::Phase::exchange, dem, &cf, T, dem.step_count()).ok());
  }
  EXPECT_TRUE(healthy(dem));
  double drop = 0;
  for (auto& [id, x] : by_gid(dem)) drop = std::max(drop, z0.at(id).z - x.z);
  EXPECT_EQ(dem.n_grains(), 8);
  return drop;
}
cfd::FluidParams closed_box() {
  cfd::FluidParams fp;
  fp.n[0] = fp.n[1] = fp.n[2] = 10;
  fp.length[0] = fp.length[1] = fp.length[2] = 0.1;
  fp.top_open = false;
  fp.gravity[0] = 0, fp.gravity[1] = 0, fp.gravity[2] = -9.81;
  return fp;
}
}  // namespace

// Grains suspended in the slurry at rest (SPEC's Herschel-Bulkley slurry: tau0 = 180 Pa,
// 1600 kg/m^3) stay suspended: their net weight per area, (rho_s - rho_f) g 4 r / 3 = 55 Pa, is far
// below the yield stress, and at the capped viscosity (16 000 Pa s) Stokes settling is 2.3 um/s,
// 0.2 um in 0.1 s (10^3 DEM steps, 100 exchanges; longer in the long script). Bound: 1 % of the
// radius (40 um). The same grains in a Newtonian fluid of
// 0.05 Pa s (tau0 = 0) sink at mm/s: the bound is not met there (checked), so the test can fail.
TEST(Stress, GrainsSuspendedInTheSlurryAtRestStaySuspended) {
  const double t = 0.1 * scaled(1);
  const double held = suspended_drop(closed_box(), t);
  auto newtonian = closed_box();
  newtonian.slurry.tau0 = 0.0;
  newtonian.slurry.kappa = 0.05;
  newtonian.slurry.n = 1.0;
  const double sank = suspended_drop(newtonian, 0.1);
  std::printf("suspended: largest drop %.3e m in the slurry over %.3g s, %.3e m in 0.05 Pa s over 0.1 s\n",
              held, t, sank);
  EXPECT_LT(held, 0.01 * 0.004);
  EXPECT_GT(sank, 0.01 * 0.004) << "the control did not sink: the bound tests nothing";
}
