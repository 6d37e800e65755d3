// The checks every grain passes whatever its file format, and the collection of the checked
// grains into ImportedGrains, see grain_validation.hpp.
#include "src/io/grain_validation.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>

#include "src/core_base/cell_list.hpp"

namespace hdz::io::detail {

Collector::Collector(const LineReader& rd, const GrainImportOptions& opt) : rd_(rd), opt_(opt) {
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

void Collector::add(int line, const GrainFields& f) {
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
    rd_.fail(line, *f.type,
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
    g.w[d] = f.w[d] ? parse_double(rd_, line, *f.w[d], std::string("angular velocity omega") + axis[d]) : 0.0;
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
    double dist = (g.x[0] - p.point[0]) * n[0] + (g.x[1] - p.point[1]) * n[1] + (g.x[2] - p.point[2]) * n[2];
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

void Collector::set_velocity(int line, const Tok& id_tok, const Tok* v[3], const Tok* w[3]) {
  std::int64_t id = parse_int(rd_, line, id_tok, "id");
  auto it = index_.find(id);
  if (it == index_.end())
    rd_.fail(line, id_tok, "Velocities line for id " + std::to_string(id) + " that is not in Atoms");
  if (vel_line_.empty()) vel_line_.assign(grains_.size(), 0);
  int& seen = vel_line_[it->second];
  if (seen)
    rd_.fail(
        line, id_tok,
        "duplicate id " + std::to_string(id) + " in Velocities (first on line " + std::to_string(seen) + ")");
  seen = line;
  auto& g = grains_[it->second];
  static const char* axis = "xyz";
  for (int d = 0; d < 3; ++d) {
    g.v[d] = parse_double(rd_, line, *v[d], std::string("velocity v") + axis[d]);
    g.w[d] = parse_double(rd_, line, *w[d], std::string("angular velocity omega") + axis[d]);
  }
}

double Collector::check_grain_overlaps() const {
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
  // The shared cell list on the host, cells of edge 2 r_max (at most ~4 per grain: a sparse
  // file only costs more candidates): an overlapping pair lies in neighbouring cells.
  Vec3View<HostSpace> x("hdz::io::overlap_x", static_cast<int>(n));
  for (std::size_t a = 0; a < n; ++a)
    for (int d = 0; d < 3; ++d) x(static_cast<int>(a), d) = grains_[a].x[d];
  CellList<HostSpace> cells;
  bin_points(HostExec(), x, static_cast<int>(n), CellGrid::covering(lo, hi, 2 * rmax, 4.0 * n + 64), cells,
             "hdz::io");
  double worst = 0;
  int bad_a = -1, bad_b = -1;  // the violating pair whose later line comes first
  for (std::size_t a = 0; a < n; ++a) {
    const RawGrain& ga = grains_[a];
    cells.for_each_near(cells.cell_of(static_cast<int>(a)), [&](int j) {
      const std::size_t b = static_cast<std::size_t>(j);
      if (b <= a) return;  // each pair once
      const RawGrain& gb = grains_[b];
      const double dx = ga.x[0] - gb.x[0], dy = ga.x[1] - gb.x[1], dz = ga.x[2] - gb.x[2];
      const double delta = ga.radius + gb.radius - std::sqrt(dx * dx + dy * dy + dz * dz);
      if (delta <= 0) return;
      const double frac = delta / std::min(ga.radius, gb.radius);
      worst = std::max(worst, frac);
      if (opt_.max_grain_overlap_fraction && frac > *opt_.max_grain_overlap_fraction &&
          (bad_b < 0 || static_cast<int>(b) < bad_b ||
           (static_cast<int>(b) == bad_b && static_cast<int>(a) < bad_a))) {
        bad_a = static_cast<int>(a);
        bad_b = static_cast<int>(b);
      }
    });
  }
  if (bad_b >= 0) {
    const RawGrain& ga = grains_[static_cast<std::size_t>(bad_a)];
    const RawGrain& gb = grains_[static_cast<std::size_t>(bad_b)];
    const double dx = ga.x[0] - gb.x[0], dy = ga.x[1] - gb.x[1], dz = ga.x[2] - gb.x[2];
    const double delta = ga.radius + gb.radius - std::sqrt(dx * dx + dy * dy + dz * dz);
    rd_.fail(lines_[static_cast<std::size_t>(bad_b)], xcols_[static_cast<std::size_t>(bad_b)],
             "grain " + std::to_string(gb.id) + " overlaps grain " + std::to_string(ga.id) + " (line " +
                 std::to_string(lines_[static_cast<std::size_t>(bad_a)]) + ") by " + fmt(delta) +
                 " m = " + fmt(delta / std::min(ga.radius, gb.radius)) + " of the smaller radius (allowed " +
                 fmt(*opt_.max_grain_overlap_fraction) + ")",
             fmt(gb.x[0]) + " " + fmt(gb.x[1]) + " " + fmt(gb.x[2]));
  }
  return worst;
}

void Collector::finish(ImportedGrains& out) {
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

}  // namespace hdz::io::detail
