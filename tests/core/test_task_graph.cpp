// Task graph: declaration order, dependency edges, async overlap and conflict waits.
#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "src/run/task_graph.hpp"

using hdz::Stage;
using hdz::TaskGraph;

TEST(TaskGraph, RunsDueStagesInOrder) {
  TaskGraph g;
  std::vector<std::string> log;
  g.add({"a", {}, {"x"}, nullptr, [&](long long) { log.push_back("a"); }, nullptr, {}, {}});
  g.add({"b",
         {"x"},
         {"y"},
         [](long long s) { return s % 2 == 0; },
         [&](long long) { log.push_back("b"); },
         nullptr,
         {},
         {}});
  for (long long s = 0; s < 3; ++s) g.execute(s);
  EXPECT_EQ(log, (std::vector<std::string>{"a", "b", "a", "a", "b"}));
  auto e = g.edges();
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(std::get<2>(e[0]), "x");
  EXPECT_THROW(g.add({"a", {}, {}, nullptr, [](long long) {}, nullptr, {}, {}}), std::logic_error);
}

TEST(TaskGraph, AsyncPartOverlapsUnrelatedStagesAndBlocksConflictingOnes) {
  TaskGraph g;
  std::atomic<int> written{0};
  int seen_by_reader = -1;
  // "output" writes file asynchronously; "work" is unrelated; "reader" reads file.
  g.add({"output",
         {"snapshot"},
         {"file"},
         [](long long s) { return s == 0; },
         nullptr,
         [&](long long) {
           std::this_thread::sleep_for(std::chrono::milliseconds(50));
           written = 1;
         },
         {"snapshot"},
         {"file"}});
  g.add({"work",
         {},
         {"state"},
         nullptr,
         [](long long) { std::this_thread::sleep_for(std::chrono::milliseconds(20)); },
         nullptr,
         {},
         {}});
  g.add({"reader",
         {"file"},
         {},
         [](long long s) { return s == 2; },
         [&](long long) { seen_by_reader = written; },
         nullptr,
         {},
         {}});
  for (long long s = 0; s < 3; ++s) g.execute(s);
  g.drain();
  EXPECT_EQ(seen_by_reader, 1);  // the reader waited for the asynchronous writer
  const auto& st = g.stats("output");
  EXPECT_GE(st.async_s, 0.045);
  // the 20 ms of "work" at steps 0 and 1 ran while "output" was in flight
  EXPECT_GT(st.overlapped_s(), 0.015);
}

TEST(TaskGraph, ExceptionInAsyncPartSurfaces) {
  TaskGraph g;
  g.add(
      {"bad", {}, {}, nullptr, nullptr, [](long long) { throw std::runtime_error("disk full"); }, {}, {"f"}});
  g.execute(0);
  EXPECT_THROW(g.drain(), std::runtime_error);
}

TEST(TaskGraph, InlineModeRunsTheAsyncPartAtOnce) {
  TaskGraph g;
  g.set_overlap(false);
  int done = 0, seen = -1;
  g.add({"out", {}, {}, nullptr, nullptr, [&](long long) { done = 1; }, {}, {"file"}});
  g.add({"next", {}, {}, nullptr, [&](long long) { seen = done; }, nullptr, {}, {}});
  g.execute(0);
  EXPECT_EQ(seen, 1);
  EXPECT_EQ(g.stats("out").overlapped_s(), 0.0);
}
