// The sanitizer builds' canaries (docs/sanitizers.md): each mode commits the error its build is
// there to catch, so that ctest proves the instrumentation is on and stops a program. Built and
// registered only in a sanitizer build, where the report is the expected outcome.
//
//   canary view-overrun   reads past the end of a Kokkos View (AddressSanitizer)
//   canary signed-overflow  overflows an int (UndefinedBehaviorSanitizer)
//   canary race           an asynchronous part writes what a later stage reads, the conflict
//                         left undeclared (ThreadSanitizer)
//   canary no-race        the same with the conflict declared: must run clean
#include <Kokkos_Core.hpp>
#include <cstdio>
#include <cstring>

#include "src/run/task_graph.hpp"

namespace {

int view_overrun(int n) {
  Kokkos::View<double*, Kokkos::HostSpace> v("v", n);
  double* volatile p = v.data();
  // Kokkos 3.4's HostSpace pads an allocation by up to its alignment (64 bytes) and a pointer, so an
  // overrun shorter than that can land in the padding, where AddressSanitizer sees nothing
  // (docs/sanitizers.md: measured, one element past the end of a View of 8 doubles goes unseen).
  // 9 doubles past the end is past any padding.
  return static_cast<int>(p[n + 9]);
}

int signed_overflow(int n) {
  volatile int big = 2147483647 - n;
  return big + n + 1;
}

int graph_race(bool declared) {
  using hdz::Resource;
  hdz::TaskGraph g;
  g.set_overlap(true);
  int shared = 0, seen = 0;
  g.add(hdz::Stage("writer")
            .when([](long long s) { return s == 0; })
            .then_async([&](long long) { shared = 1; }, {}, {Resource::scratch}));
  g.add(hdz::Stage("reader")
            .reads(declared ? hdz::ResourceSet{Resource::scratch} : hdz::ResourceSet{})
            .runs([&](long long) { seen += shared; }));
  for (long long s = 0; s < 3; ++s) g.execute(s);
  g.drain();
  return seen >= 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  const char* mode = argc > 1 ? argv[1] : "";
  if (!std::strcmp(mode, "view-overrun")) {
    Kokkos::ScopeGuard kokkos(argc, argv);
    return view_overrun(argc + 7);
  }
  if (!std::strcmp(mode, "signed-overflow")) return signed_overflow(argc);
  if (!std::strcmp(mode, "race")) return graph_race(false);
  if (!std::strcmp(mode, "no-race")) return graph_race(true);
  std::fprintf(stderr, "canary: unknown mode '%s'\n", mode);
  return 2;
}
