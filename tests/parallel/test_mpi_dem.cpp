// The decomposed DEM against the undecomposed one, on however many ranks mpirun gave (ctest runs
// 1, 2 and 3): a dam break that flows along x through the cuts, so that grains migrate, the halo
// changes and the cuts are rebalanced. Every rank also runs the whole sample alone (the
// reference); the sums compared are over all ranks.
#include <gtest/gtest.h>
#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <map>
#include <set>
#include <vector>

#include "src/analysis/in_situ_analysis.hpp"
#include "src/dem/dem_solver.hpp"
#include "src/dem/deposition.hpp"
#include "src/parallel/mpi_decomposition.hpp"

namespace hdz {
namespace {
using dem::DemParams;
using dem::DemSolver;

int n_ranks() {
  int p = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &p);
  return p;
}

DemParams dam_break_params() {
  DemParams p;
  p.materials = {dem::Material{5e7, 0.3, 2650, false}, dem::Material{5e8, 0.3, 2650, true}};
  p.set_pair(0, 0, 0.3, 0.5, 0.1);
  p.set_pair(0, 1, 0.3, 0.5, 0.1);
  p.set_pair(1, 1, 0.3, 0.5, 0.1);
  p.dt = 0.1 * dem::rayleigh_time(0.002, 2650, 5e7, 0.3);
  const double a = 30.0 * M_PI / 180.0;
  p.gravity = Vec3{9.81 * std::sin(a), 0, -9.81 * std::cos(a)};
  p.skin = 0.001;
  p.sort_interval = 50;
  p.rolling = dem::RollingModel::epsd2;  // rolling springs to carry too
  p.walls = {
      dem::WallSpec::plane("bed", {0, 0, 0}, {0, 0, 1}), dem::WallSpec::plane("x0", {0, 0, 0}, {1, 0, 0}),
      dem::WallSpec::plane("y0", {0, 0, 0}, {0, 1, 0}), dem::WallSpec::plane("y1", {0, 0.03, 0}, {0, -1, 0})};
  return p;
}

// A column of 1,200 grains of 2 and 3 mm (30 / 70 % by mass), inserted at random in a 6 x 3 cm
// box and settled behind a gate under vertical gravity (12,000 steps, the same on every rank); then
// the gate goes, the bed tilts to 30 degrees (gravity along +x and -z) and the grains get a push
// of 1 m/s downslope: a dense collapse that runs out along x through every cut.
HostGrains dam_break_grains(std::uint64_t seed) {
  dem::DepositionParams dp;
  dp.lo = Vec3{0, 0, 0};
  dp.hi = Vec3{0.06, 0.03, 0.06};
  dp.radii = {0.002, 0.003};
  dp.mass_fractions = {0.3, 0.7};
  dp.n_grains = 1200;
  dp.seed = seed;
  DemParams p = dam_break_params();
  p.gravity = Vec3{0, 0, -9.81};
  p.walls.push_back(dem::WallSpec::plane("gate", {0.06, 0, 0}, {-1, 0, 0}));
  DemSolver settle(p, dem::random_insertion(dp, 0.09));
  settle.run(12000);
  HostGrains g(settle.grains().capacity());
  deep_copy_grains(g, settle.grains());
  for (int i = 0; i < g.n_owned; ++i) {
    g.v(i, 0) += 1.0;
    for (int d = 0; d < 3; ++d) g.f(i, d) = g.t(i, d) = 0;
  }
  return g;
}

double rel(double a, double b) { return std::abs(a - b) / std::max(std::abs(b), 1e-300); }

bool root() {
  int r = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &r);
  return r == 0;
}

// Every rank's values, concatenated in rank order, on every rank.
std::vector<double> allgather(const std::vector<double>& mine) {
  const int P = n_ranks();
  std::vector<int> counts(P), displs(P);
  int len = static_cast<int>(mine.size());
  MPI_Allgather(&len, 1, MPI_INT, counts.data(), 1, MPI_INT, MPI_COMM_WORLD);
  int tot = 0;
  for (int q = 0; q < P; ++q) {
    displs[q] = tot;
    tot += counts[q];
  }
  std::vector<double> all(tot);
  MPI_Allgatherv(mine.data(), len, MPI_DOUBLE, all.data(), counts.data(), displs.data(), MPI_DOUBLE,
                 MPI_COMM_WORLD);
  return all;
}

struct GrainRow {
  Vec3 x, v, w;
};

// Every rank's owned grains, gathered on every rank by id.
std::map<long, GrainRow> gather_by_gid(const DemSolver& s) {
  HostGrains h(s.grains().capacity());
  deep_copy_grains(h, s.grains());
  const int n = h.n_owned;
  std::vector<double> mine(10 * static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    mine[10 * i] = static_cast<double>(h.gid(i));
    for (int d = 0; d < 3; ++d) {
      mine[10 * i + 1 + d] = h.x(i, d);
      mine[10 * i + 4 + d] = h.v(i, d);
      mine[10 * i + 7 + d] = h.w(i, d);
    }
  }
  const std::vector<double> all = allgather(mine);
  const int tot = static_cast<int>(all.size());
  std::map<long, GrainRow> out;
  for (int k = 0; k + 10 <= tot; k += 10) {
    const long id = static_cast<long>(all[k]);
    EXPECT_EQ(out.count(id), 0u) << "grain " << id << " owned twice";
    out[id] = GrainRow{{all[k + 1], all[k + 2], all[k + 3]},
                       {all[k + 4], all[k + 5], all[k + 6]},
                       {all[k + 7], all[k + 8], all[k + 9]}};
  }
  return out;
}

// The springs of every pair in touch by grain ids, (lo, hi) -> spring of lo relative to hi,
// over all ranks (a pair that spans two ranks is listed on both, with the same spring).
std::map<std::pair<long, long>, Vec3> springs_by_gid(const DemSolver& s) {
  const auto& L = s.neighbor_list();
  auto off = Kokkos::create_mirror_view_and_copy(HostSpace(), L.offsets);
  auto nb = Kokkos::create_mirror_view_and_copy(HostSpace(), L.neighbors);
  auto sh = Kokkos::create_mirror_view_and_copy(HostSpace(), L.shear);
  auto ov = Kokkos::create_mirror_view_and_copy(HostSpace(), L.overlap);
  auto gid = Kokkos::create_mirror_view_and_copy(HostSpace(), s.grains().gid);
  std::vector<double> mine;
  for (int i = 0; i < L.n; ++i)
    for (int q = off(i); q < off(i + 1); ++q) {
      if (ov(q) <= 0) continue;
      long a = gid(i), b = gid(nb(q));
      double sg = 1;
      if (a > b) {
        std::swap(a, b);
        sg = -1;
      }
      mine.insert(mine.end(), {double(a), double(b), sg * sh(q, 0), sg * sh(q, 1), sg * sh(q, 2)});
    }
  const std::vector<double> all = allgather(mine);
  const int tot = static_cast<int>(all.size());
  std::map<std::pair<long, long>, Vec3> out;
  for (int k = 0; k + 5 <= tot; k += 5)
    out[{static_cast<long>(all[k]), static_cast<long>(all[k + 1])}] =
        Vec3{all[k + 2], all[k + 3], all[k + 4]};
  return out;
}

TEST(DecomposedDem, DamBreakAgreesWithOneRankAndLosesNoGrain) {
  const int P = n_ranks();
  const HostGrains grains = dam_break_grains(3);
  const int N = grains.n_owned;
  ASSERT_EQ(N, 1200);
  const DemParams p = dam_break_params();

  DemSolver ref(p, grains);  // the whole sample, undecomposed, on every rank
  DemSolver dist(p, grains);
  // A control: the same sample in the reverse order on one rank. Its difference from `ref` is what
  // the order of the force sums alone makes of this flow in 1000 steps.
  HostGrains reversed(grains.capacity());
  {
    HostGrains tmp(grains.capacity());
    deep_copy_grains(tmp, grains);
    deep_copy_grains(reversed, grains);
    for_each_grain_field([&](const GrainField&, auto get) {
      auto& dst = get(reversed);
      const auto& src = get(tmp);
      for (int i = 0; i < N; ++i) {
        if constexpr (std::decay_t<decltype(dst)>::rank == 1)
          dst(i) = src(N - 1 - i);
        else
          for (int k = 0; k < static_cast<int>(dst.extent(1)); ++k) dst(i, k) = src(N - 1 - i, k);
      }
    });
  }
  DemSolver ctl(p, reversed);
  parallel::DecompositionOptions opt;
  opt.rebalance_min_steps = 200;  // the run-out unbalances the slabs: rebalance during the test
  opt.log = false;
  auto dec = std::make_shared<parallel::MpiDecomposition>(MPI_COMM_WORLD, opt);
  dist.set_decomposition(dec);

  std::set<long> ever_moved;  // grains that changed owner at least once
  std::map<long, int> owner0;
  {
    HostGrains h(dist.grains().capacity());
    deep_copy_grains(h, dist.grains());
    std::vector<int> mine(N, -1), all(N);
    for (int i = 0; i < h.n_owned; ++i) mine[h.gid(i)] = dec->rank();
    MPI_Allreduce(mine.data(), all.data(), N, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
    for (int k = 0; k < N; ++k) owner0[k] = all[k];
  }
  for (int block = 0; block < 10; ++block) {
    ref.run(100);
    dist.run(100);
    // No grain lost or duplicated: the owned counts sum to N and every id is owned once.
    double n_sum = dist.n_grains();
    dec->sum_over_ranks(&n_sum, 1);
    EXPECT_EQ(static_cast<int>(n_sum), N) << "after " << dist.step_count() << " steps";
    const auto rows = gather_by_gid(dist);
    EXPECT_EQ(static_cast<int>(rows.size()), N);
    HostGrains h(dist.grains().capacity());
    deep_copy_grains(h, dist.grains());
    std::vector<int> mine(N, -1), all(N);
    for (int i = 0; i < h.n_owned; ++i) mine[h.gid(i)] = dec->rank();
    MPI_Allreduce(mine.data(), all.data(), N, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
    for (int k = 0; k < N; ++k)
      if (all[k] != owner0[k]) ever_moved.insert(k);
    ctl.run(100);
    if (std::getenv("HDZ_TEST_DIAG")) {
      HostGrains hr(ref.grains().capacity()), hc(ctl.grains().capacity());
      deep_copy_grains(hr, ref.grains());
      deep_copy_grains(hc, ctl.grains());
      std::map<long, Vec3> xc;
      for (int i = 0; i < hc.n_owned; ++i) xc[hc.gid(i)] = load3(hc.x, i);
      double wd = 0, wc = 0;
      for (int i = 0; i < hr.n_owned; ++i) {
        wd = std::max(wd, norm(rows.at(hr.gid(i)).x - load3(hr.x, i)));
        wc = std::max(wc, norm(xc.at(hr.gid(i)) - load3(hr.x, i)));
      }
      auto e = dist.energies();
      double s3[3] = {e.kinetic_translational, e.kinetic_rotational, e.potential};
      dec->sum_over_ranks(s3, 3);
      const auto er = ref.energies(), ec = ctl.energies();
      if (root())
        std::printf(
            "step %lld: decomposed - one rank %.3e m, KE %.2e %.2e; re-sorted control - one rank %.3e m, KE "
            "%.2e %.2e\n",
            (long long)dist.step_count(), wd, rel(s3[0], er.kinetic_translational),
            rel(s3[1], er.kinetic_rotational), wc, rel(ec.kinetic_translational, er.kinetic_translational),
            rel(ec.kinetic_rotational, er.kinetic_rotational));
    }
  }
  ASSERT_EQ(dist.step_count(), 1000);

  // The kinetic energies after 1000 steps: the same to 1e-9 relative (only the order of the
  // force sums differs between the local and the whole sample's list; 1 against 2 threads on one
  // rank differ by about as much).
  auto e = dist.energies();
  double s[3] = {e.kinetic_translational, e.kinetic_rotational, e.potential};
  dec->sum_over_ranks(s, 3);
  const auto er = ref.energies();
  const auto ec = ctl.energies();
  if (root())
    std::printf("one rank, the sample in reverse order: E_kt rel %.2e, E_kr rel %.2e\n",
                rel(ec.kinetic_translational, er.kinetic_translational),
                rel(ec.kinetic_rotational, er.kinetic_rotational));
  if (root())
    std::printf(
        "ranks %d: E_kt %.15e (one rank %.15e, rel %.2e), E_kr %.15e (rel %.2e); %d rebalances, "
        "%zu grains changed owner\n",
        P, s[0], er.kinetic_translational, rel(s[0], er.kinetic_translational), s[1],
        rel(s[1], er.kinetic_rotational), dec->n_rebalances(), ever_moved.size());
  EXPECT_LT(rel(s[0], er.kinetic_translational), 1e-9);
  EXPECT_LT(rel(s[1], er.kinetic_rotational), 1e-9);
  EXPECT_LT(rel(s[2], er.potential), 1e-9);
  EXPECT_GT(s[0], 1e-4);  // it does flow
  // The dissipated energies (the half-step count: per pair and per wall contact) summed over
  // the ranks: each spanning pair's losses counted once.
  const auto dd = dist.dissipated(), dr = ref.dissipated();
  double ds[3] = {dd.normal, dd.sliding, dd.rolling};
  dec->sum_over_ranks(ds, 3);
  EXPECT_LT(rel(ds[0], dr.normal), 1e-9);
  EXPECT_LT(rel(ds[1], dr.sliding), 1e-9);
  EXPECT_LT(rel(ds[2], dr.rolling), 1e-9);
  if (root())
    std::printf(
        "ranks %d: dissipated normal %.9e (one rank %.9e), sliding %.9e (%.9e), rolling %.9e (%.9e)\n", P,
        ds[0], dr.normal, ds[1], dr.sliding, ds[2], dr.rolling);
  // The pair reductions summed over the ranks count each spanning pair once.
  const auto el = dist.elastic_energy(), elr = ref.elastic_energy();
  double es[4] = {el.normal, el.tangential, el.rolling, static_cast<double>(dist.n_contacts())};
  dec->sum_over_ranks(es, 4);
  EXPECT_LT(rel(es[0], elr.normal), 1e-9);
  EXPECT_LT(rel(es[1], elr.tangential), 1e-6);  // springs near zero: differences of round-off size
  EXPECT_LT(rel(es[2], elr.rolling), 1e-6);
  EXPECT_EQ(static_cast<int>(es[3]), ref.n_contacts());
  EXPECT_LT(rel(dec->max_over_ranks(dist.max_overlap_ratio()), ref.max_overlap_ratio()), 1e-6);
  if (root())
    std::printf(
        "ranks %d: elastic energy normal %.6e (one rank %.6e), tangential %.6e (%.6e), contacts %d (%d)\n", P,
        es[0], elr.normal, es[1], elr.tangential, static_cast<int>(es[3]), ref.n_contacts());

  // Positions grain by grain.
  const auto rows = gather_by_gid(dist);
  HostGrains hr(ref.grains().capacity());
  deep_copy_grains(hr, ref.grains());
  double worst = 0;
  for (int i = 0; i < hr.n_owned; ++i) {
    auto it = rows.find(hr.gid(i));
    ASSERT_NE(it, rows.end());
    worst = std::max(worst, norm(it->second.x - load3(hr.x, i)));
  }
  EXPECT_LT(worst, 1e-9 * 0.002) << "largest position difference [m]";

  // The springs: every pair in touch in the reference is in touch in the decomposed run with the
  // same tangential spring, those of grains that changed owner included.
  const auto sr = springs_by_gid(ref);
  const auto sd = springs_by_gid(dist);
  int moved_pairs = 0, checked = 0;
  double worst_spring = 0, scale = 0;
  for (const auto& kv : sr) scale = std::max(scale, norm(kv.second));
  for (const auto& kv : sr) {
    auto it = sd.find(kv.first);
    EXPECT_NE(it, sd.end()) << "pair " << kv.first.first << "-" << kv.first.second << " lost";
    if (it == sd.end()) continue;
    ++checked;
    worst_spring = std::max(worst_spring, norm(it->second - kv.second));
    if (ever_moved.count(kv.first.first) || ever_moved.count(kv.first.second)) ++moved_pairs;
  }
  EXPECT_EQ(sd.size(), sr.size());
  EXPECT_LT(worst_spring, 1e-6 * scale);
  if (root())
    std::printf(
        "ranks %d: %d pairs in touch, %d of them with a grain that changed owner; largest spring "
        "difference %.2e of the largest spring\n",
        P, checked, moved_pairs, scale > 0 ? worst_spring / scale : 0.0);
  if (P > 1) {
    EXPECT_GT(static_cast<int>(ever_moved.size()), 20);  // the test does exercise migration
    EXPECT_GT(moved_pairs, 20);
    EXPECT_GE(dec->n_rebalances(), 1);
  }
}

// A grain rolling without slip down a 10 degree bed, across every cut (fixed at 3 and 4 cm): its
// static friction, (2/7) m g sin(theta), is the bed contact's tangential spring. Lost at a
// migration, the spring would restart from zero and the grain's x force would jump by that much.
// Its force is compared step by step with the same grain on one rank.
TEST(DecomposedDem, RollingGrainKeepsItsWallSpringAcrossTheCuts) {
  const int P = n_ranks();
  DemParams p;
  p.materials = {dem::Material{5e7, 0.3, 2650, false}, dem::Material{5e8, 0.3, 2650, true}};
  p.set_pair(0, 0, 0.3, 0.5, 0.0);
  p.set_pair(0, 1, 0.3, 0.5, 0.0);
  p.set_pair(1, 1, 0.3, 0.5, 0.0);
  const double R = 0.003, theta = 10.0 * M_PI / 180.0, g = 9.81;
  p.dt = 0.1 * dem::rayleigh_time(R, 2650, 5e7, 0.3);
  p.gravity = Vec3{g * std::sin(theta), 0, -g * std::cos(theta)};
  p.skin = 0.001;
  p.walls = {dem::WallSpec::plane("bed", {0, 0, 0}, {0, 0, 1})};
  HostGrains one(1, "rolling");
  one.n_owned = 1;
  store3(one.x, 0, Vec3{0.02, 0.01, R});
  store3(one.v, 0, Vec3{0.3, 0, 0});
  store3(one.w, 0, Vec3{0, 0.3 / R, 0});  // rolling: the contact point at rest
  one.r(0) = R;
  one.m(0) = 2650 * 4.0 / 3.0 * M_PI * R * R * R;
  one.mat(0) = 0;
  one.gid(0) = 0;
  DemSolver ref(p, one), dist(p, one);
  parallel::DecompositionOptions opt;
  for (int k = 1; k < P; ++k) opt.fixed_cuts.push_back(0.02 + 0.01 * k);
  auto dec = std::make_shared<parallel::MpiDecomposition>(MPI_COMM_WORLD, opt);
  dist.set_decomposition(dec);
  const double Ft = 2.0 / 7.0 * one.m(0) * g * std::sin(theta);
  double worst_diff = 0, worst_jump = 0, last = 0;
  std::set<int> owners;
  int steps = 0;
  while (steps < 40000) {
    ref.step();
    dist.step();
    ++steps;
    auto fr = Kokkos::create_mirror_view_and_copy(HostSpace(), ref.grains().f);
    auto fd = Kokkos::create_mirror_view_and_copy(HostSpace(), dist.grains().f);
    double row[2] = {dist.n_grains() == 1 ? fd(0, 0) : 0.0, dist.n_grains() == 1 ? 1.0 * dec->rank() : 0.0};
    dec->sum_over_ranks(row, 2);
    owners.insert(static_cast<int>(row[1]));
    if (steps > 2000) {  // past the landing's normal transient
      worst_diff = std::max(worst_diff, std::abs(row[0] - fr(0, 0)));
      worst_jump = std::max(worst_jump, std::abs(row[0] - last));
    }
    last = row[0];
    auto xr = Kokkos::create_mirror_view_and_copy(HostSpace(), ref.grains().x);
    if (xr(0, 0) > 0.02 + 0.01 * P) break;  // past the last cut
  }
  if (root())
    std::printf(
        "ranks %d: rolling grain over %d steps, owners %zu; x force %.6e N against (5/7) m g sin = "
        "%.6e N; largest difference from one rank %.2e N, largest step-to-step change %.2e N "
        "(the spring %.3e N)\n",
        P, steps, owners.size(), last, 5.0 / 7.0 * one.m(0) * g * std::sin(theta), worst_diff, worst_jump,
        Ft);
  EXPECT_EQ(static_cast<int>(owners.size()), P);                             // it did cross every cut
  EXPECT_LT(worst_diff, 1e-9 * Ft);                                          // the same force as on one rank
  EXPECT_LT(worst_jump, 1e-2 * Ft);                                          // and continuous: no spring lost
  EXPECT_NEAR(last, 5.0 / 7.0 * one.m(0) * g * std::sin(theta), 0.02 * Ft);  // rolling, not sliding
}

// Each rank's checkpoint of a decomposed run, taken after 300 steps (between rebalances and
// migrations), resumes to the same bits as the run that went on.
TEST(DecomposedDem, ResumesFromItsCheckpointBitForBit) {
  const HostGrains grains = dam_break_grains(7);
  const DemParams p = dam_break_params();
  parallel::DecompositionOptions opt;
  opt.rebalance_min_steps = 100;
  opt.log = false;
  DemSolver a(p, grains);
  a.set_decomposition(std::make_shared<parallel::MpiDecomposition>(MPI_COMM_WORLD, opt));
  a.run(300);
  const dem::DemCheckpoint c = a.save();
  a.run(300);
  DemSolver b(p, grains);  // built anew, then this rank's part of the checkpoint
  b.restore(c, std::make_shared<parallel::MpiDecomposition>(MPI_COMM_WORLD, opt));
  EXPECT_EQ(b.step_count(), 300);
  b.run(300);
  const auto ra = gather_by_gid(a), rb = gather_by_gid(b);
  ASSERT_EQ(ra.size(), rb.size());
  int differ = 0;
  for (const auto& kv : ra) differ += std::memcmp(&kv.second, &rb.at(kv.first), sizeof(GrainRow)) != 0;
  EXPECT_EQ(differ, 0);
  const auto ea = a.energies(), eb = b.energies();
  EXPECT_EQ(std::memcmp(&ea, &eb, sizeof ea), 0);
  const auto* da = dynamic_cast<const parallel::MpiDecomposition*>(a.decomposition());
  const auto* db = dynamic_cast<const parallel::MpiDecomposition*>(b.decomposition());
  ASSERT_TRUE(da && db);
  EXPECT_EQ(da->cuts(), db->cuts());
  EXPECT_EQ(da->n_rebalances(), db->n_rebalances());
  if (n_ranks() > 1) EXPECT_GT(da->grains_migrated(), 0);  // migration happened after the checkpoint too
  // A checkpoint of rank r of P is refused elsewhere (the decomposition checks it).
  if (n_ranks() == 1) {
    auto bad = c;
    bad.decomposition[0] = 2;  // written "by 2 ranks"
    DemSolver z(p, grains);
    EXPECT_THROW(z.restore(bad, std::make_shared<parallel::MpiDecomposition>(MPI_COMM_WORLD, opt)),
                 std::runtime_error);
  }
}

// The in-situ analysis of a decomposed run (each rank its grains and rows, reduced over the ranks)
// against the analysis of the whole sample on one rank: the same maps to round-off.
TEST(DecomposedDem, AnalysisFrameEqualsTheOneRankFrame) {
  const HostGrains grains = dam_break_grains(3);
  const DemParams p = dam_break_params();
  DemSolver ref(p, grains), dist(p, grains);
  parallel::DecompositionOptions opt;
  opt.log = false;
  auto dec = std::make_shared<parallel::MpiDecomposition>(MPI_COMM_WORLD, opt);
  dist.set_decomposition(dec);
  ref.run(300);
  dist.run(300);
  analysis::AnalysisGeometry geom;
  geom.x_B = 0.08;
  geom.H_B = 0.03;
  geom.W_B = 0.01;
  geom.W = 0.03;
  geom.theta_deg = 30;
  geom.x_gauge = 0.04;
  analysis::AnalysisParams ap;
  ap.window = 0.006;
  ap.map_upstream = 0.08;
  analysis::InSituAnalysis a1(geom, ap, 0.0), a2(geom, ap, 0.0);
  a2.set_rank_reduction(dec.get());
  const analysis::AnalysisFrame f1 = a1.compute(ref.grains(), ref.contacts(), ref.time(), ref.step_count());
  const analysis::AnalysisFrame f2 =
      a2.compute(dist.grains(), dist.contacts(), dist.time(), dist.step_count());
  // Largest difference relative to the largest magnitude of each field; NaNs (empty windows) must match.
  auto compare = [](const char* name, const std::vector<double>& a, const std::vector<double>& b) {
    ASSERT_EQ(a.size(), b.size()) << name;
    double scale = 0, worst = 0;
    int nan_mismatch = 0, finite = 0;
    for (std::size_t k = 0; k < a.size(); ++k) {
      if (std::isnan(a[k]) || std::isnan(b[k])) {
        nan_mismatch += std::isnan(a[k]) != std::isnan(b[k]);
        continue;
      }
      ++finite;
      scale = std::max(scale, std::abs(a[k]));
      worst = std::max(worst, std::abs(a[k] - b[k]));
    }
    EXPECT_EQ(nan_mismatch, 0) << name;
    EXPECT_LE(worst, 1e-9 * scale) << name << ": " << worst << " of " << scale;
    if (root())
      std::printf("  %-14s %5d values, largest difference %.2e of %.3e\n", name, finite, worst, scale);
  };
  if (root())
    std::printf("ranks %d: analysis frame at step %lld against one rank\n", n_ranks(), (long long)f1.step);
  compare("count", f1.count, f2.count);
  compare("T_s", f1.T_s, f2.T_s);
  compare("T_t", f1.T_t, f2.T_t);
  compare("T_r", f1.T_r, f2.T_r);
  compare("phi", f1.phi, f2.phi);
  compare("vx", f1.vx, f2.vx);
  compare("vz", f1.vz, f2.vz);
  compare("fabric_hist", f1.fabric_hist, f2.fabric_hist);
  compare("fabric_tensor", f1.fabric_tensor, f2.fabric_tensor);
  compare("gauge_phi", f1.gauge_phi, f2.gauge_phi);
  compare("gauge_top", f1.gauge_top, f2.gauge_top);
  compare("front_depth", f1.front_depth, f2.front_depth);
  compare("system", {f1.E_kt, f1.E_kr, f1.E_p, f1.mass, f1.n_grains, f1.x_front},
          {f2.E_kt, f2.E_kr, f2.E_p, f2.mass, f2.n_grains, f2.x_front});
  double contacts = 0;
  for (double c : f1.fabric_hist) contacts += c;
  EXPECT_GT(contacts, 50);  // the fabric does see contacts (spanning ones among them on 2+ ranks)
  int occupied = 0;
  for (double c : f1.count) occupied += c >= ap.min_grains;
  EXPECT_GT(occupied, 20);  // and the map has temperatures
}

TEST(DecomposedDem, RepeatsItselfBitForBit) {
  const HostGrains grains = dam_break_grains(5);
  const DemParams p = dam_break_params();
  std::map<long, GrainRow> first;
  for (int run = 0; run < 2; ++run) {
    DemSolver s(p, grains);
    parallel::DecompositionOptions opt;
    opt.rebalance_min_steps = 100;
    opt.log = false;
    s.set_decomposition(std::make_shared<parallel::MpiDecomposition>(MPI_COMM_WORLD, opt));
    s.run(400);
    const auto rows = gather_by_gid(s);
    if (run == 0) {
      first = rows;
      continue;
    }
    ASSERT_EQ(rows.size(), first.size());
    int differ = 0;
    for (const auto& kv : rows) {
      const auto& a = first.at(kv.first);
      differ += std::memcmp(&a, &kv.second, sizeof(GrainRow)) != 0;
    }
    EXPECT_EQ(differ, 0);
  }
}

}  // namespace
}  // namespace hdz
