// Google Benchmark of the grain <-> grid transfers of the coupling (src/coupling/void_fraction.hpp)
// at the reduced wet demo's size: 5,511 grains of r = 8 mm piled in the lower part of a
// 99 x 5 x 36 grid of 2 cm cells, bandwidth b = h (a 7-cell window on each axis, folded onto the
// 5 cells across the channel). Each transfer reads one kernel table built outside the timed loop,
// as the exchange does. Argument: 0 = no solid cells, 1 = a barrier (a slab of solid cells across
// the channel inside the pile), which turns the cell mask on. HDZ_BENCH_SMOKE=1: a tenth of the
// grains.
#include <benchmark/benchmark.h>

#include <Kokkos_Core.hpp>
#include <cstdlib>
#include <memory>
#include <random>

#include "src/coupling/void_fraction.hpp"

namespace {
using namespace hdz;
using namespace hdz::coupling;

bool smoke() { return std::getenv("HDZ_BENCH_SMOKE") != nullptr; }

struct Setup {
  cfd::MacGrid g;
  SmoothingParams sp;
  int n = 0;
  Vec3View<> x, v;
  ScalarView<> r, s, inv_w;
  cfd::Flag3<> solid;
  KernelTable t;
  CellMask mask;
  cfd::Field3<> f[3];
  CellVec3<> fv[2];
  Vec3View<> gv[2];
  ScalarView<> gs[3];
};

std::unique_ptr<Setup> make(bool barrier) {
  auto S = std::make_unique<Setup>();
  cfd::MacGrid& g = S->g;
  g.n[0] = 99;
  g.n[1] = 5;
  g.n[2] = 36;
  for (int e = 0; e < 3; ++e) g.h[e] = 0.02;
  S->sp.bandwidth = 0.02;
  const int n = smoke() ? 551 : 5511;
  S->n = n;
  S->x = Vec3View<>("hdz::bench::x", n);
  S->v = Vec3View<>("hdz::bench::v", n);
  S->r = ScalarView<>("hdz::bench::r", n);
  S->s = ScalarView<>("hdz::bench::s", n);
  auto hx = Kokkos::create_mirror_view(S->x);
  auto hv = Kokkos::create_mirror_view(S->v);
  auto hr = Kokkos::create_mirror_view(S->r);
  auto hs = Kokkos::create_mirror_view(S->s);
  // The pile: the first metre of the channel, 0.3 m deep, grains in random order (as after a
  // while of flow: neighbours in memory are not neighbours in space).
  std::mt19937 rng(2026);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  for (int i = 0; i < n; ++i) {
    hx(i, 0) = 1.0 * U(rng);
    hx(i, 1) = 0.1 * U(rng);
    hx(i, 2) = 0.3 * U(rng);
    for (int e = 0; e < 3; ++e) hv(i, e) = U(rng) - 0.5;
    hr(i) = 0.008;
    hs(i) = U(rng);
  }
  Kokkos::deep_copy(S->x, hx);
  Kokkos::deep_copy(S->v, hv);
  Kokkos::deep_copy(S->r, hr);
  Kokkos::deep_copy(S->s, hs);
  S->solid = cfd::Flag3<>("hdz::bench::solid", g.n[0], g.n[1], g.n[2]);
  if (barrier) {
    auto h = Kokkos::create_mirror_view(S->solid);
    for (int j = 0; j < g.n[1]; ++j)
      for (int k = 0; k < 6; ++k) h(40, j, k) = 1;  // a 12 cm barrier 0.8 m down the channel
    Kokkos::deep_copy(S->solid, h);
  }
  build_kernel_table(g, S->sp, S->x, n, S->t);
  S->mask = fluid_weights(S->t, S->solid, S->inv_w);
  for (int q = 0; q < 3; ++q) {
    S->f[q] = cfd::Field3<>("hdz::bench::f", g.n[0], g.n[1], g.n[2]);
    Kokkos::deep_copy(S->f[q], 0.5 + q);
    S->gs[q] = ScalarView<>("hdz::bench::gs", n);
  }
  for (int q = 0; q < 2; ++q) {
    S->fv[q] = CellVec3<>("hdz::bench::fv", g.n[0], g.n[1], g.n[2]);
    Kokkos::deep_copy(S->fv[q], 1.5 - q);
    S->gv[q] = Vec3View<>("hdz::bench::gv", n);
  }
  Kokkos::fence();
  return S;
}

template <class F>
void run(benchmark::State& st, F&& transfer) {
  auto S = make(st.range(0) != 0);
  for (auto _ : st) {
    Kokkos::fence();
    transfer(*S);
    Kokkos::fence();
  }
  st.counters["grains/s"] = benchmark::Counter(double(S->n), benchmark::Counter::kIsIterationInvariantRate);
  st.counters["masked"] = S->mask.on ? 1 : 0;
}

void BM_DepositVolume(benchmark::State& st) {
  run(st, [](Setup& S) { deposit_volume(S.t, S.r, S.f[0], S.mask); });
}
void BM_DepositVector(benchmark::State& st) {
  run(st, [](Setup& S) { deposit_vector(S.t, S.v, -1.0, S.fv[0], S.mask); });
}
void BM_DepositScalar(benchmark::State& st) {
  run(st, [](Setup& S) { deposit_scalar(S.t, S.s, 2.0, S.f[1], S.mask); });
}
void BM_InterpolateScalar(benchmark::State& st) {
  run(st, [](Setup& S) { interpolate_scalar(S.t, S.f[0], S.gs[0], S.mask); });
}
void BM_InterpolateVector(benchmark::State& st) {
  run(st, [](Setup& S) { interpolate_vector(S.t, S.fv[0], S.gv[0], S.mask); });
}
void BM_InterpolateMany(benchmark::State& st) {
  // The exchange's read: two vector and three scalar fields.
  run(st, [](Setup& S) {
    GrainReads rd;
    for (int q = 0; q < 2; ++q) {
      rd.vec_in[q] = S.fv[q];
      rd.vec_out[q] = S.gv[q];
    }
    for (int q = 0; q < 3; ++q) {
      rd.sca_in[q] = S.f[q];
      rd.sca_out[q] = S.gs[q];
    }
    interpolate_many(S.t, rd, S.mask);
  });
}
void BM_FluidWeights(benchmark::State& st) {
  run(st, [](Setup& S) { fluid_weights(S.t, S.solid, S.inv_w); });
}
void BM_KernelTable(benchmark::State& st) {
  run(st, [](Setup& S) { build_kernel_table(S.g, S.sp, S.x, S.n, S.t); });
}

// Argument: 0 = no solid cells, 1 = the barrier (mask on).
BENCHMARK(BM_DepositVolume)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK(BM_DepositVector)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK(BM_DepositScalar)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK(BM_InterpolateScalar)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK(BM_InterpolateVector)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK(BM_InterpolateMany)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK(BM_FluidWeights)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK(BM_KernelTable)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond)->UseRealTime();

}  // namespace

int main(int argc, char** argv) {
  Kokkos::initialize(argc, argv);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  Kokkos::finalize();
  return 0;
}
