// Device phase of the in-situ HDZ analysis (SPEC.md section 5): window moments by scatter, the
// two-pass temperatures, fabric histograms, the gauge profile, and energy/tracer reductions.
#include "src/analysis/in_situ_analysis.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace hdz::analysis {

namespace {

constexpr double pi = 3.14159265358979323846;

// Zero a work array. Where the host can reach it (host backends) by a plain fill on the calling
// thread: a parallel fill would be one more fork-join of the DEM's threads (docs/analysis.md).
template <class V>
void zero_fill(const V& a) {
  if constexpr (Kokkos::SpaceAccessibility<HostSpace, typename V::memory_space>::accessible)
    std::fill(a.data(), a.data() + a.size(), 0.0);
  else
    Kokkos::deep_copy(a, 0.0);
}

constexpr int n_moments = 7;  // per window in pass 1
constexpr int n_gauge = 3;    // per gauge bin
constexpr int n_tensor = 3;   // per fabric column
constexpr int n_system = 6;   // E_kt, E_kr, E_p, mass, count, front (a maximum)
constexpr int n_tracer = 8;   // per group: n, E_kt, E_kr, E_p, E_d, F_fx, F_fz, z
constexpr int front_slot = 5;
constexpr double no_front = -1e300;

// Arguments of an array reduction's join: volatile before Kokkos 4.
#if KOKKOS_VERSION >= 40000
using JoinDst = double*;
using JoinSrc = const double*;
#else
using JoinDst = volatile double*;
using JoinSrc = const volatile double*;
#endif

// Pass 1 over the grains, one kernel: each grain scatters its window moments, its gauge bin and
// (with the DEM's rows) the fabric of its contacts into one flat array, and adds to the system
// and tracer sums, an array reduction (sums, and maxima for the front and the gauge bins' tops).
// The reduction runs in one pass with one join tree, so the host backend gives the same bits for
// a given thread count.
struct GrainPass {
  using value_type = double[];
  using size_type = int;
  int value_count = n_system;

  Vec3View<MemSpace> x, v, w, ff;
  ScalarView<MemSpace> r, m, e_d;
  IdView<MemSpace> gid;
  bool has_ed = false;
  double g_sin = 0, g_cos = 0;
  // windows
  WindowGrid grid;
  // gauge strip |x - xg| <= half, bins of dz from the bed
  double xg = 0, half = 0, dz = 0;
  int nb = 0;
  // fabric of the neighbour rows (n_rows = 0: none)
  IntView<MemSpace> offsets, neighbors;
  ScalarView<MemSpace> overlap;
  int n_rows = 0;
  int n_local = 0;  // owned grains; neighbours at or past it are ghosts (decomposed domain)
  double x_B = 0, H_B = 0, fdx = 0;
  int ncol = 0;
  // tracers
  Kokkos::View<std::int64_t*, MemSpace> ids;
  Kokkos::View<int*, MemSpace> id_offsets;
  int n_groups = 0;
  // front bins along the channel: [b front_dx, (b + 1) front_dx) from x = 0
  double front_dx = 0;
  int n_front = 0;
  // scatter target; the gauge bins' tops (maxima) are the last nb values of the reduction
  ScatterOf<Kokkos::View<double*, Kokkos::LayoutRight, MemSpace>> acc;
  int off_gauge = 0, off_hist = 0, off_tensor = 0, off_front = 0, off_top = 0;

  KOKKOS_INLINE_FUNCTION bool is_max(int k) const { return k == front_slot || k >= off_top; }
  KOKKOS_INLINE_FUNCTION void init(value_type s) const {
    for (int k = 0; k < value_count; ++k) s[k] = is_max(k) ? no_front : 0.0;
  }
  KOKKOS_INLINE_FUNCTION void join(JoinDst dst, JoinSrc src) const {
    for (int k = 0; k < value_count; ++k) {
      if (is_max(k))
        dst[k] = dst[k] > src[k] ? dst[k] : src[k];
      else
        dst[k] += src[k];
    }
  }

  KOKKOS_INLINE_FUNCTION bool member(int g, std::int64_t id) const {
    int lo = id_offsets(g), hi = id_offsets(g + 1);
    const int end = hi;
    while (lo < hi) {
      const int mid = (lo + hi) / 2;
      if (ids(mid) < id)
        lo = mid + 1;
      else
        hi = mid;
    }
    return lo < end && ids(lo) == id;
  }

  KOKKOS_INLINE_FUNCTION void operator()(int p, value_type s) const {
    const double mp = m(p), rp = r(p), ip = sphere_inertia(mp, rp);
    const double xp = x(p, 0), zp = x(p, 2);
    // System sums and the front.
    s[0] += 0.5 * mp * norm2(load3(v, p));
    s[1] += 0.5 * ip * norm2(load3(w, p));
    s[2] += mp * (g_cos * zp - g_sin * xp);
    s[3] += mp;
    s[4] += 1.0;
    const double e = xp + rp;
    s[front_slot] = s[front_slot] > e ? s[front_slot] : e;
    // Tracked groups.
    for (int g = 0; g < n_groups; ++g) {
      if (!member(g, gid(p))) continue;
      double* t = s + n_system + n_tracer * g;
      t[0] += 1.0;
      t[1] += 0.5 * mp * norm2(load3(v, p));
      t[2] += 0.5 * sphere_inertia(mp, rp) * norm2(load3(w, p));
      t[3] += mp * (g_cos * zp - g_sin * xp);
      t[4] += has_ed ? e_d(p) : 0.0;
      t[5] += ff(p, 0);
      t[6] += ff(p, 2);
      t[7] += zp;
    }
    const double vol = (4.0 / 3.0) * pi * rp * rp * rp;
    // Windows containing the grain's centre (first-pass moments).
    int i_lo, i_hi, j_lo, j_hi;
    if (grid.windows_of(xp, zp, i_lo, i_hi, j_lo, j_hi)) {
      auto a = acc.access();
      const double speed = norm(load3(v, p)), spin = norm(load3(w, p));
      for (int j = j_lo; j <= j_hi; ++j)
        for (int i = i_lo; i <= i_hi; ++i) {
          const int q = n_moments * grid.index(i, j);
          a(q + 0) += 1.0;
          a(q + 1) += mp;
          a(q + 2) += speed;
          a(q + 3) += spin;
          a(q + 4) += vol;
          a(q + 5) += mp * v(p, 0);
          a(q + 6) += mp * v(p, 2);
        }
    }
    // Front bin: the solid volume along the channel (the whole depth and width).
    if (xp >= 0.0) {
      const int b = static_cast<int>(xp / front_dx);
      if (b < n_front) {
        auto a = acc.access();
        a(off_front + b) += vol;
      }
    }
    // Gauge bin.
    if (math::fabs(xp - xg) <= half && zp >= 0.0) {
      const int b = static_cast<int>(zp / dz);
      if (b < nb) {
        auto a = acc.access();
        a(off_gauge + n_gauge * b + 0) += vol;
        a(off_gauge + n_gauge * b + 1) += mp;
        a(off_gauge + n_gauge * b + 2) += mp * v(p, 0);
        const double t = zp + rp;
        s[off_top + b] = s[off_top + b] > t ? s[off_top + b] : t;
      }
    }
    // Fabric of the grain's row. A contact point lies within r_p of x_p, so a grain farther than
    // 2 r_p from the statistical zone's bounding box has no contact in it.
    if (p < n_rows && xp <= x_B + 2 * rp && xp >= x_B - ncol * fdx - 2 * rp && zp >= -2 * rp &&
        zp <= H_B + 2 * rp) {
      auto a = acc.access();
      const Vec3 xi = load3(x, p);
      for (int c = offsets(p); c < offsets(p + 1); ++c) {
        if (overlap(c) <= 0) continue;
        const int j = neighbors(c);
        if (j >= n_local && gid(p) > gid(j)) continue;  // a ghost's pair: its other rank counts it
        const Vec3 d = xi - load3(x, j);
        const double inv = 1.0 / norm(d);
        const double f = rp / (rp + r(j));
        const double px = xp + f * (x(j, 0) - xp), pz = zp + f * (x(j, 2) - zp);
        int col, bin;
        double ux, uz;
        if (!fabric_contact(px, pz, inv * d.x, inv * d.z, x_B, H_B, fdx, ncol, col, bin, ux, uz)) continue;
        a(off_hist + fabric_bins * col + bin) += 1.0;
        a(off_tensor + n_tensor * col + 0) += ux * ux;
        a(off_tensor + n_tensor * col + 1) += ux * uz;
        a(off_tensor + n_tensor * col + 2) += uz * uz;
      }
    }
  }
};

}  // namespace

double max_grain_diameter(const Grains& grains) {
  auto r = grains.r;
  double rmax = 0.0;
  Kokkos::parallel_reduce(
      "hdz::analysis::max_radius", Kokkos::RangePolicy<ExecSpace>(0, grains.n_owned),
      KOKKOS_LAMBDA(int p, double& acc) { acc = acc > r(p) ? acc : r(p); }, Kokkos::Max<double>(rmax));
  return 2.0 * rmax;
}

std::vector<std::int64_t> select_in_box(const Grains& grains, const Vec3& lo, const Vec3& hi, double r_min,
                                        double r_max, int max_n) {
  const int n = grains.n_owned;
  auto x = grains.x;
  auto r = grains.r;
  auto gid = grains.gid;
  IdView<MemSpace> picked("hdz::analysis::select_in_box", n);
  Kokkos::parallel_for(
      "hdz::analysis::select_in_box", Kokkos::RangePolicy<ExecSpace>(0, n), KOKKOS_LAMBDA(int p) {
        const bool in = x(p, 0) >= lo.x && x(p, 0) <= hi.x && x(p, 1) >= lo.y && x(p, 1) <= hi.y &&
                        x(p, 2) >= lo.z && x(p, 2) <= hi.z && r(p) >= r_min && r(p) <= r_max;
        picked(p) = in ? gid(p) : -1;
      });
  auto h = Kokkos::create_mirror_view_and_copy(HostSpace(), picked);
  std::vector<std::int64_t> ids;
  for (int p = 0; p < n; ++p)
    if (h(p) >= 0) ids.push_back(h(p));
  std::sort(ids.begin(), ids.end());
  if (max_n > 0 && static_cast<int>(ids.size()) > max_n) ids.resize(max_n);
  return ids;
}

InSituAnalysis::InSituAnalysis(const AnalysisGeometry& geometry, const AnalysisParams& params,
                               double window_hint)
    : geom_(geometry), params_(params) {
  if (std::isnan(geom_.x_gauge)) geom_.x_gauge = geom_.x_B - 0.3;
  const double window = params_.window > 0 ? params_.window : window_hint;
  if (!(window > 0)) throw std::invalid_argument("hdz::analysis: the window size must be positive");
  params_.window = window;
  if (params_.cells_per_window < 1) params_.cells_per_window = 1;
  if (params_.map_upstream <= 0) params_.map_upstream = 5.0 * geom_.H_B;
  if (params_.map_downstream <= 0) params_.map_downstream = geom_.W_B + geom_.H_B;
  if (params_.map_height <= 0) params_.map_height = 2.5 * geom_.H_B;
  if (params_.gauge_length <= 0) params_.gauge_length = window;
  if (params_.gauge_height <= 0) params_.gauge_height = 4.0 * geom_.H_B;

  // Cell edges are aligned with the barrier face so that windows never straddle it by chance.
  const double s = window / params_.cells_per_window;
  const int n_up = static_cast<int>(std::ceil(params_.map_upstream / s - 1e-9));
  const int n_down = static_cast<int>(std::ceil(params_.map_downstream / s - 1e-9));
  grid_.s = s;
  grid_.k = params_.cells_per_window;
  grid_.x0 = geom_.x_B - n_up * s;
  grid_.z0 = 0.0;
  grid_.ncx = n_up + n_down;
  grid_.ncz = static_cast<int>(std::ceil(params_.map_height / s - 1e-9));
  if (grid_.n_windows() <= 0) throw std::invalid_argument("hdz::analysis: the map has no window");

  const int nw = grid_.n_windows();
  // Fabric columns of half a stride: L_d from the zonation is a multiple of s/2 (docs), so the
  // zone limit falls on a column edge.
  fabric_dx_ = 0.5 * s;
  fabric_cols_ = static_cast<int>(std::ceil(params_.map_upstream / fabric_dx_ - 1e-9));
  gauge_dz_ = window;
  gauge_len_ = params_.gauge_length;
  gauge_bins_ = static_cast<int>(std::ceil(params_.gauge_height / gauge_dz_ - 1e-9));

  off_gauge_ = n_moments * nw;
  off_hist_ = off_gauge_ + n_gauge * gauge_bins_;
  off_tensor_ = off_hist_ + fabric_bins * fabric_cols_;
  // Front bins from the back of the channel to the map's downstream end.
  if (params_.front_dx <= 0) params_.front_dx = window;
  if (params_.front_solid_area <= 0) params_.front_solid_area = 4.0 * window * window;
  front_dx_ = params_.front_dx;
  front_bins_ =
      std::max(1, static_cast<int>(std::ceil((geom_.x_B + params_.map_downstream) / front_dx_ - 1e-9)));
  off_front_ = off_tensor_ + n_tensor * fabric_cols_;
  acc1_ = FlatView("hdz::analysis::pass1_sums", off_front_ + front_bins_);
  acc2_ = FlatView("hdz::analysis::pass2_sums", 2 * nw);
  sv_acc1_ = FlatScatter(acc1_);
  sv_acc2_ = FlatScatter(acc2_);
  gauge_top_ = Kokkos::View<double*, HostSpace>("hdz::analysis::gauge_top", gauge_bins_);
  set_tracer_groups({});
}

void InSituAnalysis::set_tracer_groups(const std::vector<TracerGroup>& groups) {
  groups_ = groups;
  std::vector<std::int64_t> all;
  std::vector<int> off{0};
  for (auto& g : groups_) {
    std::sort(g.gids.begin(), g.gids.end());
    g.gids.erase(std::unique(g.gids.begin(), g.gids.end()), g.gids.end());
    all.insert(all.end(), g.gids.begin(), g.gids.end());
    off.push_back(static_cast<int>(all.size()));
  }
  tracer_ids_ = Kokkos::View<std::int64_t*, MemSpace>("hdz::analysis::tracer_ids", all.size());
  tracer_offsets_ = Kokkos::View<int*, MemSpace>("hdz::analysis::tracer_offsets", off.size());
  auto hi = Kokkos::create_mirror_view(tracer_ids_);
  auto ho = Kokkos::create_mirror_view(tracer_offsets_);
  for (std::size_t k = 0; k < all.size(); ++k) hi(k) = all[k];
  for (std::size_t k = 0; k < off.size(); ++k) ho(k) = off[k];
  Kokkos::deep_copy(tracer_ids_, hi);
  Kokkos::deep_copy(tracer_offsets_, ho);
  sums_ = Kokkos::View<double*, HostSpace>("hdz::analysis::pass1_reduction",
                                           n_system + n_tracer * groups_.size() + gauge_bins_);
}

AnalysisFrame InSituAnalysis::compute(const Grains& grains, const ContactSnapshot& contacts, double time,
                                      std::int64_t step) {
  Kokkos::Profiling::pushRegion("hdz::analysis::compute");
  AnalysisFrame frame;
  frame.step = step;
  frame.time = time;
  frame.normalization = params_.normalization;
  frame.grid = grid_;
  grain_pass(grains, nullptr, &contacts, frame);
  fluctuation_pass(grains);
  collect(frame);
  Kokkos::Profiling::popRegion();
  return frame;
}

AnalysisFrame InSituAnalysis::compute(const Grains& grains, const dem::ContactList& contacts, double time,
                                      std::int64_t step) {
  Kokkos::Profiling::pushRegion("hdz::analysis::compute");
  AnalysisFrame frame;
  frame.step = step;
  frame.time = time;
  frame.normalization = params_.normalization;
  frame.grid = grid_;
  grain_pass(grains, &contacts, nullptr, frame);
  fluctuation_pass(grains);
  collect(frame);
  Kokkos::Profiling::popRegion();
  return frame;
}

void InSituAnalysis::grain_pass(const Grains& grains, const dem::ContactList* rows,
                                const ContactSnapshot* snapshot, AnalysisFrame& frame) {
  Kokkos::Profiling::pushRegion("hdz::analysis::grain_pass");
  const int n = grains.n_owned;
  zero_fill(acc1_);
  sv_acc1_.reset();

  const double th = geom_.theta_deg * pi / 180.0;
  GrainPass f;
  const int off_top = n_system + n_tracer * static_cast<int>(groups_.size());
  f.value_count = off_top + gauge_bins_;
  f.off_top = off_top;
  f.x = grains.x;
  f.v = grains.v;
  f.w = grains.w;
  f.ff = ff_total_.extent(0) >= static_cast<std::size_t>(n) && n > 0 ? ff_total_ : grains.f_fluid;
  f.r = grains.r;
  f.m = grains.m;
  f.gid = grains.gid;
  f.n_local = n;
  f.has_ed = e_diss_.extent(0) >= static_cast<std::size_t>(n) && n > 0;
  f.e_d = f.has_ed ? e_diss_ : ScalarView<MemSpace>();
  f.g_sin = geom_.g * std::sin(th);
  f.g_cos = geom_.g * std::cos(th);
  f.grid = grid_;
  f.xg = geom_.x_gauge;
  f.half = 0.5 * gauge_len_;
  f.dz = gauge_dz_;
  f.nb = gauge_bins_;
  if (rows) {
    f.offsets = rows->offsets;
    f.neighbors = rows->neighbors;
    f.overlap = rows->overlap;
    f.n_rows = std::min(rows->n_grains, n);
  }
  f.x_B = geom_.x_B;
  f.H_B = geom_.H_B;
  f.fdx = fabric_dx_;
  f.ncol = fabric_cols_;
  f.ids = tracer_ids_;
  f.id_offsets = tracer_offsets_;
  f.n_groups = static_cast<int>(groups_.size());
  f.acc = sv_acc1_;
  f.off_gauge = off_gauge_;
  f.off_hist = off_hist_;
  f.off_tensor = off_tensor_;
  f.front_dx = front_dx_;
  f.n_front = front_bins_;
  f.off_front = off_front_;
  Kokkos::parallel_reduce("hdz::analysis::grain_pass", Kokkos::RangePolicy<ExecSpace>(0, n), f, sums_);
  if (snapshot) snapshot_fabric(grains, *snapshot);
  Kokkos::Experimental::contribute(acc1_, sv_acc1_);
  if (ranks_) {
    // The partial sums of every rank: the scatter array, then the reduction's sums and maxima.
    reduce_over_ranks(acc1_);
    std::vector<double> add, top;
    for (int k = 0; k < f.value_count; ++k) (f.is_max(k) ? top : add).push_back(sums_(k));
    ranks_->sum(add.data(), static_cast<int>(add.size()));
    ranks_->max(top.data(), static_cast<int>(top.size()));
    std::size_t ia = 0, it = 0;
    for (int k = 0; k < f.value_count; ++k) sums_(k) = f.is_max(k) ? top[it++] : add[ia++];
  }
  for (int b = 0; b < gauge_bins_; ++b) gauge_top_(b) = sums_(off_top + b);

  frame.E_kt = sums_(0);
  frame.E_kr = sums_(1);
  frame.E_p = sums_(2);
  frame.mass = sums_(3);
  frame.n_grains = sums_(4);
  frame.x_front = sums_(4) > 0 ? sums_(front_slot) : nan;
  frame.tracers.clear();
  for (std::size_t k = 0; k < groups_.size(); ++k) {
    const int o = n_system + n_tracer * static_cast<int>(k);
    TracerSample t;
    t.n = sums_(o);
    if (t.n > 0) {
      t.E_kt = sums_(o + 1) / t.n;
      t.E_kr = sums_(o + 2) / t.n;
      t.E_p = sums_(o + 3) / t.n;
      t.E_d = f.has_ed ? sums_(o + 4) / t.n : nan;
      t.F_fx = sums_(o + 5) / t.n;
      t.F_fz = sums_(o + 6) / t.n;
      t.z_rel = sums_(o + 7) / t.n / geom_.H_B;
    }
    frame.tracers.push_back(t);
  }
  Kokkos::Profiling::popRegion();
}

void InSituAnalysis::snapshot_fabric(const Grains& grains, const ContactSnapshot& contacts) {
  const int nc = contacts.n;
  if (nc <= 0) return;
  auto pair = contacts.pair;
  auto nrm = contacts.normal;
  auto pt = contacts.point;
  const bool has_point = contacts.point.extent(0) >= static_cast<std::size_t>(nc);
  auto x = grains.x;
  auto r = grains.r;
  auto acc = sv_acc1_;
  const double x_B = geom_.x_B, H_B = geom_.H_B, dx = fabric_dx_;
  const int ncol = fabric_cols_, off_hist = off_hist_, off_tensor = off_tensor_;
  Kokkos::parallel_for(
      "hdz::analysis::contact_fabric", Kokkos::RangePolicy<ExecSpace>(0, nc), KOKKOS_LAMBDA(int c) {
        const int i = pair(c, 0), j = pair(c, 1);
        if (i < 0 || j < 0) return;  // wall contacts are not grain-grain fabric
        double px, pz;
        if (has_point) {
          px = pt(c, 0);
          pz = pt(c, 2);
        } else {
          const double f = r(i) / (r(i) + r(j));
          px = x(i, 0) + f * (x(j, 0) - x(i, 0));
          pz = x(i, 2) + f * (x(j, 2) - x(i, 2));
        }
        int col, bin;
        double ux, uz;
        if (!fabric_contact(px, pz, nrm(c, 0), nrm(c, 2), x_B, H_B, dx, ncol, col, bin, ux, uz)) return;
        auto a = acc.access();
        a(off_hist + fabric_bins * col + bin) += 1.0;
        a(off_tensor + n_tensor * col + 0) += ux * ux;
        a(off_tensor + n_tensor * col + 1) += ux * uz;
        a(off_tensor + n_tensor * col + 2) += uz * uz;
      });
}

void InSituAnalysis::fluctuation_pass(const Grains& grains) {
  Kokkos::Profiling::pushRegion("hdz::analysis::fluctuation_pass");
  const int n = grains.n_owned;
  const WindowGrid grid = grid_;
  auto x = grains.x;
  auto v = grains.v;
  auto w = grains.w;
  auto r = grains.r;
  auto m = grains.m;
  auto mom1 = acc1_;
  auto sv2 = sv_acc2_;
  zero_fill(acc2_);
  sv2.reset();
  Kokkos::parallel_for(
      "hdz::analysis::window_fluctuations", Kokkos::RangePolicy<ExecSpace>(0, n), KOKKOS_LAMBDA(int p) {
        int i_lo, i_hi, j_lo, j_hi;
        if (!grid.windows_of(x(p, 0), x(p, 2), i_lo, i_hi, j_lo, j_hi)) return;
        auto acc = sv2.access();
        const double mp = m(p), ip = sphere_inertia(mp, r(p));
        const double speed = norm(load3(v, p)), spin = norm(load3(w, p));
        for (int j = j_lo; j <= j_hi; ++j)
          for (int i = i_lo; i <= i_hi; ++i) {
            const int q = grid.index(i, j);
            const double nq = mom1(n_moments * q);
            const double du = speed - mom1(n_moments * q + 2) / nq, dw = spin - mom1(n_moments * q + 3) / nq;
            acc(2 * q + 0) += mp * du * du;
            acc(2 * q + 1) += ip * dw * dw;
          }
      });
  Kokkos::Experimental::contribute(acc2_, sv2);
  if (ranks_) reduce_over_ranks(acc2_);
  Kokkos::Profiling::popRegion();
}

void InSituAnalysis::collect(AnalysisFrame& frame) {
  Kokkos::Profiling::pushRegion("hdz::analysis::collect");
  // On a host backend these are the arrays themselves (no copy).
  auto h1 = Kokkos::create_mirror_view_and_copy(HostSpace(), acc1_);
  auto h2 = Kokkos::create_mirror_view_and_copy(HostSpace(), acc2_);

  // Window values: temperatures (SPEC's formulas), solid fraction over the window's full-width
  // volume, mass-weighted mean velocity.
  const int nw = grid_.n_windows();
  const Normalization norm_kind = params_.normalization;
  const double vol_window = grid_.window_size() * grid_.window_size() * geom_.W;
  const double min_n = params_.min_grains;
  frame.count.resize(nw);
  frame.T_s.resize(nw);
  frame.T_t.resize(nw);
  frame.T_r.resize(nw);
  frame.phi.resize(nw);
  frame.vx.resize(nw);
  frame.vz.resize(nw);
  for (int q = 0; q < nw; ++q) {
    const double* mo = &h1(n_moments * q);
    const double nq = mo[0], sm = mo[1], du2 = h2(2 * q), dw2 = h2(2 * q + 1);
    const bool empty = nq < min_n;  // too few grains to define a temperature: empty, not 0
    frame.count[q] = nq;
    frame.T_s[q] = empty ? nan : modified_granular_temperature(norm_kind, nq, sm, du2, dw2);
    frame.T_t[q] = empty ? nan : translational_temperature(norm_kind, nq, sm, du2);
    frame.T_r[q] = empty ? nan : rotational_temperature(norm_kind, nq, sm, dw2);
    frame.phi[q] = mo[4] / vol_window;
    frame.vx[q] = nq > 0 ? (sm > 0 ? mo[5] / sm : 0.0) : nan;
    frame.vz[q] = nq > 0 ? (sm > 0 ? mo[6] / sm : 0.0) : nan;
  }

  // Gauge.
  const int nb = gauge_bins_;
  frame.gauge_dz = gauge_dz_;
  const double vol_bin = gauge_len_ * gauge_dz_ * geom_.W;
  frame.gauge_phi.resize(nb);
  frame.gauge_mass.resize(nb);
  frame.gauge_mvx.resize(nb);
  frame.gauge_top.resize(nb);
  for (int b = 0; b < nb; ++b) {
    const double* g = &h1(off_gauge_ + n_gauge * b);
    frame.gauge_phi[b] = g[0] / vol_bin;
    frame.gauge_mass[b] = g[1];
    frame.gauge_mvx[b] = g[2];
    frame.gauge_top[b] = g[1] > 0 ? gauge_top_(b) : 0.0;  // an empty bin has top 0
  }

  // Fabric per column.
  frame.fabric_dx = fabric_dx_;
  frame.fabric_cols = fabric_cols_;
  const double* hist = h1.data() + off_hist_;
  const double* tensor = h1.data() + off_tensor_;
  frame.fabric_hist.assign(hist, hist + static_cast<std::size_t>(fabric_cols_) * fabric_bins);
  frame.fabric_tensor.assign(tensor, tensor + static_cast<std::size_t>(fabric_cols_) * n_tensor);

  // Solid depth per front bin: the depth-integrated solid fraction, V / (front_dx W).
  frame.front_dx = front_dx_;
  frame.front_depth.resize(front_bins_);
  const double area = front_dx_ * geom_.W;
  for (int b = 0; b < front_bins_; ++b) frame.front_depth[b] = h1(off_front_ + b) / area;
  Kokkos::Profiling::popRegion();
}

void InSituAnalysis::reduce_over_ranks(const FlatView& a) const {
  auto h = Kokkos::create_mirror_view_and_copy(HostSpace(), a);
  ranks_->sum(h.data(), static_cast<int>(h.extent(0)));
  Kokkos::deep_copy(a, h);
}

}  // namespace hdz::analysis
