// The run's stages beyond the DEM's own, see simulation_impl.hpp: the fluid exchange (and its
// series), the analysis frame (device part, then host post-processing and output on the worker),
// the thermo line.
#include "src/run/simulation_impl.hpp"

#include <cmath>
#include <cstdio>

#include "src/cfd/fluid_output.hpp"
#include "src/run/particle_output.hpp"

namespace hdz {

// One phase of the exchange (each a stage, in the scheme's order: CoupledFluid::phases). The
// first phase starts the exchange's statistics; the last records them.
void Simulation::Impl::exchange_phase(coupling::ExchangePhase ph, long long step) {
  const auto order = cpl->phases();
  if (ph == order.front()) exch_stats = coupling::ExchangeStats{};
  try {
    cpl->run_phase(ph, *dem, prm.coupling.exchange_duration, exch_stats);
  } catch (const coupling::Diverged& d) {
    // The cfdem scheme's drag diverged over the interval just ended: a blow-up like any other (the
    // last good checkpoint is kept, the output marked, exit status 3).
    HealthReport rep;
    rep.step = step;
    rep.time = dem->time();
    HealthFinding f;
    f.check = "coupling.drag";
    f.what = d.what();
    f.count = d.count;
    f.grains = d.grains;
    f.cells = d.cells;
    f.value = d.K_max;
    f.bound = 2.0;
    rep.findings.push_back(std::move(f));
    throw BlowUp(std::move(rep));
  }
  if (ph == order.back()) exchange_done(step);
}

void Simulation::Impl::exchange_done(long long step) {
  const coupling::ExchangeStats& st = exch_stats;
  exch_prof.add(st);
  auto& fl = cpl->fluid();
  const double t = dem->time();
  const double vol = fl.slurry_volume();
  if (!root()) {  // every rank's fluid is the same: its checks run on each, its output on rank 0
    health->require(HealthCheck::Phase::exchange, *dem, cpl.get(), prm.coupling.exchange_duration, step);
    while (next_fluid_field < fluid_field_times.size() && t + 1e-12 >= fluid_field_times[next_fluid_field])
      ++next_fluid_field;
    return;
  }
  std::lock_guard<std::mutex> lock(out_mutex);
  out.append("/fluid/series/time", t);
  out.append("/fluid/series/slurry_volume", vol);
  out.append("/fluid/series/drained", cpl->drained_volume());
  out.append("/fluid/series/substeps", st.substeps);
  out.append("/fluid/series/dt", st.dt_fluid);
  out.append("/fluid/series/viscous_iterations", st.last.viscous_iterations);
  out.append("/fluid/series/poisson_iterations", st.last.poisson_iterations);
  out.append("/fluid/series/clipped_cells", st.clipped_cells);
  out.append("/fluid/series/vof_clipped", st.last.vof_clipped);
  out.append("/fluid/series/front", fl.front_position());
  out.append("/fluid/series/seconds_fluid", st.seconds_fluid);
  out.append("/fluid/series/seconds_transfer", st.seconds_transfer);
  out.append("/fluid/series/vm_limited", st.vm_limited);
  out.append("/fluid/series/held_mass", st.held_mass);
  out.append("/fluid/series/K_max", st.K_max);
  out.append("/fluid/series/K_over1", st.K_over1);
  out.append("/fluid/series/K_over2", st.K_over2);
  // The fluid after the exchange: finite, and the next exchange's sub-steps within the limit
  // (the rows above show what led to a blow-up).
  health->require(HealthCheck::Phase::exchange, *dem, cpl.get(), prm.coupling.exchange_duration, step);
  while (next_fluid_field < fluid_field_times.size() && t + 1e-12 >= fluid_field_times[next_fluid_field]) {
    char grp[64];
    std::snprintf(grp, sizeof grp, "/fluid/fields/%012lld", step);
    if (!out.exists(grp)) cfd::write_fields(out, fl, grp);
    ++next_fluid_field;
  }
}

// Device phase: contacts and window sums of the current state; host phase on the worker.
void Simulation::Impl::analysis_sync(long long step) {
  // The fabric reads the DEM's neighbour rows in place: no contact snapshot is gathered.
  if (cpl && cpl->drag()) {  // the tracked grains' F^f: held forces plus the drag
    cpl->drag()->total_fluid_force(dem->grains(), fluid_force);
    ana->set_fluid_force(fluid_force);
  }
  auto frame = std::make_shared<analysis::AnalysisFrame>(
      ana->compute(dem->grains(), dem->contacts(), dem->time(), step));
  auto diss = dem->dissipated();
  // Each rank's dissipation and elastic energy (of the pairs it counts), summed over the ranks.
  double e[5] = {diss.normal, diss.sliding, diss.rolling, dem->elastic_energy().total(),
                 cpl ? cpl->fluid_work() : 0.0};
  sum_ranks(e, 5);
  frame->energy_in.dissipated_normal = e[0];
  frame->energy_in.dissipated_sliding = e[1];
  frame->energy_in.dissipated_rolling = e[2];
  frame->energy_in.elastic = e[3];
  frame->energy_in.work_fluid = e[4];
  const bool fields = field_steps.count(step) > 0;
  std::shared_ptr<HostGrains> particles;
  if (fields && n_ranks > 1) {
    auto all = std::make_shared<HostGrains>(gather_grains());  // collective; rank 0 writes them
    if (root()) particles = std::move(all);
  } else if (fields) {
    particles = std::make_shared<HostGrains>();
    deep_copy_grains(*particles, dem->grains());
  }
  pending_frame = frame;
  pending_particles = particles;
  pending_fields = fields;
}

void Simulation::Impl::analysis_async(long long step) {
  if (!post) return;  // a rank other than 0 of a decomposed run: the frame's host part is rank 0's
  auto frame = pending_frame;
  auto particles = pending_particles;
  const bool fields = pending_fields;
  const bool edge_before = post->L_d_at_map_edge();
  post->finalize(*frame);
  if (!edge_before && post->L_d_at_map_edge()) {
    char w[320];
    std::snprintf(w, sizeof w,
                  "hdz: warning: at t = %.3f s the dead zone reaches the upstream edge of the analysis maps "
                  "(%.3f m upstream of the barrier): from now on L_d is a lower bound and alpha the edge's; "
                  "set analysis.map_upstream larger to follow it",
                  frame->time, post->map_upstream());
    say(w);
  }
  {
    std::lock_guard<std::mutex> lock(out_mutex);
    post->write(*frame, out, fields);
    if (particles) write_particles(out, *particles, step, frame->time, out_path);
    // A reader of the growing file (hdz plot, a live view) sees it as of the last flush: once a
    // second is often enough, and a flush per frame (every 10 steps) was a measurable part of
    // the analysis's cost. Checkpoints and the end of the run flush too.
    if (fields || particles || elapsed_since(t_last_flush) >= 1.0) {
      out.flush();
      t_last_flush = run_clock::now();
    }
  }
  std::lock_guard<std::mutex> lock(head_mutex);
  headline["L_d"] = frame->zone_s.L_d;
  headline["alpha"] = frame->zone_s.alpha_deg;
  headline["N_Fr"] = frame->N_Fr;
}

void Simulation::Impl::thermo(long long step) {
  auto e = dem->energies();
  double ov = dem->max_overlap_ratio();
  if (n_ranks > 1) {  // the rows of the whole system: each rank's sums, summed (overlap: largest)
    double v[2] = {e.kinetic_translational, e.kinetic_rotational};
    sum_ranks(v, 2);
    e.kinetic_translational = v[0];
    e.kinetic_rotational = v[1];
    ov = max_ranks(ov);
  }
  update_totals();
  const double wall = elapsed_since(t_start);
  const double per_step = steps_this_segment > 0 ? wall / steps_this_segment : 0;
  const double gs = per_step > 0 ? static_cast<double>(grains_total) / per_step : 0;
  const double t = dem->time();
  if (!root()) return;
  {
    std::lock_guard<std::mutex> lock(out_mutex);
    out.append("/thermo/step", static_cast<double>(step));
    out.append("/thermo/time", t);
    out.append("/thermo/grains", static_cast<double>(grains_total));
    out.append("/thermo/E_kt", e.kinetic_translational);
    out.append("/thermo/E_kr", e.kinetic_rotational);
    out.append("/thermo/max_overlap_ratio", ov);
    out.append("/thermo/wall_per_step", per_step);
    out.append("/thermo/grain_steps_per_s", gs);
    out.append("/thermo/grains_removed", static_cast<double>(outflow_total.grains_removed));
    out.flush();
  }
  if (!opt.quiet) {
    char buf[256];
    std::snprintf(buf, sizeof buf, "%10lld %10.5f %8lld %12.5e %12.5e %9.2e %10.3e %9.3e %6lld", step, t,
                  grains_total, e.kinetic_translational, e.kinetic_rotational, ov, per_step, gs,
                  static_cast<long long>(outflow_total.grains_removed));
    say(buf);
  }
}

}  // namespace hdz
