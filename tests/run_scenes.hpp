// Scenes and readers shared by the tests that run whole scenes (tests/run, tests/parallel): the
// tiny dynamic scene, the grain fired through the bed, and a top-level value of a summary.json.
#pragma once

#include <fstream>
#include <string>

#include "tests/test_files.hpp"

namespace hdz {
namespace run_scenes {

/// A small, fast, dynamic scene: 216 grains of soft material collapsing from a lattice, re-sorted
/// often so that history is carried across sorts and rebuilds; 2000 steps.
inline const char* const kTiny = R"(
[scene]
name = "tiny"
[grains]
count = 216
youngs_modulus = 7e7
[geometry]
sample_length = 0.048
width = 0.048
barrier_x = 0.2
outflow_length = 0.1
[dem]
timestep = 1e-5
sort_interval = 50
[run]
end_time = 0.02
thermo_interval = 100
checkpoint_interval = 0
)";

/// Three grains on the bed of a 0.1 m box, the third (id 7, at x = 0.08 m) 0.5 mm above the bed
/// with vertical velocity vz (imported with it); a check at every step (a thermo row each), the
/// overlap bound out of the way (5 radii). Writes grains.csv and fired.toml into dir; returns
/// the scene's path.
inline std::string fired_scene(const std::string& dir, const std::string& vz) {
  std::ofstream(dir + "/grains.csv") << "id, type, x, y, z, vx, vy, vz, wx, wy, wz, radius, density\n"
                                     << "1, 1, 0.02, 0.05, 0.004, 0, 0, 0, 0, 0, 0, 0.004, 2650\n"
                                     << "2, 1, 0.05, 0.05, 0.004, 0, 0, 0, 0, 0, 0, 0.004, 2650\n"
                                     << "7, 1, 0.08, 0.05, 0.0045, 0, 0, " << vz
                                     << ", 0, 0, 0, 0.004, 2650\n";
  std::ofstream(dir + "/fired.toml") << R"(
[scene]
name = "fired"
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
timestep = 1e-5
[run]
end_time = 0.001
thermo_interval = 1
checkpoint_interval = 0
blowup_overlap = 5
)";
  return dir + "/fired.toml";
}

/// The text of a top-level value in a summary.json ("" if absent); strings keep their quotes.
inline std::string json_value(const std::string& path, const std::string& key) {
  const std::string text = test_files::read_text(path), tag = "\"" + key + "\": ";
  auto p = text.find(tag);
  if (p == std::string::npos) return "";
  p += tag.size();
  return text.substr(p, text.find_first_of(",\n", p) - p);
}

}  // namespace run_scenes
}  // namespace hdz
