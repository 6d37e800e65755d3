// The statistics of the analysis' host phase (docs/analysis.md): the normalized maps, the
// zonation (L_d, alpha), the fabric of the contacts in the zone, the gauge flow and the tracked
// groups' flowing-layer regimes. Pure functions of their arguments, no Kokkos.
#include "src/analysis/statistics.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <deque>

namespace hdz::analysis {

int nearest_index(double value, double first, double step, int n) {
  const int k = static_cast<int>(std::lround((value - first) / step));
  return std::min(std::max(k, 0), n - 1);
}

std::vector<double> normalize_map(const std::vector<double>& T) {
  double mx = 0;
  for (double t : T)
    if (std::isfinite(t)) mx = std::max(mx, t);
  std::vector<double> N(T.size());
  for (std::size_t q = 0; q < T.size(); ++q) N[q] = std::isfinite(T[q]) ? (mx > 0 ? T[q] / mx : 0.0) : nan;
  return N;
}

Zone zonate(const WindowGrid& grid, const std::vector<double>& TN, double x_B, double H_B, double threshold,
            double depth) {
  Zone z;
  const int nx = grid.nwx(), nz = grid.nwz(), half_k = grid.k;
  z.mask.assign(static_cast<std::size_t>(nx) * nz, 0);
  auto candidate = [&](int i, int j) {
    const double t = TN[grid.index(i, j)];
    // Upstream of the face only: a window whose centre is downstream belongs to the barrier
    // or the overflow, not to the heap against the face.
    return std::isfinite(t) && t < threshold && grid.center_x(i) < x_B;
  };
  // Seeds: the column of windows that end at the face (the last full window upstream of it),
  // with centres at most at the crest.
  const int i_face = nearest_index(x_B - 0.5 * half_k * grid.s, grid.center_x(0), grid.s, nx);
  std::deque<int> queue;
  for (int j = 0; j < nz && grid.center_z(j) <= H_B; ++j)
    if (candidate(i_face, j)) {
      z.mask[grid.index(i_face, j)] = 1;
      queue.push_back(grid.index(i_face, j));
    }
  while (!queue.empty()) {  // breadth-first flood fill, 4-neighbour connectivity
    const int q = queue.front();
    queue.pop_front();
    const int i = q % nx, j = q / nx;
    const int di[4] = {1, -1, 0, 0}, dj[4] = {0, 0, 1, -1};
    for (int e = 0; e < 4; ++e) {
      const int a = i + di[e], b = j + dj[e];
      if (a < 0 || a >= nx || b < 0 || b >= nz) continue;
      const int qq = grid.index(a, b);
      if (z.mask[qq] || !candidate(a, b)) continue;
      z.mask[qq] = 1;
      queue.push_back(qq);
    }
  }
  // Boundary points: per row within `depth` of the bed, the upstream edge of the upstream-most
  // zone window (a window is dead only if all its grains are, so its edge, not its centre, is
  // the estimate of where the zone begins). x is the quantized coordinate, so x is regressed on
  // z: x = a + b z, and alpha = atan(1 / b) is the angle between the bed (+x) and that line.
  const double half_w = 0.5 * grid.window_size();
  for (int j = 0; j < nz && grid.center_z(j) <= depth; ++j) {
    for (int i = 0; i < nx; ++i)
      if (z.mask[grid.index(i, j)]) {
        z.boundary_x.push_back(grid.center_x(i) - half_w);
        z.boundary_z.push_back(grid.center_z(j));
        break;
      }
  }
  if (!z.mask[grid.index(i_face, 0)]) return z;  // the zone does not reach the bed: L_d = 0
  // L_d: where the boundary meets the bed. The bottom row's centre is half a window above the
  // bed, so with a line through two or more rows the line's intercept at z = 0 is used; with
  // one row, that row's boundary point.
  double x_toe = z.boundary_x.empty() ? x_B : z.boundary_x.front();
  const std::size_t m = z.boundary_x.size();
  if (m >= 2) {
    double mz = 0, mx = 0;
    for (std::size_t k = 0; k < m; ++k) {
      mz += z.boundary_z[k] / m;
      mx += z.boundary_x[k] / m;
    }
    double szz = 0, szx = 0;
    for (std::size_t k = 0; k < m; ++k) {
      szz += (z.boundary_z[k] - mz) * (z.boundary_z[k] - mz);
      szx += (z.boundary_z[k] - mz) * (z.boundary_x[k] - mx);
    }
    const double b = szx / szz;                       // dx/dz of the boundary
    z.alpha_deg = std::atan2(1.0, b) * 180.0 / M_PI;  // in (0, 180): < 90 for a heap rising downstream
    x_toe = mx - b * mz;
  }
  x_toe = std::min(std::max(x_toe, grid.x0), x_B);
  z.L_d = x_B - x_toe;
  return z;
}

FabricStats fabric_in_zone(const AnalysisFrame& frame, double L_d) {
  FabricStats fs;
  if (!(frame.fabric_dx > 0) || !std::isfinite(L_d)) return fs;
  const int ncol = std::min(frame.fabric_cols, static_cast<int>(std::lround(L_d / frame.fabric_dx)));
  fs.zone_x_min = -ncol * frame.fabric_dx;  // relative to x_B
  double t00 = 0, t01 = 0, t11 = 0;
  for (int c = 0; c < ncol; ++c) {
    for (int b = 0; b < fabric_bins; ++b) fs.xi_c[b] += frame.fabric_hist[c * fabric_bins + b];
    t00 += frame.fabric_tensor[c * 3 + 0];
    t01 += frame.fabric_tensor[c * 3 + 1];
    t11 += frame.fabric_tensor[c * 3 + 2];
  }
  for (double x : fs.xi_c) fs.n_contacts += x;
  if (fs.n_contacts <= 0) return fs;
  // Three dominant directions: the centres of the three fullest bins (ties: lower angle first).
  std::array<int, fabric_bins> order;
  for (int b = 0; b < fabric_bins; ++b) order[b] = b;
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return fs.xi_c[a] > fs.xi_c[b]; });
  for (int k = 0; k < 3; ++k)
    fs.dominant_deg[k] = fs.xi_c[order[k]] > 0 ? (order[k] + 0.5) * fabric_bin_deg : nan;
  // Fabric tensor F = <n n> of the in-plane unit normals (Satake 1982); its major eigenvector
  // gives the principal direction, 2 (l1 - l2) / (l1 + l2) the anisotropy.
  Eigen::Matrix2d F;
  F << t00, t01, t01, t11;
  F /= fs.n_contacts;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(F);
  const double l1 = es.eigenvalues()(1), l2 = es.eigenvalues()(0);
  const Eigen::Vector2d e1 = es.eigenvectors().col(1);
  double a = std::atan2(e1(1), e1(0)) * 180.0 / M_PI;
  if (a < 0) a += 180.0;
  if (a >= 180.0) a -= 180.0;
  fs.principal_deg = a;
  fs.anisotropy = (l1 + l2) > 0 ? 2.0 * (l1 - l2) / (l1 + l2) : nan;
  return fs;
}

void gauge_flow(const AnalysisFrame& frame, double phi_min, double& h, double& v) {
  // The flowing body is the run of bins from the bed up whose solid fraction is at least
  // phi_min; saltating grains above the first dilute bin do not count.
  h = 0;
  v = nan;
  double m = 0, mv = 0;
  for (std::size_t b = 0; b < frame.gauge_phi.size(); ++b) {
    if (!(frame.gauge_phi[b] >= phi_min)) break;
    h = std::max(h, frame.gauge_top[b]);
    m += frame.gauge_mass[b];
    mv += frame.gauge_mvx[b];
  }
  if (m > 0) v = mv / m;
}

double body_front(const std::vector<double>& depth, double dx, double area) {
  // A cumulative sum from the downstream end: monotone, so a fluctuation of one bin moves the front
  // by that bin's share of `area`, not by the distance to the next bin above a level.
  double ahead = 0;
  for (int b = static_cast<int>(depth.size()) - 1; b >= 0; --b) {
    const double a = depth[b] * dx;
    if (a > 0 && ahead + a >= area) return (b + 1) * dx - (area - ahead) / depth[b];
    ahead += a;
  }
  return nan;
}

double slope_since(const std::vector<double>& t, const std::vector<double>& x, double t_from) {
  const std::size_t k0 = static_cast<std::size_t>(std::lower_bound(t.begin(), t.end(), t_from) - t.begin());
  double st = 0, sx = 0, n = 0;
  for (std::size_t k = k0; k < t.size(); ++k)
    if (std::isfinite(x[k])) {
      st += t[k];
      sx += x[k];
      n += 1;
    }
  if (n < 2) return nan;
  const double tm = st / n, xm = sx / n;
  double stt = 0, stx = 0;
  for (std::size_t k = k0; k < t.size(); ++k)
    if (std::isfinite(x[k])) {
      stt += (t[k] - tm) * (t[k] - tm);
      stx += (t[k] - tm) * (x[k] - xm);
    }
  return stt > 0 ? stx / stt : nan;
}

std::vector<int> tracer_regimes(const std::vector<double>& t, const std::vector<double>& E_kt,
                                const std::vector<double>& E_kr, int span) {
  const int n = static_cast<int>(t.size());
  std::vector<int> reg(n, 0);
  bool rolled = false;
  for (int k = 0; k < n; ++k) {
    const int a = std::max(0, k - span), b = std::min(n - 1, k + span);
    if (b <= a || !(t[b] > t[a])) continue;
    // Slopes over a centred span smooth the jitter of single contacts.
    const double dt = t[b] - t[a];
    const double st = (E_kt[b] - E_kt[a]) / dt, sr = (E_kr[b] - E_kr[a]) / dt;
    if (!std::isfinite(st) || !std::isfinite(sr)) continue;
    if (st < 0 && sr < 0)
      reg[k] = rolled ? 3 : 1;
    else if (st < 0 && sr > 0) {
      reg[k] = 2;
      rolled = true;
    } else if (st > 0 && sr > 0)
      reg[k] = 4;
  }
  return reg;
}

}  // namespace hdz::analysis
