// The state of one run (Simulation::Impl), shared by the files that implement it:
// simulation.cpp (the loop, the stages' declaration, progress), simulation_setup.cpp (the solvers
// from the resolved parameters), simulation_stages.cpp (the exchange, analysis and thermo stages),
// simulation_output.cpp (the output's header, fluid fields, headline, state hash, summary.json) and
// simulation_replay.cpp (checkpoints, resuming from one, the tracked group's replay).
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "src/analysis/in_situ_analysis.hpp"
#include "src/analysis/postprocess.hpp"
#include "src/coupling/coupled_fluid.hpp"
#include "src/dem/dem_solver.hpp"
#include "src/io/h5file.hpp"
#include "src/run/checkpoint.hpp"
#include "src/run/contact_snapshot.hpp"
#include "src/run/health_check.hpp"
#include "src/run/params.hpp"
#include "src/run/simulation.hpp"
#include "src/run/task_graph.hpp"

namespace hdz {

using run_clock = std::chrono::steady_clock;
inline double elapsed_since(run_clock::time_point t0) {
  return std::chrono::duration<double>(run_clock::now() - t0).count();
}

/// Where the exchanges' time goes (the log's breakdown of the coupling.to_grid, fluid.step and
/// coupling.to_grains stages).
struct ExchangeProfile {
  long long exchanges = 0, substeps = 0, viscous_it = 0, poisson_it = 0;
  double transfer = 0, stage[6] = {0, 0, 0, 0, 0, 0};
  void add(const coupling::ExchangeStats& st) {
    ++exchanges;
    substeps += st.substeps;
    viscous_it += st.last.viscous_iterations;
    poisson_it += st.last.poisson_iterations;
    transfer += st.seconds_transfer;
    for (int i = 0; i < 6; ++i) stage[i] += st.last.seconds[i];
  }
  std::string report() const;
};

struct Simulation::Impl {
  Scene scene;  // its text only: the output's echo, the hashes a checkpoint is matched by
  RunParams prm;
  RunOptions opt;
  // A run over MPI ranks (RunOptions::decomposition): every rank steps its slab of the grains
  // and takes part in every sum; rank 0 alone writes the output, the log and summary.json, each
  // rank its own checkpoint file (simulation_ranks.cpp, docs/parallel.md "hdz run on ranks").
  std::shared_ptr<dem::Decomposition> decomp;
  const RankReduction* ranks = nullptr;
  int rank = 0, n_ranks = 1;
  bool root() const { return rank == 0; }
  long long grains_total = 0;       // over the ranks, as of the last thermo row (the progress line)
  dem::OutflowStats outflow_total;  // over the ranks, as of the last update_totals()
  double fluid_work_total = 0;      // the fluid's work on every rank's grains, likewise
  bool checkpoint_agreed = false;   // on ranks: rank 0's checkpoint_due(), agreed at the step's start
  std::string dir, name, out_path, chk_path, summary_path;
  std::unique_ptr<dem::DemSolver> dem;
  // the fluid of a wet scene and its exchange with the grains (every N_c steps)
  std::unique_ptr<coupling::CoupledFluid> cpl;
  long long coupling_interval = 0;
  std::vector<double> fluid_field_times;
  Vec3View<> fluid_force;  // the tracked grains' F^f in a wet run (coupling::DragState::total_fluid_force)
  size_t next_fluid_field = 0;
  double slurry_volume0 = 0;
  io::H5File out;
  std::mutex out_mutex;  // the output file is touched by the main thread and async stages
  TaskGraph graph;
  long long start_step = 0, n_steps = 0, thermo_interval = 1;
  run_clock::time_point t_start, t_last_chk, t_last_progress;
  double wall_before = 0;  // wall time of earlier segments (resumed runs)
  long long steps_this_segment = 0;
  bool progress = false;
  std::ostringstream log_text;

  // in-situ analysis: device phase (sync) and host phase (async)
  std::unique_ptr<analysis::InSituAnalysis> ana;
  std::unique_ptr<analysis::AnalysisPost> post;
  analysis::ContactSnapshot contacts;
  std::set<long long> field_steps;
  long long analysis_interval = 10;
  std::vector<char> resume_analysis_state;
  bool rebuilt_output = false;  // resumed into a fresh output rebuilt from the checkpoint

  // tracked group: chosen at t_sel, its past recorded by replaying from a snapshot at t_sel - Δ
  bool tracer_enabled = false, tracer_selected = false;
  long long tracer_s0 = 0, tracer_ssel = 0;
  std::vector<std::int64_t> tracer_gids;
  std::string replay_path;

  // the blow-up checks (health_check.hpp): at the health cadence, after each exchange, before
  // every checkpoint; last_good_checkpoint: the step of the checkpoint on disk (-1: none yet)
  std::unique_ptr<HealthCheck> health;
  long long last_good_checkpoint = -1;

  ExchangeProfile exch_prof;
  coupling::ExchangeStats exch_stats;  // gathered over the phases of the exchange in progress
  run_clock::time_point t_last_flush = run_clock::now();  // of the output, by the analysis's frames
  // the frame handed from the analysis's sync part to its async part
  std::shared_ptr<analysis::AnalysisFrame> pending_frame;
  std::shared_ptr<HostGrains> pending_particles;
  bool pending_fields = false;

  // headline values shared with the progress line
  std::mutex head_mutex;
  std::map<std::string, double> headline;

  std::mutex say_mutex;  // say() is also called from the analysis worker thread

  // simulation.cpp: the loop
  void say(const std::string& line);
  void declare_stages();
  bool checkpoint_due() const;
  bool health_due(long long step) const;
  void show_progress(long long step);
  RunResult run();
  RunResult end_by_blowup(const BlowUp& b);
  // simulation_setup.cpp
  void setup();
  void refuse_on_ranks() const;
  void start_fresh(const dem::DemParams& params);
  double setup_fluid(const HostGrains& g);
  void setup_analysis();
  // simulation_stages.cpp
  void exchange_phase(coupling::ExchangePhase ph, long long step);
  void exchange_done(long long step);
  void analysis_sync(long long step);
  void analysis_async(long long step);
  void thermo(long long step);
  // simulation_output.cpp
  void write_header();
  void skip_past_fluid_fields();
  void write_final_fluid_fields(long long step);
  void write_fluid_xdmf();
  std::string headline_text();
  std::string state_hash() const;
  /// status: "completed", "interrupted" or "blow-up" (then r.blowup says what)
  void write_summary(const RunResult& r, const std::string& status);
  // simulation_ranks.cpp: sums over the ranks (the rank's own value on one rank)
  void sum_ranks(double* v, int n) const;
  double sum_ranks(double v) const;
  double max_ranks(double v) const;
  long long total_grains() const;
  /// grains_total and outflow_total, summed now (collective).
  void update_totals();
  /// Every grain of every rank, ascending by id (collective; on one rank, the grains as stored).
  HostGrains gather_grains() const;
  /// At the start of a step on ranks: the stop request and rank 0's checkpoint clock, agreed.
  bool agree_on_stop(bool stop);
  /// A decomposed run's checkpoint: every rank writes its file beside the last one, then all
  /// replace theirs (a kill between leaves a whole set of one step or the other: resume_path).
  void write_rank_checkpoint(const RunCheckpoint& c);
  /// The checkpoint file this rank resumes from: of the newest step every rank holds (a newer
  /// ".new" of a set that not every rank finished is removed).
  std::string resume_path() const;
  /// The exchanges' costs over the ranks, one line for the log (collective); also rank_costs.
  std::string ranks_report();
  std::map<std::string, double> rank_costs;  // summary.json's mpi_* figures
  // simulation_replay.cpp
  void resume(const dem::DemParams& params);
  void open_output_for_resume(const RunCheckpoint& c);
  void write_checkpoint();
  RunCheckpoint make_checkpoint();
  long long select_and_replay();
};

}  // namespace hdz
