// Readers for grain states from LIGGGHTS/LAMMPS data files (atom_style granular), LAMMPS text
// dumps with named columns, and CSV with a header; the common per-grain checks (SI plausibility,
// type -> material, domain, wall overlap, duplicate ids) and the writer of data files.
// All parsing is host-side; the result is built in locals and returned only when complete.
#include "src/io/grain_import.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <numeric>
#include <regex>
#include <sstream>
#include <unordered_map>

namespace hdz::io {

namespace {

std::string format_what(const std::string& file, int line, int column, const std::string& message,
                        const std::string& text) {
  std::ostringstream s;
  s << file;
  if (line > 0) s << ':' << line;
  if (line > 0 && column > 0) s << ':' << column;
  s << ": " << message;
  if (!text.empty()) s << " (at '" << text << "')";
  return s.str();
}

}  // namespace

ImportError::ImportError(const std::string& file, int line, int column, const std::string& message,
                         const std::string& text)
    : std::runtime_error(format_what(file, line, column, message, text)),
      file_(file),
      line_(line),
      column_(column),
      message_(message),
      text_(text) {}

const char* to_string(GrainFileFormat f) {
  switch (f) {
    case GrainFileFormat::automatic:
      return "automatic";
    case GrainFileFormat::lammps_data:
      return "LAMMPS/LIGGGHTS data file (atom_style granular)";
    case GrainFileFormat::lammps_dump:
      return "LAMMPS/LIGGGHTS text dump";
    case GrainFileFormat::csv:
      return "CSV";
  }
  return "unknown";
}

namespace detail {

constexpr double kPi = 3.14159265358979323846;

/// A token of a line with its 1-based starting column.
struct Tok {
  std::string text;
  int col = 0;
};

std::string lower(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string fmt(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

/// Whitespace tokens of `line`; with strip_comment, everything from '#' on is dropped (LAMMPS
/// data files allow comments anywhere). `comment_col` gets the column of '#' (0 if none).
std::vector<Tok> split_ws(const std::string& line, bool strip_comment, int* comment_col = nullptr) {
  std::vector<Tok> out;
  std::size_t end = line.size();
  if (comment_col) *comment_col = 0;
  if (strip_comment) {
    auto h = line.find('#');
    if (h != std::string::npos) {
      end = h;
      if (comment_col) *comment_col = static_cast<int>(h) + 1;
    }
  }
  std::size_t i = 0;
  while (i < end) {
    while (i < end && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
    if (i >= end) break;
    std::size_t j = i;
    while (j < end && !std::isspace(static_cast<unsigned char>(line[j]))) ++j;
    out.push_back({line.substr(i, j - i), static_cast<int>(i) + 1});
    i = j;
  }
  return out;
}

/// Comma-separated fields of `line`, each trimmed of surrounding blanks; an empty field keeps the
/// column where it starts.
std::vector<Tok> split_csv(const std::string& line) {
  std::vector<Tok> out;
  std::size_t i = 0;
  while (true) {
    std::size_t j = line.find(',', i);
    if (j == std::string::npos) j = line.size();
    std::size_t a = i, b = j;
    while (a < b && std::isspace(static_cast<unsigned char>(line[a]))) ++a;
    while (b > a && std::isspace(static_cast<unsigned char>(line[b - 1]))) --b;
    out.push_back({line.substr(a, b - a), static_cast<int>(a == b ? i : a) + 1});
    if (j == line.size()) break;
    i = j + 1;
  }
  return out;
}

bool is_blank(const std::string& s) {
  return std::all_of(s.begin(), s.end(), [](char c) { return std::isspace(static_cast<unsigned char>(c)); });
}

std::string trim(const std::string& s) {
  std::size_t a = 0, b = s.size();
  while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
  while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
  return s.substr(a, b - a);
}

/// Line source with 1-based line numbers; strips a trailing '\r' (files written on Windows).
class LineReader {
 public:
  LineReader(std::istream& in, std::string name) : in_(in), name_(std::move(name)) {}
  bool next(std::string& line) {
    if (!std::getline(in_, line)) return false;
    ++lineno_;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    return true;
  }
  int lineno() const { return lineno_; }
  const std::string& name() const { return name_; }
  std::istream& stream() { return in_; }
  void seek(std::streampos pos, int lineno) {
    in_.clear();
    in_.seekg(pos);
    lineno_ = lineno;
  }

  [[noreturn]] void fail(int line, int col, const std::string& msg, const std::string& text) const {
    throw ImportError(name_, line, col, msg, text);
  }
  [[noreturn]] void fail(int line, const Tok& t, const std::string& msg) const {
    throw ImportError(name_, line, t.col, msg, t.text);
  }
  /// An error at the end of the input: the line after the last one, column 1.
  [[noreturn]] void fail_eof(const std::string& msg) const {
    throw ImportError(name_, lineno_ + 1, 1, msg, "end of file");
  }

 private:
  std::istream& in_;
  std::string name_;
  int lineno_ = 0;
};

/// The column just past the last token (where a missing field would start).
int past_end(const std::vector<Tok>& t) {
  return t.empty() ? 1 : t.back().col + static_cast<int>(t.back().text.size());
}

double parse_double(const LineReader& rd, int line, const Tok& t, const std::string& what) {
  double v = 0;
  const char* b = t.text.data();
  const char* e = b + t.text.size();
  if (b != e && *b == '+') ++b;  // from_chars refuses a leading '+', C's strtod and LAMMPS accept it
  auto [p, ec] = std::from_chars(b, e, v);
  if (t.text.empty()) rd.fail(line, t.col, "missing value for " + what, t.text);
  if (ec != std::errc() || p != e) rd.fail(line, t, "non-numeric value for " + what);
  if (!std::isfinite(v)) rd.fail(line, t, "non-finite value for " + what);
  return v;
}

std::int64_t parse_int(const LineReader& rd, int line, const Tok& t, const std::string& what) {
  std::int64_t v = 0;
  const char* b = t.text.data();
  const char* e = b + t.text.size();
  if (b != e && *b == '+') ++b;
  if (t.text.empty()) rd.fail(line, t.col, "missing value for " + what, t.text);
  auto [p, ec] = std::from_chars(b, e, v);
  if (ec != std::errc() || p != e) rd.fail(line, t, "non-integer value for " + what);
  return v;
}

/// The tokens that make up one grain in any format; null where the file has no such column.
struct GrainFields {
  const Tok* id = nullptr;
  const Tok* type = nullptr;
  const Tok* x[3] = {nullptr, nullptr, nullptr};
  bool x_scaled[3] = {false, false, false};  ///< dump xs/ys/zs: fraction of the box
  const Tok* v[3] = {nullptr, nullptr, nullptr};
  const Tok* w[3] = {nullptr, nullptr, nullptr};
  const Tok* radius = nullptr;
  const Tok* diameter = nullptr;
  const Tok* mass = nullptr;
  const Tok* density = nullptr;
};

struct RawGrain {
  std::int64_t id;
  int type;
  int material;
  std::array<double, 3> x, v, w;
  double radius, mass;
};

/// Collects grains in file order and applies the checks that do not depend on the format.
class Collector {
 public:
  Collector(const LineReader& rd, const GrainImportOptions& opt) : rd_(rd), opt_(opt) {
    for (const auto& p : opt.walls) {
      double n = std::sqrt(p.normal[0] * p.normal[0] + p.normal[1] * p.normal[1] + p.normal[2] * p.normal[2]);
      if (!(n > 0)) throw ImportError(rd.name(), 0, 0, "wall plane '" + p.name + "' has a zero normal", "");
      unit_normals_.push_back({p.normal[0] / n, p.normal[1] / n, p.normal[2] / n});
    }
    for (const auto& b : opt.blocks)
      for (int d = 0; d < 3; ++d)
        if (!(b.box.hi[d] > b.box.lo[d]))
          throw ImportError(rd.name(), 0, 0, "wall block '" + b.name + "' has an empty extent", "");
    if (!(opt.max_wall_overlap_fraction >= 0))
      throw ImportError(rd.name(), 0, 0, "max_wall_overlap_fraction must be >= 0", "");
  }

  double max_wall_overlap = 0;      ///< largest overlap / radius seen so far
  int max_type = 0;                 ///< data files: "atom types" from the header (0: unknown)
  std::optional<AxisBox> file_box;  ///< grains must lie in the file's own box (if it has one)

  void reserve(std::size_t n) {
    grains_.reserve(n);
    index_.reserve(n);
  }

  /// Parse, check and store one grain from line `line`; velocities may be absent.
  void add(int line, const GrainFields& f) {
    RawGrain g{};
    g.id = parse_int(rd_, line, *f.id, "id");
    if (g.id <= 0) rd_.fail(line, *f.id, "atom id must be a positive integer");
    auto [it, fresh] = index_.emplace(g.id, static_cast<int>(grains_.size()));
    if (!fresh)
      rd_.fail(line, *f.id,
               "duplicate id " + std::to_string(g.id) + " (first on line " +
                   std::to_string(lines_[it->second]) + ")");

    std::int64_t type = parse_int(rd_, line, *f.type, "type");
    if (type < 1 || type > std::numeric_limits<int>::max() || (max_type > 0 && type > max_type))
      rd_.fail(
          line, *f.type,
          "atom type " + std::to_string(type) + " outside 1.." +
              (max_type > 0 ? std::to_string(max_type) + " (the header's atom types)" : std::string("")));
    g.type = static_cast<int>(type);
    auto m = opt_.type_to_material.find(g.type);
    if (m == opt_.type_to_material.end()) {
      std::string known;
      for (const auto& [t, mat] : opt_.type_to_material)
        known += (known.empty() ? "" : ", ") + std::to_string(t) + "->" + std::to_string(mat);
      rd_.fail(line, *f.type,
               "atom type " + std::to_string(g.type) + " has no hdz material (the scene maps " +
                   (known.empty() ? std::string("no types") : known) + ")");
    }
    g.material = m->second;

    static const char* axis = "xyz";
    for (int d = 0; d < 3; ++d) {
      double c = parse_double(rd_, line, *f.x[d], std::string("coordinate ") + axis[d]);
      if (f.x_scaled[d]) c = file_box->lo[d] + c * (file_box->hi[d] - file_box->lo[d]);
      if (std::fabs(c) > opt_.limits.max_extent)
        rd_.fail(line, *f.x[d],
                 std::string("coordinate ") + axis[d] + " = " + fmt(c) + " m is implausible in SI units (|" +
                     axis[d] + "| > " + fmt(opt_.limits.max_extent) + " m)");
      g.x[d] = c;
      g.v[d] = f.v[d] ? parse_double(rd_, line, *f.v[d], std::string("velocity v") + axis[d]) : 0.0;
      g.w[d] =
          f.w[d] ? parse_double(rd_, line, *f.w[d], std::string("angular velocity omega") + axis[d]) : 0.0;
    }

    const Tok* rt = f.radius ? f.radius : f.diameter;
    g.radius = parse_double(rd_, line, *rt, f.radius ? "radius" : "diameter");
    if (!f.radius) g.radius *= 0.5;
    const auto& L = opt_.limits;
    if (!(g.radius >= L.min_radius && g.radius <= L.max_radius))
      rd_.fail(line, *rt,
               "radius " + fmt(g.radius) + " m outside [" + fmt(L.min_radius) + ", " + fmt(L.max_radius) +
                   "] m: not a grain in SI units");
    // Evaluated in LIGGGHTS' order (atom_vec_sphere: 4 pi / 3 r r r rho), so a data file gives
    // the same mass bit for bit in both codes.
    const double vol = 4.0 * kPi / 3.0 * g.radius * g.radius * g.radius;
    const Tok* mt = f.mass ? f.mass : f.density;
    double q = parse_double(rd_, line, *mt, f.mass ? "mass" : "density");
    double rho = f.mass ? q / vol : q;
    if (!(rho >= L.min_density && rho <= L.max_density))
      rd_.fail(line, *mt,
               (f.mass ? "mass " + fmt(q) + " kg with radius " + fmt(g.radius) + " m gives density "
                       : std::string("density ")) +
                   fmt(rho) + " kg/m^3, outside [" + fmt(L.min_density) + ", " + fmt(L.max_density) +
                   "] kg/m^3: not SI units");
    g.mass = f.mass ? q : q * vol;

    // Location of a position error: the first coordinate token, text "x y z" as written.
    const Tok& xt = *f.x[0];
    auto where = [&]() { return Tok{f.x[0]->text + " " + f.x[1]->text + " " + f.x[2]->text, xt.col}; };
    if (file_box) {
      for (int d = 0; d < 3; ++d) {
        // The box is printed with limited digits; allow a relative 1e-6 of its edge.
        double tol = 1e-6 * (file_box->hi[d] - file_box->lo[d]);
        if (g.x[d] < file_box->lo[d] - tol || g.x[d] > file_box->hi[d] + tol)
          rd_.fail(line, where(),
                   std::string("grain ") + std::to_string(g.id) + " lies outside the file's own box in " +
                       axis[d] + " [" + fmt(file_box->lo[d]) + ", " + fmt(file_box->hi[d]) + "]");
      }
    }
    if (opt_.domain) {
      for (int d = 0; d < 3; ++d)
        if (g.x[d] < opt_.domain->lo[d] || g.x[d] > opt_.domain->hi[d])
          rd_.fail(line, where(),
                   std::string("grain ") + std::to_string(g.id) + " centre outside the domain in " + axis[d] +
                       ": " + fmt(g.x[d]) + " not in [" + fmt(opt_.domain->lo[d]) + ", " +
                       fmt(opt_.domain->hi[d]) + "]");
    }
    for (std::size_t k = 0; k < opt_.walls.size(); ++k) {
      const auto& p = opt_.walls[k];
      const auto& n = unit_normals_[k];
      double dist =
          (g.x[0] - p.point[0]) * n[0] + (g.x[1] - p.point[1]) * n[1] + (g.x[2] - p.point[2]) * n[2];
      double overlap = g.radius - dist;
      max_wall_overlap = std::max(max_wall_overlap, overlap / g.radius);
      if (overlap > opt_.max_wall_overlap_fraction * g.radius)
        rd_.fail(line, where(),
                 "grain " + std::to_string(g.id) + " overlaps wall '" + p.name + "' by " + fmt(overlap) +
                     " m = " + fmt(overlap / g.radius) + " of its radius " + fmt(g.radius) + " m (allowed " +
                     fmt(opt_.max_wall_overlap_fraction) + ")");
    }
    for (const auto& b : opt_.blocks) {
      // Sphere against a solid box: outside, overlap = r - (distance to the box); inside,
      // overlap = r + (depth below the nearest face), which always exceeds r.
      double d2 = 0, depth = std::numeric_limits<double>::max();
      bool inside = true;
      for (int d = 0; d < 3; ++d) {
        const double lo = b.box.lo[d], hi = b.box.hi[d], c = g.x[d];
        if (c < lo) {
          d2 += (lo - c) * (lo - c);
          inside = false;
        } else if (c > hi) {
          d2 += (c - hi) * (c - hi);
          inside = false;
        } else {
          depth = std::min(depth, std::min(c - lo, hi - c));
        }
      }
      const double overlap = inside ? g.radius + depth : g.radius - std::sqrt(d2);
      max_wall_overlap = std::max(max_wall_overlap, overlap / g.radius);
      if (overlap > opt_.max_wall_overlap_fraction * g.radius)
        rd_.fail(line, where(),
                 "grain " + std::to_string(g.id) + (inside ? " lies inside block '" : " overlaps block '") +
                     b.name + "' by " + fmt(overlap) + " m = " + fmt(overlap / g.radius) + " of its radius " +
                     fmt(g.radius) + " m (allowed " + fmt(opt_.max_wall_overlap_fraction) + ")");
    }
    grains_.push_back(g);
    lines_.push_back(line);
    xcols_.push_back(xt.col);
  }

  /// Data files: the Velocities line for an id read earlier from Atoms.
  void set_velocity(int line, const Tok& id_tok, const Tok* v[3], const Tok* w[3]) {
    std::int64_t id = parse_int(rd_, line, id_tok, "id");
    auto it = index_.find(id);
    if (it == index_.end())
      rd_.fail(line, id_tok, "Velocities line for id " + std::to_string(id) + " that is not in Atoms");
    if (vel_line_.empty()) vel_line_.assign(grains_.size(), 0);
    int& seen = vel_line_[it->second];
    if (seen)
      rd_.fail(line, id_tok,
               "duplicate id " + std::to_string(id) + " in Velocities (first on line " +
                   std::to_string(seen) + ")");
    seen = line;
    auto& g = grains_[it->second];
    static const char* axis = "xyz";
    for (int d = 0; d < 3; ++d) {
      g.v[d] = parse_double(rd_, line, *v[d], std::string("velocity v") + axis[d]);
      g.w[d] = parse_double(rd_, line, *w[d], std::string("angular velocity omega") + axis[d]);
    }
  }

  std::size_t size() const { return grains_.size(); }

  /// Sorted by id, moved into the result.
  /// Largest grain-grain overlap delta / min(r_i, r_j); throws for the pair found first in
  /// file order if it exceeds the caller's limit. Cell list of edge >= 2 r_max, so every
  /// overlapping pair shares a cell or is in a neighbouring one.
  double check_grain_overlaps() const {
    const std::size_t n = grains_.size();
    if (n < 2) return 0;
    double rmax = 0, lo[3], hi[3];
    for (int d = 0; d < 3; ++d) lo[d] = hi[d] = grains_[0].x[d];
    for (const auto& g : grains_) {
      rmax = std::max(rmax, g.radius);
      for (int d = 0; d < 3; ++d) {
        lo[d] = std::min(lo[d], g.x[d]);
        hi[d] = std::max(hi[d], g.x[d]);
      }
    }
    // At most 2^20 cells per axis so that three indices pack into one 64-bit key.
    double cell = 2 * rmax;
    for (int d = 0; d < 3; ++d) cell = std::max(cell, (hi[d] - lo[d]) / 1048000.0);
    auto index = [&](const RawGrain& g, int d) { return static_cast<std::int64_t>((g.x[d] - lo[d]) / cell); };
    auto key = [](std::int64_t i, std::int64_t j, std::int64_t k) { return (i << 42) | (j << 21) | k; };
    std::vector<std::pair<std::int64_t, int>> keyed(n);
    for (std::size_t a = 0; a < n; ++a)
      keyed[a] = {key(index(grains_[a], 0), index(grains_[a], 1), index(grains_[a], 2)), static_cast<int>(a)};
    std::sort(keyed.begin(), keyed.end());
    double worst = 0;
    int bad_a = -1, bad_b = -1;  // the violating pair whose later line comes first
    for (std::size_t a = 0; a < n; ++a) {
      const RawGrain& ga = grains_[a];
      const std::int64_t c[3] = {index(ga, 0), index(ga, 1), index(ga, 2)};
      for (std::int64_t di = -1; di <= 1; ++di)
        for (std::int64_t dj = -1; dj <= 1; ++dj)
          for (std::int64_t dk = -1; dk <= 1; ++dk) {
            if (c[0] + di < 0 || c[1] + dj < 0 || c[2] + dk < 0) continue;
            const std::int64_t kk = key(c[0] + di, c[1] + dj, c[2] + dk);
            auto it = std::lower_bound(keyed.begin(), keyed.end(), std::make_pair(kk, -1));
            for (; it != keyed.end() && it->first == kk; ++it) {
              const std::size_t b = static_cast<std::size_t>(it->second);
              if (b <= a) continue;  // each pair once
              const RawGrain& gb = grains_[b];
              const double dx = ga.x[0] - gb.x[0], dy = ga.x[1] - gb.x[1], dz = ga.x[2] - gb.x[2];
              const double delta = ga.radius + gb.radius - std::sqrt(dx * dx + dy * dy + dz * dz);
              if (delta <= 0) continue;
              const double frac = delta / std::min(ga.radius, gb.radius);
              worst = std::max(worst, frac);
              if (opt_.max_grain_overlap_fraction && frac > *opt_.max_grain_overlap_fraction &&
                  (bad_b < 0 || static_cast<int>(b) < bad_b ||
                   (static_cast<int>(b) == bad_b && static_cast<int>(a) < bad_a))) {
                bad_a = static_cast<int>(a);
                bad_b = static_cast<int>(b);
              }
            }
          }
    }
    if (bad_b >= 0) {
      const RawGrain& ga = grains_[static_cast<std::size_t>(bad_a)];
      const RawGrain& gb = grains_[static_cast<std::size_t>(bad_b)];
      const double dx = ga.x[0] - gb.x[0], dy = ga.x[1] - gb.x[1], dz = ga.x[2] - gb.x[2];
      const double delta = ga.radius + gb.radius - std::sqrt(dx * dx + dy * dy + dz * dz);
      rd_.fail(lines_[static_cast<std::size_t>(bad_b)], xcols_[static_cast<std::size_t>(bad_b)],
               "grain " + std::to_string(gb.id) + " overlaps grain " + std::to_string(ga.id) + " (line " +
                   std::to_string(lines_[static_cast<std::size_t>(bad_a)]) + ") by " + fmt(delta) +
                   " m = " + fmt(delta / std::min(ga.radius, gb.radius)) +
                   " of the smaller radius (allowed " + fmt(*opt_.max_grain_overlap_fraction) + ")",
               fmt(gb.x[0]) + " " + fmt(gb.x[1]) + " " + fmt(gb.x[2]));
    }
    return worst;
  }

  void finish(ImportedGrains& out) {
    out.max_wall_overlap = max_wall_overlap;
    out.max_grain_overlap = check_grain_overlaps();
    std::vector<std::size_t> order(grains_.size());
    std::iota(order.begin(), order.end(), std::size_t(0));
    std::sort(order.begin(), order.end(),
              [&](std::size_t a, std::size_t b) { return grains_[a].id < grains_[b].id; });
    const std::size_t n = grains_.size();
    out.id.resize(n);
    out.type.resize(n);
    out.material.resize(n);
    out.x.resize(n);
    out.v.resize(n);
    out.w.resize(n);
    out.radius.resize(n);
    out.mass.resize(n);
    for (std::size_t k = 0; k < n; ++k) {
      const auto& g = grains_[order[k]];
      out.id[k] = g.id;
      out.type[k] = g.type;
      out.material[k] = g.material;
      out.x[k] = g.x;
      out.v[k] = g.v;
      out.w[k] = g.w;
      out.radius[k] = g.radius;
      out.mass[k] = g.mass;
    }
  }

 private:
  const LineReader& rd_;
  const GrainImportOptions& opt_;
  std::vector<std::array<double, 3>> unit_normals_;
  std::vector<RawGrain> grains_;
  std::vector<int> lines_;     ///< line of each grain, for duplicate-id messages
  std::vector<int> xcols_;     ///< column of each grain's x field, for overlap messages
  std::vector<int> vel_line_;  ///< line of each grain's Velocities entry (0: none yet)
  std::unordered_map<std::int64_t, int> index_;
};

/// Box edge [lo, hi] from two tokens, checked for order and SI plausibility.
void read_box_edge(const LineReader& rd, int line, const Tok& lo, const Tok& hi, int d, AxisBox& box,
                   const SiLimits& L) {
  static const char* axis = "xyz";
  box.lo[d] = parse_double(rd, line, lo, std::string(1, axis[d]) + "lo");
  box.hi[d] = parse_double(rd, line, hi, std::string(1, axis[d]) + "hi");
  if (!(box.hi[d] > box.lo[d]))
    rd.fail(line, hi, std::string("box ") + axis[d] + "hi must be larger than " + axis[d] + "lo");
  double ext = box.hi[d] - box.lo[d];
  if (ext > L.max_extent || std::fabs(box.lo[d]) > L.max_extent || std::fabs(box.hi[d]) > L.max_extent)
    rd.fail(line, hi,
            std::string("box in ") + axis[d] + " [" + fmt(box.lo[d]) + ", " + fmt(box.hi[d]) +
                "] is implausible in SI units (larger than " + fmt(L.max_extent) + " m); hdz reads SI only");
}

// ---------------------------------------------------------------------------------------------
// LAMMPS/LIGGGHTS data file, atom_style granular.

const std::vector<std::string>& data_sections() {
  // Section keywords LAMMPS' read_data knows; only some make sense for atom_style granular.
  static const std::vector<std::string> s = {"Atoms",
                                             "Velocities",
                                             "Masses",
                                             "Pair Coeffs",
                                             "PairIJ Coeffs",
                                             "Ellipsoids",
                                             "Lines",
                                             "Triangles",
                                             "Bodies",
                                             "Bonds",
                                             "Angles",
                                             "Dihedrals",
                                             "Impropers",
                                             "Bond Coeffs",
                                             "Angle Coeffs",
                                             "Dihedral Coeffs",
                                             "Improper Coeffs",
                                             "BondBond Coeffs",
                                             "BondAngle Coeffs",
                                             "MiddleBondTorsion Coeffs",
                                             "EndBondTorsion Coeffs",
                                             "AngleTorsion Coeffs",
                                             "AngleAngleTorsion Coeffs",
                                             "BondBond13 Coeffs",
                                             "AngleAngle Coeffs"};
  return s;
}

/// The section keyword of a line ("" if it is not one); `comment` gets the comment tokens.
std::string section_keyword(const std::string& line, std::vector<Tok>* comment = nullptr) {
  int ccol = 0;
  auto toks = split_ws(line, true, &ccol);
  std::string joined;
  for (const auto& t : toks) joined += (joined.empty() ? "" : " ") + t.text;
  for (const auto& s : data_sections())
    if (joined == s) {
      if (comment) {
        comment->clear();
        if (ccol > 0)
          for (auto t : split_ws(line.substr(static_cast<std::size_t>(ccol)), false)) {
            t.col += ccol;
            comment->push_back(t);
          }
      }
      return s;
    }
  return "";
}

void read_data(LineReader& rd, const GrainImportOptions& opt, ImportedGrains& out) {
  std::string line;
  if (!rd.next(line)) rd.fail_eof("empty file: a LAMMPS data file starts with a title line");
  // Line 1 is the title, skipped as read_data does, except that a "units = X" written there by
  // write_data (recent LAMMPS) must say si: other unit systems are refused, not converted.
  {
    static const std::regex units_re(R"(units\s*=\s*([A-Za-z_]+))");
    std::smatch m;
    if (std::regex_search(line, m, units_re) && lower(m[1].str()) != "si")
      rd.fail(1, static_cast<int>(m.position(1)) + 1,
              "data file written in units '" + m[1].str() + "'; hdz reads SI only", m[1].str());
  }

  std::int64_t natoms = -1;
  int ntypes = 0;
  AxisBox box;
  bool has_edge[3] = {false, false, false};
  int atoms_line = 0;
  std::string keyword;
  std::vector<Tok> comment;
  static const char* edge_kw[3] = {"xlo xhi", "ylo yhi", "zlo zhi"};

  // Header: until the first section keyword.
  while (rd.next(line)) {
    keyword = section_keyword(line, &comment);
    if (!keyword.empty()) break;
    auto t = split_ws(line, true);
    if (t.empty()) continue;
    std::string words;
    std::size_t first_word = t.size();
    for (std::size_t k = 0; k < t.size(); ++k) {
      bool numeric = std::isdigit(static_cast<unsigned char>(t[k].text[0])) || t[k].text[0] == '-' ||
                     t[k].text[0] == '+' || t[k].text[0] == '.';
      if (!numeric && first_word == t.size()) first_word = k;
      if (k >= first_word) words += (words.empty() ? "" : " ") + t[k].text;
    }
    if (first_word == 0 || first_word == t.size())
      rd.fail(rd.lineno(), t[0],
              "unrecognised header line (expected 'N atoms', 'N atom types', 'lo hi xlo xhi', ...)");
    bool done = false;
    for (int d = 0; d < 3; ++d)
      if (words == edge_kw[d]) {
        if (first_word != 2)
          rd.fail(rd.lineno(), t[0], std::string("'") + edge_kw[d] + "' needs two numbers");
        read_box_edge(rd, rd.lineno(), t[0], t[1], d, box, opt.limits);
        has_edge[d] = true;
        done = true;
      }
    if (done) continue;
    if (words == "xy xz yz") continue;  // tilt factors: the positions are read as written
    if (first_word != 1) rd.fail(rd.lineno(), t[0], "unrecognised header line");
    std::int64_t n = parse_int(rd, rd.lineno(), t[0], "'" + words + "' count");
    if (words == "atoms") {
      natoms = n;
      atoms_line = rd.lineno();
      if (n <= 0) rd.fail(rd.lineno(), t[0], "the header declares no atoms");
    } else if (words == "atom types") {
      if (n <= 0) rd.fail(rd.lineno(), t[0], "'atom types' must be positive");
      ntypes = static_cast<int>(n);
    } else if (n != 0) {
      rd.fail(rd.lineno(), t[0], "header '" + words + "' is not supported for atom_style granular");
    }
  }
  if (natoms < 0) {
    if (keyword.empty()) rd.fail_eof("missing 'atoms' header line and Atoms section");
    rd.fail(rd.lineno(), 1, "section '" + keyword + "' before the header declared 'N atoms'", trim(line));
  }
  if (has_edge[0] && has_edge[1] && has_edge[2]) out.file_box = box;

  Collector col(rd, opt);
  col.max_type = ntypes;
  col.file_box = out.file_box;
  col.reserve(static_cast<std::size_t>(natoms));
  bool have_atoms = false, have_vel = false;

  // Sections: a keyword line, blank lines, then exactly the declared number of lines.
  while (!keyword.empty()) {
    const int kw_line = rd.lineno();
    const std::string kw_text = trim(line);
    std::int64_t nlines = 0;
    if (keyword == "Atoms") {
      if (have_atoms) rd.fail(kw_line, 1, "second Atoms section", kw_text);
      // A style comment ("Atoms # granular") written by write_data must name granular/sphere.
      if (!comment.empty() && comment[0].text != "granular" && comment[0].text != "sphere")
        rd.fail(kw_line, comment[0],
                "Atoms section is for atom_style '" + comment[0].text +
                    "'; hdz reads atom_style granular (id type diameter density x y z)");
      nlines = natoms;
    } else if (keyword == "Velocities") {
      if (!have_atoms) rd.fail(kw_line, 1, "Velocities section before the Atoms section", kw_text);
      if (have_vel) rd.fail(kw_line, 1, "second Velocities section", kw_text);
      nlines = natoms;
    } else if (keyword == "Masses" || keyword == "Pair Coeffs") {
      if (ntypes <= 0)
        rd.fail(kw_line, 1, "'" + keyword + "' section needs 'N atom types' in the header", kw_text);
      nlines = ntypes;  // per-type data that atom_style granular does not use (mass is per atom)
    } else if (keyword == "PairIJ Coeffs") {
      if (ntypes <= 0)
        rd.fail(kw_line, 1, "'" + keyword + "' section needs 'N atom types' in the header", kw_text);
      nlines = static_cast<std::int64_t>(ntypes) * (ntypes + 1) / 2;
    } else {
      rd.fail(kw_line, 1, "section '" + keyword + "' is not supported for atom_style granular", kw_text);
    }

    std::int64_t k = 0;
    while (k < nlines) {
      if (!rd.next(line))
        rd.fail_eof(keyword + " section ends after " + std::to_string(k) + " of " + std::to_string(nlines) +
                    " lines (" +
                    (keyword == "Atoms" || keyword == "Velocities"
                         ? "header line " + std::to_string(atoms_line) + " declares " +
                               std::to_string(natoms) + " atoms)"
                         : std::string("one per atom type)")));
      auto t = split_ws(line, true);
      if (t.empty()) {
        if (k == 0) continue;  // blank lines between the keyword and the first entry
        rd.fail(
            rd.lineno(), 1,
            keyword + " section ends after " + std::to_string(k) + " of " + std::to_string(nlines) + " lines",
            "blank line");
      }
      if (!section_keyword(line).empty())
        rd.fail(rd.lineno(), t[0],
                keyword + " section ends after " + std::to_string(k) + " of " + std::to_string(nlines) +
                    " lines");
      ++k;
      const int ln = rd.lineno();
      if (keyword == "Atoms") {
        // id type diameter density x y z [ix iy iz]
        if (t.size() != 7 && t.size() != 10) {
          const int c = t.size() > 10 ? t[10].col : t.size() > 7 ? t[7].col : past_end(t);
          rd.fail(ln, c,
                  "Atoms line has " + std::to_string(t.size()) +
                      " columns; atom_style granular needs 7 (id type diameter density x y z) or 10 (with "
                      "image flags)",
                  trim(line));
        }
        GrainFields f;
        f.id = &t[0];
        f.type = &t[1];
        f.diameter = &t[2];
        f.density = &t[3];
        for (int d = 0; d < 3; ++d) f.x[d] = &t[4 + d];
        // Image flags must be integers; positions are used as written (wrapped into the box).
        if (t.size() == 10)
          for (int d = 0; d < 3; ++d) parse_int(rd, ln, t[7 + d], "image flag");
        col.add(ln, f);
      } else if (keyword == "Velocities") {
        // id vx vy vz wx wy wz
        if (t.size() != 7) {
          const int c = t.size() > 7 ? t[7].col : past_end(t);
          rd.fail(ln, c,
                  "Velocities line has " + std::to_string(t.size()) +
                      " columns; atom_style granular needs 7 (id vx vy vz wx wy wz)",
                  trim(line));
        }
        const Tok* v[3] = {&t[1], &t[2], &t[3]};
        const Tok* w[3] = {&t[4], &t[5], &t[6]};
        col.set_velocity(ln, t[0], v, w);
      }
    }
    if (keyword == "Atoms") have_atoms = true;
    if (keyword == "Velocities") have_vel = true;

    // Next keyword, or end of file; any other non-blank line means the count was wrong.
    keyword.clear();
    while (rd.next(line)) {
      auto t = split_ws(line, true);
      if (t.empty()) continue;
      keyword = section_keyword(line, &comment);
      if (keyword.empty())
        rd.fail(rd.lineno(), t[0],
                "unexpected line after the " + std::string(kw_text) + " section (its " +
                    std::to_string(nlines) + " lines are complete: more lines than the header declares?)");
      break;
    }
  }
  if (!have_atoms) rd.fail_eof("missing Atoms section");
  out.has_velocities = out.has_angular_velocities = have_vel;
  col.finish(out);
}

// ---------------------------------------------------------------------------------------------
// Column names shared by dumps and CSV.

struct Columns {
  int id = -1, type = -1, radius = -1, diameter = -1, mass = -1, density = -1;
  int x[3] = {-1, -1, -1}, xu[3] = {-1, -1, -1}, xs[3] = {-1, -1, -1};
  int v[3] = {-1, -1, -1}, w[3] = {-1, -1, -1};
  std::size_t count = 0;
  std::vector<std::pair<int, int>> repeats;  ///< (first, repeated) columns of one quantity
};

/// Map header names (case-insensitive) to column indices; unknown names are ignored (forces,
/// computes), a known quantity twice must carry the same text in every line (check_repeats).
Columns map_columns(const LineReader& rd, int line, const std::vector<Tok>& names) {
  Columns c;
  c.count = names.size();
  std::vector<std::pair<std::string, int*>> table = {{"id", &c.id},         {"type", &c.type},
                                                     {"radius", &c.radius}, {"diameter", &c.diameter},
                                                     {"mass", &c.mass},     {"density", &c.density}};
  static const char* axis[3] = {"x", "y", "z"};
  for (int d = 0; d < 3; ++d) {
    table.push_back({axis[d], &c.x[d]});
    table.push_back({std::string(axis[d]) + "u", &c.xu[d]});
    table.push_back({std::string(axis[d]) + "s", &c.xs[d]});
    table.push_back({std::string("v") + axis[d], &c.v[d]});
    table.push_back({std::string("omega") + axis[d], &c.w[d]});
    table.push_back({std::string("w") + axis[d], &c.w[d]});
  }
  for (std::size_t k = 0; k < names.size(); ++k) {
    const std::string n = lower(names[k].text);
    if (n.empty()) rd.fail(line, names[k].col, "empty column name", "");
    for (auto& [name, slot] : table)
      if (n == name) {
        // LIGGGHTS inputs often dump "id type type x y z ..." (the second type for a viewer): a
        // repeated quantity is accepted if every line repeats the same text (checked per line).
        if (*slot >= 0)
          c.repeats.push_back({*slot, static_cast<int>(k)});
        else
          *slot = static_cast<int>(k);
      }
  }
  return c;
}

/// Check the columns a grain needs; `names_tok` locates the error (the header's first name).
void require_columns(const LineReader& rd, int line, const Tok& where, const Columns& c, bool& has_v,
                     bool& has_w) {
  auto missing = [&](const std::string& what) { rd.fail(line, where, "missing column: " + what); };
  if (c.id < 0) missing("id");
  if (c.type < 0) missing("type");
  static const char* axis[3] = {"x", "y", "z"};
  for (int d = 0; d < 3; ++d)
    if (c.x[d] < 0 && c.xu[d] < 0 && c.xs[d] < 0)
      missing(std::string(axis[d]) + " (or " + axis[d] + "u, " + axis[d] + "s)");
  if (c.radius < 0 && c.diameter < 0) missing("radius or diameter");
  if (c.mass < 0 && c.density < 0) missing("mass or density");
  int nv = 0, nw = 0;
  for (int d = 0; d < 3; ++d) {
    nv += c.v[d] >= 0;
    nw += c.w[d] >= 0;
  }
  if (nv != 0 && nv != 3) missing("velocity needs all of vx vy vz (or none, meaning zero)");
  if (nw != 0 && nw != 3)
    missing("angular velocity needs all of omegax omegay omegaz (or none, meaning zero)");
  has_v = nv == 3;
  has_w = nw == 3;
}

void check_repeats(const LineReader& rd, int line, const Columns& c, const std::vector<Tok>& t,
                   const std::vector<Tok>& names) {
  for (const auto& [a, b] : c.repeats)
    if (t[static_cast<std::size_t>(a)].text != t[static_cast<std::size_t>(b)].text)
      rd.fail(line, t[static_cast<std::size_t>(b)],
              "column " + std::to_string(b + 1) + " ('" + names[static_cast<std::size_t>(b)].text +
                  "') repeats column " + std::to_string(a + 1) + " ('" +
                  names[static_cast<std::size_t>(a)].text + "') with a different value '" +
                  t[static_cast<std::size_t>(a)].text + "'");
}

GrainFields fields_of(const Columns& c, const std::vector<Tok>& t) {
  GrainFields f;
  auto at = [&](int k) { return k >= 0 ? &t[static_cast<std::size_t>(k)] : nullptr; };
  f.id = at(c.id);
  f.type = at(c.type);
  for (int d = 0; d < 3; ++d) {
    // x wins over xu (unwrapped, equal for fixed boundaries) over xs (scaled by the box).
    int k = c.x[d] >= 0 ? c.x[d] : c.xu[d] >= 0 ? c.xu[d] : c.xs[d];
    f.x[d] = at(k);
    f.x_scaled[d] = c.x[d] < 0 && c.xu[d] < 0;
    f.v[d] = at(c.v[d]);
    f.w[d] = at(c.w[d]);
  }
  // radius wins over diameter, mass over density.
  f.radius = at(c.radius);
  f.diameter = c.radius >= 0 ? nullptr : at(c.diameter);
  f.mass = at(c.mass);
  f.density = c.mass >= 0 ? nullptr : at(c.density);
  return f;
}

[[noreturn]] void fail_column_count(const LineReader& rd, int line, const std::string& text,
                                    const std::vector<Tok>& t, std::size_t want, const std::string& what) {
  const int c = t.size() > want ? t[want].col : past_end(t);
  rd.fail(line, c,
          "line has " + std::to_string(t.size()) + " columns, the " + what + " names " + std::to_string(want),
          trim(text));
}

// ---------------------------------------------------------------------------------------------
// LAMMPS/LIGGGHTS text dump.

struct Snapshot {
  std::int64_t timestep = 0;
  std::int64_t natoms = 0;
  AxisBox box;
  int atoms_line = 0;             ///< line of "ITEM: ATOMS ..."
  std::string atoms_header;       ///< that line
  std::streampos first_atom_pos;  ///< stream position just after it
};

void read_dump(LineReader& rd, const GrainImportOptions& opt, ImportedGrains& out) {
  // Pass 1: structure of every snapshot (headers checked, atom lines counted but not parsed).
  std::vector<Snapshot> snaps;
  std::string line;
  bool have_line = rd.next(line);
  while (have_line && is_blank(line)) have_line = rd.next(line);
  if (!have_line) rd.fail_eof("empty dump file");
  // ITEM: UNITS (dump_modify units yes: anything but SI is refused, not converted) and ITEM: TIME
  // (dump_modify time yes) come before ITEM: TIMESTEP in what LAMMPS writes.
  auto read_units_or_time = [&](const std::string& item) {
    if (!rd.next(line)) rd.fail_eof("missing value after '" + item + "'");
    auto t = split_ws(line, false);
    if (item == "ITEM: UNITS" && (t.size() != 1 || lower(t[0].text) != "si"))
      rd.fail(rd.lineno(), t.empty() ? 1 : t[0].col,
              "dump written in units '" + trim(line) + "'; hdz reads SI only", trim(line));
    if (item == "ITEM: TIME") {
      if (t.size() != 1) fail_column_count(rd, rd.lineno(), line, t, 1, "ITEM: TIME");
      parse_double(rd, rd.lineno(), t[0], "time");
    }
  };
  while (have_line) {
    while (trim(line) == "ITEM: UNITS" || trim(line) == "ITEM: TIME") {
      read_units_or_time(trim(line));
      if (!rd.next(line)) rd.fail_eof("expected 'ITEM: TIMESTEP' after '" + trim(line) + "'");
    }
    if (trim(line) != "ITEM: TIMESTEP")
      rd.fail(rd.lineno(), 1, "expected 'ITEM: TIMESTEP' (start of a dump snapshot)", trim(line));
    Snapshot s;
    const int ts_item_line = rd.lineno();
    if (!rd.next(line)) rd.fail_eof("missing timestep value after 'ITEM: TIMESTEP'");
    {
      auto t = split_ws(line, false);
      if (t.size() != 1) fail_column_count(rd, rd.lineno(), line, t, 1, "ITEM: TIMESTEP");
      s.timestep = parse_int(rd, rd.lineno(), t[0], "timestep");
    }
    bool have_n = false, have_box = false, have_atoms = false;
    while (!have_atoms) {
      if (!rd.next(line))
        rd.fail_eof("snapshot of timestep " + std::to_string(s.timestep) + " (line " +
                    std::to_string(ts_item_line) + ") has no 'ITEM: ATOMS' section");
      const std::string item = trim(line);
      if (item == "ITEM: NUMBER OF ATOMS") {
        if (!rd.next(line)) rd.fail_eof("missing count after 'ITEM: NUMBER OF ATOMS'");
        auto t = split_ws(line, false);
        if (t.size() != 1) fail_column_count(rd, rd.lineno(), line, t, 1, "ITEM: NUMBER OF ATOMS");
        s.natoms = parse_int(rd, rd.lineno(), t[0], "number of atoms");
        if (s.natoms <= 0) rd.fail(rd.lineno(), t[0], "the snapshot has no atoms");
        have_n = true;
      } else if (item.rfind("ITEM: BOX BOUNDS", 0) == 0) {
        // Orthogonal: "lo hi" per line; triclinic (xy xz yz in the item): "lo hi tilt".
        const bool tri = item.find("xy") != std::string::npos;
        for (int d = 0; d < 3; ++d) {
          if (!rd.next(line)) rd.fail_eof("box bounds need three lines");
          auto t = split_ws(line, false);
          if (t.size() != (tri ? 3u : 2u))
            fail_column_count(rd, rd.lineno(), line, t, tri ? 3 : 2, "ITEM: BOX BOUNDS");
          read_box_edge(rd, rd.lineno(), t[0], t[1], d, s.box, opt.limits);
        }
        if (tri) rd.fail(rd.lineno() - 3, 1, "triclinic dump boxes are not supported", item);
        have_box = true;
      } else if (item == "ITEM: UNITS" || item == "ITEM: TIME") {
        read_units_or_time(item);
      } else if (item.rfind("ITEM: ATOMS", 0) == 0) {
        if (!have_n) rd.fail(rd.lineno(), 1, "missing 'ITEM: NUMBER OF ATOMS' before 'ITEM: ATOMS'", item);
        if (!have_box) rd.fail(rd.lineno(), 1, "missing 'ITEM: BOX BOUNDS' before 'ITEM: ATOMS'", item);
        s.atoms_line = rd.lineno();
        s.atoms_header = line;
        s.first_atom_pos = rd.stream().tellg();
        for (std::int64_t k = 0; k < s.natoms; ++k) {
          if (!rd.next(line) || line.rfind("ITEM:", 0) == 0)
            rd.fail(rd.lineno() + (rd.stream() ? 0 : 1), 1,
                    "ITEM: ATOMS of timestep " + std::to_string(s.timestep) + " ends after " +
                        std::to_string(k) + " of " + std::to_string(s.natoms) +
                        " lines (ITEM: NUMBER OF ATOMS)",
                    rd.stream() ? trim(line) : std::string("end of file"));
        }
        have_atoms = true;
      } else {
        rd.fail(rd.lineno(), 1, "unexpected line in the dump header", item);
      }
    }
    snaps.push_back(s);
    have_line = rd.next(line);
    while (have_line && is_blank(line)) have_line = rd.next(line);
  }

  // Choose the snapshot: the requested timestep, or the last.
  std::size_t pick = snaps.size() - 1;
  if (opt.dump_timestep) {
    auto it = std::find_if(snaps.begin(), snaps.end(),
                           [&](const Snapshot& s) { return s.timestep == *opt.dump_timestep; });
    if (it == snaps.end())
      throw ImportError(rd.name(), 0, 0,
                        "no snapshot with timestep " + std::to_string(*opt.dump_timestep) +
                            " (the file has " + std::to_string(snaps.size()) + ", timesteps " +
                            std::to_string(snaps.front().timestep) + " to " +
                            std::to_string(snaps.back().timestep) + ")",
                        "");
    pick = static_cast<std::size_t>(it - snaps.begin());
  }
  const Snapshot& s = snaps[pick];

  // Pass 2: parse the chosen snapshot's atom lines.
  auto header = split_ws(s.atoms_header, false);  // "ITEM:" "ATOMS" names...
  std::vector<Tok> names(header.begin() + 2, header.end());
  if (names.empty()) rd.fail(s.atoms_line, 1, "'ITEM: ATOMS' names no columns", trim(s.atoms_header));
  Columns c = map_columns(rd, s.atoms_line, names);
  require_columns(rd, s.atoms_line, header[0], c, out.has_velocities, out.has_angular_velocities);

  Collector col(rd, opt);
  out.file_box = s.box;
  col.file_box = s.box;
  col.reserve(static_cast<std::size_t>(s.natoms));
  rd.seek(s.first_atom_pos, s.atoms_line);
  for (std::int64_t k = 0; k < s.natoms; ++k) {
    rd.next(line);  // present: counted in pass 1
    auto t = split_ws(line, false);
    if (t.size() != c.count)
      fail_column_count(rd, rd.lineno(), line, t, c.count,
                        "ITEM: ATOMS line " + std::to_string(s.atoms_line));
    check_repeats(rd, rd.lineno(), c, t, names);
    col.add(rd.lineno(), fields_of(c, t));
  }
  out.timestep = s.timestep;
  col.finish(out);
}

// ---------------------------------------------------------------------------------------------
// CSV with a header line.

void read_csv(LineReader& rd, const GrainImportOptions& opt, ImportedGrains& out) {
  std::string line;
  int header_line = 0;
  std::vector<Tok> names;
  // Header: the first line that is neither blank nor a '#' comment.
  while (rd.next(line)) {
    std::string tl = trim(line);
    if (tl.empty() || tl[0] == '#') continue;
    header_line = rd.lineno();
    names = split_csv(line);
    break;
  }
  if (header_line == 0) rd.fail_eof("empty CSV file: a header line naming the columns is needed");
  Columns c = map_columns(rd, header_line, names);
  require_columns(rd, header_line, names[0], c, out.has_velocities, out.has_angular_velocities);

  Collector col(rd, opt);
  while (rd.next(line)) {
    std::string tl = trim(line);
    if (tl.empty() || tl[0] == '#') continue;
    auto t = split_csv(line);
    if (t.size() != c.count) {
      const int cc = t.size() > c.count ? t[c.count].col : past_end(t);
      rd.fail(rd.lineno(), cc,
              "line has " + std::to_string(t.size()) + " columns, the header (line " +
                  std::to_string(header_line) + ") names " + std::to_string(c.count),
              tl);
    }
    check_repeats(rd, rd.lineno(), c, t, names);
    col.add(rd.lineno(), fields_of(c, t));
  }
  if (col.size() == 0) rd.fail_eof("CSV file has a header but no grains");
  col.finish(out);
}

std::string make_log(const ImportedGrains& g, const GrainImportOptions& opt) {
  std::ostringstream s;
  s << "imported " << g.size() << " grains from '" << g.source << "' (" << to_string(g.format);
  if (g.format == GrainFileFormat::lammps_dump) s << ", timestep " << g.timestep;
  s << "), read as SI units (m, kg, s)";
  if (g.size() > 0) {
    double rmin = *std::min_element(g.radius.begin(), g.radius.end());
    double rmax = *std::max_element(g.radius.begin(), g.radius.end());
    double mtot = std::accumulate(g.mass.begin(), g.mass.end(), 0.0);
    s << "; radius " << fmt(rmin) << " to " << fmt(rmax) << " m, total mass " << fmt(mtot) << " kg";
  }
  std::map<int, std::pair<int, int>> per_type;  // type -> (material, count)
  for (int k = 0; k < g.size(); ++k) {
    auto& e = per_type[g.type[k]];
    e.first = g.material[k];
    ++e.second;
  }
  if (opt.walls.empty() && opt.blocks.empty())
    s << "; no walls checked";
  else
    s << "; largest wall overlap " << fmt(g.max_wall_overlap) << " of a radius (allowed "
      << fmt(opt.max_wall_overlap_fraction) << ")";
  s << "; largest grain-grain overlap " << fmt(g.max_grain_overlap) << " of the smaller radius";
  if (opt.max_grain_overlap_fraction) s << " (allowed " << fmt(*opt.max_grain_overlap_fraction) << ")";
  s << "; atom type -> material:";
  for (const auto& [t, e] : per_type) s << ' ' << t << "->" << e.first << " (" << e.second << " grains)";
  s << "; velocities " << (g.has_velocities ? "from the file" : "zero (none in the file)");
  s << ", angular velocities " << (g.has_angular_velocities ? "from the file" : "zero (none in the file)");
  s << ". Contact history starts empty for imported grains: tangential springs and rolling "
       "history are zero, so contacts present in the file restart as fresh contacts.";
  return s.str();
}

bool looks_like_csv_header(const std::string& line) {
  if (line.find(',') == std::string::npos) return false;
  auto t = split_csv(line);
  bool has_id = false;
  for (const auto& f : t) {
    if (f.text.empty()) return false;
    for (char ch : f.text)
      if (!(std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '[' || ch == ']'))
        return false;
    has_id |= lower(f.text) == "id";
  }
  return has_id;
}

}  // namespace detail

GrainFileFormat detect_grain_file_format(std::istream& in) {
  const auto pos = in.tellg();
  std::string line;
  GrainFileFormat f = GrainFileFormat::lammps_data;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::string t = detail::trim(line);
    if (t.empty() || t[0] == '#') continue;
    if (t.rfind("ITEM:", 0) == 0)
      f = GrainFileFormat::lammps_dump;
    else if (detail::looks_like_csv_header(t))
      f = GrainFileFormat::csv;
    break;  // a data file's first line is a free title
  }
  in.clear();
  in.seekg(pos);
  return f;
}

ImportedGrains import_grains(std::istream& in, const std::string& name, const GrainImportOptions& options) {
  ImportedGrains out;
  out.source = name;
  out.format = options.format == GrainFileFormat::automatic ? detect_grain_file_format(in) : options.format;
  detail::LineReader rd(in, name);
  switch (out.format) {
    case GrainFileFormat::lammps_data:
      detail::read_data(rd, options, out);
      break;
    case GrainFileFormat::lammps_dump:
      detail::read_dump(rd, options, out);
      break;
    case GrainFileFormat::csv:
      detail::read_csv(rd, options, out);
      break;
    case GrainFileFormat::automatic:
      break;
  }
  out.log = detail::make_log(out, options);
  return out;
}

ImportedGrains import_grains(const std::string& path, const GrainImportOptions& options) {
  std::ifstream in(path, std::ios::binary);  // binary: tellg/seekg positions are byte offsets
  if (!in) throw ImportError(path, 0, 0, "cannot open the grain file", "");
  return import_grains(in, path, options);
}

GrainFileFormat grain_file_format_from_string(const std::string& s) {
  if (s == "auto") return GrainFileFormat::automatic;
  if (s == "data") return GrainFileFormat::lammps_data;
  if (s == "dump") return GrainFileFormat::lammps_dump;
  if (s == "csv") return GrainFileFormat::csv;
  throw std::invalid_argument("grain file format '" + s + "' is not one of auto, data, dump, csv");
}

std::map<int, int> type_materials_from_array(const std::vector<double>& materials) {
  std::map<int, int> m;
  for (std::size_t k = 0; k < materials.size(); ++k) {
    const double v = materials[k];
    if (!(v >= 0) || v != std::floor(v) || v > 1e9)
      throw std::invalid_argument("type_materials entry " + std::to_string(k + 1) + " (" + detail::fmt(v) +
                                  ") is not a material index");
    m[static_cast<int>(k) + 1] = static_cast<int>(v);
  }
  return m;
}

void write_lammps_data(std::ostream& out, const ImportedGrains& g, const AxisBox& box, int n_atom_types,
                       const std::string& title) {
  if (title.find('\n') != std::string::npos) throw std::invalid_argument("data-file title must be one line");
  for (int k = 0; k < g.size(); ++k) {
    if (g.type[k] < 1 || g.type[k] > n_atom_types)
      throw std::invalid_argument("grain " + std::to_string(g.id[k]) + " has type " +
                                  std::to_string(g.type[k]) + " outside 1.." + std::to_string(n_atom_types));
    if (g.id[k] <= 0)
      throw std::invalid_argument("atom ids must be positive (LAMMPS), got " + std::to_string(g.id[k]));
  }
  // %.17g round-trips every double exactly.
  char buf[512];
  auto line = [&](const char* f, auto... a) {
    std::snprintf(buf, sizeof buf, f, a...);
    out << buf;
  };
  out << title << ", units = si\n\n";
  line("%d atoms\n%d atom types\n\n", g.size(), n_atom_types);
  static const char* kw[3] = {"xlo xhi", "ylo yhi", "zlo zhi"};
  for (int d = 0; d < 3; ++d) line("%.17g %.17g %s\n", box.lo[d], box.hi[d], kw[d]);
  // Bare section keywords followed by exactly one blank line: LIGGGHTS' read_data takes the whole
  // keyword line as the keyword (a "# granular" comment there is an unknown section) and skips
  // one line after it.
  out << "\nAtoms\n\n";
  for (int k = 0; k < g.size(); ++k) {
    const double r = g.radius[k];
    const double rho = g.mass[k] / (4.0 * detail::kPi / 3.0 * r * r * r);
    line("%lld %d %.17g %.17g %.17g %.17g %.17g 0 0 0\n", static_cast<long long>(g.id[k]), g.type[k], 2 * r,
         rho, g.x[k][0], g.x[k][1], g.x[k][2]);
  }
  out << "\nVelocities\n\n";
  for (int k = 0; k < g.size(); ++k)
    line("%lld %.17g %.17g %.17g %.17g %.17g %.17g\n", static_cast<long long>(g.id[k]), g.v[k][0], g.v[k][1],
         g.v[k][2], g.w[k][0], g.w[k][1], g.w[k][2]);
  if (!out) throw std::runtime_error("writing the data file failed");
}

void write_lammps_data(const std::string& path, const ImportedGrains& g, const AxisBox& box, int n_atom_types,
                       const std::string& title) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error(path + ": cannot open for writing");
  write_lammps_data(out, g, box, n_atom_types, title);
  out.close();
  if (!out) throw std::runtime_error(path + ": writing failed");
}

}  // namespace hdz::io
