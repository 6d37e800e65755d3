// Synthetic grain states for the analysis tests: grains built on the host, copied to the device.
#pragma once

#include <cstdint>
#include <vector>

#include "src/analysis/in_situ_analysis.hpp"
#include "src/analysis/postprocess.hpp"

namespace hdz::analysis::test {

struct HostGrain {
  Vec3 x, v, w, ff;
  double r = 0.004;
  double m = 0;  // 0: solid sphere of density 2650
  std::int64_t gid = -1;
};

inline double sphere_mass(double r) { return 2650.0 * 4.0 / 3.0 * 3.14159265358979323846 * r * r * r; }

inline Grains make_grains(const std::vector<HostGrain>& hg) {
  const int n = static_cast<int>(hg.size());
  Grains g(n > 0 ? n : 1, "test::grains");
  HostGrains h(n > 0 ? n : 1, "test::host_grains");
  for (int p = 0; p < n; ++p) {
    store3(h.x, p, hg[p].x);
    store3(h.v, p, hg[p].v);
    store3(h.w, p, hg[p].w);
    store3(h.f_fluid, p, hg[p].ff);
    h.r(p) = hg[p].r;
    h.m(p) = hg[p].m > 0 ? hg[p].m : sphere_mass(hg[p].r);
    h.gid(p) = hg[p].gid >= 0 ? hg[p].gid : p;
  }
  h.n_owned = n;
  deep_copy_grains(g, h);
  return g;
}

/// Deterministic pseudo-random numbers (SplitMix64), identical on every platform.
struct Rng {
  std::uint64_t s;
  explicit Rng(std::uint64_t seed) : s(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return (next() >> 11) * (1.0 / 9007199254740992.0); }
  double uniform(double a, double b) { return a + (b - a) * uniform(); }
  double normal() {  // Box-Muller
    const double u1 = uniform() + 1e-300, u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * 3.14159265358979323846 * u2);
  }
  Vec3 direction() {
    const double z = uniform(-1, 1), ph = uniform(0, 2 * 3.14159265358979323846), s = std::sqrt(1 - z * z);
    return {s * std::cos(ph), s * std::sin(ph), z};
  }
};

}  // namespace hdz::analysis::test
