// Checkpoints of a run, see simulation_impl.hpp: writing one, resuming from one (--resume), and the
// tracked group's replay from the snapshot at t_sel - Δ (a checkpoint in all but name).
#include "src/run/simulation_impl.hpp"

#include <cstdio>
#include <filesystem>

namespace hdz {

// From the run's checkpoint: the scene's physics must be the checkpoint's (its run control may
// differ: a later end time, another output interval).
void Simulation::Impl::resume(const dem::DemParams& params) {
  if (n_ranks == 1 && !std::filesystem::exists(chk_path)) {
    std::string other;  // a decomposed run's files: resumed on its rank count
    std::error_code ec;
    for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
      const std::string f = e.path().filename().string();
      if (f.rfind("checkpoint.rank", 0) == 0) other = f;
    }
    throw std::runtime_error("--resume: no checkpoint at " + chk_path +
                             (other.empty() ? std::string()
                                            : " (" + other +
                                                  " is there: a run on MPI ranks resumes on "
                                                  "its rank count, mpirun -np N hdz run ... --resume)"));
  }
  const std::string path = resume_path();  // on ranks: of the newest step every rank holds
  RunCheckpoint c = read_checkpoint(path);
  if (c.scene_hash != scene.physics_hash())
    throw std::runtime_error("--resume: the checkpoint was written by a different scene (hash " +
                             c.scene_hash + ", this scene " + scene.physics_hash() + ")");
  if (c.dem.decomposition.empty() != (n_ranks == 1))
    throw std::runtime_error("--resume: " + path + " was written by a run on " +
                             (n_ranks == 1 ? "MPI ranks" : "one rank") + "; resume it on as many ranks");
  dem = std::make_unique<dem::DemSolver>(params, c.dem.grains);
  dem->restore(c.dem, decomp);
  if (prm.fluid.enabled) {
    if (!c.fluid) throw std::runtime_error("--resume: the checkpoint holds no fluid state");
    setup_fluid(c.dem.grains);
    cpl->restore(*dem, *c.fluid);
    slurry_volume0 = c.slurry_volume0;
  }
  resume_analysis_state = c.analysis_state;
  tracer_selected = c.tracer_selected;
  tracer_gids = c.tracer_gids;
  start_step = c.dem.step;
  last_good_checkpoint = start_step;
  wall_before = c.wall_s;
  if (root()) open_output_for_resume(c);
  skip_past_fluid_fields();
  say("hdz: resumed from " + path + (n_ranks > 1 ? " (and the other ranks' files)" : "") + " at step " +
      std::to_string(start_step));
}

// The output as the checkpoint left it: reopened and cut back to the checkpoint's rows, or, where a
// hard kill left it unreadable or short of them, rebuilt from the checkpoint (its header and
// series; the damaged file is kept beside it under another name).
void Simulation::Impl::open_output_for_resume(const RunCheckpoint& c) {
  std::string why;
  try {
    out = io::H5File(out_path, io::H5File::Mode::append);
    for (auto& [p, n] : c.series_rows) {
      if (out.rows(p) < n)
        throw std::runtime_error("series " + p + " holds " + std::to_string(out.rows(p)) +
                                 " rows, the checkpoint records " + std::to_string(n));
      out.read_doubles(p);  // readable to the end
    }
    truncate_series(out, c.series_rows);
    out.flush();
    if (out.repaired())
      say("hdz: output " + out_path + ".partial: stale write flags of a killed run cleared");
    return;
  } catch (const std::exception& e) {
    why = e.what();
  }
  out = io::H5File();
  const std::string partial = out_path + ".partial", damaged = out_path + ".damaged";
  std::error_code ec;
  if (std::filesystem::exists(partial))
    std::filesystem::rename(partial, damaged, ec);
  else if (std::filesystem::exists(out_path))
    std::filesystem::rename(out_path, damaged, ec);
  out = io::H5File(out_path, io::H5File::Mode::create);
  write_header();
  restore_series(out, c.series_data);
  rebuilt_output = true;
  say("hdz: warning: the output could not be reopened (" + why + "); rebuilt from the checkpoint: " +
      (c.series_data.empty()
           ? std::string("the checkpoint holds no series (an earlier format), they start empty")
           : "its " + std::to_string(c.series_data.size()) + " series up to step " +
                 std::to_string(c.dem.step) + " are kept") +
      "; fields and snapshots before the checkpoint are only in " + damaged);
}

// Never over the last good checkpoint with a bad state: the state is checked first (a BlowUp
// leaves the checkpoint on disk as it is).
void Simulation::Impl::write_checkpoint() {
  graph.drain();
  health->require(HealthCheck::Phase::grains, *dem, cpl.get(), prm.coupling.exchange_duration,
                  dem->step_count());
  if (n_ranks > 1)
    write_rank_checkpoint(make_checkpoint());
  else
    write_checkpoint_file(chk_path, make_checkpoint());
  last_good_checkpoint = dem->step_count();
  t_last_chk = run_clock::now();
}

RunCheckpoint Simulation::Impl::make_checkpoint() {
  graph.drain();
  RunCheckpoint c;
  c.tracer_selected = tracer_selected;
  c.tracer_gids = tracer_gids;
  c.dem = dem->save();
  c.scene_hash = scene.physics_hash();
  if (post) c.analysis_state = post->save_state();
  if (cpl) {
    c.fluid = std::make_shared<coupling::CoupledState>(cpl->save());
    c.slurry_volume0 = slurry_volume0;
  }
  c.wall_s = wall_before + elapsed_since(t_start);
  if (root()) {
    std::lock_guard<std::mutex> lock(out_mutex);
    // On the disk before the checkpoint that records these rows replaces the previous one.
    out.sync();
    c.series_rows = series_rows(out);
    c.series_data = series_data(out, c.series_rows);
  }
  return c;
}

// At t_sel: choose the group, go back to the snapshot at t_sel - Δ and replay (deterministic:
// the same trajectory, now with the group's equivalent-grain history recorded).
long long Simulation::Impl::select_and_replay() {
  graph.drain();
  const auto& b = prm.analysis.tracer_box;
  const auto& rr = prm.analysis.tracer_radius;
  tracer_gids =
      analysis::select_in_box(dem->grains(), {b[0], b[1], b[2]}, {b[3], b[4], b[5]}, rr.empty() ? 0.0 : rr[0],
                              rr.empty() ? 1e30 : rr[1], static_cast<int>(prm.analysis.tracer_count));
  tracer_selected = true;
  const double t_sel = dem->time();
  RunCheckpoint c = read_checkpoint(replay_path);
  dem->restore(c.dem);
  if (cpl && c.fluid) cpl->restore(*dem, *c.fluid);
  skip_past_fluid_fields();
  post->load_state(c.analysis_state);
  {
    std::lock_guard<std::mutex> lock(out_mutex);
    truncate_series(out, c.series_rows);
  }
  ana->set_tracer_groups({{"group", tracer_gids}});
  char buf[256];
  std::snprintf(
      buf, sizeof buf,
      "hdz: tracked group: %zu grains in the box at t_sel = %.4g s; replaying from t = %.4g s to record "
      "their past",
      tracer_gids.size(), t_sel, dem->time());
  say(buf);
  return c.dem.step;
}

}  // namespace hdz
