// Scene parsing and validation (toml++), see scene.hpp.
#include "src/io/scene.hpp"

#include <toml++/toml.h>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

namespace hdz {

int edit_distance(const std::string& a, const std::string& b) {
  std::vector<int> prev(b.size() + 1), cur(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) prev[j] = static_cast<int>(j);
  for (size_t i = 1; i <= a.size(); ++i) {
    cur[0] = static_cast<int>(i);
    for (size_t j = 1; j <= b.size(); ++j)
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

namespace {

const SchemaKey* find_key(const std::string& key) {
  for (const auto& k : scene_schema())
    if (k.key == key) return &k;
  return nullptr;
}

std::string suggestion(const std::string& key) {
  const SchemaKey* best = nullptr;
  int best_d = 1 << 30;
  for (const auto& k : scene_schema()) {
    // compare against the full key and against the leaf in the same section
    int d = edit_distance(key, k.key);
    auto leaf = k.key.substr(k.key.find('.') + 1);
    auto kleaf = key.substr(key.find('.') + 1);
    d = std::min(d, edit_distance(kleaf, leaf) +
                        (key.substr(0, key.find('.')) == k.key.substr(0, k.key.find('.')) ? 0 : 2));
    if (d < best_d) best_d = d, best = &k;
  }
  if (best && best_d <= std::max<int>(3, static_cast<int>(key.size()) / 3))
    return "; did you mean '" + best->key + "'?";
  return "";
}

std::string range_text(const SchemaKey& k) {
  char buf[128];
  if (!k.choices.empty()) {
    std::string s = "one of";
    for (size_t i = 0; i < k.choices.size(); ++i) s += (i ? ", \"" : " \"") + k.choices[i] + "\"";
    return s;
  }
  if (k.min > k.max) return "any";
  std::snprintf(buf, sizeof buf, "[%g, %g]%s%s", k.min, k.max, k.unit.empty() ? "" : " ", k.unit.c_str());
  return buf;
}

const char* type_name(KeyType t) {
  switch (t) {
    case KeyType::real:
      return "a number";
    case KeyType::integer:
      return "an integer";
    case KeyType::boolean:
      return "true or false";
    case KeyType::string:
      return "a string";
    case KeyType::real_array:
      return "an array of numbers";
  }
  return "?";
}

std::string where(const std::string& file, const toml::source_region& src) {
  if (src.begin.line == 0) return file + ": ";
  return file + ":" + std::to_string(src.begin.line) + ": ";
}

// Convert one TOML node to the key's type, checking its range. Throws SceneError.
SceneValue convert(const SchemaKey& k, const toml::node& node, const std::string& at) {
  auto bad_type = [&]() -> SceneError {
    return SceneError(at + "key '" + k.key + "' must be " + type_name(k.type) + " (" + range_text(k) + ")");
  };
  auto check_range = [&](double v) {
    if (!std::isfinite(v) || (k.min <= k.max && (v < k.min || v > k.max))) {
      std::ostringstream os;
      os << at << "key '" << k.key << "' = " << v << " is out of range " << range_text(k);
      throw SceneError(os.str());
    }
  };
  switch (k.type) {
    case KeyType::real: {
      double v;
      if (auto d = node.value_exact<double>())
        v = *d;
      else if (auto i = node.value_exact<int64_t>())
        v = static_cast<double>(*i);
      else
        throw bad_type();
      check_range(v);
      return v;
    }
    case KeyType::integer: {
      auto i = node.value_exact<int64_t>();
      if (!i) throw bad_type();
      check_range(static_cast<double>(*i));
      return static_cast<long long>(*i);
    }
    case KeyType::boolean: {
      auto b = node.value_exact<bool>();
      if (!b) throw bad_type();
      return *b;
    }
    case KeyType::string: {
      auto s = node.value_exact<std::string>();
      if (!s) throw bad_type();
      if (!k.choices.empty() && std::find(k.choices.begin(), k.choices.end(), *s) == k.choices.end()) {
        std::string hint;
        for (auto& c : k.choices)
          if (edit_distance(c, *s) <= 2) hint = "; did you mean \"" + c + "\"?";
        throw SceneError(at + "key '" + k.key + "' = \"" + *s + "\" is not " + range_text(k) + hint);
      }
      return *s;
    }
    case KeyType::real_array: {
      auto arr = node.as_array();
      if (!arr) throw bad_type();
      std::vector<double> out;
      for (auto& e : *arr) {
        double v;
        if (auto d = e.value_exact<double>())
          v = *d;
        else if (auto i = e.value_exact<int64_t>())
          v = static_cast<double>(*i);
        else
          throw bad_type();
        check_range(v);
        out.push_back(v);
      }
      return out;
    }
  }
  throw bad_type();
}

bool is_auto_node(const SchemaKey& k, const toml::node& node) {
  auto s = node.value_exact<std::string>();
  return k.type != KeyType::string && k.default_value == "auto" && s && *s == "auto";
}

}  // namespace

struct SceneParser {
  static void parse(Scene& scene, const std::string& text, const std::string& file) {
    toml::table tbl;
    try {
      tbl = toml::parse(text, file);
    } catch (const toml::parse_error& e) {
      throw SceneError(file + ":" + std::to_string(e.source().begin.line) +
                       ": malformed TOML: " + std::string(e.description()));
    }
    for (auto&& [section, node] : tbl) {
      std::string sec(section.str());
      auto* t = node.as_table();
      if (!t) {
        throw SceneError(where(file, node.source()) + "key '" + sec +
                         "' is outside any section; keys live in sections such as [grains], [dem], [run]" +
                         suggestion(sec));
      }
      for (auto&& [name, value] : *t) {
        std::string key = sec + "." + std::string(name.str());
        const SchemaKey* k = find_key(key);
        if (!k) throw SceneError(where(file, value.source()) + "unknown key '" + key + "'" + suggestion(key));
        if (is_auto_node(*k, value)) continue;
        scene.values_[key] = convert(*k, value, where(file, value.source()));
        scene.given_[key] = true;
        scene.lines_[key] = static_cast<int>(value.source().begin.line);
      }
    }
  }
};

void Scene::fill_defaults() {
  for (const auto& k : scene_schema()) {
    if (values_.count(k.key) || k.default_value == "auto") continue;
    auto tbl = toml::parse("v = " + k.default_value);
    values_[k.key] = convert(k, *tbl.get("v"), "schema: ");
  }
}

std::string Scene::at(std::initializer_list<const char*> keys) const {
  for (const char* k : keys) {
    auto it = lines_.find(k);
    if (it != lines_.end() && it->second > 0) return name_ + ":" + std::to_string(it->second) + ": ";
  }
  return name_ + ": ";
}

void Scene::check_consistency() const {
  const auto& r = reals("grains.radii");
  const auto& f = reals("grains.mass_fractions");
  if (r.empty()) throw SceneError(at({"grains.radii"}) + "key 'grains.radii' must list at least one radius");
  if (r.size() != f.size())
    throw SceneError(at({"grains.mass_fractions", "grains.radii"}) + "keys 'grains.radii' (" +
                     std::to_string(r.size()) + " values) and " + "'grains.mass_fractions' (" +
                     std::to_string(f.size()) + ") must have the same length");
  double s = 0;
  for (double x : f) s += x;
  if (std::fabs(s - 1.0) > 1e-9)
    throw SceneError(at({"grains.mass_fractions"}) + "key 'grains.mass_fractions' must sum to 1 (sums to " +
                     std::to_string(s) + ")");
  const auto& box = reals("analysis.tracer_box");
  if (!box.empty()) {
    if (box.size() != 6 || box[0] >= box[3] || box[1] >= box[4] || box[2] >= box[5])
      throw SceneError(
          at({"analysis.tracer_box"}) +
          "key 'analysis.tracer_box' must be [x0, y0, z0, x1, y1, z1] with x0 < x1, y0 < y1, z0 < z1");
    if (!is_set("analysis.tracer_time"))
      throw SceneError(at({"analysis.tracer_box"}) +
                       "key 'analysis.tracer_time' is required with analysis.tracer_box");
  }
  const auto& rr = reals("analysis.tracer_radius");
  if (!rr.empty() && (rr.size() != 2 || rr[0] > rr[1]))
    throw SceneError(at({"analysis.tracer_radius"}) +
                     "key 'analysis.tracer_radius' must be [r_min, r_max] with r_min <= r_max");
  if (string("sample.method") == "import" && string("sample.file").empty())
    throw SceneError(at({"sample.file", "sample.method"}) +
                     "key 'sample.file' is required when sample.method = \"import\"");
  if (boolean("geometry.barrier") && real("geometry.barrier_x") <= real("geometry.sample_length"))
    throw SceneError(at({"geometry.barrier_x", "geometry.sample_length", "geometry.barrier"}) +
                     "key 'geometry.barrier_x' must lie downstream of the gate (> sample_length)");
}

Scene Scene::from_string(const std::string& text, const std::string& name) {
  Scene s;
  s.name_ = name;
  s.source_ = text;
  SceneParser::parse(s, text, name);
  s.fill_defaults();
  s.check_consistency();
  return s;
}

Scene Scene::from_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw SceneError(path + ": cannot open scene file");
  std::stringstream ss;
  ss << in.rdbuf();
  return from_string(ss.str(), path);
}

namespace {
template <class T>
const T& get_as(const std::map<std::string, SceneValue>& values, const std::string& key) {
  auto it = values.find(key);
  if (it == values.end()) throw SceneError("scene: key '" + key + "' has no value (it is 'auto' or unknown)");
  if (auto p = std::get_if<T>(&it->second)) return *p;
  throw SceneError("scene: key '" + key + "' read with the wrong type");
}
}  // namespace

double Scene::real(const std::string& key) const { return get_as<double>(values_, key); }
long long Scene::integer(const std::string& key) const { return get_as<long long>(values_, key); }
bool Scene::boolean(const std::string& key) const { return get_as<bool>(values_, key); }
const std::string& Scene::string(const std::string& key) const { return get_as<std::string>(values_, key); }
const std::vector<double>& Scene::reals(const std::string& key) const {
  return get_as<std::vector<double>>(values_, key);
}
bool Scene::is_set(const std::string& key) const { return values_.count(key) > 0; }
bool Scene::given(const std::string& key) const { return given_.count(key) > 0; }

void Scene::set(const std::string& key, const std::string& toml_value) {
  const SchemaKey* k = find_key(key);
  if (!k) throw SceneError("--set: unknown key '" + key + "'" + suggestion(key));
  toml::table tbl;
  try {
    tbl = toml::parse("v = " + toml_value);
  } catch (const toml::parse_error& e) {
    // bare words are taken as strings
    tbl = toml::parse("v = \"" + toml_value + "\"");
  }
  if (is_auto_node(*k, *tbl.get("v"))) {
    values_.erase(key);
  } else {
    values_[key] = convert(*k, *tbl.get("v"), "--set: ");
  }
  given_[key] = true;
  lines_.erase(key);  // no longer the file's value: a consistency error must not point there
  check_consistency();
}

std::string Scene::resolved_toml() const {
  std::ostringstream os;
  std::string section;
  os.precision(10);
  for (const auto& k : scene_schema()) {
    auto sec = k.key.substr(0, k.key.find('.'));
    if (sec != section) {
      os << (section.empty() ? "" : "\n") << "[" << sec << "]\n";
      section = sec;
    }
    std::string leaf = k.key.substr(k.key.find('.') + 1);
    std::ostringstream val;
    val.precision(10);
    auto it = values_.find(k.key);
    if (it == values_.end()) {
      val << "\"auto\"";
    } else {
      std::visit(
          [&](auto&& v) {
            using T = std::decay_t<decltype(v)>;
            if constexpr (std::is_same_v<T, std::string>)
              val << '"' << v << '"';
            else if constexpr (std::is_same_v<T, bool>)
              val << (v ? "true" : "false");
            else if constexpr (std::is_same_v<T, std::vector<double>>) {
              val << "[";
              for (size_t i = 0; i < v.size(); ++i) val << (i ? ", " : "") << v[i];
              val << "]";
            } else
              val << v;
          },
          it->second);
    }
    os << leaf << " = " << val.str();
    std::string note = k.unit;
    if (given_.count(k.key)) note += note.empty() ? "set" : ", set";
    if (!note.empty()) os << "  # " << note;
    os << "\n";
  }
  return os.str();
}

namespace {
std::string fnv_hex(const std::string& text) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : text) h = (h ^ c) * 1099511628211ull;
  char buf[20];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}
}  // namespace

std::string Scene::hash() const { return fnv_hex(resolved_toml()); }

std::string Scene::physics_hash() const {
  std::string text, line;
  std::istringstream in(resolved_toml());
  bool in_run = false;
  while (std::getline(in, line)) {
    if (!line.empty() && line[0] == '[') in_run = line == "[run]";
    if (in_run) continue;
    auto hash_pos = line.find("  #");  // "set" notes do not change the physics
    text += line.substr(0, hash_pos) + "\n";
  }
  return fnv_hex(text);
}

}  // namespace hdz
