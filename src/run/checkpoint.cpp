// Checkpoint files, see checkpoint.hpp. Arrays are written row-major element by element, so the
// file does not depend on the Views' layout (host mirrors of GPU Views are LayoutLeft).
#include "src/run/checkpoint.hpp"

#include <csignal>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>

namespace hdz {
namespace {

template <class V>
void put(io::H5File& f, const std::string& path, const V& v) {
  using T = typename V::non_const_value_type;
  const size_t n0 = v.extent(0), n1 = V::rank == 1 ? 1 : v.extent(1);
  std::vector<std::uint64_t> dims = {n0};
  if (V::rank == 2) dims.push_back(n1);
  if constexpr (std::is_floating_point_v<T>) {
    std::vector<double> buf(n0 * n1);
    for (size_t i = 0; i < n0; ++i)
      for (size_t k = 0; k < n1; ++k) {
        if constexpr (V::rank == 1)
          buf[i] = v(i);
        else
          buf[i * n1 + k] = v(i, k);
      }
    f.write_array(path, buf, dims);
  } else {
    std::vector<std::int64_t> buf(n0 * n1);
    for (size_t i = 0; i < n0; ++i)
      for (size_t k = 0; k < n1; ++k) {
        if constexpr (V::rank == 1)
          buf[i] = static_cast<std::int64_t>(v(i));
        else
          buf[i * n1 + k] = static_cast<std::int64_t>(v(i, k));
      }
    f.write_array(path, buf, dims);
  }
}

template <class V>
void get(const io::H5File& f, const std::string& path, V& v) {
  using T = typename V::non_const_value_type;
  auto dims = f.dims(path);
  const size_t n0 = dims.empty() ? 0 : dims[0], n1 = dims.size() > 1 ? dims[1] : 1;
  if constexpr (V::rank == 1)
    v = V(path, n0);
  else if constexpr (V::rank_dynamic == 1)
    v = V(path, n0);
  else
    v = V(path, n0, n1);
  if (V::rank == 2 && v.extent(1) != n1) throw std::runtime_error("checkpoint: wrong shape of " + path);
  if constexpr (std::is_floating_point_v<T>) {
    auto buf = f.read_doubles(path);
    for (size_t i = 0; i < n0; ++i)
      for (size_t k = 0; k < n1; ++k) {
        if constexpr (V::rank == 1)
          v(i) = buf[i];
        else
          v(i, k) = buf[i * n1 + k];
      }
  } else {
    auto buf = f.read_ints(path);
    for (size_t i = 0; i < n0; ++i)
      for (size_t k = 0; k < n1; ++k) {
        if constexpr (V::rank == 1)
          v(i) = static_cast<T>(buf[i]);
        else
          v(i, k) = static_cast<T>(buf[i * n1 + k]);
      }
  }
}

// Test hook (HDZ_TEST_KILL_IN_CHECKPOINT=N): the process kills itself with SIGKILL halfway through
// its N-th checkpoint write, so that the kill test can hit the inside of a write exactly.
void test_kill_in_checkpoint(io::H5File& f) {
  static const long long n = [] {
    const char* e = std::getenv("HDZ_TEST_KILL_IN_CHECKPOINT");
    return e ? std::atoll(e) : 0LL;
  }();
  static long long count = 0;
  if (n > 0 && ++count == n) {
    f.flush();  // the half-written file on the disk, as a kill at this point would leave it
    std::raise(SIGKILL);
  }
}

}  // namespace

void write_checkpoint_file(const std::string& path, const RunCheckpoint& c) {
  // NAME.partial until close(), which renames it over the previous checkpoint.
  io::H5File f(path, io::H5File::Mode::replace);
  auto& d = c.dem;
  for_each_grain_field([&](const GrainField& fd, auto field) {
    put(f, std::string("/dem/grains/") + fd.name, field(d.grains));
  });
  f.write_attr("/dem/grains", "n_owned", static_cast<std::int64_t>(d.grains.n_owned));
  f.write_attr("/dem/grains", "n_ghost", static_cast<std::int64_t>(d.grains.n_ghost));
  put(f, "/dem/list/offsets", d.offsets);
  test_kill_in_checkpoint(f);
  put(f, "/dem/list/neighbors", d.neighbors);
  put(f, "/dem/list/shear", d.shear);
  put(f, "/dem/list/roll", d.roll);
  put(f, "/dem/list/overlap", d.overlap);
  put(f, "/dem/wall_history", d.wall_history);
  put(f, "/dem/wall_touch", d.wall_touch);
  put(f, "/dem/x_ref", d.x_ref);
  f.write_attr("/dem", "step", static_cast<std::int64_t>(d.step));
  f.write_attr("/dem", "last_sort_step", static_cast<std::int64_t>(d.last_sort_step));
  f.write_array("/dem/dissipated", std::vector<double>(d.dissipated, d.dissipated + 3), {3});
  f.write_array("/dem/dissipation_pending",
                std::vector<double>(d.dissipation_pending, d.dissipation_pending + 3), {3});
  f.write_attr("/dem", "grains_removed", static_cast<std::int64_t>(d.outflow.grains_removed));
  f.write_attr("/dem", "mass_removed", d.outflow.mass_removed);
  if (!d.decomposition.empty()) {  // a decomposed run's rank: its slab's cuts and counters
    f.write_array("/dem/decomposition", d.decomposition, {d.decomposition.size()});
    f.write_attr("/dem", "n_interior", static_cast<std::int64_t>(d.n_interior));
  }
  if (c.fluid) {
    coupling::write_fluid_checkpoint(f, *c.fluid);
    f.write_attr("/fluid", "slurry_volume0", c.slurry_volume0);
  }
  f.write_attr("/", "scene_hash", c.scene_hash);
  f.write_attr("/", "wall_s", c.wall_s);
  for (auto& [name, rows] : c.series_rows)
    f.write_attr("/series_rows", name, static_cast<std::int64_t>(rows));
  for (auto& [name, v] : c.series_data) f.write_array("/series_data" + name, v.first, v.second);
  f.write_string("/series_rows/names", [&] {
    std::string s;
    for (auto& [name, rows] : c.series_rows) s += name + "\n";
    return s;
  }());
  {
    // bytes packed into 64-bit words (the file layer stores numbers), with the exact length
    std::vector<std::int64_t> words((c.analysis_state.size() + 7) / 8, 0);
    if (!c.analysis_state.empty())
      std::memcpy(words.data(), c.analysis_state.data(), c.analysis_state.size());
    f.write_array("/analysis_state", words, {words.size()});
    f.write_attr("/", "analysis_state_bytes", static_cast<std::int64_t>(c.analysis_state.size()));
  }
  f.write_attr("/", "tracer_selected", static_cast<std::int64_t>(c.tracer_selected));
  f.write_array("/tracer_gids", c.tracer_gids, {c.tracer_gids.size()});
  f.close();
}

RunCheckpoint read_checkpoint(const std::string& path) {
  io::H5File f(path, io::H5File::Mode::read);
  RunCheckpoint c;
  auto& d = c.dem;
  for_each_grain_field([&](const GrainField& fd, auto field) {
    get(f, std::string("/dem/grains/") + fd.name, field(d.grains));
  });
  d.grains.n_owned = static_cast<int>(f.read_attr_double("/dem/grains", "n_owned"));
  d.grains.n_ghost = static_cast<int>(f.read_attr_double("/dem/grains", "n_ghost"));
  get(f, "/dem/list/offsets", d.offsets);
  get(f, "/dem/list/neighbors", d.neighbors);
  get(f, "/dem/list/shear", d.shear);
  get(f, "/dem/list/roll", d.roll);
  get(f, "/dem/list/overlap", d.overlap);
  get(f, "/dem/wall_history", d.wall_history);
  get(f, "/dem/wall_touch", d.wall_touch);
  get(f, "/dem/x_ref", d.x_ref);
  d.step = static_cast<std::int64_t>(f.read_attr_double("/dem", "step"));
  d.last_sort_step = static_cast<std::int64_t>(f.read_attr_double("/dem", "last_sort_step"));
  auto diss = f.read_doubles("/dem/dissipated");
  for (int k = 0; k < 3; ++k) d.dissipated[k] = diss[k];
  // Checkpoints before the half-kick count have none: its loss (one half step) is then not counted.
  if (f.exists("/dem/dissipation_pending")) {
    auto pend = f.read_doubles("/dem/dissipation_pending");
    for (int k = 0; k < 3; ++k) d.dissipation_pending[k] = pend[k];
  }
  d.outflow.grains_removed = static_cast<std::int64_t>(f.read_attr_double("/dem", "grains_removed"));
  d.outflow.mass_removed = f.read_attr_double("/dem", "mass_removed");
  if (f.exists("/dem/decomposition")) {
    d.decomposition = f.read_doubles("/dem/decomposition");
    d.n_interior = static_cast<int>(f.read_attr_double("/dem", "n_interior"));
  }
  if (f.exists("/fluid")) {
    c.fluid = std::make_shared<coupling::CoupledState>(coupling::read_fluid_checkpoint(f));
    c.slurry_volume0 = f.read_attr_double("/fluid", "slurry_volume0");
  }
  c.scene_hash = f.read_attr_string("/", "scene_hash");
  c.wall_s = f.read_attr_double("/", "wall_s");
  {
    auto words = f.read_ints("/analysis_state");
    const auto n = static_cast<size_t>(f.read_attr_double("/", "analysis_state_bytes"));
    c.analysis_state.resize(n);
    if (n > 0) std::memcpy(c.analysis_state.data(), words.data(), n);
  }
  c.tracer_selected = f.read_attr_double("/", "tracer_selected") != 0;
  c.tracer_gids = f.read_ints("/tracer_gids");
  std::string names = f.read_string("/series_rows/names");
  size_t a = 0;
  while (a < names.size()) {
    size_t b = names.find('\n', a);
    std::string n = names.substr(a, b - a);
    if (!n.empty()) {
      c.series_rows[n] = static_cast<std::uint64_t>(f.read_attr_double("/series_rows", n));
      // Checkpoints before the rebuild have no values: their output can only be repaired.
      if (f.exists("/series_data" + n))
        c.series_data[n] = {f.read_doubles("/series_data" + n), f.dims("/series_data" + n)};
    }
    a = b == std::string::npos ? names.size() : b + 1;
  }
  return c;
}

std::map<std::string, std::pair<std::vector<double>, std::vector<std::uint64_t>>> series_data(
    const io::H5File& out, const std::map<std::string, std::uint64_t>& rows) {
  std::map<std::string, std::pair<std::vector<double>, std::vector<std::uint64_t>>> data;
  for (auto& [p, n] : rows)
    if (out.exists(p)) data[p] = {out.read_doubles(p), out.dims(p)};
  return data;
}

void restore_series(
    io::H5File& out,
    const std::map<std::string, std::pair<std::vector<double>, std::vector<std::uint64_t>>>& data) {
  for (auto& [p, v] : data) {
    const auto& [values, dims] = v;
    if (dims.size() < 2) {
      for (double x : values) out.append(p, x);
    } else if (dims[1] > 0) {
      for (size_t i = 0; i + dims[1] <= values.size(); i += dims[1])
        out.append_row(p, std::vector<double>(values.begin() + i, values.begin() + i + dims[1]));
    }
  }
  out.flush();
}

std::map<std::string, std::uint64_t> series_rows(const io::H5File& out) {
  std::map<std::string, std::uint64_t> rows;
  std::function<void(const std::string&)> walk = [&](const std::string& g) {
    for (auto& child : out.children(g)) {
      std::string p = g + "/" + child;
      if (!out.is_dataset(p))
        walk(p);
      else
        rows[p] = out.rows(p);
    }
  };
  for (const char* g : {"/thermo", "/timeseries", "/fluid/series"})
    if (out.exists(g)) walk(g);
  return rows;
}

void truncate_series(io::H5File& out, const std::map<std::string, std::uint64_t>& rows) {
  // A series the checkpoint does not list was begun after it (the first thermo row, analysis
  // frame or fluid exchange after an older, periodic checkpoint): it is cut back to no rows, or the
  // resumed run would write its first rows a second time.
  for (auto& [p, n] : series_rows(out)) {
    auto it = rows.find(p);
    const std::uint64_t keep = it == rows.end() ? 0 : it->second;
    if (n != keep) out.truncate(p, keep);
  }
}

}  // namespace hdz
