// The run loop, see simulation.hpp: the stages declared in order (each with what it reads and
// writes): dem.integrate_initial, dem.neighbour_update, dem.forces, dem.integrate_final,
// coupling.to_grid, fluid.step, coupling.to_grains (wet scenes), analysis (snapshot + device kernels; host
// post-processing and output asynchronous), thermo, checkpoint; then stepped, with the progress line and the
// stop requests (signals). Setup, stages, output and checkpoints: the simulation_*.cpp files.
#include "src/run/simulation.hpp"

#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>

#include "hdz/config.hpp"
#include "src/run/simulation_impl.hpp"

namespace hdz {

namespace {
std::atomic<bool> g_stop{false};
std::atomic<int> g_signal{0};
extern "C" void on_signal(int sig) {
  g_signal = sig;
  g_stop = true;
}
std::string fmt_duration(double s) {
  char buf[64];
  if (!std::isfinite(s) || s < 0) return "--";
  if (s < 60)
    std::snprintf(buf, sizeof buf, "%.0fs", s);
  else if (s < 3600)
    std::snprintf(buf, sizeof buf, "%dm%02ds", int(s) / 60, int(s) % 60);
  else
    std::snprintf(buf, sizeof buf, "%dh%02dm", int(s) / 3600, (int(s) % 3600) / 60);
  return buf;
}

}  // namespace

void install_signal_handlers() {
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
}
bool stop_requested() { return g_stop.load(); }
void request_stop() { g_stop = true; }
void clear_stop_request() {
  g_stop = false;
  g_signal = 0;
}

void Simulation::Impl::say(const std::string& line) {
  if (!root()) return;  // a decomposed run speaks through rank 0
  std::lock_guard<std::mutex> lock(say_mutex);
  if (progress) std::fputs("\r\033[K", stderr);
  std::fprintf(stdout, "%s\n", line.c_str());
  std::fflush(stdout);
  log_text << line << "\n";
}

void Simulation::Impl::declare_stages() {
  using R = Resource;
  auto* s = dem.get();
  graph.add(Stage("dem.integrate_initial")
                .reads({R::grain_forces})
                .writes({R::grain_positions, R::grain_velocities})
                .runs([s](long long) { s->integrate_initial(); }));
  graph.add(Stage("dem.neighbour_update")
                .reads({R::grain_positions})
                .writes({R::neighbours, R::grain_order})
                .runs([s](long long) { s->neighbour_update(); }));
  graph.add(Stage("dem.forces")
                .reads({R::grain_positions, R::grain_velocities, R::neighbours})
                .writes({R::grain_forces, R::contact_history})
                .runs([s](long long) { s->compute_forces(); }));
  graph.add(Stage("dem.integrate_final")
                .reads({R::grain_forces})
                .writes({R::grain_velocities})
                .runs([s](long long) { s->integrate_final(); }));
  if (cpl) {
    // The exchange as its three phases, in the scheme's order (coupling_scheme: converged steps
    // the fluid before the forces are read from it, cfdem after).
    using P = coupling::ExchangePhase;
    const auto order = cpl->phases();
    for (P ph : order) {
      Stage st(coupling::phase_stage_name(ph));
      switch (ph) {
        case P::to_grid:  // kernel table, void fraction, the interval's reaction on the fluid
          st.reads({R::grain_positions, R::grain_velocities, R::grain_forces, R::fluid})
              .writes({R::coupling, R::fluid});
          break;
        case P::fluid_step:
          st.reads({R::coupling, R::fluid}).writes({R::fluid});
          break;
        case P::to_grains:  // forces (and cfdem's coefficient, converged's mixture share)
          st.reads({R::grain_positions, R::grain_velocities, R::coupling, R::fluid})
              .writes({R::grain_forces, R::grain_velocities, R::coupling, R::fluid});
          break;
      }
      if (ph == order.back()) {  // records the exchange's series and checks the fluid
        ResourceSet w = st.write_set;
        w.insert(R::output);
        st.writes(w);
      }
      graph.add(st.every(coupling_interval).runs([this, ph](long long s) { exchange_phase(ph, s + 1); }));
    }
  }
  // Before the analysis and the thermo row of the same step: no thermo row is made from a state
  // the check has not seen, nor the analysis frame of a checked step (health_due).
  graph.add(Stage("health")
                .reads({R::grain_positions, R::grain_velocities, R::grain_forces, R::neighbours})
                .when([this](long long st) { return health_due(st); })
                .runs([this](long long st) {
                  health->require(HealthCheck::Phase::grains, *dem, cpl.get(), prm.coupling.exchange_duration,
                                  st + 1);
                }));
  if (ana) {
    // The frame handed from the sync part to the async part is copied into the closure
    // when the async part starts (pending_* are read by run_async before the next sync part).
    graph.add(Stage("analysis")
                  .reads({R::grain_positions, R::grain_velocities, R::neighbours})
                  .writes({R::analysis_frame})
                  .every(analysis_interval)
                  .runs([this](long long st) { analysis_sync(st + 1); })
                  .then_async([this](long long st) { analysis_async(st + 1); }, {R::analysis_frame},
                              {R::output, R::analysis_state}));
  }
  graph.add(Stage("thermo")
                .reads({R::grain_positions, R::grain_velocities})
                .writes({R::output})
                .every(thermo_interval)
                .runs([this](long long st) { thermo(st + 1); }));
  graph.add(Stage("checkpoint")
                .reads({R::grain_positions, R::grain_velocities, R::contact_history, R::output})
                .writes({R::checkpoint})
                .when([this](long long) { return n_ranks > 1 ? checkpoint_agreed : checkpoint_due(); })
                .runs([this](long long) { write_checkpoint(); }));
}

bool Simulation::Impl::checkpoint_due() const {
  const double every = prm.run.checkpoint_interval;
  return every > 0 && elapsed_since(t_last_chk) > every;
}

// The grains' check runs with every thermo row and every kHealthSteps steps, rounded up to a
// multiple of the analysis interval so that it falls on an analysis frame (and before every
// checkpoint). At every frame (10-20 steps) it cost 1.8 % of demo_dry's step; at 100 steps, 0.4 %.
bool Simulation::Impl::health_due(long long st) const {
  constexpr long long kHealthSteps = 100;
  const long long every =
      ana ? analysis_interval * ((kHealthSteps + analysis_interval - 1) / analysis_interval) : kHealthSteps;
  return (st + 1) % thermo_interval == 0 || (st + 1) % every == 0;
}

void Simulation::Impl::show_progress(long long step) {
  if (!progress || !root() || elapsed_since(t_last_progress) < 0.5) return;
  t_last_progress = run_clock::now();
  const double wall = elapsed_since(t_start);
  const double rate = steps_this_segment / std::max(wall, 1e-9);
  const double eta = (n_steps - step) / std::max(rate, 1e-9);
  char buf[256];
  std::snprintf(buf, sizeof buf, "\r\033[Kstep %lld/%lld (%.1f%%) t = %.4f s  %.2f M grain-steps/s  ETA %s",
                step, n_steps, 100.0 * step / std::max<long long>(n_steps, 1), dem->time(),
                rate * static_cast<double>(grains_total) / 1e6, fmt_duration(eta).c_str());
  std::string line = buf;
  {
    std::lock_guard<std::mutex> lock(head_mutex);
    for (const char* k : {"L_d", "alpha", "N_Fr"}) {
      auto it = headline.find(k);
      if (it != headline.end() && std::isfinite(it->second)) {
        std::snprintf(buf, sizeof buf, "  %s = %.3g", k, it->second);
        line += buf;
      }
    }
  }
  std::fputs(line.c_str(), stderr);
  std::fflush(stderr);
}

RunResult Simulation::Impl::run() {
  RunResult res;
  t_start = t_last_chk = t_last_progress = run_clock::now();
  grains_total = total_grains();
  const std::string threads = std::to_string(ExecSpace().concurrency()) + " threads" +
                              (n_ranks > 1 ? " on each of " + std::to_string(n_ranks) + " MPI ranks" : "");
  say("hdz " + std::string(HDZ_VERSION) + " (" + hdz::git_version() + ", " + HDZ_BACKEND + ", " + threads +
      "): scene " + scene.name() + " hash " + scene.hash());
  say(n_ranks > 1 ? "hdz: deterministic: the same scene, seed, build, rank and thread count give the same "
                    "answer (state hash at the end, of the grains in id order)"
                  : "hdz: deterministic: the same scene, seed, build and thread count give the same answer "
                    "(state hash at the end)");
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "hdz: %lld grains, dt = %.3g s (%.3f of the Rayleigh time), %lld steps to t = %.4g s",
                grains_total, prm.dem.params.dt, prm.dem.dt_fraction, n_steps, n_steps * prm.dem.params.dt);
  say(buf);
  if (!opt.quiet)
    say("      step       time   grains         E_kt         E_kr  ovl/r_max   wall/step  grain-st/s   "
        "lost");
  long long step = start_step;
  // Test hook (HDZ_TEST_KILL_AT_STEP=N): SIGKILL at the start of step N, for the hard-kill test.
  const char* kill_env = std::getenv("HDZ_TEST_KILL_AT_STEP");
  const long long kill_at = kill_env ? std::atoll(kill_env) : -1;
  bool interrupted = false;
  // A blow-up (BlowUp, thrown by the health stage, the exchange's fluid check or the check before
  // a checkpoint) ends the run here: no checkpoint of the bad state, the output marked.
  try {
    for (; step < n_steps; ++step) {
      // On ranks every rank stops at the same step and checkpoints at the same steps.
      const bool stop = n_ranks > 1 ? agree_on_stop(g_stop.load()) : g_stop.load();
      if (stop) break;
      if (step == kill_at) std::raise(SIGKILL);
      if (opt.stop_after_steps > 0 && steps_this_segment >= opt.stop_after_steps) break;
      if (tracer_enabled && !tracer_selected && step == tracer_s0) {
        health->require(HealthCheck::Phase::grains, *dem, cpl.get(), prm.coupling.exchange_duration, step);
        write_checkpoint_file(replay_path, make_checkpoint());
      }
      graph.execute(step);
      ++steps_this_segment;
      show_progress(step + 1);
      if (tracer_enabled && !tracer_selected && step + 1 == tracer_ssel) step = select_and_replay() - 1;
    }
    graph.drain();
    interrupted = step < n_steps;
    if (!interrupted) write_final_fluid_fields(step);
    if (progress) std::fputs("\r\033[K", stderr);
    res.steps = step;
    res.simulated_s = dem->time();
    res.wall_s = wall_before + elapsed_since(t_start);
    res.completed = !interrupted;
    res.state_hash = state_hash();
    // Checked before the end-of-run fits and the last checkpoint (write_checkpoint checks again:
    // a run stopped between two checks).
    health->require(HealthCheck::Phase::grains, *dem, cpl.get(), prm.coupling.exchange_duration, step);
    if (post) {  // rank 0's alone on ranks
      std::lock_guard<std::mutex> lock(out_mutex);
      post->write_run_end(out, tracer_selected ? prm.analysis.tracer_time : analysis::nan);
      std::lock_guard<std::mutex> lock2(head_mutex);
      for (auto& [k, v] : post->summary()) headline[k] = v;
    }
    // Always leave a checkpoint: an interrupted run resumes from it, a finished one can be extended.
    write_checkpoint();
  } catch (const BlowUp& b) {
    return end_by_blowup(b);
  }
  say("hdz: checkpoint " + chk_path);
  if (n_ranks > 1) {
    // The exchanges inside the DEM's stages, by their own counters (this rank's, as the table):
    // the ghosts' every step, posted before the interior contacts and completed after (waited:
    // for messages not yet there); the migration and halo of the rebuilds, blocking.
    const dem::Decomposition::Costs c = decomp->costs();
    StageStats g, m;
    g.calls = c.forward_calls;
    g.async_s = c.forward_s;
    g.waited_s = c.forward_wait_s;
    m.calls = c.rebuilds;
    m.async_s = m.waited_s = c.rebuild_s;
    graph.set_inner_part("dem.forces", "ghosts' exchange", g);
    graph.set_inner_part("dem.neighbour_update", "migration, halo", m);
  }
  say("hdz: stage timings" + std::string(n_ranks > 1 ? " (rank 0's)" : "") + "\n" + graph.report());
  if (n_ranks > 1) {
    const std::string r = ranks_report();  // every rank takes part
    say(r);
  }
  if (cpl && exch_prof.exchanges > 0) say(exch_prof.report());
  update_totals();
  if (root()) write_summary(res, interrupted ? "interrupted" : "completed");
  if (post) say(headline_text());
  if (root()) {
    std::lock_guard<std::mutex> lock(out_mutex);
    out.write_attr("/run", "completed", static_cast<std::int64_t>(!interrupted));
    out.write_attr("/run", "status", std::string(interrupted ? "interrupted" : "completed"));
    out.write_attr("/run", "state_hash", res.state_hash);
    if (cpl) write_fluid_xdmf();
    if (interrupted)
      out.flush();  // stays NAME.partial: never mistaken for complete
    else
      out.close();
  }
  res.output_file = interrupted ? out_path + ".partial" : out_path;
  res.summary_file = summary_path;
  res.checkpoint_file = chk_path;
  if (interrupted) {
    say("hdz: interrupted at step " + std::to_string(step) +
        (g_signal ? " by signal " + std::to_string(g_signal.load()) : "") + "; resume with: " +
        (opt.resume_command.empty() ? "hdz run " + scene.name() + " --resume" : opt.resume_command));
    res.exit_code = 130;
  } else {
    say("hdz: finished: " + res.output_file);
  }
  std::snprintf(buf, sizeof buf,
                "hdz: %lld steps, %.4g s simulated in %.1f s wall (%.3g grain-steps/s); state hash %s",
                res.steps, res.simulated_s, res.wall_s,
                steps_this_segment * double(grains_total) / std::max(elapsed_since(t_start), 1e-9),
                res.state_hash.c_str());
  say(buf);
  return res;
}

// The end of a run stopped by a blow-up: the checkpoint on disk is the last good one (none is
// written of this state), the output stays NAME.h5.partial, flushed, with /run's status
// "blow-up" and the message; summary.json says the same; the exit status is kExitBlowUp.
RunResult Simulation::Impl::end_by_blowup(const BlowUp& b) {
  try {
    graph.drain();
  } catch (const std::exception&) {  // an in-flight host part of the bad state: its own failure
  }
  if (progress) std::fputs("\r\033[K", stderr);
  RunResult res;
  res.exit_code = kExitBlowUp;
  res.steps = b.report.step;
  res.simulated_s = b.report.time;
  res.wall_s = wall_before + elapsed_since(t_start);
  res.blowup = b.report.message();
  res.output_file = out_path + ".partial";
  res.summary_file = summary_path;
  res.checkpoint_file = last_good_checkpoint >= 0 ? chk_path : "";
  update_totals();  // every rank is here (HealthCheck::require throws on all), so the sums meet
  if (root()) write_summary(res, "blow-up");
  if (root()) {
    std::lock_guard<std::mutex> lock(out_mutex);
    out.write_attr("/run", "completed", static_cast<std::int64_t>(0));
    out.write_attr("/run", "status", std::string("blow-up"));
    out.write_attr("/run", "blowup", res.blowup);
    out.write_attr("/run", "blowup_step", static_cast<std::int64_t>(b.report.step));
    if (cpl) write_fluid_xdmf();
    out.flush();
  }
  const std::string kept = last_good_checkpoint >= 0
                               ? "the last good checkpoint " + chk_path + " (step " +
                                     std::to_string(last_good_checkpoint) + ") is kept"
                               : "no checkpoint had been written (run.checkpoint_interval)";
  say("hdz: error: " + res.blowup + "; the run stops: " + kept + "; " + res.output_file +
      " ends here, marked as ended by a blow-up");
  return res;
}

Simulation::Simulation(Scene scene, RunOptions options) : impl_(std::make_unique<Impl>()) {
  impl_->prm = resolve(scene);
  impl_->scene = std::move(scene);
  impl_->opt = std::move(options);
  impl_->setup();
}
Simulation::Simulation(RunParams params, Scene scene, RunOptions options) : impl_(std::make_unique<Impl>()) {
  impl_->prm = std::move(params);
  impl_->scene = std::move(scene);
  impl_->opt = std::move(options);
  impl_->setup();
}
Simulation::~Simulation() = default;
RunResult Simulation::run() { return impl_->run(); }

}  // namespace hdz
