// The run loop as an explicit task graph: stages declared with the resources they read and
// write, run by one small scheduler. A stage may be split into a synchronous part (on the
// device: e.g. taking a snapshot) and an asynchronous host part (fits, file output) that runs on a
// worker thread and overlaps the following steps. The scheduler makes every later stage that
// touches a resource written by an in-flight asynchronous part wait for it (and an asynchronous
// part wait for its own previous instance), so the order of effects is that of declaration.
//
// Stages are declared by name, with named fields (no positional aggregates):
//
//   graph.add(Stage("dem.forces")
//                 .reads({Resource::grain_positions, Resource::grain_velocities, Resource::neighbours})
//                 .writes({Resource::grain_forces, Resource::contact_history})
//                 .runs([s](long long) { s->compute_forces(); }));
//
// Resources are a closed, typed set: a misspelt resource is a compile error, not a silently
// missing dependency.
#pragma once

#include <bitset>
#include <chrono>
#include <cstdint>
#include <functional>
#include <future>
#include <initializer_list>
#include <map>
#include <string>
#include <tuple>
#include <vector>

namespace hdz {

/// The state a stage can read or write; the scheduler orders stages by these.
enum class Resource : std::uint8_t {
  grain_positions,   ///< x (and the sort order's effect on it)
  grain_velocities,  ///< v, omega
  grain_forces,      ///< f, torque (DEM contacts and the held fluid forces)
  grain_order,       ///< the spatial sort permutation
  neighbours,        ///< the neighbour list and its reference positions
  contact_history,   ///< tangential and rolling springs of every contact
  fluid,             ///< the fluid's fields (velocity, pressure, volume fraction, viscosity)
  coupling,          ///< the grain<->grid transfer fields (void fraction, momentum sources)
  analysis_frame,    ///< the host frame handed from the analysis' device part to its host part
  analysis_state,    ///< the analysis' running state (fits, histories)
  output,            ///< the run's HDF5 output file
  checkpoint,        ///< the checkpoint file
  scratch,           ///< for tests and ad-hoc stages: a resource no solver stage uses
  scratch2,
  count_
};
constexpr int kResourceCount = static_cast<int>(Resource::count_);

/// Name of a resource, for reports and logs ("grain_positions").
const char* resource_name(Resource r);

/// A set of resources (a bitset over `Resource`).
class ResourceSet {
 public:
  ResourceSet() = default;
  ResourceSet(std::initializer_list<Resource> rs) {
    for (auto r : rs) insert(r);
  }
  void insert(Resource r) { bits_.set(static_cast<std::size_t>(r)); }
  bool contains(Resource r) const { return bits_.test(static_cast<std::size_t>(r)); }
  bool intersects(const ResourceSet& o) const { return (bits_ & o.bits_).any(); }
  bool empty() const { return bits_.none(); }
  /// The members in enumeration order.
  std::vector<Resource> members() const;
  /// "grain_positions, neighbours"
  std::string names() const;

 private:
  std::bitset<kResourceCount> bits_;
};

struct Stage {
  explicit Stage(std::string stage_name) : name(std::move(stage_name)) {}

  std::string name;
  ResourceSet read_set, write_set;
  /// Runs on steps where `due(step)` is true (default: every step).
  std::function<bool(long long)> due;
  /// Synchronous part (may launch device kernels).
  std::function<void(long long)> run;
  /// Optional asynchronous host part, started after `run`; must not call Kokkos.
  std::function<void(long long)> run_async;
  /// What the asynchronous part reads and writes while in flight (the synchronous part's are
  /// `read_set`/`write_set`); a later stage that conflicts with these waits for it.
  ResourceSet async_read_set, async_write_set;

  // Named setters, chainable.
  Stage& reads(ResourceSet r) {
    read_set = r;
    return *this;
  }
  Stage& writes(ResourceSet w) {
    write_set = w;
    return *this;
  }
  Stage& when(std::function<bool(long long)> f) {
    due = std::move(f);
    return *this;
  }
  /// Due on the steps `step` with (step + 1) % n == 0, i.e. after every n-th step.
  Stage& every(long long n) {
    due = [n](long long st) { return (st + 1) % n == 0; };
    return *this;
  }
  Stage& runs(std::function<void(long long)> f) {
    run = std::move(f);
    return *this;
  }
  /// The asynchronous host part and what it reads and writes while in flight.
  Stage& then_async(std::function<void(long long)> f, ResourceSet r, ResourceSet w) {
    run_async = std::move(f);
    async_read_set = r;
    async_write_set = w;
    return *this;
  }
};

struct StageStats {
  long long calls = 0;
  double sync_s = 0;    ///< time in the synchronous part
  double async_s = 0;   ///< time the asynchronous part ran on the worker
  double waited_s = 0;  ///< time the main thread waited for it
  double overlapped_s() const { return async_s > waited_s ? async_s - waited_s : 0.0; }
};

/// A dependency edge derived from the declarations: `later` must see `earlier`'s effect on
/// `resource` (read-after-write, write-after-write or write-after-read).
struct StageEdge {
  std::string earlier, later;
  Resource resource;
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
  /// The dependency edges derived from reads/writes.
  std::vector<StageEdge> edges() const;
  /// A part of a stage that the stage overlaps within itself rather than on the worker (on MPI
  /// ranks, dem.forces' ghost exchange: posted before the interior contacts, completed after).
  /// Its counters come from the component: calls, the part's time (async_s) and the time the
  /// step waited for it (waited_s). report() prints it under its stage.
  void set_inner_part(const std::string& stage, const std::string& part, const StageStats& st);
  /// A table of per-stage timings and overlap, for the log.
  std::string report() const;
  /// The declared stages with what they read and write (and their asynchronous parts), for
  /// `hdz check` and the docs.
  std::string describe() const;

 private:
  struct InFlight {
    std::future<double> done;
    ResourceSet writes, reads;
  };
  bool overlap_ = true;
  std::vector<Stage> stages_;
  std::map<std::string, StageStats> stats_;
  std::map<std::string, InFlight> inflight_;                                      // by stage name
  std::map<std::string, std::vector<std::pair<std::string, StageStats>>> inner_;  // by stage name
  void wait_for(const std::string& name);
  void wait_conflicts(const Stage& s);
};

}  // namespace hdz
