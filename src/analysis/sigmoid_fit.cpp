// Levenberg-Marquardt fit of the Boltzmann sigmoid and the transition metrics (SPEC.md section 5).
#include "src/analysis/sigmoid_fit.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numeric>

namespace hdz::analysis {

namespace {

// Logistic s(u) = 1 / (1 + exp(-u)), written to avoid overflow for large |u|.
double logistic(double u) {
  if (u >= 0) return 1.0 / (1.0 + std::exp(-u));
  const double e = std::exp(u);
  return e / (1.0 + e);
}

// Model and Jacobian with p = (T_HDZ, T_DGI, x_i, d).
double model(const Eigen::Vector4d& p, double x) {
  return p(0) + (p(1) - p(0)) * logistic((x - p(2)) / p(3));
}
Eigen::Vector4d gradient(const Eigen::Vector4d& p, double x) {
  const double u = (x - p(2)) / p(3), s = logistic(u), ds = s * (1.0 - s);
  const double dT = p(1) - p(0);
  return {1.0 - s, s, -dT * ds / p(3), -dT * ds * u / p(3)};
}

// Trapezoid integral of the piecewise-linear interpolant of (x, f) over [a, b] (a < b).
double trapezoid(const std::vector<double>& x, const std::vector<double>& f, double a, double b) {
  double sum = 0;
  for (std::size_t k = 0; k + 1 < x.size(); ++k) {
    const double lo = std::max(a, x[k]), hi = std::min(b, x[k + 1]);
    if (hi <= lo) continue;
    const double slope = (f[k + 1] - f[k]) / (x[k + 1] - x[k]);
    const double fl = f[k] + slope * (lo - x[k]), fh = f[k] + slope * (hi - x[k]);
    sum += 0.5 * (fl + fh) * (hi - lo);
  }
  return sum;
}

}  // namespace

double SigmoidFit::eval(double x) const { return T_HDZ + (T_DGI - T_HDZ) * logistic((x - x_i) / d); }
double SigmoidFit::slope(double x) const {
  const double s = logistic((x - x_i) / d);
  return (T_DGI - T_HDZ) * s * (1.0 - s) / d;
}

SigmoidFit fit_boltzmann(const std::vector<double>& xin, const std::vector<double>& yin) {
  SigmoidFit fit;
  std::vector<std::pair<double, double>> pts;
  for (std::size_t k = 0; k < xin.size() && k < yin.size(); ++k)
    if (std::isfinite(xin[k]) && std::isfinite(yin[k])) pts.emplace_back(xin[k], yin[k]);
  std::sort(pts.begin(), pts.end());
  const int n = static_cast<int>(pts.size());
  fit.n = n;
  if (n < 5) return fit;

  // Scale x and y to O(1) so that one damping schedule fits metres, seconds and any temperature.
  const double x0 = pts.front().first, xs = std::max(pts.back().first - x0, 1e-300);
  double ys = 0;
  for (auto& q : pts) ys = std::max(ys, std::fabs(q.second));
  if (ys == 0) ys = 1;
  Eigen::VectorXd X(n), Y(n);
  for (int k = 0; k < n; ++k) {
    X(k) = (pts[k].first - x0) / xs;
    Y(k) = pts[k].second / ys;
  }

  // Start: plateaus from the outer fifths; the side with the larger mean is T_DGI (the flowing
  // side), which fixes the sign of d; x_i where the data first cross the mid level.
  const int tail = std::max(1, n / 5);
  double left = 0, right = 0;
  for (int k = 0; k < tail; ++k) {
    left += Y(k) / tail;
    right += Y(n - 1 - k) / tail;
  }
  Eigen::Vector4d p;
  const bool dgi_left = left > right;
  p(0) = dgi_left ? right : left;
  p(1) = dgi_left ? left : right;
  const double mid = 0.5 * (left + right);
  double xi = 0.5;
  for (int k = 0; k + 1 < n; ++k)
    if ((Y(k) - mid) * (Y(k + 1) - mid) <= 0) {
      xi = 0.5 * (X(k) + X(k + 1));
      break;
    }
  p(2) = xi;
  p(3) = dgi_left ? -0.05 : 0.05;

  auto ssr = [&](const Eigen::Vector4d& q) {
    double s = 0;
    for (int k = 0; k < n; ++k) s += std::pow(Y(k) - model(q, X(k)), 2);
    return s;
  };
  double lambda = 1e-3, cost = ssr(p);
  int it = 0;
  bool converged = false;
  for (; it < 500; ++it) {
    Eigen::Matrix4d A = Eigen::Matrix4d::Zero();
    Eigen::Vector4d b = Eigen::Vector4d::Zero();
    for (int k = 0; k < n; ++k) {
      const Eigen::Vector4d gk = gradient(p, X(k));
      A += gk * gk.transpose();
      b += gk * (Y(k) - model(p, X(k)));
    }
    bool accepted = false;
    while (lambda < 1e12) {
      Eigen::Matrix4d Ad = A;
      for (int c = 0; c < 4; ++c) Ad(c, c) += lambda * std::max(A(c, c), 1e-12);  // Marquardt scaling
      const Eigen::Vector4d step = Ad.ldlt().solve(b);
      Eigen::Vector4d q = p + step;
      if (q(3) == 0 || !q.allFinite()) {
        lambda *= 10;
        continue;
      }
      const double c2 = ssr(q);
      if (c2 <= cost) {
        const double rel = (cost - c2) / std::max(cost, 1e-300);
        const double step_rel = step.norm() / std::max(p.norm(), 1e-300);
        p = q;
        cost = c2;
        lambda = std::max(lambda / 10, 1e-12);
        accepted = true;
        if (rel < 1e-14 || step_rel < 1e-12) converged = true;
        break;
      }
      lambda *= 10;
    }
    if (!accepted) converged = true;  // no downhill step at any damping: at the minimum
    if (converged) break;
  }
  fit.iterations = it + 1;

  // Covariance at the optimum, in scaled units, then back to physical ones.
  Eigen::Matrix4d A = Eigen::Matrix4d::Zero();
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector4d gk = gradient(p, X(k));
    A += gk * gk.transpose();
  }
  const double s2 = cost / std::max(n - 4, 1);
  Eigen::FullPivLU<Eigen::Matrix4d> lu(A);
  const Eigen::Matrix4d cov =
      lu.isInvertible() ? Eigen::Matrix4d(s2 * lu.inverse()) : Eigen::Matrix4d::Constant(NAN);
  fit.T_HDZ = p(0) * ys;
  fit.T_DGI = p(1) * ys;
  fit.x_i = x0 + p(2) * xs;
  fit.d = p(3) * xs;
  fit.se_T_HDZ = std::sqrt(cov(0, 0)) * ys;
  fit.se_T_DGI = std::sqrt(cov(1, 1)) * ys;
  fit.se_x_i = std::sqrt(cov(2, 2)) * xs;
  fit.se_d = std::sqrt(cov(3, 3)) * xs;
  const double ymean = Y.mean();
  const double sst = (Y.array() - ymean).square().sum();
  fit.R2 = sst > 0 ? 1.0 - cost / sst : nan;
  fit.ok = converged && std::isfinite(fit.x_i) && std::isfinite(fit.d);
  return fit;
}

TransitionMetrics transition_metrics(const std::vector<double>& xin, const std::vector<double>& yin,
                                     const SigmoidFit& fit, double level) {
  TransitionMetrics tm;
  if (!fit.ok) return tm;
  const double ad = std::fabs(fit.d), dT = fit.T_DGI - fit.T_HDZ;
  // max |dT/dx| of the fitted curve, sampled densely around x_i (for a logistic it is
  // |dT| / (4 |d|), so delta = 4 |d|; the sampling keeps the code honest if the model changes).
  double gmax = 0;
  for (int k = -2000; k <= 2000; ++k) gmax = std::max(gmax, std::fabs(fit.slope(fit.x_i + k * ad * 1e-3)));
  tm.max_grad = gmax;
  tm.delta = gmax > 0 ? std::fabs(dT) / gmax : nan;
  // Regime limits: |dT/dx| / max = 4 s (1 - s) = level  ->  |x - x_i| = 2 |d| atanh(sqrt(1 - level)).
  const double half = 2.0 * ad * std::atanh(std::sqrt(1.0 - std::min(std::max(level, 1e-12), 1.0)));
  // The DGI plateau is where the curve tends to T_DGI: x -> +inf if d > 0, -inf if d < 0.
  const double dgi_dir = fit.d > 0 ? 1.0 : -1.0;
  tm.x_star = fit.x_i;  // T = (T_DGI + T_HDZ) / 2 exactly at x_i
  tm.x_DGI = fit.x_i + dgi_dir * half;
  tm.x_HDZ = fit.x_i - dgi_dir * half;

  std::vector<std::pair<double, double>> pts;
  for (std::size_t k = 0; k < xin.size() && k < yin.size(); ++k)
    if (std::isfinite(xin[k]) && std::isfinite(yin[k])) pts.emplace_back(xin[k], yin[k]);
  std::sort(pts.begin(), pts.end());
  std::vector<double> x, y, fy;
  for (auto& q : pts) {
    x.push_back(q.first);
    y.push_back(q.second);
    fy.push_back(fit.eval(q.first));
  }
  // Regime of each data point, walking from the DGI side to the HDZ side.
  for (double xk : x) {
    const double s = (xk - fit.x_i) * dgi_dir;  // > 0 on the DGI side
    tm.regime.push_back(s >= half ? 0 : (s >= 0 ? 1 : (s > -half ? 2 : 3)));
  }
  // I- = int between x_HDZ and x* of (T(x) - T_HDZ) dx, I+ = int between x* and x_DGI of
  // (T_DGI - T(x)) dx: the areas between the profile and its two plateaus on either side of
  // the mid point (docs/analysis.md). Integrated over increasing x whatever the orientation.
  auto interval = [](double a, double b) { return std::make_pair(std::min(a, b), std::max(a, b)); };
  const auto [m_lo, m_hi] = interval(tm.x_HDZ, tm.x_star);
  const auto [p_lo, p_hi] = interval(tm.x_star, tm.x_DGI);
  std::vector<double> gm(x.size()), gp(x.size()), gmf(x.size()), gpf(x.size());
  for (std::size_t k = 0; k < x.size(); ++k) {
    gm[k] = y[k] - fit.T_HDZ;
    gp[k] = fit.T_DGI - y[k];
    gmf[k] = fy[k] - fit.T_HDZ;
    gpf[k] = fit.T_DGI - fy[k];
  }
  const bool covered = !x.empty() && x.front() <= std::min(m_lo, p_lo) && x.back() >= std::max(m_hi, p_hi);
  if (covered) {
    tm.I_minus = trapezoid(x, gm, m_lo, m_hi);
    tm.I_plus = trapezoid(x, gp, p_lo, p_hi);
    tm.Q = tm.I_plus != 0 ? tm.I_minus / tm.I_plus : nan;
  }
  // The fit's own integrals by a fine Simpson rule (independent of the data sampling).
  auto simpson = [&](double a, double b, bool minus) {
    const int m = 2000;
    const double hstep = (b - a) / m;
    double s = 0;
    for (int k = 0; k <= m; ++k) {
      const double xx = a + k * hstep, t = fit.eval(xx);
      const double f = minus ? t - fit.T_HDZ : fit.T_DGI - t;
      s += f * (k == 0 || k == m ? 1 : (k % 2 ? 4 : 2));
    }
    return s * hstep / 3.0;
  };
  tm.I_minus_fit = simpson(m_lo, m_hi, true);
  tm.I_plus_fit = simpson(p_lo, p_hi, false);
  tm.Q_fit = tm.I_plus_fit != 0 ? tm.I_minus_fit / tm.I_plus_fit : nan;
  return tm;
}

}  // namespace hdz::analysis
