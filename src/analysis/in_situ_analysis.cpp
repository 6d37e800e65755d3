// Device phase of the in-situ HDZ analysis (SPEC.md section 5): window moments by scatter, the
// two-pass temperatures, fabric histograms, the gauge profile, and energy/tracer reductions.
#include "src/analysis/in_situ_analysis.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace hdz::analysis {

namespace {

constexpr double pi = 3.14159265358979323846;

// Whole-system sums: E_kt, E_kr, E_p, mass, count. An array reduction (one pass, one join
// tree) so the host backend gives the same bits for a given thread count.
struct SystemSums {
  using value_type = double[];
  using size_type = int;
  static constexpr int n_values = 5;
  int value_count = n_values;
  Vec3View<MemSpace> x, v, w;
  ScalarView<MemSpace> r, m;
  double g_sin, g_cos;

  KOKKOS_INLINE_FUNCTION void init(value_type acc) const {
    for (int k = 0; k < n_values; ++k) acc[k] = 0.0;
  }
#if KOKKOS_VERSION >= 40000
  KOKKOS_INLINE_FUNCTION void join(value_type dst, const value_type src) const {
#else
  KOKKOS_INLINE_FUNCTION void join(volatile value_type dst, const volatile value_type src) const {
#endif
      for (int k = 0; k < n_values; ++k) dst[k] += src[k];
} KOKKOS_INLINE_FUNCTION void operator()(int p, value_type acc) const {
  const double mp = m(p), ip = sphere_inertia(mp, r(p));
  acc[0] += 0.5 * mp * norm2(load3(v, p));
  acc[1] += 0.5 * ip * norm2(load3(w, p));
  acc[2] += mp * (g_cos * x(p, 2) - g_sin * x(p, 0));
  acc[3] += mp;
  acc[4] += 1.0;
}
};  // namespace

// Sums over one tracked group (membership by binary search in its sorted ids):
// n, E_kt, E_kr, E_p, E_d, F_fx, F_fz, z.
struct TracerSums {
  using value_type = double[];
  using size_type = int;
  static constexpr int n_values = 8;
  int value_count = n_values;
  Vec3View<MemSpace> x, v, w, ff;
  ScalarView<MemSpace> r, m, e_d;
  IdView<MemSpace> gid;
  Kokkos::View<std::int64_t*, MemSpace> members;
  double g_sin, g_cos;
  bool has_ed;

  KOKKOS_INLINE_FUNCTION void init(value_type acc) const {
    for (int k = 0; k < n_values; ++k) acc[k] = 0.0;
  }
#if KOKKOS_VERSION >= 40000
  KOKKOS_INLINE_FUNCTION void join(value_type dst, const value_type src) const {
#else
  KOKKOS_INLINE_FUNCTION void join(volatile value_type dst, const volatile value_type src) const {
#endif
      for (int k = 0; k < n_values; ++k) dst[k] += src[k];
} KOKKOS_INLINE_FUNCTION bool member(std::int64_t id) const {
  int lo = 0, hi = static_cast<int>(members.extent(0));
  while (lo < hi) {
    const int mid = (lo + hi) / 2;
    if (members(mid) < id)
      lo = mid + 1;
    else
      hi = mid;
  }
  return lo < static_cast<int>(members.extent(0)) && members(lo) == id;
}
KOKKOS_INLINE_FUNCTION void operator()(int p, value_type acc) const {
  if (!member(gid(p))) return;
  const double mp = m(p);
  acc[0] += 1.0;
  acc[1] += 0.5 * mp * norm2(load3(v, p));
  acc[2] += 0.5 * sphere_inertia(mp, r(p)) * norm2(load3(w, p));
  acc[3] += mp * (g_cos * x(p, 2) - g_sin * x(p, 0));
  acc[4] += has_ed ? e_d(p) : 0.0;
  acc[5] += ff(p, 0);
  acc[6] += ff(p, 2);
  acc[7] += x(p, 2);
}
};  // namespace hdz::analysis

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
  mom1_ = MomentView("hdz::analysis::moments1", nw, 7);
  mom2_ = MomentView("hdz::analysis::moments2", nw, 2);
  out_ = MomentView("hdz::analysis::window_out", nw, 7);
  sv1_ = SumScatter(mom1_);
  sv2_ = SumScatter(mom2_);

  // Fabric columns of half a stride: L_d from the zonation is a multiple of s/2 (docs), so the
  // zone limit falls on a column edge.
  fabric_dx_ = 0.5 * s;
  fabric_cols_ = static_cast<int>(std::ceil(params_.map_upstream / fabric_dx_ - 1e-9));
  fab_hist_ = CountView("hdz::analysis::fabric_hist", fabric_cols_, fabric_bins);
  sv_fab_ = CountScatter(fab_hist_);
  fab_tensor_ = MomentView("hdz::analysis::fabric_tensor", fabric_cols_, 3);
  sv_fab_tensor_ = SumScatter(fab_tensor_);

  gauge_dz_ = window;
  gauge_len_ = params_.gauge_length;
  gauge_bins_ = static_cast<int>(std::ceil(params_.gauge_height / gauge_dz_ - 1e-9));
  gauge_sums_ = MomentView("hdz::analysis::gauge_sums", gauge_bins_, 3);
  sv_gauge_ = SumScatter(gauge_sums_);
  gauge_top_ = Kokkos::View<double*, Kokkos::LayoutRight, MemSpace>("hdz::analysis::gauge_top", gauge_bins_);
  sv_gauge_top_ = MaxScatter(gauge_top_);
}

void InSituAnalysis::set_tracer_groups(const std::vector<TracerGroup>& groups) {
  groups_ = groups;
  group_gids_.clear();
  for (auto& g : groups_) {
    std::sort(g.gids.begin(), g.gids.end());
    g.gids.erase(std::unique(g.gids.begin(), g.gids.end()), g.gids.end());
    Kokkos::View<std::int64_t*, MemSpace> d("hdz::analysis::tracer_ids", g.gids.size());
    auto h = Kokkos::create_mirror_view(d);
    for (std::size_t k = 0; k < g.gids.size(); ++k) h(k) = g.gids[k];
    Kokkos::deep_copy(d, h);
    group_gids_.push_back(d);
  }
}

AnalysisFrame InSituAnalysis::compute(const Grains& grains, const ContactSnapshot& contacts, double time,
                                      std::int64_t step) {
  Kokkos::Profiling::pushRegion("hdz::analysis::compute");
  AnalysisFrame frame;
  frame.step = step;
  frame.time = time;
  frame.normalization = params_.normalization;
  frame.grid = grid_;
  window_maps(grains, frame);
  fabric(grains, contacts, frame);
  gauge(grains, frame);
  sums(grains, frame);
  Kokkos::Profiling::popRegion();
  return frame;
}

void InSituAnalysis::window_maps(const Grains& grains, AnalysisFrame& frame) {
  Kokkos::Profiling::pushRegion("hdz::analysis::window_maps");
  const int n = grains.n_owned;
  const WindowGrid grid = grid_;
  const int nw = grid.n_windows();
  auto x = grains.x;
  auto v = grains.v;
  auto w = grains.w;
  auto r = grains.r;
  auto m = grains.m;
  auto mom1 = mom1_;
  auto mom2 = mom2_;
  auto out = out_;
  auto sv1 = sv1_;
  auto sv2 = sv2_;

  // Pass 1: linear moments of every window containing the grain (centre-in-window rule).
  Kokkos::deep_copy(mom1, 0.0);
  sv1.reset();
  Kokkos::parallel_for(
      "hdz::analysis::window_moments", Kokkos::RangePolicy<ExecSpace>(0, n), KOKKOS_LAMBDA(int p) {
        int i_lo, i_hi, j_lo, j_hi;
        if (!grid.windows_of(x(p, 0), x(p, 2), i_lo, i_hi, j_lo, j_hi)) return;
        auto acc = sv1.access();
        const double mp = m(p), rp = r(p);
        const double speed = norm(load3(v, p)), spin = norm(load3(w, p));
        const double vol = (4.0 / 3.0) * 3.14159265358979323846 * rp * rp * rp;
        for (int j = j_lo; j <= j_hi; ++j)
          for (int i = i_lo; i <= i_hi; ++i) {
            const int q = grid.index(i, j);
            acc(q, 0) += 1.0;
            acc(q, 1) += mp;
            acc(q, 2) += speed;
            acc(q, 3) += spin;
            acc(q, 4) += vol;
            acc(q, 5) += mp * v(p, 0);
            acc(q, 6) += mp * v(p, 2);
          }
      });
  Kokkos::Experimental::contribute(mom1, sv1);

  // Pass 2: fluctuations about the window means <|u|>, <|w|> of pass 1.
  Kokkos::deep_copy(mom2, 0.0);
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
            const double nq = mom1(q, 0);
            const double du = speed - mom1(q, 2) / nq, dw = spin - mom1(q, 3) / nq;
            acc(q, 0) += mp * du * du;
            acc(q, 1) += ip * dw * dw;
          }
      });
  Kokkos::Experimental::contribute(mom2, sv2);

  // Window values: temperatures (SPEC's formulas), solid fraction over the window's full-width
  // volume, mass-weighted mean velocity.
  const Normalization norm_kind = params_.normalization;
  const double vol_window = grid.window_size() * grid.window_size() * geom_.W;
  Kokkos::parallel_for(
      "hdz::analysis::window_temperatures", Kokkos::RangePolicy<ExecSpace>(0, nw), KOKKOS_LAMBDA(int q) {
        const double nq = mom1(q, 0), sm = mom1(q, 1);
        out(q, 0) = nq;
        out(q, 1) = modified_granular_temperature(norm_kind, nq, sm, mom2(q, 0), mom2(q, 1));
        out(q, 2) = translational_temperature(norm_kind, nq, sm, mom2(q, 0));
        out(q, 3) = rotational_temperature(norm_kind, nq, sm, mom2(q, 1));
        out(q, 4) = mom1(q, 4) / vol_window;
        out(q, 5) = sm > 0 ? mom1(q, 5) / sm : 0.0;
        out(q, 6) = sm > 0 ? mom1(q, 6) / sm : 0.0;
      });
  auto h = Kokkos::create_mirror_view_and_copy(HostSpace(), out);
  frame.count.resize(nw);
  frame.T_s.resize(nw);
  frame.T_t.resize(nw);
  frame.T_r.resize(nw);
  frame.phi.resize(nw);
  frame.vx.resize(nw);
  frame.vz.resize(nw);
  const double min_n = params_.min_grains;
  for (int q = 0; q < nw; ++q) {
    const bool empty = h(q, 0) < min_n;  // too few grains to define a temperature: empty, not 0
    frame.count[q] = h(q, 0);
    frame.T_s[q] = empty ? nan : h(q, 1);
    frame.T_t[q] = empty ? nan : h(q, 2);
    frame.T_r[q] = empty ? nan : h(q, 3);
    frame.phi[q] = h(q, 4);
    frame.vx[q] = h(q, 0) > 0 ? h(q, 5) : nan;
    frame.vz[q] = h(q, 0) > 0 ? h(q, 6) : nan;
  }
  Kokkos::Profiling::popRegion();
}

void InSituAnalysis::fabric(const Grains& grains, const ContactSnapshot& contacts, AnalysisFrame& frame) {
  Kokkos::Profiling::pushRegion("hdz::analysis::fabric");
  auto hist = fab_hist_;
  auto tens = fab_tensor_;
  auto sv_h = sv_fab_;
  auto sv_t = sv_fab_tensor_;
  Kokkos::deep_copy(hist, 0);
  Kokkos::deep_copy(tens, 0.0);
  sv_h.reset();
  sv_t.reset();
  const int nc = contacts.n;
  if (nc > 0) {
    auto pair = contacts.pair;
    auto nrm = contacts.normal;
    auto pt = contacts.point;
    const bool has_point = contacts.point.extent(0) >= static_cast<std::size_t>(nc);
    auto x = grains.x;
    auto r = grains.r;
    const double x_B = geom_.x_B, H_B = geom_.H_B, dx = fabric_dx_;
    const int ncol = fabric_cols_;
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
          if (!(pz >= 0.0 && pz <= H_B)) return;
          double q = (x_B - px) / dx;
          const double qr = static_cast<double>(static_cast<long>(q + 0.5));
          if (math::fabs(q - qr) < 1e-9) q = qr;  // on a column edge (see fabric_edge_snap)
          if (q < 0.0) return;                    // downstream of the face
          int col = static_cast<int>(q);
          if (static_cast<double>(col) == q) col -= 1;  // column c holds (c, c+1] * dx upstream
          if (col < 0) col = 0;                         // the face itself
          if (col >= ncol) return;
          const int b = fabric_bin(nrm(c, 0), nrm(c, 2));
          if (b < 0) return;
          const double l = math::sqrt(nrm(c, 0) * nrm(c, 0) + nrm(c, 2) * nrm(c, 2));
          const double ux = nrm(c, 0) / l, uz = nrm(c, 2) / l;
          auto ah = sv_h.access();
          auto at = sv_t.access();
          ah(col, b) += 1;
          at(col, 0) += ux * ux;
          at(col, 1) += ux * uz;
          at(col, 2) += uz * uz;
        });
  }
  Kokkos::Experimental::contribute(hist, sv_h);
  Kokkos::Experimental::contribute(tens, sv_t);
  auto hh = Kokkos::create_mirror_view_and_copy(HostSpace(), hist);
  auto ht = Kokkos::create_mirror_view_and_copy(HostSpace(), tens);
  frame.fabric_dx = fabric_dx_;
  frame.fabric_cols = fabric_cols_;
  frame.fabric_hist.resize(static_cast<std::size_t>(fabric_cols_) * fabric_bins);
  frame.fabric_tensor.resize(static_cast<std::size_t>(fabric_cols_) * 3);
  for (int c = 0; c < fabric_cols_; ++c) {
    for (int b = 0; b < fabric_bins; ++b) frame.fabric_hist[c * fabric_bins + b] = hh(c, b);
    for (int k = 0; k < 3; ++k) frame.fabric_tensor[c * 3 + k] = ht(c, k);
  }
  Kokkos::Profiling::popRegion();
}

void InSituAnalysis::gauge(const Grains& grains, AnalysisFrame& frame) {
  Kokkos::Profiling::pushRegion("hdz::analysis::gauge");
  auto sums = gauge_sums_;
  auto top = gauge_top_;
  auto sv_s = sv_gauge_;
  auto sv_top = sv_gauge_top_;
  Kokkos::deep_copy(sums, 0.0);
  Kokkos::deep_copy(top, 0.0);
  sv_s.reset();
  sv_top.reset();
  auto x = grains.x;
  auto v = grains.v;
  auto r = grains.r;
  auto m = grains.m;
  const double xg = geom_.x_gauge, half = 0.5 * gauge_len_, dz = gauge_dz_;
  const int nb = gauge_bins_;
  Kokkos::parallel_for(
      "hdz::analysis::gauge", Kokkos::RangePolicy<ExecSpace>(0, grains.n_owned), KOKKOS_LAMBDA(int p) {
        if (!(math::fabs(x(p, 0) - xg) <= half) || !(x(p, 2) >= 0.0)) return;
        const int b = static_cast<int>(x(p, 2) / dz);
        if (b >= nb) return;
        const double rp = r(p);
        auto as = sv_s.access();
        auto at = sv_top.access();
        as(b, 0) += (4.0 / 3.0) * 3.14159265358979323846 * rp * rp * rp;
        as(b, 1) += m(p);
        as(b, 2) += m(p) * v(p, 0);
        at(b).update(x(p, 2) + rp);
      });
  Kokkos::Experimental::contribute(sums, sv_s);
  Kokkos::Experimental::contribute(top, sv_top);
  auto hs = Kokkos::create_mirror_view_and_copy(HostSpace(), sums);
  auto ht = Kokkos::create_mirror_view_and_copy(HostSpace(), top);
  frame.gauge_dz = dz;
  const double vol_bin = gauge_len_ * dz * geom_.W;
  frame.gauge_phi.resize(nb);
  frame.gauge_mass.resize(nb);
  frame.gauge_mvx.resize(nb);
  frame.gauge_top.resize(nb);
  for (int b = 0; b < nb; ++b) {
    frame.gauge_phi[b] = hs(b, 0) / vol_bin;
    frame.gauge_mass[b] = hs(b, 1);
    frame.gauge_mvx[b] = hs(b, 2);
    // An atomic (GPU) ScatterMax resets its target to the lowest double; an empty bin has top 0.
    frame.gauge_top[b] = hs(b, 1) > 0 ? ht(b) : 0.0;
  }
  Kokkos::Profiling::popRegion();
}

void InSituAnalysis::sums(const Grains& grains, AnalysisFrame& frame) {
  Kokkos::Profiling::pushRegion("hdz::analysis::sums");
  const double th = geom_.theta_deg * pi / 180.0;
  const double g_sin = geom_.g * std::sin(th), g_cos = geom_.g * std::cos(th);
  const int n = grains.n_owned;
  {
    SystemSums f;
    f.x = grains.x;
    f.v = grains.v;
    f.w = grains.w;
    f.r = grains.r;
    f.m = grains.m;
    f.g_sin = g_sin;
    f.g_cos = g_cos;
    Kokkos::View<double*, HostSpace> res("hdz::analysis::system_sums", SystemSums::n_values);
    Kokkos::parallel_reduce("hdz::analysis::system_sums", Kokkos::RangePolicy<ExecSpace>(0, n), f, res);
    frame.E_kt = res(0);
    frame.E_kr = res(1);
    frame.E_p = res(2);
    frame.mass = res(3);
    frame.n_grains = res(4);
  }
  {
    auto x = grains.x;
    auto r = grains.r;
    double front = -1e300;
    Kokkos::parallel_reduce(
        "hdz::analysis::front", Kokkos::RangePolicy<ExecSpace>(0, n),
        KOKKOS_LAMBDA(int p, double& acc) {
          const double e = x(p, 0) + r(p);
          acc = acc > e ? acc : e;
        },
        Kokkos::Max<double>(front));
    frame.x_front = n > 0 ? front : nan;
  }
  frame.tracers.clear();
  for (std::size_t k = 0; k < groups_.size(); ++k) {
    TracerSums f;
    f.x = grains.x;
    f.v = grains.v;
    f.w = grains.w;
    f.ff = grains.f_fluid;
    f.r = grains.r;
    f.m = grains.m;
    f.gid = grains.gid;
    f.members = group_gids_[k];
    f.has_ed = e_diss_.extent(0) >= static_cast<std::size_t>(n) && n > 0;
    f.e_d = f.has_ed ? e_diss_ : ScalarView<MemSpace>();
    f.g_sin = g_sin;
    f.g_cos = g_cos;
    Kokkos::View<double*, HostSpace> res("hdz::analysis::tracer_sums", TracerSums::n_values);
    Kokkos::parallel_reduce("hdz::analysis::tracer_sums", Kokkos::RangePolicy<ExecSpace>(0, n), f, res);
    TracerSample s;
    s.n = res(0);
    if (s.n > 0) {
      s.E_kt = res(1) / s.n;
      s.E_kr = res(2) / s.n;
      s.E_p = res(3) / s.n;
      s.E_d = f.has_ed ? res(4) / s.n : nan;
      s.F_fx = res(5) / s.n;
      s.F_fz = res(6) / s.n;
      s.z_rel = res(7) / s.n / geom_.H_B;
    }
    frame.tracers.push_back(s);
  }
  Kokkos::Profiling::popRegion();
}

}  // namespace hdz::analysis
