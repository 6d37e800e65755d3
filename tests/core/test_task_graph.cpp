// Task graph: declaration order, dependency edges, async overlap and conflict waits. The overlap
// is asserted by ordering (what the asynchronous part saw happen while it was in flight), not by
// wall-clock durations, which a loaded machine stretches.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>

#include "src/run/task_graph.hpp"

using hdz::Resource;
using hdz::ResourceSet;
using hdz::Stage;
using hdz::TaskGraph;

TEST(TaskGraph, RunsDueStagesInOrder) {
  TaskGraph g;
  std::vector<std::string> log;
  g.add(Stage("a").writes({Resource::scratch}).runs([&](long long) { log.push_back("a"); }));
  g.add(Stage("b")
            .reads({Resource::scratch})
            .writes({Resource::scratch2})
            .when([](long long s) { return s % 2 == 0; })
            .runs([&](long long) { log.push_back("b"); }));
  for (long long s = 0; s < 3; ++s) g.execute(s);
  EXPECT_EQ(log, (std::vector<std::string>{"a", "b", "a", "a", "b"}));
  auto e = g.edges();
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].earlier, "a");
  EXPECT_EQ(e[0].later, "b");
  EXPECT_EQ(e[0].resource, Resource::scratch);
  EXPECT_THROW(g.add(Stage("a").runs([](long long) {})), std::logic_error);  // duplicate name
  EXPECT_THROW(g.add(Stage("idle")), std::logic_error);                      // does nothing
}

TEST(TaskGraph, EveryNIsDueAfterEachNthStep) {
  TaskGraph g;
  std::vector<long long> at;
  g.add(Stage("x").every(3).runs([&](long long s) { at.push_back(s); }));
  for (long long s = 0; s < 9; ++s) g.execute(s);
  EXPECT_EQ(at, (std::vector<long long>{2, 5, 8}));
}

TEST(TaskGraph, EdgesCoverReadAfterWriteWriteAfterReadAndAsyncWrites) {
  TaskGraph g;
  auto nop = [](long long) {};
  g.add(Stage("w").writes({Resource::grain_positions}).runs(nop));
  g.add(Stage("r").reads({Resource::grain_positions, Resource::grain_velocities}).runs(nop));
  g.add(Stage("v").writes({Resource::grain_velocities}).runs(nop));  // write after r's read
  g.add(Stage("out").then_async(nop, {}, {Resource::output}));
  g.add(Stage("chk").reads({Resource::output}).runs(nop));
  auto e = g.edges();
  auto has = [&](const char* a, const char* b, Resource r) {
    for (auto& x : e)
      if (x.earlier == a && x.later == b && x.resource == r) return true;
    return false;
  };
  EXPECT_TRUE(has("w", "r", Resource::grain_positions));
  EXPECT_TRUE(has("r", "v", Resource::grain_velocities));
  EXPECT_TRUE(has("out(async)", "chk", Resource::output));
  EXPECT_EQ(e.size(), 3u);
  EXPECT_NE(g.describe().find("async part writes output"), std::string::npos);
}

TEST(ResourceSet, MembersNamesAndIntersection) {
  ResourceSet a{Resource::neighbours, Resource::grain_positions};
  ResourceSet b{Resource::neighbours};
  ResourceSet c{Resource::fluid};
  EXPECT_TRUE(a.intersects(b));
  EXPECT_FALSE(a.intersects(c));
  EXPECT_EQ(a.names(), "grain_positions, neighbours");  // enumeration order, not insertion order
  EXPECT_EQ(ResourceSet{}.names(), "-");
}

TEST(TaskGraph, AsyncPartOverlapsUnrelatedStagesAndBlocksConflictingOnes) {
  TaskGraph g;
  std::atomic<int> written{0}, work_calls{0};
  std::atomic<int> work_seen_in_flight{-1};
  int seen_by_reader = -1;
  // "output" writes a file asynchronously at step 0 and stays in flight until it has seen the
  // unrelated "work" stage run at steps 0 and 1 (bounded wait: if the scheduler serialised them,
  // it gives up after 10 s and records what it saw). "reader" reads the file at step 2 and must
  // wait for the writer.
  g.add(Stage("output")
            .when([](long long s) { return s == 0; })
            .then_async(
                [&](long long) {
                  const auto t0 = std::chrono::steady_clock::now();
                  while (work_calls < 2 && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(10))
                    std::this_thread::sleep_for(std::chrono::milliseconds(1));
                  work_seen_in_flight = work_calls.load();
                  written = 1;
                },
                {Resource::scratch2}, {Resource::output}));
  g.add(Stage("work").writes({Resource::scratch}).runs([&](long long) { ++work_calls; }));
  g.add(
      Stage("reader").reads({Resource::output}).when([](long long s) { return s == 2; }).runs([&](long long) {
        seen_by_reader = written;
      }));
  for (long long s = 0; s < 3; ++s) g.execute(s);
  g.drain();
  EXPECT_EQ(seen_by_reader, 1);              // the reader waited for the asynchronous writer
  EXPECT_GE(work_seen_in_flight.load(), 2);  // "work" ran twice while "output" was in flight
  EXPECT_EQ(g.stats("output").calls, 1);
  EXPECT_EQ(g.stats("work").calls, 3);
}

TEST(TaskGraph, ExceptionInAsyncPartSurfaces) {
  TaskGraph g;
  g.add(Stage("bad").then_async([](long long) { throw std::runtime_error("disk full"); }, {},
                                {Resource::scratch}));
  g.execute(0);
  EXPECT_THROW(g.drain(), std::runtime_error);
}

TEST(TaskGraph, InlineModeRunsTheAsyncPartAtOnce) {
  TaskGraph g;
  g.set_overlap(false);
  int done = 0, seen = -1;
  g.add(Stage("out").then_async([&](long long) { done = 1; }, {}, {Resource::scratch}));
  g.add(Stage("next").runs([&](long long) { seen = done; }));
  g.execute(0);
  EXPECT_EQ(seen, 1);
  EXPECT_EQ(g.stats("out").overlapped_s(), 0.0);
}
