// Google Benchmark of the fluid solver's stages on the hbDamBreak3D scene (slurry column in air,
// 18° slope): the MG-preconditioned pressure solve, the VOF + momentum advection, the implicit
// viscous solve, and a whole step; rates in cells/s. HDZ_BENCH_SMOKE=1: the smallest grid only,
// after the smoke checks (smoke_checks(); their failure fails the program and so its ctest).
#include <benchmark/benchmark.h>

#include <Kokkos_Core.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>

#include "src/cfd/fluid_solver.hpp"

namespace {

bool smoke() { return std::getenv("HDZ_BENCH_SMOKE") != nullptr; }

std::unique_ptr<hdz::cfd::FluidSolver> make_scene(int nx, int ny, int nz) {
  hdz::cfd::FluidParams p;
  p.n[0] = nx;
  p.n[1] = ny;
  p.n[2] = nz;
  p.length[0] = 1.6;
  p.length[1] = 0.1;
  p.length[2] = 0.6;
  p.set_capped_cap_from_nu0(10.0);
  p.dt_fixed = 5e-5;
  p.poisson_rtol = 1e-7;
  p.viscous_rtol = 1e-7;
  auto s = std::make_unique<hdz::cfd::FluidSolver>(p);
  hdz::cfd::Box col;
  col.lo[0] = col.lo[1] = col.lo[2] = -1.0;
  col.hi[0] = 0.4;
  col.hi[1] = 1.0;
  col.hi[2] = 0.5628;
  s->set_slurry_box(col);
  for (int n = 0; n < 3; ++n) s->step(5e-5);  // a developed (non-trivial) velocity field
  return s;
}

void set_rate(benchmark::State& st, double cells) {
  st.counters["cells/s"] = benchmark::Counter(cells, benchmark::Counter::kIsIterationInvariantRate);
}

void BM_poisson(benchmark::State& st) {
  auto s = make_scene(int(st.range(0)), int(st.range(1)), int(st.range(2)));
  const double dt = 5e-5;
  s->update_viscosity();
  s->momentum_predictor(dt);
  s->viscous_solve(dt);
  Kokkos::fence();
  for (auto _ : st) {
    s->pressure_projection(dt);
    Kokkos::fence();
  }
  st.counters["iterations"] = s->last_stats().poisson_iterations;
  set_rate(st, double(s->grid().n_cells()));
}

void BM_advection(benchmark::State& st) {
  auto s = make_scene(int(st.range(0)), int(st.range(1)), int(st.range(2)));
  const double dt = 5e-5;
  Kokkos::fence();
  for (auto _ : st) {
    s->advect_vof(dt);
    s->momentum_predictor(dt);
    Kokkos::fence();
  }
  set_rate(st, double(s->grid().n_cells()));
}

void BM_viscous(benchmark::State& st) {
  auto s = make_scene(int(st.range(0)), int(st.range(1)), int(st.range(2)));
  const double dt = 5e-5;
  s->update_viscosity();
  Kokkos::fence();
  for (auto _ : st) {
    s->momentum_predictor(dt);
    s->viscous_solve(dt);
    Kokkos::fence();
  }
  st.counters["iterations"] = s->last_stats().viscous_iterations;
  set_rate(st, double(s->grid().n_cells()));
}

void BM_step(benchmark::State& st) {
  auto s = make_scene(int(st.range(0)), int(st.range(1)), int(st.range(2)));
  Kokkos::fence();
  for (auto _ : st) {
    s->step(5e-5);
    Kokkos::fence();
  }
  set_rate(st, double(s->grid().n_cells()));
}

void sizes(benchmark::internal::Benchmark* b) {
  b->Args({16, 2, 6});
  if (!smoke()) {
    b->Args({80, 10, 30});
    b->Args({160, 10, 60});
  }
  b->Unit(benchmark::kMillisecond);
}

BENCHMARK(BM_poisson)->Apply(sizes);
BENCHMARK(BM_advection)->Apply(sizes);
BENCHMARK(BM_viscous)->Apply(sizes);
BENCHMARK(BM_step)->Apply(sizes);

// The smoke grid's scene 20 steps on (23 in all, t = 1.15 ms): the slurry volume is conserved to
// SPEC's 1e-6, the fraction stays in [0, 1], every speed is finite, and the largest speed is at
// its stored reference within 1e-6 relative. The run is deterministic (fixed step, solver
// tolerances 1e-7 whose residuals the thread count changes only at round-off: the same digits
// measured at 1 and 2 threads); the band leaves room for another backend's round-off carried
// through the solvers' tolerances, while any change of the scheme moves the speed of the
// collapsing column by far more.
int smoke_checks() {
  int failed = 0;
  auto check = [&](bool ok, const char* what, double got, double want) {
    std::printf("smoke check %-48s %s (%.12g, expected %.12g)\n", what, ok ? "ok" : "FAILED", got, want);
    failed += !ok;
  };
  auto s = make_scene(16, 2, 6);
  const double v0 = s->slurry_volume();
  for (int n = 0; n < 20; ++n) s->step(5e-5);
  const double v1 = s->slurry_volume(), umax = s->max_speed();
  check(std::fabs(v1 - v0) <= 1e-6 * v0, "slurry volume conserved", v1, v0);
  check(s->alpha_min() >= 0.0 && s->alpha_max() <= 1.0, "fraction in [0, 1] (min)", s->alpha_min(), 0.0);
  check(std::isfinite(umax), "speeds finite", umax, umax);
  const double ref = 0.00907602256774;  // measured at 1 and 2 threads (OpenMP), the same 12 digits
  check(std::fabs(umax - ref) <= 1e-6 * ref, "largest speed after 23 steps (stored)", umax, ref);
  return failed;
}

}  // namespace

int main(int argc, char** argv) {
  Kokkos::ScopeGuard guard(argc, argv);
  const int failed = smoke() ? smoke_checks() : 0;
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return failed > 0 ? 1 : 0;
}
