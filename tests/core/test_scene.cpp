// Scene parsing: defaults, overrides, the error for each kind of bad input, the resolution into
// typed parameters, and every scene shipped in inputs/ parsed, resolved and round-tripped.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "src/io/scene.hpp"
#include "src/run/params.hpp"

using hdz::Scene;
using hdz::SceneError;

namespace {
// The message of the SceneError thrown by parsing `text`, or "" if it parsed.
std::string error_of(const std::string& text) {
  try {
    Scene::from_string(text, "bad.toml");
  } catch (const SceneError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(Scene, DefaultsAreTheReferenceConfiguration) {
  auto s = Scene::from_string("", "empty.toml");
  EXPECT_DOUBLE_EQ(s.real("geometry.slope_deg"), 18.0);
  EXPECT_DOUBLE_EQ(s.real("dem.timestep"), 5e-7);
  EXPECT_DOUBLE_EQ(s.real("grains.youngs_modulus"), 70e9);
  EXPECT_DOUBLE_EQ(s.real("walls.youngs_modulus"), 700e9);
  EXPECT_EQ(s.string("grains.rolling_model"), "cdt");
  EXPECT_FALSE(s.is_set("dem.skin"));  // "auto": derived later
}

TEST(Scene, FileValuesOverrideDefaultsAndIntegersAreAcceptedAsReals) {
  auto s = Scene::from_string("[dem]\ntimestep = 1e-6\n[geometry]\nbarrier_x = 2\n", "a.toml");
  EXPECT_DOUBLE_EQ(s.real("dem.timestep"), 1e-6);
  EXPECT_DOUBLE_EQ(s.real("geometry.barrier_x"), 2.0);
}

TEST(Scene, UnknownKeyNamesLineAndSuggests) {
  auto e = error_of("[dem]\n\ntimstep = 1e-6\n");
  EXPECT_NE(e.find("bad.toml:3:"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown key 'dem.timstep'"), std::string::npos) << e;
  EXPECT_NE(e.find("did you mean 'dem.timestep'"), std::string::npos) << e;
}

TEST(Scene, UnknownSectionIsRejected) {
  auto e = error_of("[gains]\nradii = [0.004]\n");
  EXPECT_NE(e.find("unknown key 'gains.radii'"), std::string::npos) << e;
  EXPECT_NE(e.find("did you mean 'grains.radii'"), std::string::npos) << e;
}

TEST(Scene, WrongTypeNamesKeyAndType) {
  auto e = error_of("[run]\nend_time = \"ten\"\n");
  EXPECT_NE(e.find("bad.toml:2:"), std::string::npos) << e;
  EXPECT_NE(e.find("'run.end_time' must be a number"), std::string::npos) << e;
}

TEST(Scene, OutOfRangeNamesTheRange) {
  auto e = error_of("[grains]\npoisson_ratio = 0.7\n");
  EXPECT_NE(e.find("bad.toml:2:"), std::string::npos) << e;
  EXPECT_NE(e.find("out of range [0, 0.5]"), std::string::npos) << e;
  auto e2 = error_of("[grains]\nradii = [0.004, -1]\n");
  EXPECT_NE(e2.find("'grains.radii'"), std::string::npos) << e2;
}

TEST(Scene, BadChoiceSuggests) {
  auto e = error_of("[grains]\nrolling_model = \"epsd\"\n");
  EXPECT_NE(e.find("did you mean \"epsd2\""), std::string::npos) << e;
}

TEST(Scene, MalformedSyntaxNamesLine) {
  auto e = error_of("[dem]\ntimestep = = 3\n");
  EXPECT_NE(e.find("bad.toml:2: malformed TOML"), std::string::npos) << e;
}

TEST(Scene, InconsistentValuesAreRejected) {
  EXPECT_NE(error_of("[grains]\nradii = [0.002, 0.006]\nmass_fractions = [1.0]\n").find("same length"),
            std::string::npos);
  EXPECT_NE(error_of("[grains]\nradii = [0.002, 0.006]\nmass_fractions = [0.5, 0.6]\n").find("sum to 1"),
            std::string::npos);
}

TEST(Scene, MissingFileIsAnError) { EXPECT_THROW(Scene::from_file("no/such/scene.toml"), SceneError); }

TEST(Scene, SetOverridesAreValidated) {
  auto s = Scene::from_string("", "a.toml");
  s.set("run.end_time", "2.5");
  EXPECT_DOUBLE_EQ(s.real("run.end_time"), 2.5);
  EXPECT_THROW(s.set("run.end_tme", "1"), SceneError);
  EXPECT_THROW(s.set("grains.poisson_ratio", "0.9"), SceneError);
}

TEST(Scene, ResolvedTextParsesBackToTheSameScene) {
  auto s = Scene::from_string("[dem]\ntimestep = 2e-7\n", "a.toml");
  auto again = Scene::from_string(s.resolved_toml(), "resolved.toml");
  EXPECT_EQ(again.real("dem.timestep"), 2e-7);
  EXPECT_EQ(again.hash(), Scene::from_string(again.resolved_toml(), "r2").hash());
}

// Every scene under inputs/ (recursively) and the embedded default: parsed, with the derived
// values a run starts from (resolve() refuses what cannot run), and the resolved text parses back
// to the same scene. A scene that goes stale as keys are renamed or ranges tightened fails here.
// inputs/studies/ holds study files of hdz batch, not scenes: tests/batch validates them (and
// their scene keys against their base scenes).
TEST(Scene, EveryDefaultSceneInInputsIsValid) {
  namespace fs = std::filesystem;
  std::vector<std::string> paths;
  const fs::path studies = fs::path(HDZ_SOURCE_DIR "/inputs/studies");
  for (const auto& e : fs::recursive_directory_iterator(HDZ_SOURCE_DIR "/inputs"))
    if (e.is_regular_file() && e.path().extension() == ".toml" && e.path().parent_path() != studies)
      paths.push_back(e.path().string());
  std::sort(paths.begin(), paths.end());
  // The reference cases (B1, B2, DM, M, T and their reduced forms) and the demos.
  ASSERT_GE(paths.size(), 10u) << "inputs/ not found under " HDZ_SOURCE_DIR;
  auto check = [](const Scene& s, const std::string& what) {
    hdz::RunParams p;
    ASSERT_NO_THROW(p = hdz::resolve(s)) << what;
    EXPECT_GT(p.grains.n_grains, 0) << what;
    EXPECT_GT(p.run.n_steps, 0) << what;
    EXPECT_GT(p.dem.dt_fraction, 0.0) << what;
    if (!s.boolean("dem.force_timestep")) {
      EXPECT_LT(p.dem.dt_fraction, hdz::dem::kRayleighRefuse) << what;
    }
    EXPECT_GT(p.analysis.window, 0.0) << what;
    const auto again = Scene::from_string(s.resolved_toml(), what + " (resolved)");
    EXPECT_EQ(again.physics_hash(), s.physics_hash()) << what;  // the notes of "given" keys aside
    EXPECT_EQ(again.real("run.end_time"), s.real("run.end_time")) << what;
  };
  for (const auto& p : paths) {
    SCOPED_TRACE(p);
    Scene s = Scene::from_string("", "unparsed");
    ASSERT_NO_THROW(s = Scene::from_file(p)) << p;
    check(s, p);
  }
  check(Scene::from_string(hdz::default_scene_text(), "default"), "default scene");
}

// The fluid exchange interval is a time: N_c x dt above 1e-4 s warns (docs/coupling_study.md finds
// the splitting error large there); SPEC's reference, 100 x 5e-7 s = 5e-5 s, does not.
TEST(Scene, LongFluidExchangeIntervalWarns) {
  auto has_warning = [](const std::string& text) {
    const auto d = hdz::resolve(Scene::from_string(text, "wet.toml"));
    for (const auto& w : d.warnings)
      if (w.find("exchange interval") != std::string::npos) return true;
    return false;
  };
  EXPECT_FALSE(has_warning("[fluid]\nenabled = true\n"));  // the reference: 5e-5 s
  EXPECT_TRUE(
      has_warning("[grains]\nradii = [0.008]\nyoungs_modulus = 7e7\n[dem]\ntimestep = 3e-5\n"
                  "[fluid]\nenabled = true\ncell_size = 0.02\n"));  // the default run: 3e-3 s
  EXPECT_FALSE(
      has_warning("[grains]\nradii = [0.008]\nyoungs_modulus = 7e7\n[dem]\ntimestep = 3e-5\n"
                  "[fluid]\nenabled = true\ncell_size = 0.02\ncoupling_interval = 2\n"));
}

// The scene is resolved once: the slope's gravity is built once and both the grains and the fluid
// fall under it, the exchange interval's duration is N_c x dt, the Rayleigh time is the DEM's
// formula, and "hdz check" prints every group.
TEST(Scene, ResolvedOnceIntoTypedParameters) {
  const auto scene = Scene::from_string(
      "[geometry]\nslope_deg = 25.0\n[fluid]\nenabled = true\ncoupling_interval = 40\n", "wet.toml");
  const auto p = hdz::resolve(scene);
  const double th = 25.0 * M_PI / 180.0;
  EXPECT_EQ(p.geometry.gravity.x, 9.81 * std::sin(th));
  EXPECT_EQ(p.geometry.gravity.z, -9.81 * std::cos(th));
  EXPECT_EQ(p.dem.params.gravity.x, p.geometry.gravity.x);
  EXPECT_EQ(p.dem.params.gravity.z, p.geometry.gravity.z);
  EXPECT_EQ(p.fluid.params.gravity[0], p.geometry.gravity.x);
  EXPECT_EQ(p.fluid.params.gravity[2], p.geometry.gravity.z);
  EXPECT_EQ(p.coupling.params.interval, 40);
  EXPECT_EQ(p.coupling.exchange_duration, 40 * p.dem.params.dt);
  EXPECT_EQ(p.dem.t_rayleigh, hdz::dem::rayleigh_time(0.004, 2650, 70e9, 0.3));
  EXPECT_EQ(p.dem.params.walls.size(), 6u);  // bed, two sides, back, gate, barrier
  EXPECT_EQ(p.coupling.params.drain_x, p.geometry.x_end);
  const std::string text = hdz::describe(scene, p);
  for (const char* group :
       {"[geometry]", "[grains]", "[dem]", "[sample]", "[fluid]", "[coupling]", "[analysis]", "[run]"})
    EXPECT_NE(text.find(std::string("\n") + group + "\n"), std::string::npos) << group;
}

// Above half the Rayleigh time the scene is refused, naming the key; dem.force_timestep runs it
// with a warning.
TEST(Scene, TimestepAboveTheRefusalBoundIsRefused) {
  const std::string text = "[dem]\ntimestep = 3e-6\n";  // 0.70 of 4.26e-6 s
  try {
    hdz::resolve(Scene::from_string(text, "fast.toml"));
    ADD_FAILURE() << "not refused";
  } catch (const SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("fast.toml: key 'dem.timestep'"), std::string::npos) << e.what();
  }
  const auto p = hdz::resolve(Scene::from_string(text + "force_timestep = true\n", "fast.toml"));
  ASSERT_EQ(p.warnings.size(), 1u);
  EXPECT_NE(p.warnings[0].find("Rayleigh time"), std::string::npos);
}
