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

// The overlap is shown by ordering, not by wall-clock amounts (which a loaded machine stretches):
// the asynchronous "output" of step 0 waits until the unrelated "work" of step 1 has run, which
// can only happen if the graph went on with the next step while "output" was in flight; the
// conflicting "reader" of step 2 still sees the finished write. The wait is bounded (10 s) so that
// a graph that runs the async part inline fails the test instead of hanging.
TEST(TaskGraph, AsyncPartOverlapsUnrelatedStagesAndBlocksConflictingOnes) {
  TaskGraph g;
  std::atomic<int> written{0}, work_runs{0};
  std::atomic<bool> work_seen_in_flight{false};
  int seen_by_reader = -1, written_at_work1 = -1;
  // "output" writes file asynchronously; "work" is unrelated; "reader" reads file.
  g.add({"output",
         {"snapshot"},
         {"file"},
         [](long long s) { return s == 0; },
         nullptr,
         [&](long long) {
           for (int i = 0; i < 10000 && work_runs.load() < 2; ++i)
             std::this_thread::sleep_for(std::chrono::milliseconds(1));
           work_seen_in_flight = work_runs.load() >= 2;
           written = 1;
         },
         {"snapshot"},
         {"file"}});
  g.add({"work",
         {},
         {"state"},
         nullptr,
         [&](long long s) {
           if (s == 1) written_at_work1 = written.load();
           ++work_runs;
         },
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
  EXPECT_TRUE(work_seen_in_flight) << "the async part finished before the next step's work ran";
  EXPECT_EQ(written_at_work1, 0);  // step 1's work ran while the write was still in flight
  EXPECT_EQ(seen_by_reader, 1);    // the reader waited for the asynchronous writer
  EXPECT_EQ(work_runs.load(), 3);
  const auto& st = g.stats("output");
  EXPECT_EQ(st.calls, 1);
  EXPECT_EQ(g.stats("work").calls, 3);
  EXPECT_EQ(g.stats("reader").calls, 1);
  EXPECT_GT(st.async_s, 0.0);  // the worker's time was recorded (the amount is the machine's)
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
