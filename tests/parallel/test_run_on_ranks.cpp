// hdz run under mpirun: the driver on two ranks against the driver on one, as a user runs it.
// Two ranks give the one-rank run's rows to round-off (only the order of the force sums differs)
// and write one output, one summary and a checkpoint file per rank; a run stopped on two ranks
// and resumed on two ends bit for bit where the uninterrupted two-rank run ends; what is not
// decomposed yet (the cfdem scheme) is refused before any work, with one line; a checkpoint of
// one rank count is not resumed on another; a wet run on two ranks gives the one-rank run.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

#include "src/io/h5file.hpp"
#include "tests/run_scenes.hpp"
#include "tests/test_files.hpp"

namespace fs = std::filesystem;

namespace {
// The run tests' tiny scene (216 soft grains collapsing from a lattice, re-sorted often), 1000
// steps: the slabs' cut falls inside the collapsing lattice, grains cross it and contacts span it.
std::string tiny_1000_steps() {
  std::string s = hdz::run_scenes::kTiny;
  auto swap = [&](const std::string& from, const std::string& to) {
    s.replace(s.find(from), from.size(), to);
  };
  swap("end_time = 0.02", "end_time = 0.01");
  swap("thermo_interval = 100", "thermo_interval = 50");
  return s;
}
const std::string kScene = tiny_1000_steps();

std::string tmpdir(const std::string& name) { return hdz::test_files::scratch_dir("hdz_ranks_", name); }
std::string slurp(const std::string& path) { return hdz::test_files::read_text(path); }
using hdz::run_scenes::json_value;

// One rank per core's share of the machine: one thread each, as the parallel tests run.
const std::string kEnv =
    "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMP_NUM_THREADS=1 OMP_PROC_BIND=false ";

// The driver's exit status for `args`, on `np` ranks (0: without mpirun), with more environment
// `env` ("NAME=value "); its output in `log`.
int hdz_run(int np, const std::string& args, const std::string& log, const std::string& env = "") {
  std::string cmd = kEnv + env;
  if (np > 0)
    cmd += std::string(HDZ_MPIEXEC) + " -np " + std::to_string(np) + " --oversubscribe --bind-to none ";
  cmd += std::string(HDZ_DRIVER_PATH) + " run " + args + " --no-progress >" + log + " 2>&1";
  const int st = std::system(cmd.c_str());
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

std::string scene_file(const std::string& dir, const std::string& text) {
  const std::string p = dir + "/tiny.toml";
  std::ofstream(p) << text;
  return p;
}

double rel(double a, double b) { return std::abs(a - b) / std::max(std::abs(b), 1e-300); }

int count_of(const std::string& text, const std::string& what) {
  int n = 0;
  for (auto p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}
}  // namespace

TEST(RunOnRanks, TwoRanksGiveTheOneRankRunAndResumeBitForBit) {
  const std::string base = tmpdir("two");
  const std::string scene = scene_file(base, kScene);
  const std::string one = base + "/one", two = base + "/two", split = base + "/split";
  ASSERT_EQ(hdz_run(0, scene + " --out " + one, base + "/one.log"), 0) << slurp(base + "/one.log");
  ASSERT_EQ(hdz_run(2, scene + " --out " + two, base + "/two.log"), 0) << slurp(base + "/two.log");

  // Rank 0 speaks and writes: one header, one output, one summary; a checkpoint per rank.
  const std::string log = slurp(base + "/two.log");
  EXPECT_EQ(count_of(log, "hdz: 2 ranks: the grains cut into slabs"), 1) << log;
  EXPECT_EQ(count_of(log, "threads on each of 2 MPI ranks"), 1) << log;
  EXPECT_TRUE(fs::exists(two + "/tiny.h5"));
  EXPECT_FALSE(fs::exists(two + "/tiny.h5.partial"));
  EXPECT_TRUE(fs::exists(two + "/checkpoint.rank0of2.h5"));
  EXPECT_TRUE(fs::exists(two + "/checkpoint.rank1of2.h5"));
  EXPECT_FALSE(fs::exists(two + "/checkpoint.h5"));
  EXPECT_FALSE(fs::exists(two + "/checkpoint.rank0of2.h5.new"));
  EXPECT_EQ(json_value(two + "/summary.json", "mpi_ranks"), "2");
  EXPECT_EQ(json_value(two + "/summary.json", "n_grains"), "216");

  // The rows of the whole system, the same as on one rank to round-off: the thermo rows and the
  // analysis's series (its frames reduced over the ranks). 1e-9 relative: the decomposed DEM's
  // own test (test_mpi_dem.cpp) bounds the energies by it over 1000 steps; 1 against 2 threads
  // on one rank differ by about as much.
  hdz::io::H5File a(one + "/tiny.h5", hdz::io::H5File::Mode::read);
  hdz::io::H5File b(two + "/tiny.h5", hdz::io::H5File::Mode::read);
  ASSERT_EQ(a.read_doubles("/thermo/step"), b.read_doubles("/thermo/step"));  // each row once
  EXPECT_EQ(a.read_doubles("/thermo/grains"), b.read_doubles("/thermo/grains"));
  double worst = 0;
  for (const char* ds : {"/thermo/E_kt", "/thermo/E_kr", "/timeseries/E_kt", "/timeseries/Ts_max"}) {
    ASSERT_TRUE(b.exists(ds)) << ds;
    const auto va = a.read_doubles(ds), vb = b.read_doubles(ds);
    ASSERT_EQ(va.size(), vb.size()) << ds;
    double w = 0;
    for (size_t i = 0; i < va.size(); ++i) {
      if (std::isnan(va[i]) || std::isnan(vb[i])) {
        EXPECT_EQ(std::isnan(va[i]), std::isnan(vb[i])) << ds << "[" << i << "]";
        continue;
      }
      w = std::max(w, rel(vb[i], va[i]));
    }
    std::printf("  %-18s %3zu rows, largest relative difference 2 ranks - 1 rank %.2e\n", ds, va.size(), w);
    EXPECT_LT(w, 1e-9) << ds;
    worst = std::max(worst, w);
  }
  const auto ekt = a.read_doubles("/thermo/E_kt");
  EXPECT_GT(ekt.back(), 1e-6);  // the lattice does collapse: there is motion to compare

  // Stopped on two ranks at a step that is no multiple of anything periodic, resumed on two.
  EXPECT_EQ(hdz_run(2, scene + " --out " + split + " --stop-after 377", base + "/split1.log"), 130)
      << slurp(base + "/split1.log");
  EXPECT_TRUE(fs::exists(split + "/tiny.h5.partial"));
  EXPECT_NE(slurp(base + "/split1.log").find("mpirun -np 2 hdz run"), std::string::npos)
      << "the resume command names the ranks";
  ASSERT_EQ(hdz_run(2, scene + " --out " + split + " --resume", base + "/split2.log"), 0)
      << slurp(base + "/split2.log");
  const std::string h2 = json_value(two + "/summary.json", "state_hash");
  EXPECT_EQ(h2.size(), 18u);  // "0123456789abcdef" with its quotes
  EXPECT_EQ(json_value(split + "/summary.json", "state_hash"), h2) << "resumed on two ranks differs";
  hdz::io::H5File c(split + "/tiny.h5", hdz::io::H5File::Mode::read);
  EXPECT_EQ(c.read_doubles("/thermo/step"), b.read_doubles("/thermo/step"));
  EXPECT_EQ(c.read_doubles("/thermo/E_kt"), b.read_doubles("/thermo/E_kt"));
  EXPECT_EQ(c.read_doubles("/timeseries/E_kt"), b.read_doubles("/timeseries/E_kt"));

  // Twice on two ranks: the same state hash (deterministic for a rank and thread count).
  ASSERT_EQ(hdz_run(2, scene + " --out " + base + "/again", base + "/again.log"), 0);
  EXPECT_EQ(json_value(base + "/again/summary.json", "state_hash"), h2);

  // A two-rank checkpoint is not resumed on one rank (nor the other way round).
  EXPECT_NE(hdz_run(0, scene + " --out " + two + " --resume", base + "/wrong.log"), 0);
  EXPECT_NE(slurp(base + "/wrong.log").find("checkpoint.rank"), std::string::npos)
      << slurp(base + "/wrong.log");
  EXPECT_NE(hdz_run(2, scene + " --out " + one + " --resume", base + "/wrong2.log"), 0);
  EXPECT_NE(slurp(base + "/wrong2.log").find("rank"), std::string::npos) << slurp(base + "/wrong2.log");
}

// Twenty grains sliding at 1 m/s through the slurry of the sample box, across the cut between
// the two ranks' slabs: grains migrate between exchanges and take their drag state with them.
const char* kWetScene = R"(
[scene]
name = "wet"
[sample]
method = "import"
file = "grains.csv"
type_materials = [0]
[grains]
youngs_modulus = 7e7
[geometry]
sample_length = 0.1
width = 0.1
sample_height = 0.03
barrier_x = 0.4
[dem]
timestep = 1e-5
[run]
end_time = 0.02
thermo_interval = 100
checkpoint_interval = 0
[fluid]
enabled = true
cell_size = 0.01
coupling_interval = 50
)";

std::string wet_scene(const std::string& dir, const std::string& extra = "") {
  std::ofstream csv(dir + "/grains.csv");
  csv << "id, type, x, y, z, vx, vy, vz, wx, wy, wz, radius, density\n";
  for (int i = 0, id = 1; i < 10; ++i)
    for (int j = 0; j < 2; ++j, ++id)
      csv << id << ", 1, " << 0.01 + 0.009 * i << ", " << 0.03 + 0.04 * j
          << ", 0.0041, 1.0, 0, 0, 0, 0, 0, 0.004, 2650\n";
  const std::string p = dir + "/wet.toml";
  std::ofstream(p) << kWetScene << extra;
  return p;
}

// The coupled run on two ranks: each rank's grains deposit on the whole grid, the deposits are
// summed over the ranks, each rank steps the same fluid and reads it at its own grains. Against
// one rank, 40 exchanges: the energies and the exchange's series within 1e-7 relative. The
// fluid's iterative solves stop at relative residuals of 1e-8 (viscous) and 1e-9 (pressure), so
// deposits that differ in their last bits (summed in another order) move the answer by about
// that much: measured 3.8e-9 (E_kt), 1.4e-9 (K_max). With the migrating grains' drag state
// dropped instead of carried (checked once by hand), E_kt differed by 0.15. Stopped and resumed
// on two ranks: bit for bit.
TEST(RunOnRanks, WetRunOnTwoRanksGivesTheOneRankRunAndResumesBitForBit) {
  const std::string base = tmpdir("wet");
  const std::string scene = wet_scene(base);
  const std::string one = base + "/one", two = base + "/two", split = base + "/split";
  ASSERT_EQ(hdz_run(0, scene + " --out " + one + " --quiet", base + "/one.log"), 0)
      << slurp(base + "/one.log");
  ASSERT_EQ(hdz_run(2, scene + " --out " + two + " --quiet", base + "/two.log"), 0)
      << slurp(base + "/two.log");
  const std::string migrated = json_value(two + "/summary.json", "mpi_grains_migrated");
  ASSERT_FALSE(migrated.empty());
  EXPECT_GT(std::stod(migrated), 0) << "no grain crossed the cut: the drag state's carry is not exercised";
  hdz::io::H5File a(one + "/wet.h5", hdz::io::H5File::Mode::read);
  hdz::io::H5File b(two + "/wet.h5", hdz::io::H5File::Mode::read);
  ASSERT_EQ(a.read_doubles("/thermo/step"), b.read_doubles("/thermo/step"));
  ASSERT_EQ(a.read_doubles("/fluid/series/time"), b.read_doubles("/fluid/series/time"));  // each row once
  for (const char* ds : {"/thermo/E_kt", "/fluid/series/K_max", "/fluid/series/held_mass",
                         "/fluid/series/slurry_volume", "/fluid/series/front"}) {
    const auto va = a.read_doubles(ds), vb = b.read_doubles(ds);
    ASSERT_EQ(va.size(), vb.size()) << ds;
    double w = 0;
    for (size_t i = 0; i < va.size(); ++i) w = std::max(w, rel(vb[i], va[i]));
    std::printf("  %-28s %3zu rows, largest relative difference 2 ranks - 1 rank %.2e\n", ds, va.size(), w);
    EXPECT_LT(w, 1e-7) << ds;
  }
  EXPECT_GT(a.read_doubles("/fluid/series/K_max").back(), 1.0);  // the drag does act
  const double wa = std::stod(json_value(one + "/summary.json", "fluid_work_on_grains_J"));
  const double wb = std::stod(json_value(two + "/summary.json", "fluid_work_on_grains_J"));
  EXPECT_LT(rel(wb, wa), 1e-7) << "the fluid's work, summed over the ranks";

  EXPECT_EQ(hdz_run(2, scene + " --out " + split + " --quiet --stop-after 777", base + "/s1.log"), 130);
  ASSERT_EQ(hdz_run(2, scene + " --out " + split + " --quiet --resume", base + "/s2.log"), 0)
      << slurp(base + "/s2.log");
  EXPECT_EQ(json_value(split + "/summary.json", "state_hash"),
            json_value(two + "/summary.json", "state_hash"));
  hdz::io::H5File c(split + "/wet.h5", hdz::io::H5File::Mode::read);
  EXPECT_EQ(c.read_doubles("/fluid/series/K_max"), b.read_doubles("/fluid/series/K_max"));
}

TEST(RunOnRanks, CfdemSchemeIsRefusedBeforeAnyWork) {
  const std::string base = tmpdir("cfdem");
  const std::string scene = wet_scene(base, "coupling_scheme = \"cfdem\"\nmixture_inertia = false\n");
  EXPECT_EQ(hdz_run(2, scene + " --out " + base + "/out", base + "/cfdem.log"), 2);
  const std::string err = slurp(base + "/cfdem.log");
  EXPECT_EQ(count_of(err, "hdz: error:"), 1) << err;  // said once, by rank 0
  EXPECT_NE(err.find("fluid.coupling_scheme"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(base + "/out/wet.h5")) << "nothing written";
}

// A blow-up in one rank's grains stops every rank at the same check: the grain fired through the
// bed (tests/run/test_blowup.cpp's case) lies in rank 1's slab, and rank 0, which prints and
// records the run's end, names it from rank 1's findings; exit status 3, one error line.
TEST(RunOnRanks, ABlowUpOnOneRankStopsEveryRankAndIsNamedByRankZero) {
  const std::string base = tmpdir("blowup");
  hdz::run_scenes::fired_scene(base, "-300");
  EXPECT_EQ(hdz_run(2, base + "/fired.toml --out " + base + "/out --quiet", base + "/log.txt"), 3)
      << slurp(base + "/log.txt");
  const std::string log = slurp(base + "/log.txt");
  EXPECT_EQ(count_of(log, "hdz: error:"), 1) << log;
  const auto at = log.find("hdz: error: blow-up at step ");
  ASSERT_NE(at, std::string::npos) << log;
  const std::string line = log.substr(at, log.find('\n', at) - at);
  EXPECT_NE(line.find("ranks: rank 1 found a blow-up (rank 1: grains.walls: 1 grain(s) through "
                      "a wall: grain 7 through bed"),
            std::string::npos)
      << line;
  EXPECT_EQ(json_value(base + "/out/summary.json", "status"), "\"blow-up\"");
  EXPECT_TRUE(fs::exists(base + "/out/fired.h5.partial"));
}

// A kill between the ranks' renames of a new checkpoint set leaves each rank with the last set's
// file, the new one (".new"), or both. The resume takes the newest step that every rank holds:
// the new set where rank 1 had not renamed yet, the last one where rank 1 had not written its new
// file; either way the run ends where the uninterrupted run ends, bit for bit.
TEST(RunOnRanks, AKillBetweenTheRanksRenamesResumesFromAWholeSet) {
  const std::string base = tmpdir("renames");
  const std::string scene = scene_file(base, kScene);
  const std::string full = base + "/full", a = base + "/a";
  ASSERT_EQ(hdz_run(2, scene + " --out " + full, base + "/full.log"), 0) << slurp(base + "/full.log");
  ASSERT_EQ(hdz_run(2, scene + " --out " + a + " --stop-after 377", base + "/a1.log"), 130);
  const std::string r0 = "/checkpoint.rank0of2.h5", r1 = "/checkpoint.rank1of2.h5";
  fs::copy_file(a + r0, base + "/old0.h5");
  fs::copy_file(a + r1, base + "/old1.h5");
  ASSERT_EQ(hdz_run(2, scene + " --out " + a + " --resume --stop-after 200", base + "/a2.log"), 130);
  // The files as such a kill leaves them, beside the output as it was at step 577.
  auto set_up = [&](const std::string& dir, const std::vector<std::pair<std::string, std::string>>& files) {
    fs::create_directories(dir);
    fs::copy_file(a + "/tiny.h5.partial", dir + "/tiny.h5.partial");
    for (const auto& [from, to] : files) fs::copy_file(from, dir + to);
  };
  const std::string renamed = base + "/renamed", unwritten = base + "/unwritten";
  set_up(renamed, {{a + r0, r0}, {base + "/old1.h5", r1}, {a + r1, r1 + ".new"}});
  set_up(unwritten, {{base + "/old0.h5", r0}, {a + r0, r0 + ".new"}, {base + "/old1.h5", r1}});
  const std::string hash = json_value(full + "/summary.json", "state_hash");
  // (A named vector, not a braced list: nvcc 11.8 cannot deduce the range of the latter.)
  const std::vector<std::pair<std::string, std::string>> cases = {{renamed, "577"}, {unwritten, "377"}};
  for (const auto& [dir, step] : cases) {
    ASSERT_EQ(hdz_run(2, scene + " --out " + dir + " --resume", dir + ".log"), 0) << slurp(dir + ".log");
    const std::string log = slurp(dir + ".log");
    EXPECT_NE(log.find(" at step " + step + "\n"), std::string::npos) << log;
    EXPECT_EQ(json_value(dir + "/summary.json", "state_hash"), hash) << dir;
    EXPECT_FALSE(fs::exists(dir + r0 + ".new") || fs::exists(dir + r1 + ".new")) << "the set is one again";
  }
}

// A hard kill of the ranks (SIGKILL at the start of step 700, every rank) after a checkpoint set
// at step 377: the resume cuts rank 0's output back to the set's rows and ends bit for bit where
// the uninterrupted run ends, each row once.
TEST(RunOnRanks, AHardKillResumesFromTheLastSetBitForBit) {
  const std::string base = tmpdir("kill");
  const std::string scene = scene_file(base, kScene);
  const std::string full = base + "/full", k = base + "/k";
  ASSERT_EQ(hdz_run(2, scene + " --out " + full, base + "/full.log"), 0) << slurp(base + "/full.log");
  ASSERT_EQ(hdz_run(2, scene + " --out " + k + " --stop-after 377", base + "/k1.log"), 130);
  EXPECT_NE(hdz_run(2, scene + " --out " + k + " --resume", base + "/k2.log", "HDZ_TEST_KILL_AT_STEP=700 "),
            0);
  EXPECT_TRUE(fs::exists(k + "/tiny.h5.partial"));
  ASSERT_EQ(hdz_run(2, scene + " --out " + k + " --resume", base + "/k3.log"), 0) << slurp(base + "/k3.log");
  EXPECT_NE(slurp(base + "/k3.log").find(" at step 377\n"), std::string::npos) << slurp(base + "/k3.log");
  EXPECT_EQ(json_value(k + "/summary.json", "state_hash"), json_value(full + "/summary.json", "state_hash"));
  hdz::io::H5File a(full + "/tiny.h5", hdz::io::H5File::Mode::read);
  hdz::io::H5File b(k + "/tiny.h5", hdz::io::H5File::Mode::read);
  EXPECT_EQ(a.read_doubles("/thermo/step"), b.read_doubles("/thermo/step"));
  EXPECT_EQ(a.read_doubles("/timeseries/time"), b.read_doubles("/timeseries/time"));
  EXPECT_EQ(a.read_doubles("/timeseries/E_kt"), b.read_doubles("/timeseries/E_kt"));
}
