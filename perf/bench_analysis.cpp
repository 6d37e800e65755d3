// Cost of the in-situ HDZ analysis per call on an M-sized synthetic bed (44,088 grains of
// r = 4 mm, ~3 contacts per grain): the device phase (compute) and the host phase (finalize),
// to set against the DEM's wall time for 10 steps. HDZ_BENCH_SMOKE=1 uses 2,000 grains and first
// runs the smoke checks (smoke_checks(); their failure fails the program and so its ctest).
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>

#include "src/analysis/in_situ_analysis.hpp"
#include "src/analysis/postprocess.hpp"

namespace {

using namespace hdz;
using namespace hdz::analysis;

int bed_size() { return std::getenv("HDZ_BENCH_SMOKE") ? 2000 : 44088; }

struct Bed {
  Grains grains;
  ContactSnapshot contacts;
  dem::ContactList rows;  // the same contacts as the DEM keeps them (CSR rows, overlap > 0)
  AnalysisGeometry geom;
};

// Grains spread over the last metre upstream of the barrier up to a 0.15 m deep layer (the
// packing fraction of a flowing bed), a dead wedge against the face, random velocities above.
Bed make_bed(int n) {
  Bed b;
  b.geom.x_B = 1.6;
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  HostGrains h(n, "bench::host_grains");
  const double r = 0.004, m = 2650.0 * 4.0 / 3.0 * M_PI * r * r * r;
  for (int p = 0; p < n; ++p) {
    const double x = b.geom.x_B - 1.0 * U(rng), y = r + (b.geom.W - 2 * r) * U(rng), z = r + 0.15 * U(rng);
    h.x(p, 0) = x;
    h.x(p, 1) = y;
    h.x(p, 2) = z;
    const bool dead = z < 0.6 * (x - (b.geom.x_B - 0.2));
    for (int d = 0; d < 3; ++d) {
      h.v(p, d) = dead ? 0.0 : (d == 0 ? 2.0 : 0.0) + 0.3 * (U(rng) - 0.5);
      h.w(p, d) = dead ? 0.0 : 40.0 * (U(rng) - 0.5);
      h.f_fluid(p, d) = 0.0;
    }
    h.r(p) = r;
    h.m(p) = m;
    h.gid(p) = p;
  }
  h.n_owned = n;
  b.grains = Grains(n, "bench::grains");
  deep_copy_grains(b.grains, h);
  const int nc = 3 * n;
  b.contacts.n = nc;
  b.contacts.pair = Kokkos::View<int* [2], MemSpace>("bench::pair", nc);
  b.contacts.normal = Kokkos::View<double* [3], MemSpace>("bench::normal", nc);
  auto hp = Kokkos::create_mirror_view(b.contacts.pair);
  auto hn = Kokkos::create_mirror_view(b.contacts.normal);
  for (int c = 0; c < nc; ++c) {
    hp(c, 0) = c / 3;
    hp(c, 1) = (c / 3 + 1 + c % 3) % n;
    const double a = M_PI * U(rng), e = 0.3 * (U(rng) - 0.5);
    hn(c, 0) = std::cos(a) * std::cos(e);
    hn(c, 1) = std::sin(e);
    hn(c, 2) = std::sin(a) * std::cos(e);
  }
  Kokkos::deep_copy(b.contacts.pair, hp);
  Kokkos::deep_copy(b.contacts.normal, hn);
  // Rows: slots 3p .. 3p + 2 of grain p hold its three partners, all in contact. (The snapshot's
  // normals are random; the rows' come from the positions, as in the run.)
  b.rows.n_grains = n;
  b.rows.offsets = IntView<>("bench::offsets", n + 1);
  b.rows.neighbors = IntView<>("bench::neighbors", nc);
  b.rows.overlap = ScalarView<>("bench::overlap", nc);
  auto ho = Kokkos::create_mirror_view(b.rows.offsets);
  auto hb = Kokkos::create_mirror_view(b.rows.neighbors);
  for (int p = 0; p <= n; ++p) ho(p) = 3 * p;
  for (int c = 0; c < nc; ++c) hb(c) = hp(c, 1);
  Kokkos::deep_copy(b.rows.offsets, ho);
  Kokkos::deep_copy(b.rows.neighbors, hb);
  Kokkos::deep_copy(b.rows.overlap, 1e-6);
  return b;
}

void BM_AnalysisCompute(benchmark::State& state) {
  const int n = bed_size();
  Bed b = make_bed(n);
  InSituAnalysis an(b.geom, AnalysisParams{}, max_grain_diameter(b.grains));
  an.set_tracer_groups({{"crest", {1, 2, 3, 4, 5, 6, 7, 8, 9, 10}}});
  Kokkos::fence();
  for (auto _ : state) {
    auto frame = an.compute(b.grains, b.contacts, 0.0, 0);  // fences: it copies results to the host
    benchmark::DoNotOptimize(frame.E_kt);
  }
  state.counters["grains"] = n;
  state.counters["windows"] = an.grid().n_windows();
  state.counters["grains_per_s"] =
      benchmark::Counter(static_cast<double>(n), benchmark::Counter::kIsIterationInvariantRate);
}

// The device phase with the contacts read from the DEM's rows (what the run loop calls).
void BM_AnalysisComputeRows(benchmark::State& state) {
  const int n = bed_size();
  Bed b = make_bed(n);
  InSituAnalysis an(b.geom, AnalysisParams{}, max_grain_diameter(b.grains));
  an.set_tracer_groups({{"crest", {1, 2, 3, 4, 5, 6, 7, 8, 9, 10}}});
  Kokkos::fence();
  for (auto _ : state) {
    auto frame = an.compute(b.grains, b.rows, 0.0, 0);
    benchmark::DoNotOptimize(frame.E_kt);
  }
  state.counters["grains"] = n;
  state.counters["grains_per_s"] = benchmark::Counter(n, benchmark::Counter::kIsIterationInvariantRate);
}

// The stages of compute() alone (0 pass 1 with the snapshot's fabric, 1 pass 1 with the rows'
// fabric, 2 pass 2, 3 host collection), to show where the device phase spends its time.
void BM_AnalysisStage(benchmark::State& state) {
  const int n = bed_size();
  Bed b = make_bed(n);
  InSituAnalysis an(b.geom, AnalysisParams{}, max_grain_diameter(b.grains));
  an.set_tracer_groups({{"crest", {1, 2, 3, 4, 5, 6, 7, 8, 9, 10}}});
  AnalysisFrame frame;
  an.grain_pass(b.grains, nullptr, &b.contacts, frame);
  const int stage = static_cast<int>(state.range(0));
  for (auto _ : state) {
    switch (stage) {
      case 0:
        an.grain_pass(b.grains, nullptr, &b.contacts, frame);
        break;
      case 1:
        an.grain_pass(b.grains, &b.rows, nullptr, frame);
        break;
      case 2:
        an.fluctuation_pass(b.grains);
        break;
      default:
        an.collect(frame);
        break;
    }
    Kokkos::fence();
  }
  state.SetLabel(stage == 0   ? "grain_pass (snapshot)"
                 : stage == 1 ? "grain_pass (rows)"
                 : stage == 2 ? "fluctuation_pass"
                              : "collect");
}

void BM_AnalysisFinalize(benchmark::State& state) {
  const int n = bed_size();
  Bed b = make_bed(n);
  InSituAnalysis an(b.geom, AnalysisParams{}, max_grain_diameter(b.grains));
  const AnalysisFrame raw = an.compute(b.grains, b.contacts, 0.0, 0);
  AnalysisPost post(an.geometry(), an.params());
  for (auto _ : state) {
    AnalysisFrame f = raw;  // the copy is part of the host phase's cost in the run loop too
    post.finalize(f);
    benchmark::DoNotOptimize(f.zone_s.L_d);
  }
  state.counters["windows"] = an.grid().n_windows();
}

BENCHMARK(BM_AnalysisCompute)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_AnalysisComputeRows)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_AnalysisStage)->DenseRange(0, 3)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_AnalysisFinalize)->Unit(benchmark::kMillisecond)->UseRealTime();

// The smoke bed through compute() and finalize(): every grain counted once, the kinetic
// energies equal to the host sums over the bed (sum m v^2 / 2, sum I w^2 / 2 with I = 2/5 m r^2:
// the reductions' round-off only, 1e-12), the maps' largest temperature finite and at its stored
// reference within 1e-9 relative (the bed is made from a fixed seed; the window sums' order is
// the only thing the thread count changes: the same digits measured at 1 and 2 threads).
int smoke_checks() {
  int failed = 0;
  auto check = [&](bool ok, const char* what, double got, double want) {
    std::printf("smoke check %-48s %s (%.12g, expected %.12g)\n", what, ok ? "ok" : "FAILED", got, want);
    failed += !ok;
  };
  const int n = bed_size();
  Bed b = make_bed(n);
  InSituAnalysis an(b.geom, AnalysisParams{}, max_grain_diameter(b.grains));
  AnalysisFrame f = an.compute(b.grains, b.contacts, 0.0, 0);
  AnalysisPost post(an.geometry(), an.params());
  post.finalize(f);
  auto v = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), b.grains.v);
  auto w = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), b.grains.w);
  auto m = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), b.grains.m);
  auto r = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), b.grains.r);
  double ekt = 0, ekr = 0;
  for (int p = 0; p < n; ++p) {
    const double I = 0.4 * m(p) * r(p) * r(p);
    for (int d = 0; d < 3; ++d) {
      ekt += 0.5 * m(p) * v(p, d) * v(p, d);
      ekr += 0.5 * I * w(p, d) * w(p, d);
    }
  }
  check(f.n_grains == n, "grains counted", f.n_grains, n);
  check(std::fabs(f.E_kt - ekt) <= 1e-12 * ekt, "translational kinetic energy (host sum)", f.E_kt, ekt);
  check(std::fabs(f.E_kr - ekr) <= 1e-12 * ekr, "rotational kinetic energy (host sum)", f.E_kr, ekr);
  check(std::isfinite(f.Ts_max), "largest T_s finite", f.Ts_max, f.Ts_max);
  const double ref = 0.107264978583;  // measured at 1 and 2 threads (OpenMP), the same 12 digits
  check(std::fabs(f.Ts_max - ref) <= 1e-9 * ref, "largest T_s (stored)", f.Ts_max, ref);
  return failed;
}

}  // namespace

int main(int argc, char** argv) {
  Kokkos::ScopeGuard kokkos(argc, argv);
  const int failed = std::getenv("HDZ_BENCH_SMOKE") ? smoke_checks() : 0;
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return failed > 0 ? 1 : 0;
}
