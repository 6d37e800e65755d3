// Scene files: a TOML description of one run (geometry, materials, sample, solvers, analysis,
// output), validated against one schema. Every key has a type, a range and a default; unknown
// keys are rejected with a did-you-mean; every error names the file, line, key and range.
#pragma once

#include <initializer_list>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

namespace hdz {

/// A scene that cannot be used, with a message of the form "file:line: key: what is wrong".
class SceneError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class KeyType { real, integer, boolean, string, real_array };

/// One entry of the schema.
struct SchemaKey {
  std::string key;  ///< dotted path, e.g. "dem.timestep"
  KeyType type;
  std::string default_value;         ///< as TOML text; empty: required or derived ("auto")
  double min = 0, max = 0;           ///< inclusive range for numbers and array elements (min > max: none)
  std::vector<std::string> choices;  ///< allowed strings (empty: any)
  std::string unit;
  std::string doc;
};

const std::vector<SchemaKey>& scene_schema();

using SceneValue = std::variant<double, long long, bool, std::string, std::vector<double>>;

/// The resolved scene: every schema key with its value (the file's or the default), where it
/// came from, and the source text for the run's echo.
class Scene {
 public:
  static Scene from_file(const std::string& path);
  static Scene from_string(const std::string& text, const std::string& name);

  double real(const std::string& key) const;
  long long integer(const std::string& key) const;
  bool boolean(const std::string& key) const;
  const std::string& string(const std::string& key) const;
  const std::vector<double>& reals(const std::string& key) const;
  bool is_set(const std::string& key) const;  ///< has a value (given, or a default other than "auto")
  bool given(const std::string& key) const;   ///< written in the file or set with --set
  /// Override a value after parsing (command line --set key=value), validated like the file.
  void set(const std::string& key, const std::string& toml_value);

  const std::string& name() const { return name_; }
  const std::string& source() const { return source_; }
  /// The resolved scene as TOML text (every key, defaults included, with units as comments).
  std::string resolved_toml() const;
  /// A 64-bit FNV-1a hash of the resolved scene, for the run's echo.
  std::string hash() const;
  /// The same over every key but run control ([run]): a checkpoint may be resumed with a later
  /// end time or another output interval, never with other physics.
  std::string physics_hash() const;

 private:
  std::string name_, source_;
  std::map<std::string, SceneValue> values_;
  std::map<std::string, bool> given_;
  std::map<std::string, int> lines_;  ///< the line of each key given in the file
  /// "name:LINE: " of the first of `keys` the file gives (a consistency error names a line
  /// whichever key caused it), "name: " if none is in the file.
  std::string at(std::initializer_list<const char*> keys) const;
  void fill_defaults();
  void check_consistency() const;
  friend struct SceneParser;
};

/// The embedded default scene ("./hdz run" with no argument): inputs/demo_dry.toml.
const char* default_scene_text();
/// The embedded reduced wet M (inputs/demo.toml), for tools that want a wet channel by default.
const char* wet_demo_scene_text();

/// The schema as a Markdown reference (docs/scenes.md is generated from it).
std::string schema_markdown();

/// Levenshtein distance, for did-you-mean suggestions.
int edit_distance(const std::string& a, const std::string& b);

}  // namespace hdz
