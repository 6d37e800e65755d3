// Regression against LIGGGHTS, force for force (LAMMPS' force-style tests are the model): a 40-grain
// heap that LIGGGHTS moved and wrote with write_data (tests/dem/data/liggghts_forces, README there),
// imported into hdz; the per-grain forces and torques and the energies that LIGGGHTS printed for
// that state (at its setup and 400 steps later) against hdz's, with explicit epsilons.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "perf/compare_liggghts/anchor_params.hpp"
#include "src/dem/grains_from_import.hpp"
#include "src/io/grain_import.hpp"
#include "tests/dem/dem_test_util.hpp"

namespace hdz {
namespace dem {
namespace {

const std::string data_dir = HDZ_DEM_TEST_DATA "/liggghts_forces";

/// One snapshot of forces.dump: per id, x, v, w, f, t.
struct DumpRow {
  std::array<double, 15> q;
};
std::map<long, std::map<long, DumpRow>> read_dump(const std::string& path) {
  std::ifstream in(path);
  std::map<long, std::map<long, DumpRow>> out;
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("ITEM: TIMESTEP", 0) != 0) continue;
    long step = 0, n = 0;
    std::getline(in, line);
    step = std::stol(line);
    std::getline(in, line);  // ITEM: NUMBER OF ATOMS
    std::getline(in, line);
    n = std::stol(line);
    for (int k = 0; k < 5; ++k) std::getline(in, line);  // box (4 lines) and the ATOMS header
    for (long a = 0; a < n; ++a) {
      std::getline(in, line);
      std::istringstream ss(line);
      long id;
      DumpRow r;
      ss >> id;
      for (double& v : r.q) ss >> v;
      out[step][id] = r;
    }
  }
  return out;
}

// The anchor scene's physics (the fixture's physics.in is the anchor's), in the fixture's own
// small box.
DemParams fixture_params() {
  DemParams p = liggghts_anchor_params(/*sort_interval=*/0);
  p.walls = {WallSpec::plane("bed", Vec3{0, 0, 0}, Vec3{0, 0, 1}),
             WallSpec::plane("side1", Vec3{0, 0, 0}, Vec3{0, 1, 0}),
             WallSpec::plane("side2", Vec3{0, 0.04, 0}, Vec3{0, -1, 0}),
             WallSpec::plane("back", Vec3{0, 0, 0}, Vec3{1, 0, 0}),
             WallSpec::plane("front", Vec3{0.06, 0, 0}, Vec3{-1, 0, 0})};
  return p;
}

HostGrains import_state() {
  io::GrainImportOptions opt;
  opt.type_to_material = {{1, 0}};
  return to_host_grains(io::import_grains(data_dir + "/state.data", opt));
}

/// Largest per-grain differences from LIGGGHTS' dump, each on the grain's own scale: force by its
/// weight m g, torque by m g r, position by r, velocity by the largest speed, spin by the largest
/// spin of the snapshot.
struct Differences {
  double force = 0, torque = 0, position = 0, velocity = 0, spin = 0;
  long worst_force_id = 0;
};
Differences compare(const DemSolver& s, const std::map<long, DumpRow>& ref) {
  HostGrains h(s.grains().capacity());
  deep_copy_grains(h, s.grains());
  double vmax = 0, wmax = 0;
  for (const auto& kv : ref) {
    vmax = std::max(vmax, std::hypot(kv.second.q[3], kv.second.q[4], kv.second.q[5]));
    wmax = std::max(wmax, std::hypot(kv.second.q[6], kv.second.q[7], kv.second.q[8]));
  }
  Differences d;
  EXPECT_EQ(static_cast<std::size_t>(h.n_owned), ref.size());
  for (int i = 0; i < h.n_owned; ++i) {
    const auto& q = ref.at(h.gid(i)).q;
    const double mg = h.m(i) * 9.81, r = h.r(i);
    const double df = norm(load3(h.f, i) - Vec3{q[9], q[10], q[11]}) / mg;
    if (df > d.force) d.worst_force_id = h.gid(i);
    d.force = std::max(d.force, df);
    d.torque = std::max(d.torque, norm(load3(h.t, i) - Vec3{q[12], q[13], q[14]}) / (mg * r));
    d.position = std::max(d.position, norm(load3(h.x, i) - Vec3{q[0], q[1], q[2]}) / r);
    d.velocity = std::max(d.velocity, norm(load3(h.v, i) - Vec3{q[3], q[4], q[5]}) / vmax);
    d.spin = std::max(d.spin, norm(load3(h.w, i) - Vec3{q[6], q[7], q[8]}) / wmax);
  }
  return d;
}

/// LIGGGHTS' thermo line of `step` in log.forces: step atoms ke rke.
std::array<double, 2> liggghts_energies(long step) {
  std::ifstream in(data_dir + "/log.forces");
  std::string line;
  bool table = false;
  while (std::getline(in, line)) {
    std::istringstream ss(line);
    std::string first;
    ss >> first;
    if (first == "Step") table = true;
    if (!table || first != std::to_string(step)) continue;
    long atoms;
    std::array<double, 2> e;
    ss >> atoms >> e[0] >> e[1];
    return e;
  }
  ADD_FAILURE() << "no thermo line for step " << step;
  return {0, 0};
}

// Setup forces of the imported state: LIGGGHTS computes them with the springs as stored (zero after
// read_data), so every tangential force is the damping -gamma_t v_t alone (up to 186 m g where a
// grain slides along a wall at an overlap of 3 nm). hdz's first evaluation adds the step's spring
// increment dt v_t to the force without storing it (and then caps that contact on the Coulomb
// cone), so the solver is built with dt = 1e-30 s here, which leaves the force law alone.
// Measured: forces within 3.1e-4 m g, torques 2.1e-4 m g r (of the size LIGGGHTS' lever arm r - delta/2 in
// the contact-point velocity of those damping forces); the energies are the imported ones (1e-16). Bounds
// 5e-4 and 5e-4; a damping, stiffness or rolling coefficient off by 1 % moves them by 1e-2 m g and more.
TEST(LiggghtsForces, SetupForcesAndTorquesOfTheWrittenState) {
  const auto dump = read_dump(data_dir + "/forces.dump");
  auto p = fixture_params();
  p.dt = 1e-30;
  DemSolver s(p, import_state());
  EXPECT_EQ(s.n_contacts(), 41);
  EXPECT_EQ(s.n_wall_contacts(), 33);
  const Differences d = compare(s, dump.at(0));
  const Energies e = s.energies();
  const auto el = liggghts_energies(0);
  std::printf("LIGGGHTS setup: force %.3e m g (grain %ld), torque %.3e m g r; E_t %+.2e, E_r %+.2e\n",
              d.force, d.worst_force_id, d.torque, e.kinetic_translational / el[0] - 1,
              e.kinetic_rotational / el[1] - 1);
  EXPECT_LT(d.force, 5e-4);
  EXPECT_LT(d.torque, 5e-4);
  EXPECT_EQ(d.position, 0.0);
  EXPECT_EQ(d.velocity, 0.0);
  EXPECT_NEAR(e.kinetic_translational / el[0], 1.0, 1e-14);
  EXPECT_NEAR(e.kinetic_rotational / el[1], 1.0, 1e-14);
}

// 400 steps from the written state, started with LIGGGHTS' setup forces (so that the first half
// kick is the same in both codes; see above), at the fixture's dt = 5e-7 s. Measured: forces within
// 3.0e-5 m g, torques 1.05e-4 m g r, positions 6.9e-9 r, velocities 3.3e-7 and spins 4.1e-7 of the
// largest, kinetic energies +7.1e-7 (translational) and -1.3e-6 (rotational). Bounds about twice
// those: 1e-4, 2e-4, 2e-8, 1e-6, 1e-6, 3e-6.
TEST(LiggghtsForces, FourHundredStepsFromTheWrittenState) {
  const auto dump = read_dump(data_dir + "/forces.dump");
  DemSolver s(fixture_params(), import_state());
  {
    auto f = Kokkos::create_mirror_view_and_copy(HostSpace(), s.grains().f);
    auto t = Kokkos::create_mirror_view_and_copy(HostSpace(), s.grains().t);
    auto gid = Kokkos::create_mirror_view_and_copy(HostSpace(), s.grains().gid);
    for (int i = 0; i < s.n_grains(); ++i) {
      const DumpRow& r = dump.at(0).at(gid(i));
      for (int d = 0; d < 3; ++d) {
        f(i, d) = r.q[9 + d];
        t(i, d) = r.q[12 + d];
      }
    }
    Kokkos::deep_copy(s.grains().f, f);
    Kokkos::deep_copy(s.grains().t, t);
  }
  s.run(400);
  const Differences d = compare(s, dump.at(400));
  const Energies e = s.energies();
  const auto el = liggghts_energies(400);
  std::printf(
      "LIGGGHTS after 400 steps: force %.3e m g (grain %ld), torque %.3e m g r, position %.2e r, velocity "
      "%.2e, spin %.2e; E_t %+.2e, E_r %+.2e\n",
      d.force, d.worst_force_id, d.torque, d.position, d.velocity, d.spin,
      e.kinetic_translational / el[0] - 1, e.kinetic_rotational / el[1] - 1);
  EXPECT_LT(d.force, 1e-4);
  EXPECT_LT(d.torque, 2e-4);
  EXPECT_LT(d.position, 2e-8);
  EXPECT_LT(d.velocity, 1e-6);
  EXPECT_LT(d.spin, 1e-6);
  EXPECT_NEAR(e.kinetic_translational / el[0], 1.0, 3e-6);
  EXPECT_NEAR(e.kinetic_rotational / el[1], 1.0, 3e-6);
}

}  // namespace
}  // namespace dem
}  // namespace hdz
