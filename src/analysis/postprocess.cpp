// The host phase of the in-situ HDZ analysis (SPEC.md section 5; definitions in docs/analysis.md):
// AnalysisPost's finalize (the derived part of a frame from the statistics of
// src/analysis/statistics.hpp, the run's histories, the pre-impact values, the energy budget, the
// arrest), its summary and its checkpoint state. The HDF5 writer is in postprocess_hdf5.cpp.
#include "src/analysis/postprocess.hpp"

#include <cstring>
#include <stdexcept>
#include <type_traits>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace hdz::analysis {

namespace {

constexpr double pi = 3.14159265358979323846;

void mean_max(const std::vector<double>& T, double& mean, double& max) {
  double s = 0, mx = -1, n = 0;
  for (double t : T)
    if (std::isfinite(t)) {
      s += t;
      n += 1;
      mx = std::max(mx, t);
    }
  mean = n > 0 ? s / n : nan;
  max = n > 0 ? mx : nan;
}

// The scalars of a frame that the summary keeps: one list for the copy (scalars_of) and for the
// checkpoint (state_io), so that they cannot drift apart. fn(a.x, b.x) for each.
template <class A, class B, class Fn>
void frame_scalars(A& a, B& b, Fn&& fn) {
  fn(a.time, b.time);
  fn(a.step, b.step);
  fn(a.zone_s.L_d, b.zone_s.L_d);
  fn(a.zone_s.alpha_deg, b.zone_s.alpha_deg);
  fn(a.zone_t.L_d, b.zone_t.L_d);
  fn(a.zone_r.L_d, b.zone_r.L_d);
  fn(a.h, b.h);
  fn(a.v, b.v);
  fn(a.N_Fr, b.N_Fr);
  fn(a.Ts_max, b.Ts_max);
  fn(a.Tr_share, b.Tr_share);
  fn(a.fit_space, b.fit_space);
  fn(a.transition_space.delta, b.transition_space.delta);
  fn(a.transition_space.Q, b.transition_space.Q);
  fn(a.fabric, b.fabric);
  fn(a.energy_closure_rel, b.energy_closure_rel);
}
}  // namespace

AnalysisPost::AnalysisPost(const AnalysisGeometry& geometry, const AnalysisParams& params)
    : geom_(geometry), params_(params) {
  cos_t_ = std::cos(geom_.theta_deg * pi / 180.0);
  monitored_.resize(params_.monitored.size());
  // The defaults InSituAnalysis resolves, for parameters not passed through it.
  if (params_.front_solid_area <= 0) params_.front_solid_area = 4.0 * params_.window * params_.window;
}

void AnalysisPost::finalize(AnalysisFrame& f) {
  const WindowGrid& g = f.grid;
  // Incoming flow at the gauge, and the pre-impact values: the mean over the frames of the
  // last pre_impact_window seconds before the front first reaches the face.
  gauge_flow(f, params_.gauge_phi_min, f.h, f.v);
  f.N_Fr = f.h > 0 && std::isfinite(f.v) ? f.v / std::sqrt(geom_.g * f.h * cos_t_) : nan;
  f.HB_over_h = f.h > 0 ? geom_.H_B / f.h : nan;

  // Front of the flowing body and its velocity, the slope over the trailing front_window; the
  // leading grain's slope beside it (docs/analysis.md, "Incoming flow").
  f.x_front_body = body_front(f.front_depth, f.front_dx, params_.front_solid_area);
  front_t_.push_back(f.time);
  front_x_.push_back(f.x_front_body);
  front_lead_.push_back(f.x_front);
  {
    const double keep = std::max(params_.front_window, params_.front_pre_window);
    std::size_t old = 0;
    while (old < front_t_.size() && front_t_[old] < f.time - keep - 1e-12) ++old;
    if (2 * old > front_t_.size()) {  // drop the stale prefix once it is the larger half
      front_t_.erase(front_t_.begin(), front_t_.begin() + old);
      front_x_.erase(front_x_.begin(), front_x_.begin() + old);
      front_lead_.erase(front_lead_.begin(), front_lead_.begin() + old);
    }
  }
  const double t_v = f.time - params_.front_window - 1e-12;
  f.v_front = slope_since(front_t_, front_x_, t_v);
  f.v_front_lead = slope_since(front_t_, front_lead_, t_v);
  f.N_Fr_front = f.h > 0 && std::isfinite(f.v_front) ? f.v_front / std::sqrt(geom_.g * f.h * cos_t_) : nan;

  if (std::isnan(t_impact_)) {
    if (f.h > 0 && std::isfinite(f.v)) recent_.push_back({f.time, f.h, f.v});
    while (!recent_.empty() && recent_.front().t < f.time - params_.pre_impact_window)
      recent_.erase(recent_.begin());
    if (f.x_front >= geom_.x_B - 1e-9) {
      t_impact_ = f.time;
      double sh = 0, sv = 0;
      for (auto& s : recent_) {
        sh += s.h / recent_.size();
        sv += s.v / recent_.size();
      }
      if (!recent_.empty()) {
        pre_h_ = sh;
        pre_v_ = sv;
        pre_fr_ = sv / std::sqrt(geom_.g * sh * cos_t_);
      }
      const double t_pre = f.time - params_.front_pre_window - 1e-12;
      pre_v_front_ = slope_since(front_t_, front_x_, t_pre);
      pre_v_lead_ = slope_since(front_t_, front_lead_, t_pre);
      pre_fr_front_ = pre_h_ > 0 ? pre_v_front_ / std::sqrt(geom_.g * pre_h_ * cos_t_) : nan;
    }
  }

  const double depth = params_.alpha_depth > 0
                           ? params_.alpha_depth
                           : (std::isfinite(pre_h_) ? pre_h_ : (f.h > 0 ? f.h : geom_.H_B));
  derive_from_maps(f, depth);

  // Monitored windows.
  f.monitored_Ts.clear();
  for (std::size_t k = 0; k < params_.monitored.size(); ++k) {
    const auto& mw = params_.monitored[k];
    const int i = nearest_index(geom_.x_B + mw.x_rel * geom_.H_B, g.center_x(0), g.s, g.nwx());
    const int j = nearest_index(mw.z_rel * geom_.H_B, g.center_z(0), g.s, g.nwz());
    f.monitored_Ts.push_back(f.T_s[g.index(i, j)]);
    monitored_[k].push_back(f.T_s[g.index(i, j)]);
  }
  times_.push_back(f.time);

  // Energy budget: E = E_kt + E_kr + E_p + E_elastic; closure = [E + D + R - W](t) - [..](t0)
  // with D dissipated, R carried out by removed grains, W work of fluid forces (all cumulative).
  const EnergyInputs& in = f.energy_in;
  f.E_total = f.E_kt + f.E_kr + f.E_p + in.elastic;
  const double budget = f.E_total + in.total_dissipated() + in.removed - in.work_fluid;
  if (!have_ref_) {
    have_ref_ = true;
    ref_budget_ = budget;
  }
  energy_scale_ = std::max({energy_scale_, f.E_kt + f.E_kr, in.total_dissipated(), std::fabs(in.work_fluid)});
  f.energy_closure = budget - ref_budget_;
  f.energy_closure_rel = energy_scale_ > 0 ? f.energy_closure / energy_scale_ : 0.0;
  max_closure_rel_ = std::max(max_closure_rel_, std::fabs(f.energy_closure_rel));

  if (!f.tracers.empty()) {
    tracer_hist_.resize(f.tracers.size());
    for (std::size_t k = 0; k < f.tracers.size(); ++k) tracer_hist_[k].push_back(f.tracers[k]);
    tracer_times_.push_back(f.time);
  }
  f.finalized = true;

  // Keep the scalars of the last frame for the summary (not its maps), and of the last frame
  // while the flow moved: after the arrest the zone is noise (T / max T of round-off).
  last_ = scalars_of(f);
  E_kt_peak_ = std::max(E_kt_peak_, std::isfinite(f.E_kt) ? f.E_kt : 0.0);
  const bool moving = !(f.E_kt < params_.arrest_fraction * E_kt_peak_);
  if (moving) {
    last_moving_ = last_;
    have_moving_ = true;
    t_arrest_ = nan;
    L_d_max_ = std::max(L_d_max_, f.zone_s.L_d);
    const double stride = params_.window / params_.cells_per_window;
    if (f.zone_s.L_d >= params_.map_upstream - stride && !L_d_at_map_edge_) {
      L_d_at_map_edge_ = true;
      t_map_edge_ = f.time;
    }
  } else if (std::isnan(t_arrest_)) {
    t_arrest_ = f.time;
  }
  if (params_.headline_window > 0) add_to_headline_block(f, moving, depth);
}

void AnalysisPost::derive_from_maps(AnalysisFrame& f, double depth) const {
  const WindowGrid& g = f.grid;
  f.T_sN = normalize_map(f.T_s);
  f.T_tN = normalize_map(f.T_t);
  f.T_rN = normalize_map(f.T_r);
  f.zone_s = zonate(g, f.T_sN, geom_.x_B, geom_.H_B, params_.hdz_threshold, depth);
  f.zone_t = zonate(g, f.T_tN, geom_.x_B, geom_.H_B, params_.hdz_threshold, depth);
  f.zone_r = zonate(g, f.T_rN, geom_.x_B, geom_.H_B, params_.hdz_threshold, depth);
  f.fabric = fabric_in_zone(f, f.zone_s.L_d);

  mean_max(f.T_s, f.Ts_mean, f.Ts_max);
  mean_max(f.T_t, f.Tt_mean, f.Tt_max);
  mean_max(f.T_r, f.Tr_mean, f.Tr_max);
  // Rotational share over the region of interest: windows centred in
  // [x_B - max(L_d, H_B), x_B] x [0, H_B].
  {
    const double x_lo = geom_.x_B - std::max(f.zone_s.L_d, geom_.H_B);
    double st = 0, sr = 0, n = 0;
    for (int j = 0; j < g.nwz(); ++j)
      for (int i = 0; i < g.nwx(); ++i) {
        const int q = g.index(i, j);
        const double xc = g.center_x(i), zc = g.center_z(j);
        if (xc < x_lo || xc > geom_.x_B || zc > geom_.H_B || !std::isfinite(f.T_t[q])) continue;
        st += f.T_t[q];
        sr += f.T_r[q];
        n += 1;
      }
    f.Tr_share = n > 0 && st + sr > 0 ? sr / (st + sr) : nan;  // the 1/n of both means cancels
  }

  // Bottom-layer profile upstream of the face and its sigmoid fit.
  {
    const int j = nearest_index(params_.bottom_layer_zrel * geom_.H_B, g.center_z(0), g.s, g.nwz());
    f.profile_x.clear();
    f.profile_Ts.clear();
    for (int i = 0; i < g.nwx(); ++i) {
      const double xc = g.center_x(i), t = f.T_s[g.index(i, j)];
      if (xc >= geom_.x_B || !std::isfinite(t)) continue;
      f.profile_x.push_back(xc);
      f.profile_Ts.push_back(t);
    }
    f.fit_space = fit_boltzmann(f.profile_x, f.profile_Ts);
    f.transition_space = transition_metrics(f.profile_x, f.profile_Ts, f.fit_space, params_.regime_level);
  }
}

void AnalysisPost::add_to_headline_block(const AnalysisFrame& f, bool moving, double depth) {
  MapBlock& b = block_;
  const std::size_t n = f.T_s.size();
  if (b.frames == 0 || b.sum_s.size() != n || b.fabric_hist.size() != f.fabric_hist.size()) {
    b = MapBlock{};
    b.t_first = f.time;
    for (auto* v : {&b.sum_s, &b.sum_t, &b.sum_r, &b.n_s, &b.n_t, &b.n_r, &b.sum_count}) v->assign(n, 0.0);
    b.fabric_hist.assign(f.fabric_hist.size(), 0.0);
    b.fabric_tensor.assign(f.fabric_tensor.size(), 0.0);
  }
  auto add = [n](std::vector<double>& sum, std::vector<double>& cnt, const std::vector<double>& T) {
    for (std::size_t q = 0; q < n; ++q)
      if (std::isfinite(T[q])) {
        sum[q] += T[q];
        cnt[q] += 1;
      }
  };
  add(b.sum_s, b.n_s, f.T_s);
  add(b.sum_t, b.n_t, f.T_t);
  add(b.sum_r, b.n_r, f.T_r);
  for (std::size_t q = 0; q < n && q < f.count.size(); ++q) b.sum_count[q] += f.count[q];
  for (std::size_t q = 0; q < b.fabric_hist.size(); ++q) b.fabric_hist[q] += f.fabric_hist[q];
  for (std::size_t q = 0; q < b.fabric_tensor.size(); ++q) b.fabric_tensor[q] += f.fabric_tensor[q];
  b.frames += 1;
  b.all_moving = b.all_moving && moving;
  b.t_last = f.time;
  if (f.time - b.t_first < params_.headline_window * (1 - 1e-9)) return;

  // The block is complete. Its mean maps: a window's mean over the frames where it was occupied,
  // empty where it was empty in more than half of them (a window the flow only grazed).
  Headline h;
  h.t_first = b.t_first;
  h.t_last = b.t_last;
  h.frames = b.frames;
  h.depth = depth;
  AnalysisFrame& mf = h.maps;
  mf.grid = f.grid;
  mf.time = b.t_last;
  mf.normalization = params_.normalization;
  mf.fabric_dx = f.fabric_dx;
  mf.fabric_cols = f.fabric_cols;
  auto mean = [&](const std::vector<double>& sum, const std::vector<double>& cnt) {
    std::vector<double> m(n, nan);
    for (std::size_t q = 0; q < n; ++q)
      if (2 * cnt[q] > static_cast<double>(b.frames)) m[q] = sum[q] / cnt[q];
    return m;
  };
  mf.T_s = mean(b.sum_s, b.n_s);
  mf.T_t = mean(b.sum_t, b.n_t);
  mf.T_r = mean(b.sum_r, b.n_r);
  mf.count.resize(n);
  for (std::size_t q = 0; q < n; ++q) mf.count[q] = b.sum_count[q] / b.frames;
  mf.fabric_hist = b.fabric_hist;
  mf.fabric_tensor = b.fabric_tensor;
  h.valid = true;
  const bool all_moving = b.all_moving;
  b.frames = 0;
  if (!all_moving) return;
  // The zone of the mean maps; the flow's scalars (gauge, energy) of the block's last frame.
  const AnalysisFrame m = headline_frame_of(h);
  AnalysisFrame zs = scalars_of(m);
  zs.time = f.time;
  zs.step = f.step;
  zs.h = f.h;
  zs.v = f.v;
  zs.N_Fr = f.N_Fr;
  zs.energy_closure_rel = f.energy_closure_rel;
  h.z = zs;
  // The block's zone inside the maps: none of its windows within one window of the maps'
  // upstream edge (a zone that reaches there may extend beyond it: its boundary is the edge's).
  bool inside = true;
  const WindowGrid& g = m.grid;
  for (int j = 0; j < g.nwz() && inside; ++j)
    for (int i = 0; i < g.nwx(); ++i)
      if (m.zone_s.mask[g.index(i, j)] && g.center_x(i) - 0.5 * g.window_size() < g.x0 + g.window_size()) {
        inside = false;
        break;
      }
  // The transition resolved: the fit converged, explains at least headline_min_R2 of the
  // profile's variance, has its mid point inside the profile, at least a window from its
  // upstream end (a zone grown to the maps' edge leaves no flowing layer to fit), and a width the
  // maps can see: the thickness 4|d| at least one stride (a fitted jump between two neighbouring
  // windows says where, not how wide).
  const SigmoidFit& fit = m.fit_space;
  const bool resolved = fit.ok && fit.R2 >= params_.headline_min_R2 && !m.profile_x.empty() &&
                        fit.x_i > m.profile_x.front() + g.window_size() && fit.x_i < m.profile_x.back() &&
                        4 * std::fabs(fit.d) >= g.s;
  h.zone_inside = m.zone_s.L_d > 0 && inside;
  h.transition_resolved = h.zone_inside && resolved;
  // Keep the last block of the highest rank so far: 0 no zone inside the maps, 1 a zone inside
  // them, 2 that zone with its transition resolved.
  if (!headline_.valid || rank_of(h) >= rank_of(headline_)) headline_ = std::move(h);
}

int AnalysisPost::rank_of(const Headline& h) {
  return (h.zone_inside ? 1 : 0) + (h.transition_resolved ? 1 : 0);
}

AnalysisFrame AnalysisPost::headline_frame_of(const Headline& h) const {
  AnalysisFrame m = h.maps;
  derive_from_maps(m, h.depth);
  return m;
}

AnalysisFrame AnalysisPost::headline_frame() const { return headline_frame_of(headline_); }

AnalysisFrame AnalysisPost::scalars_of(const AnalysisFrame& f) {
  AnalysisFrame k;
  frame_scalars(k, f, [](auto& to, const auto& from) { to = from; });
  return k;
}

SigmoidFit AnalysisPost::fit_monitored(int k) const { return fit_boltzmann(times_, monitored_.at(k)); }

namespace {
// Byte (de)serialization of trivially copyable values and vectors of them.
struct ByteWriter {
  std::vector<char> out;
  template <class T>
  void pod(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    const char* p = reinterpret_cast<const char*>(&v);
    out.insert(out.end(), p, p + sizeof(T));
  }
  template <class T>
  void vec(const std::vector<T>& v) {
    pod(static_cast<std::uint64_t>(v.size()));
    for (const auto& x : v) pod(x);
  }
};
struct ByteReader {
  const std::vector<char>& in;
  size_t pos = 0;
  template <class T>
  void pod(T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    if (pos + sizeof(T) > in.size()) throw std::runtime_error("analysis state: truncated checkpoint data");
    std::memcpy(&v, in.data() + pos, sizeof(T));
    pos += sizeof(T);
  }
  template <class T>
  void vec(std::vector<T>& v) {
    std::uint64_t n = 0;
    pod(n);
    v.resize(n);
    for (auto& x : v) pod(x);
  }
};
// 2: the last frame while the flow moved, the arrest and the map edge (a version-1 state loads
// with the last frame in their place: the arrest is then detected afresh from the resumed frames).
// 3: the front history and the pre-impact front velocity (a version-2 state loads without them:
// the front velocity restarts from the resumed frames, and the pre-impact one is NaN if the impact
// was before the resume).
// 4: the headline's current block and kept blocks (a version-3 state loads without them: the
// blocks restart at the first resumed frame).
constexpr std::uint64_t kStateVersion = 4;

}  // namespace

// The same member list for both directions, so they cannot drift apart.
template <class IO, class Self>
void AnalysisPost::state_io(IO& io, Self& p, std::uint64_t version) {
  auto& last = p.last_;
  auto& monitored = p.monitored_;
  auto& tracer_hist = p.tracer_hist_;
  io.vec(p.times_);
  std::uint64_t nm = monitored.size();
  io.pod(nm);
  monitored.resize(nm);
  for (auto& m : monitored) io.vec(m);
  std::uint64_t nt = tracer_hist.size();
  io.pod(nt);
  tracer_hist.resize(nt);
  for (auto& h : tracer_hist) io.vec(h);
  io.vec(p.tracer_times_);
  io.vec(p.recent_);
  io.pod(p.t_impact_);
  io.pod(p.pre_h_);
  io.pod(p.pre_v_);
  io.pod(p.pre_fr_);
  io.pod(p.have_ref_);
  io.pod(p.ref_budget_);
  io.pod(p.energy_scale_);
  io.pod(p.max_closure_rel_);
  io.pod(p.L_d_max_);
  frame_scalars(last, last, [&](auto& x, auto&) { io.pod(x); });
  if (version < 2) {
    p.last_moving_ = p.last_;
    p.have_moving_ = true;
    return;
  }
  frame_scalars(p.last_moving_, p.last_moving_, [&](auto& x, auto&) { io.pod(x); });
  io.pod(p.have_moving_);
  io.pod(p.E_kt_peak_);
  io.pod(p.t_arrest_);
  io.pod(p.L_d_at_map_edge_);
  io.pod(p.t_map_edge_);
  if (version < 3) return;
  io.vec(p.front_t_);
  io.vec(p.front_x_);
  io.vec(p.front_lead_);
  io.pod(p.pre_v_front_);
  io.pod(p.pre_fr_front_);
  io.pod(p.pre_v_lead_);
  if (version < 4) return;
  auto& b = p.block_;
  io.pod(b.t_first);
  io.pod(b.t_last);
  io.pod(b.frames);
  io.pod(b.all_moving);
  for (auto* v :
       {&b.sum_s, &b.sum_t, &b.sum_r, &b.n_s, &b.n_t, &b.n_r, &b.sum_count, &b.fabric_hist, &b.fabric_tensor})
    io.vec(*v);
  for (auto* h : {&p.headline_}) {
    frame_scalars(h->z, h->z, [&](auto& x, auto&) { io.pod(x); });
    io.pod(h->t_first);
    io.pod(h->t_last);
    io.pod(h->depth);
    io.pod(h->frames);
    io.pod(h->valid);
    io.pod(h->zone_inside);
    io.pod(h->transition_resolved);
    // The mean frame's raw part; its time and normalization follow from t_last and the params.
    AnalysisFrame& mf = h->maps;
    io.pod(mf.grid);
    io.pod(mf.fabric_dx);
    std::int64_t cols = mf.fabric_cols;
    io.pod(cols);
    mf.fabric_cols = static_cast<int>(cols);
    mf.time = h->t_last;
    mf.normalization = p.params_.normalization;
    for (auto* v : {&mf.T_s, &mf.T_t, &mf.T_r, &mf.count, &mf.fabric_hist, &mf.fabric_tensor}) io.vec(*v);
  }
}

std::vector<char> AnalysisPost::save_state() const {
  ByteWriter w;
  w.pod(kStateVersion);
  state_io(w, const_cast<AnalysisPost&>(*this), kStateVersion);  // the writer only reads
  return w.out;
}

void AnalysisPost::load_state(const std::vector<char>& bytes) {
  ByteReader r{bytes};
  std::uint64_t version = 0;
  r.pod(version);
  if (version < 1 || version > kStateVersion)
    throw std::runtime_error("analysis state: unknown checkpoint version " + std::to_string(version));
  state_io(r, *this, version);
  if (r.pos != bytes.size()) throw std::runtime_error("analysis state: checkpoint data of the wrong size");
}

std::map<std::string, double> AnalysisPost::summary() const {
  std::map<std::string, double> s;
  // The zone, fit and fabric of the headline block's mean maps (the last block while the flow
  // moved with its zone inside the maps, else the last block while it moved); without a block,
  // of the last frame while the flow moved (after the arrest the zone is noise). The flow and
  // energy figures of the run as a whole.
  const bool arrested = std::isfinite(t_arrest_) && have_moving_;
  const AnalysisFrame& zf = arrested ? last_moving_ : last_;
  const Headline* hl = headline_.valid ? &headline_ : nullptr;
  const AnalysisFrame& z = hl ? hl->z : zf;
  s["hdz_time"] = z.time;
  s["hdz_window_start"] = hl ? hl->t_first : zf.time;
  s["hdz_window_frames"] = hl ? static_cast<double>(hl->frames) : 1.0;
  s["hdz_window_zone_inside"] = hl ? (hl->zone_inside ? 1.0 : 0.0) : nan;
  s["hdz_window_transition_resolved"] = hl ? (hl->transition_resolved ? 1.0 : 0.0) : nan;
  s["hdz_frame_time"] = zf.time;
  s["hdz_frame_L_d"] = zf.zone_s.L_d;
  s["hdz_frame_alpha_deg"] = zf.zone_s.alpha_deg;
  s["fit_frame_space_R2"] = zf.fit_space.R2;
  s["hdz_L_d"] = z.zone_s.L_d;
  s["hdz_L_d_max"] = L_d_max_;
  s["hdz_alpha_deg"] = z.zone_s.alpha_deg;
  s["hdz_L_d_Tt"] = z.zone_t.L_d;
  s["hdz_L_d_Tr"] = z.zone_r.L_d;
  s["hdz_Tr_share"] = z.Tr_share;
  s["hdz_Ts_max"] = z.Ts_max;
  s["hdz_L_d_at_map_edge"] = L_d_at_map_edge_ ? 1.0 : 0.0;
  s["hdz_t_map_edge"] = t_map_edge_;
  s["hdz_map_upstream"] = params_.map_upstream;
  s["flow_t_arrest"] = t_arrest_;
  s["flow_t_impact"] = t_impact_;
  s["flow_h_pre_impact"] = pre_h_;
  s["flow_v_pre_impact"] = pre_v_;
  s["flow_N_Fr_pre_impact"] = pre_fr_;
  s["flow_v_front_pre_impact"] = pre_v_front_;
  s["flow_N_Fr_front_pre_impact"] = pre_fr_front_;
  s["flow_v_front_lead_pre_impact"] = pre_v_lead_;
  s["flow_HB_over_h_pre_impact"] = pre_h_ > 0 ? geom_.H_B / pre_h_ : nan;
  s["fit_space_T_HDZ"] = z.fit_space.T_HDZ;
  s["fit_space_T_DGI"] = z.fit_space.T_DGI;
  s["fit_space_x_i"] = z.fit_space.x_i;
  s["fit_space_d"] = z.fit_space.d;
  s["fit_space_R2"] = z.fit_space.R2;
  s["fit_space_delta"] = z.transition_space.delta;
  s["fit_space_Q"] = z.transition_space.Q;
  s["fabric_principal_deg"] = z.fabric.principal_deg;
  s["fabric_anisotropy"] = z.fabric.anisotropy;
  for (int k = 0; k < 3; ++k)
    s["fabric_dominant_" + std::to_string(k + 1) + "_deg"] = z.fabric.dominant_deg[k];
  s["energy_closure_rel_max"] = max_closure_rel_;
  s["temperature_normalization_per_mass"] = params_.normalization == Normalization::per_mass ? 1.0 : 0.0;
  return s;
}

std::string AnalysisPost::progress(const AnalysisFrame& f) {
  char buf[200];
  std::snprintf(buf, sizeof buf, "L_d=%.3f m alpha=%.1f deg N_Fr=%.2f (front %.2f) h=%.3f m closure=%.1e",
                f.zone_s.L_d, f.zone_s.alpha_deg, f.N_Fr, f.N_Fr_front, f.h, f.energy_closure_rel);
  return buf;
}

}  // namespace hdz::analysis
