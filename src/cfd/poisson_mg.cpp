// Multigrid-preconditioned conjugate gradients for the pressure Poisson equation (see header): the
// hierarchy, its coefficients, the V-cycle, and the fine level's vectors for the CG of pcg.hpp.
#include "src/cfd/poisson_mg.hpp"
#include "src/cfd/launch.hpp"
#include "src/cfd/pcg.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace hdz::cfd {

namespace {

// The device view of one level: its extents, 1/h^2, periodicity and coefficients.
struct LevelOp {
  int n[3];
  double ih2[3];
  bool periodic[3];
  bool dtop;
  Field3<> beta[3];
  Field3<> diag;
};

LevelOp make_op(const PoissonLevel& L, bool dtop) {
  LevelOp op;
  for (int d = 0; d < 3; ++d) {
    op.n[d] = L.n[d];
    op.ih2[d] = 1.0 / (L.h[d] * L.h[d]);
    op.periodic[d] = L.periodic[d];
    op.beta[d] = L.beta[d];
  }
  op.dtop = dtop;
  op.diag = L.diag;
  return op;
}

// A level's cells, and a face array b of it, along x cut to its slab (whole unless the level is
// split: PoissonMG::set_decomposition).
Ext3 level_cells(const PoissonLevel& L) {
  return cut_x(Ext3{{L.n[0], L.n[1], L.n[2]}}, L.xlo, L.xhi, L.n[0]);
}
Ext3 level_faces(const PoissonLevel& L, const Field3<>& b) {
  return cut_x(Ext3{{int(b.extent(0)), int(b.extent(1)), int(b.extent(2))}}, L.xlo, L.xhi, L.n[0]);
}

// Sum over the neighbours of beta phi_nb / h^2 (the off-diagonal part of A, negated).
KOKKOS_INLINE_FUNCTION double neighbor_sum(const LevelOp& op, const Field3<>& x, int i, int j, int k) {
  const int c[3] = {i, j, k};
  double s = 0.0;
  for (int d = 0; d < 3; ++d) {
    int lo[3] = {i, j, k}, hi[3] = {i, j, k};
    hi[d] += 1;
    const double bm = op.beta[d](c[0], c[1], c[2]);
    const double bp = op.beta[d](hi[0], hi[1], hi[2]);
    int m[3] = {i, j, k}, p[3] = {i, j, k};
    m[d] -= 1;
    p[d] += 1;
    if (op.periodic[d]) {
      m[d] = wrap_index(m[d], op.n[d]);
      p[d] = wrap_index(p[d], op.n[d]);
    }
    if (bm != 0.0 && m[d] >= 0) s += bm * x(m[0], m[1], m[2]) * op.ih2[d];
    if (bp != 0.0 && p[d] < op.n[d]) s += bp * x(p[0], p[1], p[2]) * op.ih2[d];
    (void)lo;
  }
  return s;
}

void gs_half_sweep(const PoissonLevel& L, const LevelOp& op, Field3<> x, Field3<> b, int color) {
  const int nk = (op.n[2] + 1) / 2;
  Ext3 e = level_cells(L);
  e.n[2] = nk;
  for3(
      "hdz::cfd::poisson_rbgs", e, KOKKOS_LAMBDA(int i, int j, int kk) {
        const int k = 2 * kk + ((i + j + color) & 1);
        if (k >= op.n[2]) return;
        const double dg = op.diag(i, j, k);
        x(i, j, k) = dg > 0.0 ? (b(i, j, k) + neighbor_sum(op, x, i, j, k)) / dg : 0.0;
      });
}

void residual(const PoissonLevel& L, const LevelOp& op, Field3<> x, Field3<> b, Field3<> r) {
  for3(
      "hdz::cfd::poisson_residual", level_cells(L), KOKKOS_LAMBDA(int i, int j, int k) {
        const double dg = op.diag(i, j, k);
        r(i, j, k) = dg > 0.0 ? b(i, j, k) - (dg * x(i, j, k) - neighbor_sum(op, x, i, j, k)) : 0.0;
      });
}

// The fine level's vectors as pcg() works on them; the V-cycle preconditions.
struct PoissonCgSystem {
  PoissonMG* mg;
  Field3<> x, r, z, p, q;
  Ext3 e;
  double first_direction() {
    mg->precondition(r, z);
    const Field3<> zz = z, pp = p;
    for3(
        "hdz::cfd::pcg_first_direction", e,
        KOKKOS_LAMBDA(int i, int j, int k) { pp(i, j, k) = zz(i, j, k); });
    return mg->dot(r, z);
  }
  double apply() {
    mg->apply(p, q);
    return mg->dot(p, q);
  }
  double update(double a) {
    const Field3<> xx = x, rr = r, pp = p, qq = q;
    for3(
        "hdz::cfd::pcg_update", e, KOKKOS_LAMBDA(int i, int j, int k) {
          xx(i, j, k) += a * pp(i, j, k);
          rr(i, j, k) -= a * qq(i, j, k);
        });
    return mg->dot(r, r);
  }
  double precondition() {
    mg->precondition(r, z);
    return mg->dot(r, z);
  }
  void direction(double bta) {
    const Field3<> zz = z, pp = p;
    for3(
        "hdz::cfd::pcg_direction", e,
        KOKKOS_LAMBDA(int i, int j, int k) { pp(i, j, k) = zz(i, j, k) + bta * pp(i, j, k); });
  }
};

}  // namespace

void PoissonMG::allocate(const MacGrid& g, bool dirichlet_top, bool shifted) {
  dirichlet_top_ = dirichlet_top;
  shifted_ = shifted;
  levels_.clear();
  PoissonLevel L;
  for (int d = 0; d < 3; ++d) {
    L.n[d] = g.n[d];
    L.h[d] = g.h[d];
    L.periodic[d] = g.periodic[d];
    if (g.periodic[d] && g.n[d] > 1 && g.n[d] % 2 != 0)
      throw std::invalid_argument(
          "hdz::cfd::PoissonMG: a periodic axis needs an even cell count (red-black)");
  }
  for (int l = 0;; ++l) {
    const std::string s = "hdz::cfd::mg" + std::to_string(l) + "::";
    for (int d = 0; d < 3; ++d) {
      int e[3] = {L.n[0], L.n[1], L.n[2]};
      e[d] += 1;
      L.beta[d] = Field3<>(s + "beta" + std::to_string(d), e[0], e[1], e[2]);
    }
    L.diag = Field3<>(s + "diag", L.n[0], L.n[1], L.n[2]);
    L.x = Field3<>(s + "x", L.n[0], L.n[1], L.n[2]);
    L.b = Field3<>(s + "b", L.n[0], L.n[1], L.n[2]);
    L.r = Field3<>(s + "r", L.n[0], L.n[1], L.n[2]);
    if (shifted) L.shift = Field3<>(s + "shift", L.n[0], L.n[1], L.n[2]);
    levels_.push_back(L);
    // Coarsen an axis by two (a periodic one must stay even). A non-periodic odd extent n
    // coarsens too, to (n + 1)/2: its last coarse cell has one child (the coarse grid reaches one
    // fine cell beyond the domain, a zero-flux or Dirichlet face moved by h; exact enough for a
    // preconditioner, which only has to be SPD). Stopping at odd extents left the 99 x 5 x 36
    // channel of the reduced wet case with a coarsest level of 4,455 cells and ~33 PCG iterations.
    PoissonLevel C;
    bool any = false;
    for (int d = 0; d < 3; ++d) {
      const bool can = L.periodic[d] ? (L.n[d] % 4 == 0) : (L.n[d] >= 3);
      C.n[d] = can ? (L.n[d] + 1) / 2 : L.n[d];
      C.h[d] = can ? 2.0 * L.h[d] : L.h[d];
      C.periodic[d] = L.periodic[d];
      any = any || can;
    }
    if (!any || L.n[0] * L.n[1] * L.n[2] <= 64) break;
    L = C;
  }
  const auto& f = levels_[0];
  r_ = Field3<>("hdz::cfd::pcg_r", f.n[0], f.n[1], f.n[2]);
  z_ = Field3<>("hdz::cfd::pcg_z", f.n[0], f.n[1], f.n[2]);
  p_ = Field3<>("hdz::cfd::pcg_p", f.n[0], f.n[1], f.n[2]);
  q_ = Field3<>("hdz::cfd::pcg_q", f.n[0], f.n[1], f.n[2]);
}

void PoissonMG::update_coefficients() {
  Kokkos::Profiling::pushRegion("hdz::cfd::poisson_setup");
  for (std::size_t l = 0; l < levels_.size(); ++l) {
    PoissonLevel& L = levels_[l];
    if (l > 0) {
      const PoissonLevel& F = levels_[l - 1];
      // Below the last split level the coefficients are restricted whole: gather its own.
      if (F.split && !L.split)
        for (int d = 0; d < 3; ++d) dec_->allgather(F.beta[d], F.cuts);
      for (int d = 0; d < 3; ++d) {
        int r[3], fn[3];
        for (int e = 0; e < 3; ++e) {
          r[e] = F.n[e] == L.n[e] ? 1 : 2;
          fn[e] = F.n[e];
        }
        const Field3<> fb = F.beta[d], cb = L.beta[d];
        const int dd = d;
        for3(
            "hdz::cfd::mg_restrict_beta", level_faces(L, cb), KOKKOS_LAMBDA(int I, int J, int K) {
              const int C[3] = {I, J, K};
              int lo[3], cnt[3];
              for (int e = 0; e < 3; ++e) {
                lo[e] = C[e] * r[e];
                if (e == dd) {  // the fine face under the coarse one (the last face of an odd axis: the
                                // boundary's)
                  lo[e] = lo[e] < fn[e] ? lo[e] : fn[e];
                  cnt[e] = 1;
                } else {  // the fine cells' faces that exist
                  cnt[e] = lo[e] + r[e] <= fn[e] ? r[e] : fn[e] - lo[e];
                }
              }
              double s = 0.0;
              for (int a = 0; a < cnt[0]; ++a)
                for (int b = 0; b < cnt[1]; ++b)
                  for (int c = 0; c < cnt[2]; ++c) s += fb(lo[0] + a, lo[1] + b, lo[2] + c);
              cb(I, J, K) = s / double(cnt[0] * cnt[1] * cnt[2]);
            });
      }
      if (shifted_) {
        int r[3], fn[3];
        for (int e = 0; e < 3; ++e) {
          r[e] = F.n[e] == L.n[e] ? 1 : 2;
          fn[e] = F.n[e];
        }
        const Field3<> fs = F.shift, cs = L.shift;
        for3(
            "hdz::cfd::mg_restrict_shift", Ext3{{L.n[0], L.n[1], L.n[2]}},
            KOKKOS_LAMBDA(int I, int J, int K) {
              // The mean over the children that exist (an odd extent's last cell has one).
              double s = 0.0;
              int cnt = 0;
              for (int a = 0; a < r[0]; ++a)
                for (int b = 0; b < r[1]; ++b)
                  for (int c = 0; c < r[2]; ++c) {
                    const int i = I * r[0] + a, j = J * r[1] + b, k = K * r[2] + c;
                    if (i < fn[0] && j < fn[1] && k < fn[2]) {
                      s += fs(i, j, k);
                      ++cnt;
                    }
                  }
              cs(I, J, K) = cnt ? s / cnt : 0.0;
            });
      }
    }
    // A split level's cells read the x face beyond the slab (the neighbour's first).
    if (L.split) halo_faces(L, L.beta[0]);
    const LevelOp op = make_op(L, dirichlet_top_);
    if (shifted_) {
      const Field3<> sh = L.shift;
      for3(
          "hdz::cfd::mg_diag_shifted", Ext3{{L.n[0], L.n[1], L.n[2]}}, KOKKOS_LAMBDA(int i, int j, int k) {
            // Every face counts, the boundary's included (Dirichlet there); inactive: shift 0.
            double s = 0.0;
            if (sh(i, j, k) > 0.0) {
              const int c[3] = {i, j, k};
              for (int d = 0; d < 3; ++d) {
                int hi[3] = {i, j, k};
                hi[d] += 1;
                s += (op.beta[d](c[0], c[1], c[2]) + op.beta[d](hi[0], hi[1], hi[2])) * op.ih2[d];
              }
              s += sh(i, j, k);
            }
            op.diag(i, j, k) = s;
          });
      continue;
    }
    for3(
        "hdz::cfd::mg_diag", level_cells(L), KOKKOS_LAMBDA(int i, int j, int k) {
          double s = 0.0;
          const int c[3] = {i, j, k};
          for (int d = 0; d < 3; ++d) {
            int hi[3] = {i, j, k};
            hi[d] += 1;
            double bm = op.beta[d](c[0], c[1], c[2]);
            double bp = op.beta[d](hi[0], hi[1], hi[2]);
            // A face to outside a non-periodic boundary is zero-flux, except the Dirichlet top
            // (mirror ghost -phi: twice the coefficient on the diagonal).
            if (!op.periodic[d] && c[d] == 0) bm = 0.0;
            if (!op.periodic[d] && hi[d] == op.n[d]) bp = (d == 2 && op.dtop) ? 2.0 * bp : 0.0;
            s += (bm + bp) * op.ih2[d];
          }
          op.diag(i, j, k) = s;
        });
  }
  Kokkos::Profiling::popRegion();
}

void PoissonMG::apply(Field3<> x, Field3<> y) const {
  const PoissonLevel& L = levels_[0];
  const LevelOp op = make_op(L, dirichlet_top_);
  if (L.split) halo_cells(L, x);
  for3(
      "hdz::cfd::poisson_apply", level_cells(L), KOKKOS_LAMBDA(int i, int j, int k) {
        const double dg = op.diag(i, j, k);
        y(i, j, k) = dg > 0.0 ? dg * x(i, j, k) - neighbor_sum(op, x, i, j, k) : 0.0;
      });
}

void PoissonMG::remove_mean(Field3<> v) const {
  const PoissonLevel& L = levels_[0];
  const Field3<> dg = L.diag;
  double s = 0.0, cnt = 0.0;
  reduce3(
      "hdz::cfd::poisson_mean", level_cells(L),
      KOKKOS_LAMBDA(int i, int j, int k, double& a) {
        if (dg(i, j, k) > 0.0) a += v(i, j, k);
      },
      s);
  reduce3(
      "hdz::cfd::poisson_count", level_cells(L),
      KOKKOS_LAMBDA(int i, int j, int k, double& a) {
        if (dg(i, j, k) > 0.0) a += 1.0;
      },
      cnt);
  if (L.split) {
    double v[2] = {s, cnt};
    dec_->sum(v, 2);
    s = v[0];
    cnt = v[1];
  }
  const double mean = cnt > 0 ? s / cnt : 0.0;
  for3(
      "hdz::cfd::poisson_sub_mean", level_cells(L), KOKKOS_LAMBDA(int i, int j, int k) {
        if (dg(i, j, k) > 0.0) v(i, j, k) -= mean;
      });
}

void PoissonMG::vcycle(int l) {
  PoissonLevel& L = levels_[l];
  const LevelOp op = make_op(L, dirichlet_top_);
  // A split level's half sweep reads the other colour beside the slab: its halo first.
  auto sweep = [&](int color) {
    if (L.split) halo_cells(L, L.x);
    gs_half_sweep(L, op, L.x, L.b, color);
  };
  if (l + 1 == int(levels_.size())) {
    // Coarsest level: a symmetric sequence of red-black sweeps keeps the preconditioner SPD.
    for (int s = 0; s < coarse_sweeps; ++s) {
      sweep(0);
      sweep(1);
    }
    for (int s = 0; s < coarse_sweeps; ++s) {
      sweep(1);
      sweep(0);
    }
    return;
  }
  for (int s = 0; s < pre_smooth; ++s) {
    sweep(0);
    sweep(1);
  }
  if (L.split) halo_cells(L, L.x);
  residual(L, op, L.x, L.b, L.r);
  PoissonLevel& C = levels_[l + 1];
  if (L.split && !C.split) dec_->allgather(L.r, L.cuts);  // the coarse levels are solved whole
  int r[3], fn[3];
  for (int e = 0; e < 3; ++e) {
    r[e] = L.n[e] == C.n[e] ? 1 : 2;
    fn[e] = L.n[e];
  }
  {
    const Field3<> fr = L.r, cb = C.b, cx = C.x;
    for3(
        "hdz::cfd::mg_restrict", level_cells(C), KOKKOS_LAMBDA(int I, int J, int K) {
          // The transpose of the piecewise-constant prolongation over 2^k (a fixed scale, so the
          // V-cycle stays symmetric): children beyond an odd extent do not exist and add nothing.
          double s = 0.0;
          for (int a = 0; a < r[0]; ++a)
            for (int b = 0; b < r[1]; ++b)
              for (int c = 0; c < r[2]; ++c) {
                const int i = I * r[0] + a, j = J * r[1] + b, k = K * r[2] + c;
                if (i < fn[0] && j < fn[1] && k < fn[2]) s += fr(i, j, k);
              }
          cb(I, J, K) = s / double(r[0] * r[1] * r[2]);
          cx(I, J, K) = 0.0;
        });
  }
  vcycle(l + 1);
  if (shifted_) {
    // Inactive cells stay at zero: their neighbours read them as Dirichlet values.
    const Field3<> fx = L.x, cx = C.x, dg = L.diag;
    for3(
        "hdz::cfd::mg_prolong_shifted", level_cells(L), KOKKOS_LAMBDA(int i, int j, int k) {
          if (dg(i, j, k) > 0.0) fx(i, j, k) += cx(i / r[0], j / r[1], k / r[2]);
        });
  } else {
    const Field3<> fx = L.x, cx = C.x;
    for3(
        "hdz::cfd::mg_prolong", level_cells(L),
        KOKKOS_LAMBDA(int i, int j, int k) { fx(i, j, k) += cx(i / r[0], j / r[1], k / r[2]); });
  }
  for (int s = 0; s < post_smooth; ++s) {
    sweep(1);
    sweep(0);
  }
}

void PoissonMG::precondition(Field3<> r, Field3<> z) {
  PoissonLevel& L = levels_[0];
  const Field3<> b = L.b, x = L.x;
  const Ext3 e = level_cells(L);
  for3(
      "hdz::cfd::mg_start", e, KOKKOS_LAMBDA(int i, int j, int k) {
        b(i, j, k) = r(i, j, k);
        x(i, j, k) = 0.0;
      });
  vcycle(0);
  for3(
      "hdz::cfd::mg_finish", e, KOKKOS_LAMBDA(int i, int j, int k) { z(i, j, k) = x(i, j, k); });
  if (singular()) remove_mean(z);
}

PoissonStats PoissonMG::solve(Field3<> x, Field3<> b, double rtol, double atol, int max_iter) {
  Kokkos::Profiling::pushRegion("hdz::cfd::poisson_pcg");
  PoissonStats st;
  const PoissonLevel& L = levels_[0];
  const LevelOp op = make_op(L, dirichlet_top_);
  if (singular()) remove_mean(b);
  st.rhs_norm = std::sqrt(dot(b, b));
  if (L.split) halo_cells(L, x);
  residual(L, op, x, b, r_);
  if (singular()) remove_mean(r_);
  const double rn = std::sqrt(dot(r_, r_));
  const double target = std::fmax(rtol * st.rhs_norm, atol);
  PoissonCgSystem sys{this, x, r_, z_, p_, q_, level_cells(L)};
  const PcgResult res = pcg(sys, rn, target, max_iter);
  // A guess that meets the target already is returned as it came.
  if (rn > target && singular()) remove_mean(x);
  if (L.split) halo_cells(L, x);  // the caller's gradient reads the cells beside the slab
  st.iterations = res.iterations;
  st.residual = res.residual;
  Kokkos::Profiling::popRegion();
  return st;
}

double PoissonMG::dot(const Field3<>& a, const Field3<>& b) const {
  const PoissonLevel& L = levels_[0];
  double s = 0.0;
  reduce3(
      "hdz::cfd::poisson_dot", level_cells(L),
      KOKKOS_LAMBDA(int i, int j, int k, double& acc) { acc += a(i, j, k) * b(i, j, k); }, s);
  if (L.split) dec_->sum(&s, 1);
  return s;
}

void PoissonMG::halo_cells(const PoissonLevel& L, const Field3<>& x) const {
  dec_->exchange_halo(x, L.cuts, L.periodic[0]);
}

void PoissonMG::halo_faces(const PoissonLevel& L, const Field3<>& f) const {
  // The x faces are stored n_x + 1 even on a periodic axis (face n_x duplicates face 0), and a
  // cell reads its own two faces only: the face beyond the slab is all a rank needs, so the
  // exchange does not wrap.
  dec_->exchange_halo(f, L.cuts, false);
}

void PoissonMG::set_decomposition(const FluidDecomposition* d, const std::vector<int>& fine_cuts) {
  for (auto& L : levels_) {
    L.split = false;
    L.xlo = 0;
    L.xhi = 1 << 30;
    L.cuts.clear();
  }
  dec_ = (d != nullptr && d->n_ranks() > 1) ? d : nullptr;
  if (!dec_) return;
  if (shifted_) throw std::invalid_argument("hdz::cfd::PoissonMG: the shifted mode is not decomposed");
  const int P = d->n_ranks(), me = d->rank();
  std::vector<int> c = fine_cuts;
  // The fine level is always split (its coefficients and right-hand side are the slab's); a
  // coarser one while its cuts fall on its cells, the coarsest level excepted (whole: its sweeps
  // would be many small exchanges on a few cells).
  for (std::size_t l = 0; l < levels_.size(); ++l) {
    PoissonLevel& L = levels_[l];
    if (l > 0) {
      if (l + 1 == levels_.size()) break;
      const int r = levels_[l - 1].n[0] == L.n[0] ? 1 : 2;
      bool ok = true;
      for (int q = 1; q < P; ++q) ok = ok && c[q] % r == 0;
      if (!ok) break;
      for (int q = 1; q < P; ++q) c[q] /= r;
      c[P] = L.n[0];
      for (int q = 0; q < P; ++q) ok = ok && c[q + 1] - c[q] >= FluidDecomposition::halo_depth;
      if (!ok) break;
    }
    L.split = true;
    L.cuts = c;
    L.xlo = c[me];
    L.xhi = c[me + 1];
  }
}

int PoissonMG::n_split_levels() const {
  int n = 0;
  for (const auto& L : levels_) n += L.split ? 1 : 0;
  return n;
}

}  // namespace hdz::cfd
