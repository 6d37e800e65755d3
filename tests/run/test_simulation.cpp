// Whole runs: checkpoint/resume ends bit for bit where an uninterrupted run ends; a signal
// leaves a checkpoint, a .partial output and an "interrupted" summary, and the run resumed from
// them ends where the uninterrupted one ends; so does a run resumed from one of its periodic
// (wall-clock) checkpoints; bad scenes stop the driver before any work with one clear line.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "src/io/h5file.hpp"
#include "src/run/checkpoint.hpp"
#include "src/run/simulation.hpp"
#include "tests/run_scenes.hpp"
#include "tests/test_files.hpp"

namespace fs = std::filesystem;
using hdz::RunOptions;
using hdz::Scene;
using hdz::Simulation;

namespace {
const char* const kScene = hdz::run_scenes::kTiny;

std::string tmpdir(const std::string& name) { return hdz::test_files::scratch_dir("hdz_test_", name); }
std::string slurp(const std::string& path) { return hdz::test_files::read_text(path); }
using hdz::run_scenes::json_value;
}  // namespace

TEST(Simulation, ResumeFromCheckpointIsBitForBit) {
  RunOptions o;
  o.progress = 0;
  o.quiet = true;
  o.output_dir = tmpdir("full");
  auto full = Simulation(Scene::from_string(kScene, "tiny.toml"), o).run();
  ASSERT_TRUE(full.completed);
  ASSERT_EQ(full.steps, 2000);

  o.output_dir = tmpdir("split");
  o.stop_after_steps = 777;  // not a multiple of anything the run does periodically
  auto first = Simulation(Scene::from_string(kScene, "tiny.toml"), o).run();
  EXPECT_FALSE(first.completed);
  EXPECT_EQ(first.steps, 777);
  EXPECT_TRUE(fs::exists(o.output_dir + "/tiny.h5.partial"));
  EXPECT_FALSE(fs::exists(o.output_dir + "/tiny.h5"));

  o.stop_after_steps = 0;
  o.resume = true;
  auto second = Simulation(Scene::from_string(kScene, "tiny.toml"), o).run();
  ASSERT_TRUE(second.completed);
  EXPECT_EQ(second.steps, 2000);
  EXPECT_EQ(second.state_hash, full.state_hash) << "resumed run differs from the uninterrupted one";
  EXPECT_NE(first.state_hash, full.state_hash);  // the grains did move in between
  // The resumed output holds each thermo row once, as the uninterrupted one does.
  hdz::io::H5File a(full.output_file, hdz::io::H5File::Mode::read);
  hdz::io::H5File b(second.output_file, hdz::io::H5File::Mode::read);
  EXPECT_EQ(a.read_doubles("/thermo/step"), b.read_doubles("/thermo/step"));
  EXPECT_EQ(a.read_doubles("/thermo/E_kt"), b.read_doubles("/thermo/E_kt"));
  // ... and the analysis continues exactly: series and the end-of-run fits.
  for (const char* ds : {"/timeseries/time", "/timeseries/E_kt", "/timeseries/Ts_max", "/timeseries/L_d"}) {
    ASSERT_TRUE(a.exists(ds)) << ds;
    auto va = a.read_doubles(ds), vb = b.read_doubles(ds);
    ASSERT_EQ(va.size(), vb.size()) << ds;
    for (size_t i = 0; i < va.size(); ++i)
      EXPECT_TRUE(va[i] == vb[i] || (std::isnan(va[i]) && std::isnan(vb[i]))) << ds << "[" << i << "]";
  }
  for (const char* key : {"hdz_L_d", "hdz_Ts_max", "flow_t_impact", "energy_closure_rel_max"})
    EXPECT_EQ(json_value(o.output_dir + "/summary.json", key), json_value(full.summary_file, key)) << key;
}

// The tiny scene with the slurry and air (an exchange every 50 steps), fluid fields at `times`.
std::string wet_scene(const std::string& times) {
  return std::string(kScene) + "\n[fluid]\nenabled = true\ncell_size = 0.012\ncoupling_interval = 50\n" +
         "[analysis]\nfield_times = " + times + "\n";
}

// The same tiny scene with the slurry and air: the fluid, the per-grain drag state and the
// exchange counters are part of the checkpoint, so a wet run resumed mid-interval (777 is not a
// multiple of N_c = 50) ends bit for bit where the uninterrupted one ends, fluid series included.
TEST(Simulation, WetResumeFromCheckpointIsBitForBit) {
  const std::string wet = wet_scene("[0.003, 0.012, 0.02]");
  RunOptions o;
  o.progress = 0;
  o.quiet = true;
  o.output_dir = tmpdir("wet_full");
  auto full = Simulation(Scene::from_string(wet, "tiny_wet.toml"), o).run();
  ASSERT_TRUE(full.completed);
  o.output_dir = tmpdir("wet_split");
  o.stop_after_steps = 777;
  auto first = Simulation(Scene::from_string(wet, "tiny_wet.toml"), o).run();
  EXPECT_FALSE(first.completed);
  o.stop_after_steps = 0;
  o.resume = true;
  auto second = Simulation(Scene::from_string(wet, "tiny_wet.toml"), o).run();
  ASSERT_TRUE(second.completed);
  EXPECT_EQ(second.state_hash, full.state_hash) << "resumed wet run differs from the uninterrupted one";
  hdz::io::H5File a(full.output_file, hdz::io::H5File::Mode::read);
  hdz::io::H5File b(second.output_file, hdz::io::H5File::Mode::read);
  for (const char* ds : {"/fluid/series/time", "/fluid/series/slurry_volume", "/fluid/series/front"}) {
    ASSERT_TRUE(a.exists(ds)) << ds;
    EXPECT_EQ(a.read_doubles(ds), b.read_doubles(ds)) << ds;
  }
  EXPECT_EQ(a.read_doubles("/fluid/series/time").size(), 2000u / 50u);
  // The fluid fields at the three field times, once each, at the same steps with and without the
  // interruption (a resumed run wrote the passed field times again at its first exchange), the
  // last one at the end time.
  ASSERT_TRUE(a.exists("/fluid/fields") && b.exists("/fluid/fields"));
  EXPECT_EQ(a.children("/fluid/fields").size(), 3u);
  EXPECT_EQ(a.children("/fluid/fields"), b.children("/fluid/fields"));
  for (const char* key : {"fluid_slurry_volume_m3", "fluid_work_on_grains_J", "hdz_Ts_max"})
    EXPECT_EQ(json_value(o.output_dir + "/summary.json", key), json_value(full.summary_file, key)) << key;
  // The slurry is conserved as the grains displace it: sum eps alpha V plus what drained.
  const double rel = std::stod(json_value(full.summary_file, "fluid_slurry_volume_rel_change"));
  EXPECT_LT(std::fabs(rel), 1e-6) << rel;
}

TEST(Simulation, FieldsAtTheEndTimeAreWrittenThoughNoExchangeOrFrameFallsOnIt) {
  // 1025 steps, an exchange every 50 and an analysis frame every 10: the last exchange is at step
  // 1000 and the last frame at 1020, both short of the end time (and the frame nearest it, 1030,
  // lies beyond the run). The fluid field asked for at the end time is written when the run
  // completes, from the fluid of the last exchange; the grains' snapshot takes the last frame.
  const std::string wet = wet_scene("[0.01025]");
  auto scene = Scene::from_string(wet, "tiny_wet_end.toml");
  scene.set("run.end_time", "0.01025");
  ASSERT_EQ(scene.integer("analysis.interval"), 10);
  RunOptions o;
  o.progress = 0;
  o.quiet = true;
  o.output_dir = tmpdir("wet_end");
  auto r = Simulation(scene, o).run();
  ASSERT_TRUE(r.completed);
  hdz::io::H5File f(r.output_file, hdz::io::H5File::Mode::read);
  ASSERT_TRUE(f.exists("/fluid/fields"));
  EXPECT_EQ(f.children("/fluid/fields"), std::vector<std::string>{"000000001025"});
  ASSERT_TRUE(f.exists("/particles"));
  EXPECT_EQ(f.children("/particles"), std::vector<std::string>{"1020"});
}

TEST(Simulation, TrackedGroupGetsItsPastByDeterministicReplay) {
  RunOptions o;
  o.progress = 0;
  o.quiet = true;
  o.output_dir = tmpdir("plain");
  auto plain = Simulation(Scene::from_string(kScene, "tiny.toml"), o).run();
  auto scene = Scene::from_string(kScene, "tiny.toml");
  scene.set("analysis.tracer_time", "0.012");
  scene.set("analysis.tracer_box", "[0.0, 0.0, 0.0, 0.05, 0.05, 0.03]");
  scene.set("analysis.tracer_history", "0.005");
  scene.set("analysis.tracer_count", "20");
  o.output_dir = tmpdir("tracked");
  auto tracked = Simulation(scene, o).run();
  // The replay retraces the same trajectory: the end state is the untracked run's.
  EXPECT_EQ(tracked.state_hash, plain.state_hash);
  hdz::io::H5File f(tracked.output_file, hdz::io::H5File::Mode::read);
  ASSERT_TRUE(f.exists("/tracers/group"));
  bool found = false;
  for (auto& c : f.children("/tracers/group")) {
    if (!f.is_dataset("/tracers/group/" + c) || f.dims("/tracers/group/" + c).size() != 1) continue;
    // one sample per analysis frame from t_sel - Δ = 0.007 s to the end (0.02 s), every 10 steps
    EXPECT_NEAR(static_cast<double>(f.rows("/tracers/group/" + c)), (0.02 - 0.007) / 1e-4, 1.0) << c;
    found = true;
  }
  EXPECT_TRUE(found);
  // Each thermo row is written once although the replayed steps ran twice.
  hdz::io::H5File g(plain.output_file, hdz::io::H5File::Mode::read);
  EXPECT_EQ(f.read_doubles("/thermo/step"), g.read_doubles("/thermo/step"));
  EXPECT_EQ(f.read_doubles("/timeseries/time"), g.read_doubles("/timeseries/time"));
}

TEST(Simulation, ResumeRefusesOtherPhysics) {
  RunOptions o;
  o.progress = 0;
  o.quiet = true;
  o.output_dir = tmpdir("other");
  o.stop_after_steps = 10;
  Simulation(Scene::from_string(kScene, "tiny.toml"), o).run();
  o.resume = true;
  auto other = Scene::from_string(kScene, "tiny.toml");
  other.set("grains.friction", "0.3");
  EXPECT_THROW(Simulation(other, o), std::runtime_error);
  auto longer = Scene::from_string(kScene, "tiny.toml");
  longer.set("run.end_time", "0.03");  // run control may change
  EXPECT_NO_THROW(Simulation(longer, o));
}

namespace {
// Start the driver on the tiny scene in `dir` for a run far longer than any test waits, with
// `sets` as extra --set overrides; returns its pid.
pid_t start_driver(const std::string& dir, std::vector<std::string> sets) {
  const std::string scene = dir + "/tiny.toml";
  {
    std::ofstream f(scene);
    f << kScene;
  }
  sets.insert(sets.begin(), "run.end_time=100");
  std::vector<std::string> args = {HDZ_DRIVER_PATH, "run", scene};
  for (const auto& kv : sets) {
    args.push_back("--set");
    args.push_back(kv);
  }
  for (const char* a : {"--out", dir.c_str(), "--no-progress", "--quiet"}) args.push_back(a);
  pid_t pid = fork();
  if (pid == 0) {
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(HDZ_DRIVER_PATH, argv.data());
    _exit(127);
  }
  return pid;
}

// Resume the run left in `dir` (its checkpoint at step `from`) up to step from + 250, run the same
// scene uninterrupted to that step, and compare: the end state hash and the thermo series.
void resume_matches_uninterrupted(const std::string& dir, std::int64_t from,
                                  const std::string& chk_interval) {
  const long long end = from + 250;  // 250: not a multiple of the thermo or sort interval
  auto scene = [&] {
    auto s = Scene::from_string(kScene, "tiny.toml");
    s.set("run.end_time", "100");
    s.set("run.max_steps", std::to_string(end));
    s.set("run.checkpoint_interval", chk_interval);
    return s;
  };
  RunOptions o;
  o.progress = 0;
  o.quiet = true;
  o.output_dir = dir;
  o.resume = true;
  auto resumed = Simulation(scene(), o).run();
  ASSERT_TRUE(resumed.completed);
  EXPECT_EQ(resumed.steps, end);
  o.resume = false;
  o.output_dir = tmpdir("uninterrupted");
  auto full = Simulation(scene(), o).run();
  ASSERT_TRUE(full.completed);
  EXPECT_EQ(resumed.state_hash, full.state_hash)
      << "the run resumed at step " << from << " differs from the uninterrupted one at step " << end;
  hdz::io::H5File a(full.output_file, hdz::io::H5File::Mode::read);
  hdz::io::H5File b(resumed.output_file, hdz::io::H5File::Mode::read);
  EXPECT_EQ(a.read_doubles("/thermo/step"), b.read_doubles("/thermo/step"));
  EXPECT_EQ(a.read_doubles("/thermo/E_kt"), b.read_doubles("/thermo/E_kt"));
}
}  // namespace

// SIGTERM: a checkpoint, a .partial output, an "interrupted" summary; the run resumed from what it
// left ends where the uninterrupted run ends (state hash and thermo series).
TEST(Driver, SignalWritesCheckpointAndLeavesPartialOutput) {
  const std::string dir = tmpdir("signal");
  const pid_t pid = start_driver(dir, {});
  ASSERT_GT(pid, 0);
  // Wait until the run has started writing, then interrupt it.
  for (int i = 0; i < 600 && !fs::exists(dir + "/tiny.h5.partial"); ++i) usleep(50000);
  usleep(300000);
  kill(pid, SIGTERM);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 130);
  EXPECT_TRUE(fs::exists(dir + "/checkpoint.h5"));
  EXPECT_FALSE(fs::exists(dir + "/checkpoint.h5.partial"));
  EXPECT_TRUE(fs::exists(dir + "/tiny.h5.partial"));
  EXPECT_FALSE(fs::exists(dir + "/tiny.h5"));
  EXPECT_NE(slurp(dir + "/summary.json").find("\"status\": \"interrupted\""), std::string::npos);
  const std::int64_t at = hdz::read_checkpoint(dir + "/checkpoint.h5").dem.step;
  EXPECT_EQ(json_value(dir + "/summary.json", "steps"), std::to_string(at));
  ASSERT_GT(at, 0);
  {
    // The interrupted file is readable and closed cleanly.
    hdz::io::H5File f(dir + "/tiny.h5", hdz::io::H5File::Mode::read);
    EXPECT_EQ(f.read_attr_string("/scene", "hash").size(), 16u);
  }
  resume_matches_uninterrupted(dir, at, "0");
}

// run.checkpoint_interval is wall time: with 0.05 s the checkpoint of a running driver is seen to
// advance (so it is rewritten periodically, not once); a copy of one such periodic checkpoint,
// put back in place of the one the SIGTERM left, resumes to where the uninterrupted run ends (the
// output rows written after it are cut back on resume). The driver is stopped by SIGTERM, not
// SIGKILL: a run killed outright leaves its HDF5 output unclosed, and resuming then fails to
// reopen it ("HDF5: cannot reopen 'tiny.h5.partial'"), although the checkpoint itself is whole.
TEST(Driver, PeriodicWallClockCheckpointIsWrittenAndResumes) {
  const std::string dir = tmpdir("periodic");
  const std::string chk = dir + "/checkpoint.h5", kept = dir + "/periodic.h5";
  const pid_t pid = start_driver(dir, {"run.checkpoint_interval=0.05"});
  ASSERT_GT(pid, 0);
  std::int64_t first = -1, last = -1;
  for (int i = 0; i < 3000 && (first < 0 || last <= first); ++i) {
    usleep(10000);
    if (!fs::exists(chk)) continue;
    // checkpoint.h5 is only ever replaced by a rename, so what is opened is a whole file.
    fs::copy_file(chk, kept, fs::copy_options::overwrite_existing);
    const std::int64_t s = hdz::read_checkpoint(kept).dem.step;
    (first < 0 ? first : last) = s;
  }
  kill(pid, SIGTERM);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 130);
  ASSERT_GT(first, 0) << "no periodic checkpoint appeared";
  ASSERT_GT(last, first) << "the checkpoint was not rewritten";
  const std::int64_t stopped = hdz::read_checkpoint(chk).dem.step;
  EXPECT_GE(stopped, last);  // the signal's checkpoint is the later one
  fs::rename(kept, chk);
  resume_matches_uninterrupted(dir, last, "0.05");
}

TEST(Driver, BadSceneFailsBeforeAnyWorkWithOneLine) {
  const std::string dir = tmpdir("bad");
  const std::string scene = dir + "/bad.toml";
  {
    std::ofstream f(scene);
    f << "[dem]\ntimestep = 1e-6\nskn = 0.001\n";
  }
  const std::string cmd = std::string(HDZ_DRIVER_PATH) + " check " + scene + " 2>" + dir + "/err.txt";
  int rc = std::system(cmd.c_str());
  EXPECT_EQ(WEXITSTATUS(rc), 2);
  auto err = slurp(dir + "/err.txt");
  EXPECT_NE(err.find("bad.toml:3: unknown key 'dem.skn'; did you mean 'dem.skin'?"), std::string::npos)
      << err;
  const std::string cmd2 =
      std::string(HDZ_DRIVER_PATH) + " run " + dir + "/missing.toml 2>" + dir + "/err2.txt";
  EXPECT_EQ(WEXITSTATUS(std::system(cmd2.c_str())), 2);
  EXPECT_NE(slurp(dir + "/err2.txt").find("cannot open scene file"), std::string::npos);
}

namespace {
// The driver on the tiny scene in `dir` with extra arguments and one environment variable (the
// test hooks HDZ_TEST_KILL_AT_STEP / HDZ_TEST_KILL_IN_CHECKPOINT); returns waitpid's status.
int run_driver(const std::string& dir, std::vector<std::string> args, const char* env = nullptr,
               const char* value = nullptr) {
  const std::string scene = dir + "/tiny.toml";
  std::vector<std::string> argv = {
      HDZ_DRIVER_PATH, "run", scene, "--out", dir, "--no-progress", "--quiet", "--set", "run.end_time=0.003"};
  argv.insert(argv.end(), args.begin(), args.end());
  pid_t pid = fork();
  if (pid == 0) {
    if (env) setenv(env, value, 1);
    if (!std::freopen((dir + "/log.txt").c_str(), "a", stdout)) _exit(126);
    dup2(fileno(stdout), 2);
    std::vector<char*> a;
    for (auto& s : argv) a.push_back(s.data());
    a.push_back(nullptr);
    execv(HDZ_DRIVER_PATH, a.data());
    _exit(127);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  return status;
}

std::string scene_dir(const std::string& name) {
  const std::string dir = tmpdir(name);
  std::ofstream(dir + "/tiny.toml") << kScene;
  return dir;
}
}  // namespace

// A run killed by SIGKILL (no handler runs, nothing is closed) resumes from its last complete
// checkpoint and ends bit for bit where the uninterrupted run ends, with every series whole:
// killed while stepping after a checkpoint, killed inside a checkpoint write (the previous one
// must still be usable), and with an output the kill left unreadable (rebuilt from the checkpoint).
TEST(Driver, HardKillAtAnyPointResumesBitForBit) {
  const std::string ref = scene_dir("kill_ref");
  ASSERT_EQ(run_driver(ref, {}), 0) << slurp(ref + "/log.txt");
  const std::string hash = json_value(ref + "/summary.json", "state_hash");
  ASSERT_EQ(hash.size(), 18u);  // quoted 16 hex digits
  hdz::io::H5File a(ref + "/tiny.h5", hdz::io::H5File::Mode::read);

  struct Case {
    const char* name;
    const char* env;
    const char* value;
    bool damage;  // the output made unreadable before the resume
  };
  // A checkpoint at every step (interval 1 us of wall time): the kill falls right after one.
  for (const Case& k : {Case{"stepping", "HDZ_TEST_KILL_AT_STEP", "170", false},
                        Case{"checkpoint", "HDZ_TEST_KILL_IN_CHECKPOINT", "120", false},
                        Case{"damaged", "HDZ_TEST_KILL_AT_STEP", "170", true}}) {
    SCOPED_TRACE(k.name);
    const std::string dir = scene_dir(std::string("kill_") + k.name);
    const int st = run_driver(dir, {"--set", "run.checkpoint_interval=1e-6"}, k.env, k.value);
    ASSERT_TRUE(WIFSIGNALED(st) && WTERMSIG(st) == SIGKILL) << slurp(dir + "/log.txt");
    ASSERT_TRUE(fs::exists(dir + "/checkpoint.h5"));
    if (std::string(k.env) == "HDZ_TEST_KILL_IN_CHECKPOINT") {
      EXPECT_TRUE(fs::exists(dir + "/checkpoint.h5.partial"));  // the write it was killed in
    }
    {
      // The killed run's output opens for reading as it is (as h5py would open it).
      hdz::io::H5File f(dir + "/tiny.h5", hdz::io::H5File::Mode::read);
      EXPECT_EQ(f.read_attr_string("/scene", "hash").size(), 16u);
    }
    if (k.damage) fs::resize_file(dir + "/tiny.h5.partial", 100);
    ASSERT_EQ(run_driver(dir, {"--resume"}), 0) << slurp(dir + "/log.txt");
    EXPECT_EQ(json_value(dir + "/summary.json", "state_hash"), hash);
    const std::string log = slurp(dir + "/log.txt");
    EXPECT_EQ(log.find("rebuilt from the checkpoint") != std::string::npos, k.damage) << log;
    if (k.damage) {
      EXPECT_TRUE(fs::exists(dir + "/tiny.h5.damaged"));
    }
    hdz::io::H5File b(dir + "/tiny.h5", hdz::io::H5File::Mode::read);
    for (const char* ds : {"/thermo/step", "/thermo/E_kt", "/timeseries/time", "/timeseries/E_kt"}) {
      auto va = a.read_doubles(ds), vb = b.read_doubles(ds);
      ASSERT_EQ(va.size(), vb.size()) << ds;
      for (size_t i = 0; i < va.size(); ++i)
        EXPECT_TRUE(va[i] == vb[i] || (std::isnan(va[i]) && std::isnan(vb[i]))) << ds << "[" << i << "]";
    }
  }
}

// An import scene's grains are the file's (the four grains of tests/io/data/known.csv: radii 2, 4,
// 4 and 6 mm, one reaching z = 0.204 m, far above the 0.05 m sample box): their count, size classes
// and height are what the resolution, `hdz check` and the run see; [grains] size keys are ignored
// with a note instead of refusing the scene by grains the file does not hold.
TEST(Driver, ImportSceneTakesItsGrainsFromTheFile) {
  const std::string dir = tmpdir("import");
  fs::copy_file(std::string(HDZ_IO_DATA_DIR) + "/known.csv", dir + "/known.csv");
  const std::string text = R"(
[scene]
name = "imported"
[sample]
method = "import"
file = "known.csv"
type_materials = [0, 0]
[geometry]
sample_length = 0.1
width = 0.1
sample_height = 0.05
barrier_x = 0.3
[dem]
timestep = 2e-7
[run]
end_time = 2e-4
checkpoint_interval = 0
)";
  const auto p = hdz::resolve(Scene::from_string(text, dir + "/imported.toml"));
  EXPECT_EQ(p.grains.n_grains, 4);
  EXPECT_EQ(p.grains.radii, (std::vector<double>{0.002, 0.004, 0.006}));
  EXPECT_EQ(p.grains.counts, (std::vector<long long>{1, 2, 1}));
  EXPECT_EQ(p.grains.r_min, 0.002);
  EXPECT_EQ(p.grains.r_max, 0.006);
  double sum = 0;
  for (double f : p.grains.mass_fractions) sum += f;
  EXPECT_NEAR(sum, 1.0, 1e-12);
  EXPECT_DOUBLE_EQ(p.sample.loose_fill_height, 0.2 + 0.004);
  EXPECT_GT(p.geometry.top, 0.204);
  for (auto& w : p.warnings) ADD_FAILURE() << w;

  // The keys that refused the scene before are ignored, and said to be.
  const auto q = hdz::resolve(Scene::from_string(
      std::string(text) + "[grains]\ncount = 64013\nradii = [0.01]\n", dir + "/imported.toml"));
  EXPECT_EQ(q.grains.n_grains, 4);
  ASSERT_EQ(q.warnings.size(), 1u);
  EXPECT_NE(q.warnings[0].find("grains.radii, grains.count ignored"), std::string::npos) << q.warnings[0];

  std::ofstream(dir + "/imported.toml") << text;
  const std::string cmd =
      std::string(HDZ_DRIVER_PATH) + " check " + dir + "/imported.toml >" + dir + "/check.txt 2>&1";
  EXPECT_EQ(WEXITSTATUS(std::system(cmd.c_str())), 0) << slurp(dir + "/check.txt");
  const std::string check = slurp(dir + "/check.txt");
  EXPECT_NE(check.find("grains in all: 4 "), std::string::npos) << check;
  EXPECT_NE(check.find("the imported grains reach z = 0.204 m"), std::string::npos) << check;

  RunOptions o;
  o.output_dir = dir + "/run";
  o.quiet = true;
  o.progress = 0;
  auto r = Simulation(Scene::from_string(text, dir + "/imported.toml"), o).run();
  EXPECT_TRUE(r.completed);
  EXPECT_EQ(r.steps, p.run.n_steps);
}

// An output of the earlier format (version-3 superblock, as written with format bounds from 1.10)
// whose writer was killed keeps its "open for writing" flags: HDF5 refuses a plain open, and the
// resume's reopen clears them as h5clear does, keeping what was flushed.
TEST(Driver, KilledWriterOfTheEarlierFormatIsReopened) {
  const std::string dir = tmpdir("v3");
  const std::string path = dir + "/old.h5";
  pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
    H5Pset_libver_bounds(fapl, H5F_LIBVER_V110, H5F_LIBVER_LATEST);
    hid_t f = H5Fcreate((path + ".partial").c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl);
    hsize_t n = 3;
    hid_t space = H5Screate_simple(1, &n, nullptr);
    hid_t d = H5Dcreate2(f, "x", H5T_NATIVE_DOUBLE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    const double v[3] = {1, 2, 3};
    H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v);
    H5Dclose(d);
    H5Fflush(f, H5F_SCOPE_GLOBAL);
    raise(SIGKILL);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status));
  {
    H5E_auto2_t func = nullptr;
    void* data = nullptr;
    H5Eget_auto2(H5E_DEFAULT, &func, &data);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    hid_t f = H5Fopen((path + ".partial").c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    H5Eset_auto2(H5E_DEFAULT, func, data);
    EXPECT_LT(f, 0) << "the flags were not left set: this test no longer tests the repair";
    if (f >= 0) H5Fclose(f);
  }
  hdz::io::H5File out(path, hdz::io::H5File::Mode::append);
  EXPECT_TRUE(out.repaired());
  EXPECT_EQ(out.read_doubles("/x"), (std::vector<double>{1, 2, 3}));
  out.append("/s", 4.0);
  out.close();
  hdz::io::H5File back(path, hdz::io::H5File::Mode::read);
  EXPECT_EQ(back.read_doubles("/s"), (std::vector<double>{4.0}));
}
