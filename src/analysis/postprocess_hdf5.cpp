// The HDF5 writer of the analysis' host phase (AnalysisPost, src/analysis/postprocess.hpp): the
// run's description under /analysis, each frame's series, fits and tracer sums, its maps under
// /fields/<step>/, and at the end the fits in time and the tracers' histories (layout in
// docs/analysis.md).
#include "src/analysis/postprocess.hpp"

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

namespace hdz::analysis {

namespace {

// One-dimensional fixed dataset from a short list of values.
void write_vector(io::H5File& file, const std::string& path, const std::vector<double>& v) {
  file.write_array(path, v, {static_cast<std::uint64_t>(v.size())});
}

// "/a/b/" -> "/a/b": attributes go on the group itself.
std::string group_of(const std::string& prefix) { return prefix.substr(0, prefix.size() - 1); }

// The maps of a frame, its zone masks and its bottom-layer profile with the fit, under `fd`
// ("/fields/<step>/", "/headline/"); maps the frame lacks (the headline has no phi, vx, vz) are
// skipped.
void write_maps(const AnalysisFrame& f, io::H5File& file, const std::string& fd) {
  const SigmoidFit& fs = f.fit_space;
  const TransitionMetrics& tm = f.transition_space;
  const WindowGrid& g = f.grid;
  const std::size_t n = static_cast<std::size_t>(g.n_windows());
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
  if (f.count.size() == n) file.write_array(fd + "count", f.count, dims);
  if (f.phi.size() == n) file.write_array(fd + "phi", f.phi, dims);
  if (f.vx.size() == n) file.write_array(fd + "vx", f.vx, dims);
  if (f.vz.size() == n) file.write_array(fd + "vz", f.vz, dims);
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

}  // namespace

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
  file.write_attr(a, "gauge_phi_min", params_.gauge_phi_min);
  file.write_attr(a, "pre_impact_window", params_.pre_impact_window);
  file.write_attr(a, "front_dx", params_.front_dx);
  file.write_attr(a, "front_solid_area", params_.front_solid_area);
  file.write_attr(a, "front_window", params_.front_window);
  file.write_attr(a, "front_pre_window", params_.front_pre_window);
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
  file.append(ts + "x_front_body", f.x_front_body);
  file.append(ts + "v_front", f.v_front);
  file.append(ts + "v_front_lead", f.v_front_lead);
  file.append(ts + "N_Fr_front", f.N_Fr_front);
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

  if (fields) write_maps(f, file, "/fields/" + std::to_string(f.step) + "/");
}

void AnalysisPost::write_run_end(io::H5File& file, double t_sel) const {
  file.write_attr("/analysis", "t_impact", t_impact_);
  file.write_attr("/analysis", "h_pre_impact", pre_h_);
  file.write_attr("/analysis", "v_pre_impact", pre_v_);
  file.write_attr("/analysis", "N_Fr_pre_impact", pre_fr_);
  file.write_attr("/analysis", "HB_over_h_pre_impact", pre_h_ > 0 ? geom_.H_B / pre_h_ : nan);
  file.write_attr("/analysis", "v_front_pre_impact", pre_v_front_);
  file.write_attr("/analysis", "N_Fr_front_pre_impact", pre_fr_front_);
  file.write_attr("/analysis", "v_front_lead_pre_impact", pre_v_lead_);
  file.write_attr("/analysis", "headline_window", params_.headline_window);
  if (has_headline()) {
    // The headline block's mean maps, zone and profile, as a field group with its time span.
    const Headline& h = headline_;
    const AnalysisFrame m = headline_frame();
    write_maps(m, file, "/headline/");
    write_vector(file, "/headline/fit_params",
                 {m.fit_space.T_HDZ, m.fit_space.T_DGI, m.fit_space.x_i, m.fit_space.d});
    write_vector(file, "/headline/fit_R2", {m.fit_space.R2});
    write_vector(file, "/headline/L_d_alpha", {m.zone_s.L_d, m.zone_s.alpha_deg});
    write_vector(file, "/headline/boundary_x", m.zone_s.boundary_x);
    write_vector(file, "/headline/boundary_z", m.zone_s.boundary_z);
    file.write_attr("/headline", "t_first", h.t_first);
    file.write_attr("/headline", "t_last", h.t_last);
    file.write_attr("/headline", "frames", h.frames);
    file.write_attr("/headline", "zone_inside", static_cast<std::int64_t>(h.zone_inside));
    file.write_attr("/headline", "transition_resolved", static_cast<std::int64_t>(h.transition_resolved));
  }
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
