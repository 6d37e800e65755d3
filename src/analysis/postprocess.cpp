// Host phase of the in-situ HDZ analysis (SPEC.md section 5); definitions in docs/analysis.md.
#include "src/analysis/postprocess.hpp"

#include <cstring>
#include <stdexcept>
#include <type_traits>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>

namespace hdz::analysis {

namespace {

constexpr double pi = 3.14159265358979323846;

// One-dimensional fixed dataset from a short list of values.
void write_vector(io::H5File& file, const std::string& path, const std::vector<double>& v) {
  file.write_array(path, v, {static_cast<std::uint64_t>(v.size())});
}

// "/a/b/" -> "/a/b": attributes go on the group itself.
std::string group_of(const std::string& prefix) { return prefix.substr(0, prefix.size() - 1); }

int nearest_index(double value, double first, double step, int n) {
  const int k = static_cast<int>(std::lround((value - first) / step));
  return std::min(std::max(k, 0), n - 1);
}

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

}  // namespace

std::vector<double> normalize_map(const std::vector<double>& T) {
  double mx = 0;
  for (double t : T)
    if (std::isfinite(t)) mx = std::max(mx, t);
  std::vector<double> N(T.size());
  for (std::size_t q = 0; q < T.size(); ++q) N[q] = std::isfinite(T[q]) ? (mx > 0 ? T[q] / mx : 0.0) : nan;
  return N;
}

Zone zonate(const WindowGrid& grid, const std::vector<double>& TN, double x_B, double H_B, double threshold,
            double depth) {
  Zone z;
  const int nx = grid.nwx(), nz = grid.nwz(), half_k = grid.k;
  z.mask.assign(static_cast<std::size_t>(nx) * nz, 0);
  auto candidate = [&](int i, int j) {
    const double t = TN[grid.index(i, j)];
    // Upstream of the face only: a window whose centre is downstream belongs to the barrier
    // or the overflow, not to the heap against the face.
    return std::isfinite(t) && t < threshold && grid.center_x(i) < x_B;
  };
  // Seeds: the column of windows that end at the face (the last full window upstream of it),
  // with centres at most at the crest.
  const int i_face = nearest_index(x_B - 0.5 * half_k * grid.s, grid.center_x(0), grid.s, nx);
  std::deque<int> queue;
  for (int j = 0; j < nz && grid.center_z(j) <= H_B; ++j)
    if (candidate(i_face, j)) {
      z.mask[grid.index(i_face, j)] = 1;
      queue.push_back(grid.index(i_face, j));
    }
  while (!queue.empty()) {  // breadth-first flood fill, 4-neighbour connectivity
    const int q = queue.front();
    queue.pop_front();
    const int i = q % nx, j = q / nx;
    const int di[4] = {1, -1, 0, 0}, dj[4] = {0, 0, 1, -1};
    for (int e = 0; e < 4; ++e) {
      const int a = i + di[e], b = j + dj[e];
      if (a < 0 || a >= nx || b < 0 || b >= nz) continue;
      const int qq = grid.index(a, b);
      if (z.mask[qq] || !candidate(a, b)) continue;
      z.mask[qq] = 1;
      queue.push_back(qq);
    }
  }
  // Boundary points: per row within `depth` of the bed, the upstream edge of the upstream-most
  // zone window (a window is dead only if all its grains are, so its edge, not its centre, is
  // the estimate of where the zone begins). x is the quantized coordinate, so x is regressed on
  // z: x = a + b z, and alpha = atan(1 / b) is the angle between the bed (+x) and that line.
  const double half_w = 0.5 * grid.window_size();
  for (int j = 0; j < nz && grid.center_z(j) <= depth; ++j) {
    for (int i = 0; i < nx; ++i)
      if (z.mask[grid.index(i, j)]) {
        z.boundary_x.push_back(grid.center_x(i) - half_w);
        z.boundary_z.push_back(grid.center_z(j));
        break;
      }
  }
  if (!z.mask[grid.index(i_face, 0)]) return z;  // the zone does not reach the bed: L_d = 0
  // L_d: where the boundary meets the bed. The bottom row's centre is half a window above the
  // bed, so with a line through two or more rows the line's intercept at z = 0 is used; with
  // one row, that row's boundary point.
  double x_toe = z.boundary_x.empty() ? x_B : z.boundary_x.front();
  const std::size_t m = z.boundary_x.size();
  if (m >= 2) {
    double mz = 0, mx = 0;
    for (std::size_t k = 0; k < m; ++k) {
      mz += z.boundary_z[k] / m;
      mx += z.boundary_x[k] / m;
    }
    double szz = 0, szx = 0;
    for (std::size_t k = 0; k < m; ++k) {
      szz += (z.boundary_z[k] - mz) * (z.boundary_z[k] - mz);
      szx += (z.boundary_z[k] - mz) * (z.boundary_x[k] - mx);
    }
    const double b = szx / szz;                     // dx/dz of the boundary
    z.alpha_deg = std::atan2(1.0, b) * 180.0 / pi;  // in (0, 180): < 90 for a heap rising downstream
    x_toe = mx - b * mz;
  }
  x_toe = std::min(std::max(x_toe, grid.x0), x_B);
  z.L_d = x_B - x_toe;
  return z;
}

FabricStats fabric_in_zone(const AnalysisFrame& frame, double L_d) {
  FabricStats fs;
  if (!(frame.fabric_dx > 0) || !std::isfinite(L_d)) return fs;
  const int ncol = std::min(frame.fabric_cols, static_cast<int>(std::lround(L_d / frame.fabric_dx)));
  fs.zone_x_min = -ncol * frame.fabric_dx;  // relative to x_B
  double t00 = 0, t01 = 0, t11 = 0;
  for (int c = 0; c < ncol; ++c) {
    for (int b = 0; b < fabric_bins; ++b) fs.xi_c[b] += frame.fabric_hist[c * fabric_bins + b];
    t00 += frame.fabric_tensor[c * 3 + 0];
    t01 += frame.fabric_tensor[c * 3 + 1];
    t11 += frame.fabric_tensor[c * 3 + 2];
  }
  for (double x : fs.xi_c) fs.n_contacts += x;
  if (fs.n_contacts <= 0) return fs;
  // Three dominant directions: the centres of the three fullest bins (ties: lower angle first).
  std::array<int, fabric_bins> order;
  for (int b = 0; b < fabric_bins; ++b) order[b] = b;
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return fs.xi_c[a] > fs.xi_c[b]; });
  for (int k = 0; k < 3; ++k)
    fs.dominant_deg[k] = fs.xi_c[order[k]] > 0 ? (order[k] + 0.5) * fabric_bin_deg : nan;
  // Fabric tensor F = <n n> of the in-plane unit normals (Satake 1982); its major eigenvector
  // gives the principal direction, 2 (l1 - l2) / (l1 + l2) the anisotropy.
  Eigen::Matrix2d F;
  F << t00, t01, t01, t11;
  F /= fs.n_contacts;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(F);
  const double l1 = es.eigenvalues()(1), l2 = es.eigenvalues()(0);
  const Eigen::Vector2d e1 = es.eigenvectors().col(1);
  double a = std::atan2(e1(1), e1(0)) * 180.0 / pi;
  if (a < 0) a += 180.0;
  if (a >= 180.0) a -= 180.0;
  fs.principal_deg = a;
  fs.anisotropy = (l1 + l2) > 0 ? 2.0 * (l1 - l2) / (l1 + l2) : nan;
  return fs;
}

void gauge_flow(const AnalysisFrame& frame, double phi_min, double& h, double& v) {
  // The flowing body is the run of bins from the bed up whose solid fraction is at least
  // phi_min; saltating grains above the first dilute bin do not count.
  h = 0;
  v = nan;
  double m = 0, mv = 0;
  for (std::size_t b = 0; b < frame.gauge_phi.size(); ++b) {
    if (!(frame.gauge_phi[b] >= phi_min)) break;
    h = std::max(h, frame.gauge_top[b]);
    m += frame.gauge_mass[b];
    mv += frame.gauge_mvx[b];
  }
  if (m > 0) v = mv / m;
}

std::vector<int> tracer_regimes(const std::vector<double>& t, const std::vector<double>& E_kt,
                                const std::vector<double>& E_kr, int span) {
  const int n = static_cast<int>(t.size());
  std::vector<int> reg(n, 0);
  bool rolled = false;
  for (int k = 0; k < n; ++k) {
    const int a = std::max(0, k - span), b = std::min(n - 1, k + span);
    if (b <= a || !(t[b] > t[a])) continue;
    // Slopes over a centred span smooth the jitter of single contacts.
    const double dt = t[b] - t[a];
    const double st = (E_kt[b] - E_kt[a]) / dt, sr = (E_kr[b] - E_kr[a]) / dt;
    if (!std::isfinite(st) || !std::isfinite(sr)) continue;
    if (st < 0 && sr < 0)
      reg[k] = rolled ? 3 : 1;
    else if (st < 0 && sr > 0) {
      reg[k] = 2;
      rolled = true;
    } else if (st > 0 && sr > 0)
      reg[k] = 4;
  }
  return reg;
}

namespace {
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
}

void AnalysisPost::finalize(AnalysisFrame& f) {
  const WindowGrid& g = f.grid;
  f.T_sN = normalize_map(f.T_s);
  f.T_tN = normalize_map(f.T_t);
  f.T_rN = normalize_map(f.T_r);

  // Incoming flow at the gauge, and the pre-impact values: the mean over the frames of the
  // last pre_impact_window seconds before the front first reaches the face.
  gauge_flow(f, params_.gauge_phi_min, f.h, f.v);
  f.N_Fr = f.h > 0 && std::isfinite(f.v) ? f.v / std::sqrt(geom_.g * f.h * cos_t_) : nan;
  f.HB_over_h = f.h > 0 ? geom_.H_B / f.h : nan;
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
    }
  }

  const double depth = params_.alpha_depth > 0
                           ? params_.alpha_depth
                           : (std::isfinite(pre_h_) ? pre_h_ : (f.h > 0 ? f.h : geom_.H_B));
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
}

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
constexpr std::uint64_t kStateVersion = 2;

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
  // The zone, fit and fabric of the last frame while the flow moved (after the arrest they are
  // noise); the flow and energy figures of the run as a whole.
  const bool arrested = std::isfinite(t_arrest_) && have_moving_;
  const AnalysisFrame& z = arrested ? last_moving_ : last_;
  s["hdz_time"] = z.time;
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
  std::snprintf(buf, sizeof buf, "L_d=%.3f m alpha=%.1f deg N_Fr=%.2f h=%.3f m closure=%.1e", f.zone_s.L_d,
                f.zone_s.alpha_deg, f.N_Fr, f.h, f.energy_closure_rel);
  return buf;
}

void AnalysisPost::write_header(io::H5File& file) const {
  const std::string a = "/analysis";
  file.write_attr(a, "temperature_normalization",
                  params_.normalization == Normalization::spec ? std::string("spec: 1/(D N_r sum m)")
                                                               : std::string("per_mass: 1/(D sum m)"));
  file.write_attr(a, "window", params_.window);
  file.write_attr(a, "stride", params_.window / params_.cells_per_window);
  file.write_attr(a, "hdz_threshold", params_.hdz_threshold);
  file.write_attr(a, "min_grains", static_cast<std::int64_t>(params_.min_grains));
  file.write_attr(a, "x_B", geom_.x_B);
  file.write_attr(a, "H_B", geom_.H_B);
  file.write_attr(a, "W_B", geom_.W_B);
  file.write_attr(a, "x_gauge", geom_.x_gauge);
  file.write_attr(a, "theta_deg", geom_.theta_deg);
  file.write_attr(a, "bottom_layer_zrel", params_.bottom_layer_zrel);
  file.write_attr(a, "regime_level", params_.regime_level);
  std::vector<double> mon;
  for (auto& m : params_.monitored) {
    mon.push_back(m.x_rel);
    mon.push_back(m.z_rel);
  }
  if (!mon.empty()) file.write_array(a + "/monitored", mon, {params_.monitored.size(), 2});
}

void AnalysisPost::write(const AnalysisFrame& f, io::H5File& file, bool fields) const {
  const std::string ts = "/timeseries/";
  file.append(ts + "time", f.time);
  file.append(ts + "step", static_cast<double>(f.step));
  file.append(ts + "L_d", f.zone_s.L_d);
  file.append(ts + "alpha", f.zone_s.alpha_deg);
  file.append(ts + "L_d_Tt", f.zone_t.L_d);
  file.append(ts + "alpha_Tt", f.zone_t.alpha_deg);
  file.append(ts + "L_d_Tr", f.zone_r.L_d);
  file.append(ts + "alpha_Tr", f.zone_r.alpha_deg);
  file.append(ts + "h", f.h);
  file.append(ts + "v", f.v);
  file.append(ts + "N_Fr", f.N_Fr);
  file.append(ts + "HB_over_h", f.HB_over_h);
  file.append(ts + "x_front", f.x_front);
  file.append(ts + "Ts_max", f.Ts_max);
  file.append(ts + "Tt_max", f.Tt_max);
  file.append(ts + "Tr_max", f.Tr_max);
  file.append(ts + "Ts_mean", f.Ts_mean);
  file.append(ts + "Tt_mean", f.Tt_mean);
  file.append(ts + "Tr_mean", f.Tr_mean);
  file.append(ts + "Tr_share", f.Tr_share);
  file.append_row(ts + "xi_c", std::vector<double>(f.fabric.xi_c.begin(), f.fabric.xi_c.end()));
  file.append_row(ts + "xi_c_dominant",
                  std::vector<double>(f.fabric.dominant_deg.begin(), f.fabric.dominant_deg.end()));
  file.append(ts + "fabric_principal", f.fabric.principal_deg);
  file.append(ts + "fabric_anisotropy", f.fabric.anisotropy);
  if (!f.monitored_Ts.empty()) file.append_row(ts + "Ts_monitored", f.monitored_Ts);
  file.append(ts + "E_kt", f.E_kt);
  file.append(ts + "E_kr", f.E_kr);
  file.append(ts + "E_p", f.E_p);
  file.append(ts + "E_elastic", f.energy_in.elastic);
  file.append(ts + "E_dissipated", f.energy_in.total_dissipated());
  file.append(ts + "E_diss_normal", f.energy_in.dissipated_normal);
  file.append(ts + "E_diss_sliding", f.energy_in.dissipated_sliding);
  file.append(ts + "E_diss_rolling", f.energy_in.dissipated_rolling);
  file.append(ts + "E_diss_tangential", f.energy_in.dissipated_tangential_damping);
  file.append(ts + "W_fluid", f.energy_in.work_fluid);
  file.append(ts + "E_removed", f.energy_in.removed);
  file.append(ts + "energy_closure", f.energy_closure);
  file.append(ts + "energy_closure_rel", f.energy_closure_rel);

  const auto& fs = f.fit_space;
  const auto& tm = f.transition_space;
  const std::string fp = "/fits/space/";
  file.append(fp + "time", f.time);
  file.append_row(fp + "params", {fs.T_HDZ, fs.T_DGI, fs.x_i, fs.d});
  file.append_row(fp + "stderr", {fs.se_T_HDZ, fs.se_T_DGI, fs.se_x_i, fs.se_d});
  file.append(fp + "R2", fs.R2);
  file.append(fp + "delta", tm.delta);
  file.append(fp + "Q", tm.Q);
  file.append(fp + "Q_fit", tm.Q_fit);
  file.append_row(fp + "limits", {tm.x_DGI, tm.x_star, tm.x_HDZ});

  for (std::size_t k = 0; k < f.tracers.size(); ++k) {
    const std::string name = k < tracer_names_.size() ? tracer_names_[k] : "group" + std::to_string(k);
    const std::string tp = "/tracers/" + name + "/";
    const auto& s = f.tracers[k];
    file.append(tp + "time", f.time);
    file.append(tp + "n", s.n);
    file.append(tp + "E_kt", s.E_kt);
    file.append(tp + "E_kr", s.E_kr);
    file.append(tp + "E_p", s.E_p);
    file.append(tp + "E_d", s.E_d);
    file.append(tp + "F_fx", s.F_fx);
    file.append(tp + "F_fz", s.F_fz);
    file.append(tp + "z_rel", s.z_rel);
  }

  if (fields) {
    const WindowGrid& g = f.grid;
    const std::string fd = "/fields/" + std::to_string(f.step) + "/";
    const std::vector<std::uint64_t> dims = {static_cast<std::uint64_t>(g.nwz()),
                                             static_cast<std::uint64_t>(g.nwx())};
    file.write_attr(group_of(fd), "time", f.time);
    file.write_attr(group_of(fd), "normalization",
                    std::string(f.normalization == Normalization::spec ? "spec" : "per_mass"));
    std::vector<double> xc(g.nwx()), zc(g.nwz());
    for (int i = 0; i < g.nwx(); ++i) xc[i] = g.center_x(i);
    for (int j = 0; j < g.nwz(); ++j) zc[j] = g.center_z(j);
    file.write_array(fd + "x", xc, {xc.size()});
    file.write_array(fd + "z", zc, {zc.size()});
    file.write_array(fd + "T_s", f.T_s, dims);
    file.write_array(fd + "T_t", f.T_t, dims);
    file.write_array(fd + "T_r", f.T_r, dims);
    file.write_array(fd + "T_sN", f.T_sN, dims);
    file.write_array(fd + "T_tN", f.T_tN, dims);
    file.write_array(fd + "T_rN", f.T_rN, dims);
    file.write_array(fd + "count", f.count, dims);
    file.write_array(fd + "phi", f.phi, dims);
    file.write_array(fd + "vx", f.vx, dims);
    file.write_array(fd + "vz", f.vz, dims);
    auto mask = [](const Zone& z) { return std::vector<double>(z.mask.begin(), z.mask.end()); };
    file.write_array(fd + "hdz_s", mask(f.zone_s), dims);
    file.write_array(fd + "hdz_t", mask(f.zone_t), dims);
    file.write_array(fd + "hdz_r", mask(f.zone_r), dims);
    if (!f.profile_x.empty()) {
      std::vector<double> fit(f.profile_x.size(), nan), grad(f.profile_x.size(), nan),
          reg(f.profile_x.size(), nan);
      for (std::size_t k = 0; k < f.profile_x.size(); ++k) {
        if (fs.ok) {
          fit[k] = fs.eval(f.profile_x[k]);
          grad[k] = std::fabs(fs.slope(f.profile_x[k]));
        }
        if (k < tm.regime.size()) reg[k] = tm.regime[k];
      }
      file.write_array(fd + "profile_x", f.profile_x, {f.profile_x.size()});
      file.write_array(fd + "profile_Ts", f.profile_Ts, {f.profile_x.size()});
      file.write_array(fd + "profile_fit", fit, {f.profile_x.size()});
      file.write_array(fd + "profile_grad", grad, {f.profile_x.size()});
      file.write_array(fd + "profile_regime", reg, {f.profile_x.size()});
    }
  }
}

void AnalysisPost::write_run_end(io::H5File& file, double t_sel) const {
  file.write_attr("/analysis", "t_impact", t_impact_);
  file.write_attr("/analysis", "h_pre_impact", pre_h_);
  file.write_attr("/analysis", "v_pre_impact", pre_v_);
  file.write_attr("/analysis", "N_Fr_pre_impact", pre_fr_);
  file.write_attr("/analysis", "HB_over_h_pre_impact", pre_h_ > 0 ? geom_.H_B / pre_h_ : nan);
  for (std::size_t k = 0; k < monitored_.size(); ++k) {
    const SigmoidFit fit = fit_boltzmann(times_, monitored_[k]);
    const TransitionMetrics tm = transition_metrics(times_, monitored_[k], fit, params_.regime_level);
    const std::string p = "/fits/time/" + std::to_string(k) + "/";
    file.write_attr(group_of(p), "x_rel", params_.monitored[k].x_rel);
    file.write_attr(group_of(p), "z_rel", params_.monitored[k].z_rel);
    write_vector(file, p + "params", {fit.T_HDZ, fit.T_DGI, fit.x_i, fit.d});
    write_vector(file, p + "stderr", {fit.se_T_HDZ, fit.se_T_DGI, fit.se_x_i, fit.se_d});
    write_vector(file, p + "R2", {fit.R2});
    write_vector(file, p + "delta", {tm.delta});
    write_vector(file, p + "Q", {tm.Q});
    write_vector(file, p + "limits", {tm.x_DGI, tm.x_star, tm.x_HDZ});
  }
  for (std::size_t k = 0; k < tracer_hist_.size(); ++k) {
    const std::string name = k < tracer_names_.size() ? tracer_names_[k] : "group" + std::to_string(k);
    const std::string tp = "/tracers/" + name + "/";
    const auto& h = tracer_hist_[k];
    if (h.empty()) continue;
    std::size_t ref = h.size() - 1;
    if (std::isfinite(t_sel)) {
      ref = 0;
      for (std::size_t q = 0; q < h.size(); ++q)
        if (std::fabs(tracer_times_[q] - t_sel) < std::fabs(tracer_times_[ref] - t_sel)) ref = q;
    }
    std::vector<double> dEp(h.size()), Ed(h.size()), Kt(h.size()), Kr(h.size());
    for (std::size_t q = 0; q < h.size(); ++q) {
      dEp[q] = h[q].E_p - h[ref].E_p;
      Ed[q] = h[q].E_d - h[0].E_d;  // accumulated over the recorded history
      Kt[q] = h[q].E_kt;
      Kr[q] = h[q].E_kr;
    }
    const auto reg = tracer_regimes(tracer_times_, Kt, Kr, 5);
    file.write_array(tp + "dE_p", dEp, {dEp.size()});
    file.write_array(tp + "E_d_accumulated", Ed, {Ed.size()});
    file.write_array(tp + "regime", std::vector<double>(reg.begin(), reg.end()), {reg.size()});
    file.write_attr(group_of(tp), "t_sel", tracer_times_[ref]);
    file.write_attr(group_of(tp), "regime_codes",
                    std::string("0 unclassified, 1 impact-up, 2 roll-up, 3 heap-up, 4 overflow"));
  }
}

}  // namespace hdz::analysis
