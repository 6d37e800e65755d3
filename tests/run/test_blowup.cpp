// Blow-ups diagnosed, not propagated (src/run/health_check.hpp): each failure the check knows is
// provoked and must be named — a grain whose state is not finite, a contact deeper than the bound,
// a grain through a wall, a fluid that diverged (non-finite, or a CFL the sub-stepping cannot
// absorb) — and a run that meets one stops with exit status 3 and one message, its last good
// checkpoint kept and its output marked as ended by a blow-up. Each test has its healthy control:
// the same state before it was broken passes the check, so the test can fail both ways.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>

#include "src/io/h5file.hpp"
#include "src/run/checkpoint.hpp"
#include "src/run/health_check.hpp"
#include "src/run/simulation.hpp"
#include "tests/run_scenes.hpp"
#include "tests/test_files.hpp"

namespace fs = std::filesystem;
using hdz::HealthCheck;
using hdz::HealthFinding;
using hdz::Vec3;

namespace {

std::string blowup_dir(const std::string& name) { return hdz::test_files::scratch_dir("hdz_blowup_", name); }
using hdz::test_files::read_text;

// Grains of r = 4 mm, 70 MPa, on a bed (z = 0) in a box of side walls; no gravity, no motion.
hdz::dem::DemParams bed_params() {
  hdz::dem::DemParams p;
  p.materials = {hdz::dem::Material{7e7, 0.3, 2650, false}, hdz::dem::Material{7e8, 0.3, 2650, true}};
  p.set_pair(0, 0, 0.4, 0.5, 0.0);
  p.set_pair(0, 1, 0.4, 0.5, 0.0);
  p.set_pair(1, 1, 0.4, 0.5, 0.0);
  p.dt = 1e-6;
  p.gravity = Vec3{0, 0, 0};
  p.walls = {hdz::dem::WallSpec::plane("bed", {0, 0, 0}, {0, 0, 1}),
             hdz::dem::WallSpec::box("barrier", {0.2, -0.01, -0.01}, {0.22, 0.11, 0.05})};
  return p;
}

// Grain k at x (gid 10 + k), at rest.
hdz::HostGrains grains_at(const std::vector<Vec3>& xs) {
  const int n = static_cast<int>(xs.size());
  hdz::HostGrains g(n, "test");
  g.n_owned = n;
  for (int i = 0; i < n; ++i) {
    hdz::store3(g.x, i, xs[i]);
    g.r(i) = 0.004;
    g.m(i) = 2650 * 4.0 / 3.0 * M_PI * 0.004 * 0.004 * 0.004;
    g.gid(i) = 10 + i;
  }
  return g;
}

std::vector<HealthFinding> grain_findings(const hdz::HostGrains& g, double bound = 0.3) {
  hdz::dem::DemSolver dem(bed_params(), g);
  dem.step();  // the list's overlaps are those of a step's force evaluation
  hdz::HealthLimits lim;
  lim.overlap_fraction = bound;
  return HealthCheck(lim).run(HealthCheck::Phase::grains, dem, nullptr, 0, 0).findings;
}

bool names(const HealthFinding& f, std::int64_t gid) {
  return std::find(f.grains.begin(), f.grains.end(), gid) != f.grains.end();
}

}  // namespace

// Three grains apart on the bed (touching it at 1 % of the radius): healthy. Two of them pushed
// 40 % of a radius into each other (bound 30 %), one sunk through the bed, one with a NaN velocity:
// each is named with its finding, and only the broken grains are.
TEST(HealthCheck, NamesTheGrainsOfEachFinding) {
  const std::vector<Vec3> ok = {{0.05, 0.05, 0.00396}, {0.08, 0.05, 0.00396}, {0.11, 0.05, 0.00396}};
  EXPECT_TRUE(grain_findings(grains_at(ok)).empty());

  // grains 10 and 11 overlap 0.4 r (centres 2r - 0.4r apart); grain 12's centre 1 mm below the bed
  auto pushed = ok;
  pushed[1] = {0.05 + 0.0064, 0.05, 0.00396};
  pushed[2] = {0.11, 0.05, -0.001};
  auto f = grain_findings(grains_at(pushed));
  ASSERT_EQ(f.size(), 2u);
  EXPECT_EQ(f[0].check, "grains.walls");
  EXPECT_EQ(f[0].count, 1);
  EXPECT_TRUE(names(f[0], 12));
  EXPECT_NE(f[0].what.find("grain 12 through bed"), std::string::npos) << f[0].what;
  EXPECT_EQ(f[1].check, "grains.overlap");
  EXPECT_TRUE(names(f[1], 10) && names(f[1], 11) && !names(f[1], 12)) << f[1].what;
  EXPECT_NEAR(f[1].value, 0.4, 1e-3);
  // the same overlap under a bound of 0.5 is not a blow-up
  pushed[2] = ok[2];
  EXPECT_TRUE(grain_findings(grains_at(pushed), 0.5).empty());

  // a grain inside the barrier (a box) is through it
  auto boxed = ok;
  boxed[2] = {0.21, 0.05, 0.02};
  f = grain_findings(grains_at(boxed));
  ASSERT_EQ(f.size(), 1u);
  EXPECT_NE(f[0].what.find("grain 12 through barrier"), std::string::npos) << f[0].what;

  auto g = grains_at(ok);
  g.v(1, 2) = std::numeric_limits<double>::quiet_NaN();
  f = grain_findings(g);
  ASSERT_EQ(f.size(), 1u);
  EXPECT_EQ(f[0].check, "grains.finite");
  EXPECT_TRUE(names(f[0], 11) && !names(f[0], 10));
  EXPECT_NE(f[0].what.find("velocity"), std::string::npos) << f[0].what;
}

// A slurry box stepped at its stable step stays healthy; stepped at 200 times it (a fluid made
// unstable), its speed explodes and the check names the cells within 40 steps: a CFL that no
// sub-stepping within the limit absorbs, or values no longer finite. A finite speed that needs
// more sub-steps than allowed is named by its cell as well.
TEST(HealthCheck, AFluidMadeUnstableIsNamedByItsCells) {
  hdz::cfd::FluidParams fp;
  fp.n[0] = 16, fp.n[1] = 1, fp.n[2] = 16;
  fp.length[0] = 0.16, fp.length[1] = 0.01, fp.length[2] = 0.16;
  fp.periodic_y = true;
  hdz::coupling::CouplingParams cp;
  cp.max_substeps = 100;
  hdz::dem::DemSolver dem(bed_params(), grains_at({{0.05, 0.005, 0.1}}));
  auto check = [&](hdz::coupling::CoupledFluid& c, double T) {
    return HealthCheck(hdz::HealthLimits{}).run(HealthCheck::Phase::exchange, dem, &c, T, 0).findings;
  };
  hdz::cfd::Box box;
  box.hi[0] = 0.08, box.hi[1] = 0.01, box.hi[2] = 0.08;
  {
    hdz::coupling::CoupledFluid stable(fp, cp);
    stable.fluid().set_slurry_box(box);
    for (int s = 0; s < 40; ++s) stable.fluid().step(stable.fluid().stable_dt());
    EXPECT_TRUE(check(stable, 1e-3).empty());
  }
  hdz::coupling::CoupledFluid c(fp, cp);
  c.fluid().set_slurry_box(box);
  std::vector<HealthFinding> f;
  int s = 0;
  for (; s < 40 && f.empty(); ++s) {
    c.fluid().step(200 * c.fluid().stable_dt());
    f = check(c, 1e-3);
  }
  ASSERT_FALSE(f.empty()) << "the fluid stepped at 200 times its stable step was not found diverged";
  EXPECT_TRUE(f[0].check == "fluid.finite" || f[0].check == "fluid.cfl") << f[0].check;
  EXPECT_FALSE(f[0].cells.empty() && f[0].what.find("cell (") == std::string::npos) << f[0].what;
  std::printf("unstable fluid found after %d steps: %s: %s\n", s, f[0].check.c_str(), f[0].what.c_str());

  // A finite but far too fast face: the next exchange would need more than 100 sub-steps.
  hdz::coupling::CoupledFluid fast(fp, cp);
  fast.fluid().set_slurry_box(box);
  auto u = fast.fluid().velocity(0);
  Kokkos::deep_copy(Kokkos::subview(u, 5, 0, 3), 500.0);
  f = check(fast, 1e-3);
  ASSERT_EQ(f.size(), 1u);
  EXPECT_EQ(f[0].check, "fluid.cfl");
  ASSERT_EQ(f[0].cells.size(), 1u);
  EXPECT_EQ(f[0].cells[0], (std::array<int, 3>{5, 0, 3}));
  EXPECT_GT(f[0].value, 100);
  EXPECT_TRUE(check(fast, 1e-6).empty()) << "a short exchange absorbs the same speed";
}

namespace {
// 18 grains of r = 4 mm, 70 MPa, stacked in two touching 3 x 3 layers on the bed (imported), and
// `extra` appended to the file; step, checkpoints and end time as given.
std::string stack_scene(const std::string& dir, const std::string& extra = "") {
  std::ofstream csv(dir + "/grains.csv");
  csv << "id, type, x, y, z, vx, vy, vz, wx, wy, wz, radius, density\n";
  int id = 1;
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 3; ++i)
        csv << id++ << ", 1, " << 0.02 + 0.008 * i << ", " << 0.02 + 0.008 * j << ", " << 0.004 + 0.008 * k
            << ", 0, 0, 0, 0, 0, 0, 0.004, 2650\n";
  csv << extra;
  return R"(
[scene]
name = "stack"
[sample]
method = "import"
file = "grains.csv"
type_materials = [0]
[grains]
youngs_modulus = 7e7
[geometry]
sample_length = 0.1
width = 0.1
sample_height = 0.05
barrier_x = 0.3
[dem]
force_timestep = true
[run]
end_time = 0.05
checkpoint_interval = 0
)";
}
}  // namespace

// The stack at 1e-3 s, 7.4 Rayleigh times (forced): the contacts' linearised frequency under the
// grains' weight is about 3.7e3 rad/s, so the step is beyond Verlet's stability (omega dt < 2) and
// the oscillation about rest grows by an order of magnitude a step. With a checkpoint due at every
// step, the run stops at the first step whose state fails the check: the checkpoint on disk is of
// the step before, healthy and readable; the output ends marked; the summary says a blow-up. The
// same stack at 1e-4 s (omega dt = 0.37) finishes healthy.
TEST(Simulation, TooLargeAStepStopsWithTheLastGoodCheckpointKept) {
  const std::string dir = blowup_dir("dt");
  const std::string text = stack_scene(dir);
  auto scene = [&](const std::string& dt, const std::string& chk = "1e-9") {  // default: every step
    auto s = hdz::Scene::from_string(text, dir + "/stack.toml");
    s.set("dem.timestep", dt);
    s.set("run.checkpoint_interval", chk);
    return s;
  };
  hdz::RunOptions o;
  o.progress = 0;
  o.quiet = true;
  o.output_dir = dir + "/good";
  auto good = hdz::Simulation(scene("1e-4", "0"), o).run();
  EXPECT_TRUE(good.completed);
  EXPECT_EQ(good.exit_code, 0);
  EXPECT_TRUE(good.blowup.empty()) << good.blowup;

  o.output_dir = dir + "/bad";
  auto bad = hdz::Simulation(scene("1e-3"), o).run();
  std::printf("%s\n", bad.blowup.c_str());
  ASSERT_EQ(bad.exit_code, hdz::kExitBlowUp);
  EXPECT_FALSE(bad.completed);
  EXPECT_EQ(bad.blowup.find("blow-up at step " + std::to_string(bad.steps) + " "), 0u) << bad.blowup;
  EXPECT_NE(bad.blowup.find("grains."), std::string::npos) << bad.blowup;
  EXPECT_GT(bad.steps, 1);

  // The checkpoint is the last good state: the step before, and it passes the check.
  ASSERT_EQ(bad.checkpoint_file, o.output_dir + "/checkpoint.h5");
  const auto c = hdz::read_checkpoint(bad.checkpoint_file);
  EXPECT_EQ(c.dem.step, bad.steps - 1);
  const auto prm = hdz::resolve(scene("1e-3"));
  hdz::dem::DemSolver dem(prm.dem.params, c.dem.grains);
  dem.restore(c.dem);
  hdz::HealthLimits lim;
  lim.overlap_fraction = prm.run.blowup_overlap;
  EXPECT_TRUE(HealthCheck(lim).run(HealthCheck::Phase::grains, dem, nullptr, 0, c.dem.step).ok());

  // The output: readable, not renamed, marked; the summary says the same.
  EXPECT_FALSE(fs::exists(o.output_dir + "/stack.h5"));
  hdz::io::H5File out(o.output_dir + "/stack.h5.partial", hdz::io::H5File::Mode::read);
  EXPECT_EQ(out.read_attr_string("/run", "status"), "blow-up");
  EXPECT_EQ(out.read_attr_double("/run", "blowup_step"), bad.steps);
  EXPECT_EQ(out.read_attr_string("/run", "blowup"), bad.blowup);
  const std::string summary = read_text(bad.summary_file);
  EXPECT_NE(summary.find("\"status\": \"blow-up\""), std::string::npos) << summary;
}

// A grain fired at 300 m/s into the bed from 0.5 mm above it (imported with its velocity) among
// grains at rest: it crosses the bed in two steps of 1e-5 s, whatever the wall's force. With the
// overlap bound set out of the way (5 radii) and a check at every step (a thermo row each), the
// walls' check names it, through the driver, with exit status 3 and one error line. The same grain
// at 1 m/s bounces (a contact of 0.33 ms) and the run finishes.
TEST(Driver, AGrainFiredIntoAWallStopsTheRunWithStatus3) {
  const std::string dir = blowup_dir("fired");
  auto run = [&](const std::string& vz) {
    hdz::run_scenes::fired_scene(dir, vz);
    const std::string cmd = std::string(HDZ_DRIVER_PATH) + " run " + dir + "/fired.toml --out " + dir +
                            "/out --no-progress --quiet >" + dir + "/log.txt 2>&1";
    return WEXITSTATUS(std::system(cmd.c_str()));
  };
  EXPECT_EQ(run("-1"), 0) << read_text(dir + "/log.txt");
  ASSERT_EQ(run("-300"), 3) << read_text(dir + "/log.txt");
  const std::string log = read_text(dir + "/log.txt");
  const auto at = log.find("hdz: error: blow-up at step ");
  ASSERT_NE(at, std::string::npos) << log;
  EXPECT_EQ(log.find("hdz: error:", at + 1), std::string::npos) << "more than one error line:\n" << log;
  const std::string line = log.substr(at, log.find('\n', at) - at);
  EXPECT_NE(line.find("grains.walls: 1 grain(s) through a wall: grain 7 through bed"), std::string::npos)
      << line;
  EXPECT_NE(line.find("no checkpoint had been written"), std::string::npos) << line;
}

// The extension point: a check added to a phase runs after the built-in one, sees the context
// (here the DEM's grain count and the exchange duration) and turns the run's state into a blow-up
// with its own finding; it does not run in the other phase.
TEST(HealthCheck, AnAddedCheckRunsInItsPhaseAndItsFindingIsTheBlowUp) {
  hdz::dem::DemSolver dem(bed_params(), grains_at({{0.05, 0.05, 0.00396}}));
  HealthCheck hc{hdz::HealthLimits{}};
  int calls = 0;
  hc.add(HealthCheck::Phase::exchange, "coupling.drag_stiffness",
         [&](const hdz::HealthContext& c, std::vector<HealthFinding>& out) {
           ++calls;
           if (c.exchange_duration < 1e-3) return;
           HealthFinding f;
           f.check = "coupling.drag_stiffness";
           f.what = std::to_string(c.dem.n_grains()) + " grain(s) with K above the bound";
           f.grains = {10};
           out.push_back(f);
         });
  EXPECT_EQ(hc.names(HealthCheck::Phase::exchange),
            (std::vector<std::string>{"fluid.state", "coupling.drag_stiffness"}));
  EXPECT_NO_THROW(hc.require(HealthCheck::Phase::grains, dem, nullptr, 1.0, 7));
  EXPECT_EQ(calls, 0);
  EXPECT_NO_THROW(hc.require(HealthCheck::Phase::exchange, dem, nullptr, 1e-4, 7));
  try {
    hc.require(HealthCheck::Phase::exchange, dem, nullptr, 1e-2, 7);
    ADD_FAILURE() << "no blow-up";
  } catch (const hdz::BlowUp& b) {
    EXPECT_EQ(std::string(b.what()),
              "blow-up at step 7 (t = 0 s): coupling.drag_stiffness: 1 grain(s) with K "
              "above the bound");
    EXPECT_EQ(b.report.findings.at(0).grains, (std::vector<std::int64_t>{10}));
  }
  EXPECT_EQ(calls, 2);
}
