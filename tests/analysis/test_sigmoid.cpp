// Boltzmann sigmoid fit (Levenberg-Marquardt) on noisy logistic data, its standard errors,
// R^2, delta = 4|d|, the regime limits and Q by the integrals of docs/analysis.md.
#include <gtest/gtest.h>

#include <cmath>

#include "tests/analysis/synthetic.hpp"

using namespace hdz::analysis;
using hdz::analysis::test::Rng;

namespace {

struct Truth {
  double T_HDZ, T_DGI, x_i, d;
};

void noisy_logistic(const Truth& t, double sigma, std::uint64_t seed, std::vector<double>& x,
                    std::vector<double>& y, int n = 200) {
  Rng rng(seed);
  x.resize(n);
  y.resize(n);
  for (int k = 0; k < n; ++k) {
    x[k] = k / (n - 1.0);
    y[k] = t.T_HDZ + (t.T_DGI - t.T_HDZ) / (1 + std::exp(-(x[k] - t.x_i) / t.d)) + sigma * rng.normal();
  }
}

}  // namespace

TEST(SigmoidFit, RecoversPlantedParametersWithinStandardErrors) {
  // Channel orientation: the DGI side upstream (small x), so d < 0; and the opposite.
  for (Truth t : {Truth{0.01, 1.0, 0.55, -0.05}, Truth{2e-6, 3e-4, 0.4, 0.08}}) {
    const double sigma = 0.02 * (t.T_DGI - t.T_HDZ);
    std::vector<double> x, y;
    noisy_logistic(t, sigma, 5, x, y);
    const SigmoidFit f = fit_boltzmann(x, y);
    ASSERT_TRUE(f.ok);
    // Each estimate within 3 standard errors (a 99.7% interval for one parameter; the data are
    // fixed by the seed, so the test is deterministic).
    EXPECT_NEAR(f.T_HDZ, t.T_HDZ, 3 * f.se_T_HDZ);
    EXPECT_NEAR(f.T_DGI, t.T_DGI, 3 * f.se_T_DGI);
    EXPECT_NEAR(f.x_i, t.x_i, 3 * f.se_x_i);
    EXPECT_NEAR(f.d, t.d, 3 * f.se_d);
    // The errors are meaningful, not huge: a few percent of the spread at this noise.
    EXPECT_LT(f.se_x_i, 0.01);
    EXPECT_LT(f.se_d, 0.2 * std::fabs(t.d));
    // R^2 as defined: 1 - SS_res / SS_tot.
    double ybar = 0, sst = 0, ssr = 0;
    for (double v : y) ybar += v / y.size();
    for (std::size_t k = 0; k < y.size(); ++k) {
      sst += (y[k] - ybar) * (y[k] - ybar);
      ssr += (y[k] - f.eval(x[k])) * (y[k] - f.eval(x[k]));
    }
    EXPECT_NEAR(f.R2, 1 - ssr / sst, 1e-12);
    EXPECT_GT(f.R2, 0.98);
  }
}

TEST(SigmoidFit, StandardErrorsMatchTheScatterOfRepeatedFits) {
  // The reported standard error must be the spread of the estimate over noise realizations:
  // 200 fits; the sample standard deviation of x_i and d agrees with the mean reported error
  // within 20% (the sampling error of a standard deviation from 200 draws is 5%).
  const Truth t{0.0, 1.0, 0.5, -0.06};
  const int reps = 200;
  double sx = 0, sxx = 0, sd = 0, sdd = 0, se_x = 0, se_d = 0;
  for (int r = 0; r < reps; ++r) {
    std::vector<double> x, y;
    noisy_logistic(t, 0.05, 1000 + r, x, y, 100);
    const SigmoidFit f = fit_boltzmann(x, y);
    ASSERT_TRUE(f.ok);
    sx += f.x_i;
    sxx += f.x_i * f.x_i;
    sd += f.d;
    sdd += f.d * f.d;
    se_x += f.se_x_i / reps;
    se_d += f.se_d / reps;
  }
  const double std_x = std::sqrt(sxx / reps - std::pow(sx / reps, 2));
  const double std_d = std::sqrt(sdd / reps - std::pow(sd / reps, 2));
  EXPECT_NEAR(std_x / se_x, 1.0, 0.2);
  EXPECT_NEAR(std_d / se_d, 1.0, 0.2);
}

TEST(SigmoidFit, DeltaIsFourAbsDAndSymmetricQIsOne) {
  const Truth t{0.05, 0.8, 0.5, -0.04};
  std::vector<double> x, y;
  noisy_logistic(t, 0.0, 1, x, y, 2001);  // noiseless, dense
  const SigmoidFit f = fit_boltzmann(x, y);
  ASSERT_TRUE(f.ok);
  EXPECT_NEAR(f.x_i, t.x_i, 1e-8);
  EXPECT_NEAR(f.d, t.d, 1e-8);
  const TransitionMetrics tm = transition_metrics(x, y, f, 0.05);
  EXPECT_NEAR(tm.delta, 4 * std::fabs(f.d), 1e-9 * std::fabs(f.d));  // max slope dT / (4|d|) at x_i
  // A logistic is point-symmetric about x_i: the two areas are equal, Q = 1. On the fitted curve
  // by Simpson's rule (error ~1e-12 here); on the data by trapezoids of step 5e-4 (error
  // ~h^2 f''/12 relative, below 1e-5).
  EXPECT_NEAR(tm.Q_fit, 1.0, 1e-9);
  EXPECT_NEAR(tm.Q, 1.0, 1e-5);
  // Closed form of each half: dT |d| int_{-a}^{0} s(u) du = dT |d| (ln 2 - ln(1 + e^-a)),
  // a = 2 atanh(sqrt(1 - level)) the regime limit in units of |d|.
  const double a = 2 * std::atanh(std::sqrt(1 - 0.05));
  const double closed = (t.T_DGI - t.T_HDZ) * std::fabs(t.d) * (std::log(2.0) - std::log(1 + std::exp(-a)));
  EXPECT_NEAR(tm.I_minus_fit, closed, 1e-9 * closed);
  EXPECT_NEAR(tm.I_plus_fit, closed, 1e-9 * closed);
  // Regime limits: |dT/dx| = 5% of its maximum at x_i +- 2|d| atanh(sqrt(0.95)); DGI upstream.
  EXPECT_NEAR(tm.x_DGI, t.x_i - 2 * std::fabs(t.d) * std::atanh(std::sqrt(0.95)), 1e-7);
  EXPECT_NEAR(tm.x_HDZ, t.x_i + 2 * std::fabs(t.d) * std::atanh(std::sqrt(0.95)), 1e-7);
  for (std::size_t k = 0; k < x.size(); ++k) {
    const int expect = x[k] <= tm.x_DGI ? 0 : (x[k] <= t.x_i ? 1 : (x[k] < tm.x_HDZ ? 2 : 3));
    if (std::fabs(x[k] - tm.x_DGI) > 1e-6 && std::fabs(x[k] - t.x_i) > 1e-6 &&
        std::fabs(x[k] - tm.x_HDZ) > 1e-6) {
      EXPECT_EQ(tm.regime[k], expect) << "x = " << x[k];
    }
  }
}

TEST(SigmoidFit, AsymmetricProfileGivesQFromTheStatedIntegrals) {
  // A given fit fixes the limits and plateaus; the data are 0.2 above T_HDZ on the HDZ half and
  // 0.4 below T_DGI on the DGI half, so I- = 0.2 (x* - x_HDZ), I+ = 0.4 (x_DGI - x*), Q = 0.5.
  SigmoidFit f;
  f.ok = true;
  f.T_HDZ = 0.0;
  f.T_DGI = 1.0;
  f.x_i = 0.5;
  f.d = 0.05;  // DGI on the +x side here
  const double half = 2 * 0.05 * std::atanh(std::sqrt(1 - 0.05));
  std::vector<double> x, y;
  for (int k = 0; k <= 1000; ++k) {
    const double xx = k / 1000.0;
    x.push_back(xx);
    y.push_back(xx < 0.5 ? 0.2 : 0.6);
  }
  // A sharp step at x*: samples on either side 1e-12 apart.
  x.push_back(0.5 - 1e-12);
  y.push_back(0.2);
  const TransitionMetrics tm = transition_metrics(x, y, f, 0.05);
  EXPECT_NEAR(tm.I_minus, 0.2 * half, 1e-9);
  EXPECT_NEAR(tm.I_plus, 0.4 * half, 1e-9);
  EXPECT_NEAR(tm.Q, 0.5, 1e-8);
}

TEST(SigmoidFit, TooFewPointsIsNotOk) {
  EXPECT_FALSE(fit_boltzmann({0, 1, 2}, {1, 0.5, 0}).ok);
  EXPECT_FALSE(fit_boltzmann({0, 1, 2, 3, 4, 5}, {NAN, NAN, NAN, 1, 2, 3}).ok);
}
