// One run of a scene: sets up the solvers from the scene, declares the stages of the task graph,
// and drives them with progress, thermo log, HDF5 output, checkpoints and signal handling.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "src/io/scene.hpp"
#include "src/run/params.hpp"

namespace hdz {

class RankReduction;
namespace dem {
class Decomposition;
}

struct RunOptions {
  std::string output_dir;  ///< overrides run.output_dir/<name> when not empty
  bool resume = false;     ///< continue from the run's checkpoint
  int progress = -1;       ///< 1 on, 0 off, -1: when stderr is a terminal
  bool quiet = false;      ///< no thermo lines on stdout
  long long stop_after_steps =
      0;                       ///< stop (checkpoint, as on a signal) after this many steps of this segment
  std::string resume_command;  ///< printed when interrupted (empty: "hdz run <scene> --resume")
  /// A run over MPI ranks (mpirun -np N hdz run): the DEM's decomposition and the ranks' sums
  /// and maxima (src/parallel/mpi_decomposition.hpp is both). Null: one rank. Every rank builds
  /// the same Simulation; rank 0 writes the output, the log and summary.json, each rank its own
  /// checkpoint file (docs/parallel.md, "hdz run on ranks").
  std::shared_ptr<dem::Decomposition> decomposition;
  const RankReduction* ranks = nullptr;
};

/// Exit status of a run stopped by a blow-up (health_check.hpp): distinct from bad input (2), any
/// other failure (1) and an interrupted run (130).
constexpr int kExitBlowUp = 3;

/// What a finished (or interrupted, or blown-up) run reports; also written to summary.json.
struct RunResult {
  int exit_code = 0;
  std::string blowup;      ///< the blow-up's message (empty: none); exit_code is kExitBlowUp
  bool completed = false;  ///< reached the end time (not interrupted)
  long long steps = 0;
  double simulated_s = 0, wall_s = 0;
  std::string output_file, summary_file, checkpoint_file;
  std::string state_hash;  ///< hash of the final grain state, for determinism checks
};

class Simulation {
 public:
  /// Resolves the scene (resolve()), then as below.
  Simulation(Scene scene, RunOptions options);
  /// A run of the resolved parameters; the scene gives its text (the output's echo, the hashes).
  Simulation(RunParams params, Scene scene, RunOptions options);
  ~Simulation();
  RunResult run();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Install SIGINT/SIGTERM handlers that ask the running simulation to checkpoint and stop.
void install_signal_handlers();
/// True once a stop was requested (signal, or request_stop()).
bool stop_requested();
void request_stop();
void clear_stop_request();

}  // namespace hdz
