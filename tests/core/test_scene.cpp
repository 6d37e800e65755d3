// Scene parsing: defaults, overrides, the error for each kind of bad input, and every scene
// shipped in inputs/ parsed, derived and round-tripped.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "src/io/scene.hpp"
#include "src/run/derived.hpp"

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
// values a run starts from (derive() refuses what cannot run), and the resolved text parses back
// to the same scene. A scene that goes stale as keys are renamed or ranges tightened fails here.
TEST(Scene, EveryDefaultSceneInInputsIsValid) {
  namespace fs = std::filesystem;
  std::vector<std::string> paths;
  for (const auto& e : fs::recursive_directory_iterator(HDZ_SOURCE_DIR "/inputs"))
    if (e.is_regular_file() && e.path().extension() == ".toml") paths.push_back(e.path().string());
  std::sort(paths.begin(), paths.end());
  // The reference cases (B1, B2, DM, M, T and their reduced forms) and the demos.
  ASSERT_GE(paths.size(), 10u) << "inputs/ not found under " HDZ_SOURCE_DIR;
  auto check = [](const Scene& s, const std::string& what) {
    hdz::SceneDerived d;
    ASSERT_NO_THROW(d = hdz::derive(s)) << what;
    EXPECT_GT(d.n_grains, 0) << what;
    EXPECT_GT(d.n_steps, 0) << what;
    EXPECT_GT(d.dt_fraction, 0.0) << what;
    if (!s.boolean("dem.force_timestep")) {
      EXPECT_LT(d.dt_fraction, hdz::kRayleighRefuse) << what;
    }
    EXPECT_GT(d.window, 0.0) << what;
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
    const auto d = hdz::derive(Scene::from_string(text, "wet.toml"));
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
