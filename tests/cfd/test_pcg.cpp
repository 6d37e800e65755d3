// The conjugate-gradient iteration shared by the pressure and the viscous solves (pcg.hpp), on a
// small host system: it solves an SPD tridiagonal system to the direct solution in at most n
// iterations, returns a guess that meets the target untouched, and stops at a breakdown
// (p.q <= 0) and at max_iter with the counters it reports.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "src/cfd/pcg.hpp"

using namespace hdz::cfd;

namespace {

// A = tridiag(-1, 2 + c_i, -1) (c_i > 0: SPD), scaled by `scale` (0: a breakdown), Jacobi
// preconditioned; the vectors as pcg() expects them.
struct TridiagonalSystem {
  std::vector<double> c, x, r, z, p, q;
  double scale = 1.0;
  int first_calls = 0;

  double diag(std::size_t i) const { return scale * (2.0 + c[i]); }
  void multiply(const std::vector<double>& v, std::vector<double>& out) const {
    const std::size_t n = v.size();
    for (std::size_t i = 0; i < n; ++i) {
      double s = (2.0 + c[i]) * v[i];
      if (i > 0) s -= v[i - 1];
      if (i + 1 < n) s -= v[i + 1];
      out[i] = scale * s;
    }
  }
  static double dot(const std::vector<double>& a, const std::vector<double>& b) {
    double s = 0.0;
    for (std::size_t i = 0; i < a.size(); ++i) s += a[i] * b[i];
    return s;
  }
  double first_direction() {
    ++first_calls;
    const double rz = precondition();
    p = z;
    return rz;
  }
  double apply() {
    multiply(p, q);
    return dot(p, q);
  }
  double update(double a) {
    for (std::size_t i = 0; i < x.size(); ++i) {
      x[i] += a * p[i];
      r[i] -= a * q[i];
    }
    return dot(r, r);
  }
  double precondition() {
    for (std::size_t i = 0; i < r.size(); ++i) z[i] = scale != 0.0 ? r[i] / diag(i) : r[i];
    return dot(r, z);
  }
  void direction(double b) {
    for (std::size_t i = 0; i < p.size(); ++i) p[i] = z[i] + b * p[i];
  }
};

// The system A x = b from x0 = 0 (r0 = b).
TridiagonalSystem make_system(const std::vector<double>& b, double scale = 1.0) {
  TridiagonalSystem s;
  const std::size_t n = b.size();
  s.c.resize(n);
  for (std::size_t i = 0; i < n; ++i) s.c[i] = 0.1 + 0.05 * i;  // varies, so Jacobi is not exact
  s.x.assign(n, 0.0);
  s.r = b;
  s.z.assign(n, 0.0);
  s.p.assign(n, 0.0);
  s.q.assign(n, 0.0);
  s.scale = scale;
  return s;
}

}  // namespace

TEST(CfdPcg, SolvesAnSpdSystemInAtMostNIterations) {
  const std::vector<double> b = {1.0, -2.0, 0.5, 3.0, 0.0, -1.0, 2.0, 0.25};
  TridiagonalSystem s = make_system(b);
  const double r0 = std::sqrt(TridiagonalSystem::dot(b, b));
  const PcgResult res = pcg(s, r0, 1e-13 * r0, 100);
  // In exact arithmetic CG ends in at most n = 8 steps; this system is well conditioned
  // (cond ~ 20), so rounding does not delay it.
  EXPECT_LE(res.iterations, int(b.size()));
  EXPECT_GT(res.iterations, 1);
  EXPECT_LE(res.residual, 1e-13 * r0);
  // The residual reported is the true one: |b - A x| (recomputed) agrees to rounding.
  std::vector<double> ax(b.size());
  s.multiply(s.x, ax);
  double rr = 0.0, xx = 0.0;
  for (std::size_t i = 0; i < b.size(); ++i) {
    rr += (b[i] - ax[i]) * (b[i] - ax[i]);
    xx += s.x[i] * s.x[i];
  }
  EXPECT_LE(std::sqrt(rr), 1e-12 * r0);
  EXPECT_GT(xx, 0.0);
}

TEST(CfdPcg, AGuessMeetingTheTargetIsReturnedUntouched) {
  TridiagonalSystem s = make_system({1e-9, 0.0, 0.0});
  const PcgResult res = pcg(s, 1e-9, 1e-8, 100);
  EXPECT_EQ(res.iterations, 0);
  EXPECT_EQ(res.residual, 1e-9);
  EXPECT_EQ(s.first_calls, 0);
  for (double v : s.x) EXPECT_EQ(v, 0.0);
}

TEST(CfdPcg, StopsAtABreakdownAndAtMaxIter) {
  // A = 0: p.q = 0 at the first step, no update is made and r0 is reported.
  TridiagonalSystem zero = make_system({1.0, 2.0, 3.0}, 0.0);
  const PcgResult rb = pcg(zero, std::sqrt(14.0), 1e-12, 100);
  EXPECT_EQ(rb.iterations, 0);
  EXPECT_EQ(rb.residual, std::sqrt(14.0));
  for (double v : zero.x) EXPECT_EQ(v, 0.0);
  // Two iterations allowed on an 8-unknown system: stopped with the residual of the second.
  const std::vector<double> b = {1.0, -2.0, 0.5, 3.0, 0.0, -1.0, 2.0, 0.25};
  TridiagonalSystem s = make_system(b);
  const double r0 = std::sqrt(TridiagonalSystem::dot(b, b));
  const PcgResult rm = pcg(s, r0, 1e-13 * r0, 2);
  EXPECT_EQ(rm.iterations, 2);
  EXPECT_EQ(rm.residual, std::sqrt(TridiagonalSystem::dot(s.r, s.r)));
  EXPECT_GT(rm.residual, 1e-13 * r0);
  EXPECT_LT(rm.residual, r0);
}
