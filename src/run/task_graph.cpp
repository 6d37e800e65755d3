// Task-graph scheduler, see task_graph.hpp.
#include "src/run/task_graph.hpp"

#include <cstdio>
#include <sstream>
#include <stdexcept>

namespace hdz {
namespace {
using clock_type = std::chrono::steady_clock;
double seconds_since(clock_type::time_point t0) {
  return std::chrono::duration<double>(clock_type::now() - t0).count();
}
}  // namespace

const char* resource_name(Resource r) {
  switch (r) {
    case Resource::grain_positions:
      return "grain_positions";
    case Resource::grain_velocities:
      return "grain_velocities";
    case Resource::grain_forces:
      return "grain_forces";
    case Resource::grain_order:
      return "grain_order";
    case Resource::neighbours:
      return "neighbours";
    case Resource::contact_history:
      return "contact_history";
    case Resource::fluid:
      return "fluid";
    case Resource::coupling:
      return "coupling";
    case Resource::analysis_frame:
      return "analysis_frame";
    case Resource::analysis_state:
      return "analysis_state";
    case Resource::output:
      return "output";
    case Resource::checkpoint:
      return "checkpoint";
    case Resource::scratch:
      return "scratch";
    case Resource::scratch2:
      return "scratch2";
    case Resource::count_:
      break;
  }
  return "?";
}

std::vector<Resource> ResourceSet::members() const {
  std::vector<Resource> out;
  for (int i = 0; i < kResourceCount; ++i)
    if (bits_.test(static_cast<std::size_t>(i))) out.push_back(static_cast<Resource>(i));
  return out;
}

std::string ResourceSet::names() const {
  std::string s;
  for (auto r : members()) {
    if (!s.empty()) s += ", ";
    s += resource_name(r);
  }
  return s.empty() ? "-" : s;
}

TaskGraph::~TaskGraph() {
  try {
    drain();
  } catch (...) {
  }
}

void TaskGraph::add(Stage stage) {
  for (auto& s : stages_)
    if (s.name == stage.name) throw std::logic_error("task graph: duplicate stage '" + stage.name + "'");
  if (!stage.run && !stage.run_async)
    throw std::logic_error("task graph: stage '" + stage.name + "' does nothing");
  stats_[stage.name] = {};
  stages_.push_back(std::move(stage));
}

void TaskGraph::wait_for(const std::string& name) {
  auto it = inflight_.find(name);
  if (it == inflight_.end()) return;
  auto t0 = clock_type::now();
  double ran = it->second.done.get();  // rethrows an exception of the async part
  auto& st = stats_[name];
  st.waited_s += seconds_since(t0);
  st.async_s += ran;
  inflight_.erase(it);
}

void TaskGraph::wait_conflicts(const Stage& s) {
  std::vector<std::string> names;
  for (auto& [name, f] : inflight_) {
    // read-after-write, write-after-write, write-after-read
    if (name == s.name || f.writes.intersects(s.read_set) || f.writes.intersects(s.write_set) ||
        f.reads.intersects(s.write_set))
      names.push_back(name);
  }
  for (auto& n : names) wait_for(n);
}

void TaskGraph::execute(long long step) {
  for (auto& s : stages_) {
    if (s.due && !s.due(step)) continue;
    wait_conflicts(s);
    auto& st = stats_[s.name];
    ++st.calls;
    if (s.run) {
      auto t0 = clock_type::now();
      s.run(step);
      st.sync_s += seconds_since(t0);
    }
    if (s.run_async && !overlap_) {
      auto t0 = clock_type::now();
      s.run_async(step);
      const double dt = seconds_since(t0);
      st.async_s += dt;
      st.waited_s += dt;
    } else if (s.run_async) {
      auto fn = s.run_async;
      InFlight f;
      f.writes = s.async_write_set;
      f.reads = s.async_read_set;
      f.done = std::async(std::launch::async, [fn, step]() {
        auto t0 = clock_type::now();
        fn(step);
        return seconds_since(t0);
      });
      inflight_.emplace(s.name, std::move(f));
    }
  }
}

void TaskGraph::drain() {
  std::vector<std::string> names;
  for (auto& [name, f] : inflight_) names.push_back(name);
  for (auto& n : names) wait_for(n);
}

std::vector<StageEdge> TaskGraph::edges() const {
  std::vector<StageEdge> out;
  for (size_t j = 0; j < stages_.size(); ++j)
    for (size_t i = 0; i < j; ++i) {
      const auto &a = stages_[i], &b = stages_[j];
      for (auto r : a.write_set.members())
        if (b.read_set.contains(r) || b.write_set.contains(r)) out.push_back({a.name, b.name, r});
      for (auto r : a.read_set.members())
        if (b.write_set.contains(r) && !a.write_set.contains(r)) out.push_back({a.name, b.name, r});
      for (auto r : a.async_write_set.members())
        if (b.read_set.contains(r) || b.write_set.contains(r)) out.push_back({a.name + "(async)", b.name, r});
    }
  return out;
}

std::string TaskGraph::describe() const {
  std::ostringstream os;
  for (auto& s : stages_) {
    os << s.name << (s.due ? " (when due)" : " (every step)") << "\n";
    os << "    reads  " << s.read_set.names() << "\n";
    os << "    writes " << s.write_set.names() << "\n";
    if (s.run_async) {
      os << "    async part reads  " << s.async_read_set.names() << "\n";
      os << "    async part writes " << s.async_write_set.names() << "\n";
    }
  }
  return os.str();
}

std::string TaskGraph::report() const {
  std::ostringstream os;
  char line[256];
  std::snprintf(line, sizeof line, "%-22s %10s %10s %10s %10s %9s\n", "stage", "calls", "sync s", "async s",
                "waited s", "overlap");
  os << line;
  for (auto& s : stages_) {
    const auto& st = stats_.at(s.name);
    double ov = st.async_s > 0 ? 100.0 * st.overlapped_s() / st.async_s : 0.0;
    std::snprintf(line, sizeof line, "%-22s %10lld %10.3f %10.3f %10.3f %8.1f%%\n", s.name.c_str(), st.calls,
                  st.sync_s, st.async_s, st.waited_s, ov);
    os << line;
    auto in = inner_.find(s.name);
    if (in == inner_.end()) continue;
    for (auto& [part, p] : in->second) {
      const double o = p.async_s > 0 ? 100.0 * p.overlapped_s() / p.async_s : 0.0;
      std::snprintf(line, sizeof line, "  + %-18s %10lld %10s %10.3f %10.3f %8.1f%%\n", part.c_str(), p.calls,
                    "(inside)", p.async_s, p.waited_s, o);
      os << line;
    }
  }
  return os.str();
}

void TaskGraph::set_inner_part(const std::string& stage, const std::string& part, const StageStats& st) {
  auto& parts = inner_[stage];
  for (auto& [name, p] : parts)
    if (name == part) {
      p = st;
      return;
    }
  parts.emplace_back(part, st);
}

}  // namespace hdz
