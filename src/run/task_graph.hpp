// The run loop as an explicit task graph: stages declared with the resources they read and
// write, run by one small scheduler. A stage may be split into a synchronous part (on the
// device: e.g. taking a snapshot) and an asynchronous host part (fits, file output) that runs on a
// worker thread and overlaps the following steps. The scheduler makes every later stage that
// touches a resource written by an in-flight asynchronous part wait for it (and an asynchronous
// part wait for its own previous instance), so the order of effects is that of declaration.
#pragma once

#include <chrono>
#include <functional>
#include <future>
#include <map>
#include <set>
#include <string>
#include <vector>

namespace hdz {

struct Stage {
  std::string name;
  std::set<std::string> reads, writes;
  /// Runs on steps where `due(step)` is true (default: every step).
  std::function<bool(long long)> due;
  /// Synchronous part (may launch device kernels).
  std::function<void(long long)> run;
  /// Optional asynchronous host part, started after `run`; must not call Kokkos.
  std::function<void(long long)> run_async;
  /// What the asynchronous part reads and writes while in flight (the synchronous part's are
  /// `reads`/`writes`); a later stage that conflicts with these waits for it.
  std::set<std::string> async_reads, async_writes;
};

struct StageStats {
  long long calls = 0;
  double sync_s = 0;    ///< time in the synchronous part
  double async_s = 0;   ///< time the asynchronous part ran on the worker
  double waited_s = 0;  ///< time the main thread waited for it
  double overlapped_s() const { return async_s > waited_s ? async_s - waited_s : 0.0; }
};

class TaskGraph {
 public:
  TaskGraph() = default;
  ~TaskGraph();
  TaskGraph(const TaskGraph&) = delete;
  TaskGraph& operator=(const TaskGraph&) = delete;

  /// Declare a stage; stages run in declaration order within a step.
  void add(Stage stage);
  /// Run every stage due at `step`.
  void execute(long long step);
  /// Wait for every in-flight asynchronous part (before a checkpoint, at the end).
  void drain();
  /// false: asynchronous parts run inline, right after their synchronous part. On a CPU whose
  /// cores all run the kernels' threads, a worker thread only preempts one of them and every
  /// parallel region waits for it; inline is then faster.
  void set_overlap(bool on) { overlap_ = on; }
  bool overlap() const { return overlap_; }

  const std::vector<Stage>& stages() const { return stages_; }
  const StageStats& stats(const std::string& name) const { return stats_.at(name); }
  /// The dependency edges derived from reads/writes: (earlier stage, later stage, resource).
  std::vector<std::tuple<std::string, std::string, std::string>> edges() const;
  /// A table of per-stage timings and overlap, for the log.
  std::string report() const;

 private:
  struct InFlight {
    std::future<double> done;
    std::set<std::string> writes, reads;
  };
  bool overlap_ = true;
  std::vector<Stage> stages_;
  std::map<std::string, StageStats> stats_;
  std::map<std::string, InFlight> inflight_;  // by stage name
  void wait_for(const std::string& name);
  void wait_conflicts(const Stage& s);
};

}  // namespace hdz
