// Google Benchmark of the DEM: contact kernel (ns per contact), neighbour build, integration
// and the whole step, on a monodisperse bed (r = 4 mm, simple cubic, slightly compressed so
// that every lattice neighbour touches) and a B1-like bed (2 / 6 mm, 15 / 85 % by mass).
// HDZ_BENCH_SMOKE=1 selects the smallest size and first runs the smoke checks (smoke_checks()),
// whose failure fails the program: ctest runs it so, and a benchmark that runs but computes
// nonsense then fails its test instead of only timing it.
#include <benchmark/benchmark.h>

#include <Kokkos_Core.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>

#include "src/dem/dem_solver.hpp"
#include "src/dem/deposition.hpp"

namespace {
using namespace hdz;
using namespace hdz::dem;

bool smoke() { return std::getenv("HDZ_BENCH_SMOKE") != nullptr; }

DemParams bench_params() {
  DemParams p = DemParams::reference();
  p.gravity = Vec3{0, 0, 0};
  p.dt = 2e-7;  // r = 2 mm grains in the B1 bed: 0.094 of the Rayleigh time
  p.skin = 0.001;
  p.track_dissipation = false;
  return p;
}

HostGrains mono_bed() {
  const int nx = smoke() ? 10 : 50, ny = smoke() ? 6 : 12, nz = smoke() ? 10 : 70;
  const double r = 0.004, a = 0.999 * 2 * r;
  HostGrains g(nx * ny * nz, "bench");
  g.n_owned = nx * ny * nz;
  int i = 0;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int q = 0; q < nx; ++q, ++i) {
        g.x(i, 0) = (q + 0.5) * a;
        g.x(i, 1) = (j + 0.5) * a;
        g.x(i, 2) = (k + 0.5) * a;
        g.r(i) = r;
        g.m(i) = 2650 * 4.0 / 3.0 * M_PI * r * r * r;
        g.gid(i) = i;
      }
  return g;
}

HostGrains b1_bed() {
  DepositionParams d;
  d.lo = Vec3{0, 0, 0};
  d.hi = Vec3{smoke() ? 0.05 : 0.4, smoke() ? 0.05 : 0.1, 1};
  d.radii = {0.002, 0.006};
  d.mass_fractions = {0.15, 0.85};
  d.n_grains = smoke() ? 500 : 64000;
  d.phi_insert = 0.3;
  const double area = (d.hi.x - d.lo.x) * (d.hi.y - d.lo.y);
  // Solid volume of n grains with these mass fractions: n / sum_k (w_k / V_k).
  double S = 0;
  for (int k = 0; k < 2; ++k) S += d.mass_fractions[k] / (4.0 / 3.0 * M_PI * std::pow(d.radii[k], 3));
  HostGrains g = random_insertion(d, d.n_grains / S / (d.phi_insert * area));
  // Inflate by 6 % so that close neighbours overlap (contacts to measure), keep the mass.
  for (int i = 0; i < g.n_owned; ++i) g.r(i) *= 1.06;
  return g;
}

std::unique_ptr<DemSolver> make(int bed, bool track_dissipation = false) {
  DemParams p = bench_params();
  p.track_dissipation = track_dissipation;
  return std::make_unique<DemSolver>(p, bed == 0 ? mono_bed() : b1_bed());
}

void counters(benchmark::State& st, const DemSolver& s, double per_iter_grain_steps) {
  st.counters["grains"] = s.n_grains();
  st.counters["contacts"] = s.n_contacts();
  st.counters["contacts/s"] =
      benchmark::Counter(static_cast<double>(s.n_contacts()) * st.iterations(), benchmark::Counter::kIsRate);
  st.counters["ns/contact"] = benchmark::Counter(static_cast<double>(s.n_contacts()) * st.iterations() * 1e-9,
                                                 benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  st.counters["grain-steps/s"] =
      benchmark::Counter(per_iter_grain_steps * st.iterations(), benchmark::Counter::kIsRate);
}

void BM_ContactForces(benchmark::State& st) {
  auto s = make(static_cast<int>(st.range(0)));
  for (auto _ : st) {
    Kokkos::fence();
    s->compute_forces();
    Kokkos::fence();
  }
  counters(st, *s, s->n_grains());
}

void BM_NeighbourBuild(benchmark::State& st) {
  auto s = make(static_cast<int>(st.range(0)));
  for (auto _ : st) {
    Kokkos::fence();
    s->request_rebuild();
    s->neighbour_update();
    Kokkos::fence();
  }
  counters(st, *s, s->n_grains());
}

void BM_Integrate(benchmark::State& st) {
  auto s = make(static_cast<int>(st.range(0)));
  for (auto _ : st) {
    Kokkos::fence();
    s->integrate_initial();
    s->integrate_final();
    Kokkos::fence();
  }
  counters(st, *s, s->n_grains());
}

void BM_Step(benchmark::State& st) {
  auto s = make(static_cast<int>(st.range(0)), st.range(1) != 0);
  for (auto _ : st) {
    Kokkos::fence();
    s->step();
    Kokkos::fence();
  }
  counters(st, *s, s->n_grains());
}

// Argument: 0 = monodisperse bed, 1 = B1-like bed; BM_Step's second: the dissipation counters
// (the energy budget's per-grain dissipative force sums) off / on.
BENCHMARK(BM_ContactForces)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_NeighbourBuild)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Integrate)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Step)->ArgsProduct({{0, 1}, {0, 1}})->Unit(benchmark::kMillisecond)->UseRealTime();

// The smoke size's monodisperse bed (10 x 6 x 10, spacing 0.999 d): every lattice neighbour
// overlaps by delta = 0.002 r and nothing else touches (no walls, no gravity), so the start has
// a closed form: (nx-1) ny nz + nx (ny-1) nz + nx ny (nz-1) = 1580 contacts holding
// (8/15) E* sqrt(R* delta) delta^2 each (E* = E / (2 (1 - nu^2)), R* = r / 2). 100 steps later the
// grain count is unchanged, every energy is finite, the total mechanical energy has not grown
// (the contacts only dissipate) and the kinetic energy the released outer layers gained is at
// its stored reference, within 1e-6 relative: the steps are deterministic and the thread count
// changes only the order of the force sums (measured: identical digits at 1 and 2 threads), so
// the band leaves round-off of any backend and compiler but no change of the contact law or the
// integrator (a 1 % change of the damping moves it far more).
int smoke_checks() {
  int failed = 0;
  auto check = [&](bool ok, const char* what, double got, double want) {
    std::printf("smoke check %-48s %s (%.12g, expected %.12g)\n", what, ok ? "ok" : "FAILED", got, want);
    failed += !ok;
  };
  const int nx = 10, ny = 6, nz = 10;
  const double r = 0.004, delta = 2 * r - 0.999 * 2 * r;
  DemSolver s(bench_params(), mono_bed());
  const int n0 = s.n_grains();
  check(n0 == nx * ny * nz, "grains", n0, nx * ny * nz);
  s.compute_forces();
  const int contacts = (nx - 1) * ny * nz + nx * (ny - 1) * nz + nx * ny * (nz - 1);
  check(s.n_contacts() == contacts, "contacts of the lattice", s.n_contacts(), contacts);
  const DemParams prm = bench_params();
  const Material& m = prm.materials[0];
  const double E_eff = m.E / (2 * (1 - m.nu * m.nu)), R_eff = r / 2;
  const double e_el = contacts * (8.0 / 15.0) * E_eff * std::sqrt(R_eff * delta) * delta * delta;
  const double e0 = s.elastic_energy().total();
  check(std::fabs(e0 - e_el) <= 1e-9 * e_el, "elastic energy of the lattice (Hertz)", e0, e_el);
  for (int k = 0; k < 100; ++k) s.step();
  const auto e = s.energies();
  const double el = s.elastic_energy().total();
  const bool finite = std::isfinite(e.kinetic_translational) && std::isfinite(e.kinetic_rotational) &&
                      std::isfinite(e.potential) && std::isfinite(el);
  check(finite, "energies finite after 100 steps", e.kinetic_translational, e.kinetic_translational);
  check(s.n_grains() == n0, "grain count after 100 steps", s.n_grains(), n0);
  const double total = e.kinetic_translational + e.kinetic_rotational + el;
  check(total <= e0 * (1 + 1e-12), "mechanical energy not grown", total, e0);
  const double ref = 0.111197105205;  // measured at 1 and 2 threads (OpenMP), the same 12 digits
  check(std::fabs(e.kinetic_translational - ref) <= 1e-6 * ref, "kinetic energy after 100 steps (stored)",
        e.kinetic_translational, ref);
  return failed;
}

}  // namespace

int main(int argc, char** argv) {
  Kokkos::initialize(argc, argv);
  int failed = 0;
  if (smoke()) failed = smoke_checks();
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  Kokkos::finalize();
  return failed > 0 ? 1 : 0;
}
