// A run's output beyond the stages' series, see simulation_impl.hpp: the HDF5 header (the scene's
// echo, the build), the fluid snapshots and their XDMF index, the headline figures, the state hash,
// summary.json, the exchange timings.
#include "src/run/simulation_impl.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "hdz/config.hpp"
#include "src/cfd/fluid_output.hpp"

namespace hdz {

namespace {
// Write `text` to `path` atomically: a reader sees the old file or the new, never half of one.
void write_atomic(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp);
    out << text;
    if (!out) throw std::runtime_error("cannot write " + tmp);
  }
  std::filesystem::rename(tmp, path);
}

std::string json_string(const std::string& v) {
  std::string m = "\"";
  for (char ch : v) {
    if (ch == '"' || ch == '\\') m += '\\';
    if (ch == '\n') {
      m += "\\n";
      continue;
    }
    m += ch;
  }
  return m + "\"";
}

std::string json_number(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}
}  // namespace

void Simulation::Impl::write_header() {
  out.write_string("/scene/source", scene.source());
  out.write_string("/scene/resolved", scene.resolved_toml());
  out.write_attr("/scene", "hash", scene.hash());
  out.write_attr("/scene", "file", scene.name());
  out.write_attr("/build", "version", std::string(HDZ_VERSION));
  out.write_attr("/build", "git", std::string(hdz::git_version()));
  out.write_attr("/build", "backend", std::string(HDZ_BACKEND));
  out.write_attr("/build", "compiler", std::string(HDZ_CXX_COMPILER));
  out.write_attr("/build", "threads", static_cast<std::int64_t>(ExecSpace().concurrency()));
  out.write_attr("/run", "timestep", prm.dem.params.dt);
  out.write_attr("/run", "n_grains", static_cast<std::int64_t>(prm.grains.n_grains));
  out.flush();
}

/// After a restore (resume, tracer replay): the field times the restored fluid has passed were
/// written before the checkpoint; the next field is the first after the fluid's last exchange.
void Simulation::Impl::skip_past_fluid_fields() {
  if (!cpl) return;
  const double tf = cpl->fluid().time();
  next_fluid_field = 0;
  while (next_fluid_field < fluid_field_times.size() && tf + 1e-12 >= fluid_field_times[next_fluid_field])
    ++next_fluid_field;
}

/// At the end of a completed run: the field times up to the end time that no exchange reached
/// (the last exchange falls short of the end time unless the step count is a multiple of N_c),
/// from the fluid of the last exchange.
void Simulation::Impl::write_final_fluid_fields(long long step) {
  if (!cpl) return;
  const double t_end = prm.run.end_time;
  bool due = false;
  while (next_fluid_field < fluid_field_times.size() &&
         fluid_field_times[next_fluid_field] <= t_end + 1e-12) {
    due = true;
    ++next_fluid_field;
  }
  if (!due || !root()) return;
  char grp[64];
  std::snprintf(grp, sizeof grp, "/fluid/fields/%012lld", step);
  std::lock_guard<std::mutex> lock(out_mutex);
  if (!out.exists(grp)) cfd::write_fields(out, cpl->fluid(), grp);
}

// ParaView index of the fluid snapshots (NAME_fluid.xmf next to NAME.h5).
void Simulation::Impl::write_fluid_xdmf() {
  std::vector<cfd::FieldSnapshot> snaps;
  out.flush();
  if (!out.exists("/fluid/fields")) return;
  for (auto& c : out.children("/fluid/fields"))
    snaps.push_back({"/fluid/fields/" + c, std::stoll(c) * prm.dem.params.dt});
  cfd::write_xdmf(dir + "/" + name + "_fluid.xmf", name + ".h5", cpl->fluid().grid(), snaps);
}

std::string Simulation::Impl::headline_text() {
  std::lock_guard<std::mutex> lock(head_mutex);
  auto v = [&](const char* k) {
    auto it = headline.find(k);
    return it == headline.end() ? std::nan("") : it->second;
  };
  char note[256];
  std::string when, arrest, edge;
  if (v("hdz_window_frames") > 1) {
    const bool inside = v("hdz_window_zone_inside") > 0, resolved = v("hdz_window_transition_resolved") > 0;
    std::snprintf(
        note, sizeof note,
        "over t = %.3f to %.3f s (the mean maps of %.0f frames; the last block while the flow moved %s)",
        v("hdz_window_start"), v("hdz_time"), v("hdz_window_frames"),
        resolved ? "with a zone inside the maps and its T_s(x) transition resolved"
        : inside ? "with a zone inside the maps; no such block resolved the T_s(x) transition"
                 : "; no block had a dead zone inside the maps");
    when = note;
  } else {
    std::snprintf(note, sizeof note, "at t = %.4f s", v("hdz_time"));
    when = note;
    if (std::isfinite(v("flow_t_arrest"))) {
      std::snprintf(note, sizeof note, " (the last frame while the flow moved; it stopped at t = %.4f s)",
                    v("flow_t_arrest"));
      arrest = note;
    }
  }
  if (v("hdz_L_d_at_map_edge") > 0) {
    std::snprintf(note, sizeof note,
                  "; a frame's zone reached the map's upstream edge (%.3f m) at t = %.3f s",
                  v("hdz_map_upstream"), v("hdz_t_map_edge"));
    edge = note;
  }
  char buf[1600];
  std::snprintf(
      buf, sizeof buf,
      "hdz: HDZ headline figures\n"
      "  impact of the front at t = %.3f s; pre-impact flow: h = %.4f m, v = %.3f m/s, N_Fr = %.2f, "
      "H_B/h = %.2f; front velocity v_front = %.3f m/s, N_Fr_front = %.2f\n"
      "  dead zone %s%s: L_d = %.3f m (largest in a frame while moving %.3f m%s), alpha = %.1f deg, "
      "rotational share %.3f\n"
      "  T_s(x) sigmoid on the bottom layer: x_i = %.3f m, d = %.3g m, R2 = %.3f, delta = %.3g m, Q = "
      "%.3g\n"
      "  fabric: principal direction %.1f deg, anisotropy %.3f; energy closure (largest, relative) %.3g",
      v("flow_t_impact"), v("flow_h_pre_impact"), v("flow_v_pre_impact"), v("flow_N_Fr_pre_impact"),
      v("flow_HB_over_h_pre_impact"), v("flow_v_front_pre_impact"), v("flow_N_Fr_front_pre_impact"),
      when.c_str(), arrest.c_str(), v("hdz_L_d"), v("hdz_L_d_max"), edge.c_str(), v("hdz_alpha_deg"),
      v("hdz_Tr_share"), v("fit_space_x_i"), v("fit_space_d"), v("fit_space_R2"), v("fit_space_delta"),
      v("fit_space_Q"), v("fabric_principal_deg"), v("fabric_anisotropy"), v("energy_closure_rel_max"));
  // A figure that is nan is undefined for this flow: say why, in words, rather than print nan alone.
  std::string why;
  auto undefined = [&](const std::string& what) { why += "\n  undefined: " + what; };
  if (!std::isfinite(v("flow_t_impact")))
    undefined("impact and pre-impact flow: no grains reached the barrier's face");
  else if (!std::isfinite(v("flow_N_Fr_pre_impact")))
    undefined(
        "pre-impact h, v, N_Fr: no granular flow (solid fraction above the gauge's threshold) crossed "
        "the gauge before the impact");
  if (!(v("hdz_L_d") > 0))
    undefined("alpha: no dead zone reaches the bed at the barrier's face (L_d = 0)");
  else if (!std::isfinite(v("hdz_alpha_deg")))
    undefined(
        "alpha: the dead zone's upstream boundary spans a single row of analysis windows (a line needs two)");
  if (!std::isfinite(v("fit_space_R2")))
    undefined(
        "T_s(x) sigmoid: fewer than five occupied analysis windows on the bottom layer upstream of the "
        "barrier, or a flat profile");
  return buf + why;
}

std::string Simulation::Impl::state_hash() const {
  // On ranks: of every grain, in id order (collective); on one rank, as stored.
  const HostGrains h = n_ranks > 1 ? gather_grains() : dem->save().grains;
  std::uint64_t x = 1469598103934665603ull;
  auto mix = [&](const void* p, size_t n) {
    auto c = static_cast<const unsigned char*>(p);
    for (size_t i = 0; i < n; ++i) x = (x ^ c[i]) * 1099511628211ull;
  };
  for (int i = 0; i < h.n_owned; ++i) {
    mix(&h.gid(i), sizeof(std::int64_t));
    for (int k = 0; k < 3; ++k) {
      mix(&h.x(i, k), 8);
      mix(&h.v(i, k), 8);
      mix(&h.w(i, k), 8);
    }
  }
  char buf[20];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(x));
  return buf;
}

void Simulation::Impl::write_summary(const RunResult& r, const std::string& status) {
  std::ostringstream js;
  // The grain counts over every rank (update_totals, just before).
  const double gs = r.wall_s > 0 ? double(r.steps - 0) * static_cast<double>(grains_total) / r.wall_s : 0;
  js << "{\n";
  js << "  \"scene\": \"" << scene.name() << "\",\n";
  js << "  \"scene_hash\": \"" << scene.hash() << "\",\n";
  js << "  \"status\": \"" << status << "\",\n";
  if (!r.blowup.empty()) js << "  \"blowup\": " << json_string(r.blowup) << ",\n";
  js << "  \"configuration\": " << json_string(prm.run.configuration) << ",\n";
  js << "  \"coupling_scheme\": \"" << (!cpl ? "none" : cpl->cfdem() ? "cfdem" : "converged") << "\",\n";
  js << "  \"version\": \"" << HDZ_VERSION << " " << hdz::git_version() << "\",\n";
  js << "  \"backend\": \"" << HDZ_BACKEND << "\",\n";
  js << "  \"threads\": " << ExecSpace().concurrency() << ",\n";
  js << "  \"mpi_ranks\": " << n_ranks << ",\n";
  for (auto& [k, v] : rank_costs) js << "  \"" << k << "\": " << json_number(v) << ",\n";
  js << "  \"steps\": " << r.steps << ",\n";
  js << "  \"simulated_s\": " << json_number(r.simulated_s) << ",\n";
  js << "  \"wall_s\": " << json_number(r.wall_s) << ",\n";
  js << "  \"grain_steps_per_s\": " << json_number(gs) << ",\n";
  js << "  \"n_grains\": " << grains_total << ",\n";
  js << "  \"grains_removed\": " << outflow_total.grains_removed << ",\n";
  js << "  \"mass_removed_kg\": " << json_number(outflow_total.mass_removed) << ",\n";
  if (cpl) {
    auto& fl = cpl->fluid();
    const double vol = fl.slurry_volume();
    js << "  \"fluid_cells\": " << fl.grid().n_cells() << ",\n";
    js << "  \"fluid_exchanges\": " << cpl->exchanges() << ",\n";
    js << "  \"fluid_slurry_volume_initial_m3\": " << json_number(slurry_volume0) << ",\n";
    js << "  \"fluid_slurry_volume_m3\": " << json_number(vol) << ",\n";
    js << "  \"fluid_slurry_drained_m3\": " << json_number(cpl->drained_volume()) << ",\n";
    js << "  \"fluid_slurry_volume_rel_change\": "
       << json_number((vol + cpl->drained_volume() - slurry_volume0) / slurry_volume0) << ",\n";
    js << "  \"fluid_front_m\": " << json_number(fl.front_position()) << ",\n";
    js << "  \"fluid_work_on_grains_J\": " << json_number(fluid_work_total) << ",\n";
  }
  {
    std::lock_guard<std::mutex> lock(head_mutex);
    // The live values of the progress line (L_d, alpha, N_Fr of the latest frame) are not
    // summary figures: the hdz_* and flow_* keys are (after the arrest, of the last moving frame).
    for (auto& [k, v] : headline)
      if (k != "L_d" && k != "alpha" && k != "N_Fr") js << "  \"" << k << "\": " << json_number(v) << ",\n";
  }
  js << "  \"state_hash\": \"" << r.state_hash << "\"\n}\n";
  write_atomic(summary_path, js.str());
}

std::string ExchangeProfile::report() const {
  const double per = 1e3 / static_cast<double>(exchanges);
  char buf[600];
  std::snprintf(buf, sizeof buf,
                "hdz: exchange timings (ms per exchange, %lld exchanges, %.2f fluid sub-steps each; the "
                "stages of the last sub-step): grain<->grid transfers %.2f; fluid: viscosity %.2f, VOF "
                "%.2f, predictor %.2f, viscous solve %.2f (%.1f CG iterations), projection %.2f (%.1f "
                "MG-PCG iterations), correction %.2f",
                exchanges, static_cast<double>(substeps) / exchanges, transfer * per, stage[0] * per,
                stage[1] * per, stage[2] * per, stage[3] * per, static_cast<double>(viscous_it) / exchanges,
                stage[4] * per, static_cast<double>(poisson_it) / exchanges, stage[5] * per);
  return buf;
}

}  // namespace hdz
