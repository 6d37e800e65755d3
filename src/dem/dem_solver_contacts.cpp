// DemSolver's contact stages: the force kernel over the Verlet half list and the walls (one
// instantiation per dissipation-count mode), and the reductions that walk the same contacts
// (elastic energy, largest overlap, contact counts, the contact export for the analysis).
#include <cstdint>

#include "kernels/dem/contact_walk.hpp"
#include "kernels/dem/hertz_mindlin.hpp"
#include "kernels/dem/wall_geometry.hpp"
#include "src/core_base/scatter_reduce.hpp"
#include "src/dem/dem_solver.hpp"

namespace hdz {
namespace dem {

void DemSolver::compute_forces() { compute_forces_impl(true); }

void DemSolver::compute_forces_impl(bool update_history) {
  Kokkos::Profiling::pushRegion("hdz::dem::compute_forces");
  // The counting mode is a template argument: a runtime switch in the innermost loop cost 13-15 %
  // of the contact kernel with the count off (registers kept for the unused per-grain sums).
  if (!params_.track_dissipation)
    contact_kernel<DissCount::none>(update_history);
  else if (params_.exact_dissipation)
    contact_kernel<DissCount::end_of_step>(update_history);
  else
    contact_kernel<DissCount::half_step>(update_history);
  Kokkos::Profiling::popRegion();
}

template <DemSolver::DissCount Count>
void DemSolver::contact_kernel(bool update_history) {
  auto x = g_.x;
  auto v = g_.v;
  auto w = g_.w;
  auto f = g_.f;
  auto t = g_.t;
  auto ff = g_.f_fluid;
  auto r = g_.r;
  auto m = g_.m;
  auto mat = g_.mat;
  const ContactWalk walk{list_.offsets, list_.neighbors, static_cast<int>(params_.walls.size())};
  auto shear = list_.shear;
  auto roll = list_.roll;
  auto overlap = list_.overlap;
  auto coeff = coeff_;
  auto walls = walls_;
  auto wall_mat = wall_mat_;
  const WallHistory wh{wall_hist_};
  auto wt = wall_touch_;
  auto wc = wall_cand_;
  auto fs = f_scatter_;
  auto ts = t_scatter_;
  const std::uint32_t mask = wall_mask_;
  const double dt = params_.dt;
  const Vec3 g = params_.gravity;
  const RollingModel rolling = params_.rolling;
  const bool with_roll = rolling == RollingModel::epsd2;
  f_scatter_.reset();
  t_scatter_.reset();
  // Exact count: the rate forces are kept per grain for count_dissipative_work, also at setup
  // (no history update), where the second half kick of the initial force is counted and the
  // cut-back losses are not.
  constexpr bool track = Count != DissCount::none;
  constexpr bool exact = Count == DissCount::end_of_step;
  const bool half_step = Count == DissCount::half_step && update_history;
  auto dfv = diss_force_;
  auto dsc = diss_scatter_;
  auto gid = g_.gid;
  const int n_own_k = g_.n_owned;
  if (exact) diss_scatter_.reset();
  auto row = KOKKOS_LAMBDA(int i, Sum3& acc) {
    auto fa = fs.access();
    auto ta = ts.access();
    double Di[12] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0};  // i's rate-dissipative forces
    const Vec3 xi = load3(x, i);
    const Vec3 vi = load3(v, i);
    const Vec3 wi = load3(w, i);
    const double ri = r(i), mi = m(i);
    const int mati = mat(i);
    Vec3 Fi = mi * g + load3(ff, i);
    Vec3 Ti{};
    int touch = wt(i);
    // Walls: the same law with j of infinite radius and mass, at rest. Only the walls
    // within r + skin at the last list build can be touched (wall neighbour list).
    const std::uint32_t cand = static_cast<std::uint32_t>(wc(i)) & mask;
    walk(
        i, cand,
        [&](int s, int j) HDZ_INLINE_LAMBDA {
          const Vec3 d = xi - load3(x, j);
          const double rj = r(j);
          const double radsum = ri + rj;
          const double rsq = dot(d, d);
          if (rsq >= radsum * radsum) {
            // Out of touch: the springs of this pair start afresh at the next contact.
            if (update_history && overlap(s) != 0.0) {
              overlap(s) = 0.0;
              store3(shear, s, Vec3{});
              if (with_roll) store3(roll, s, Vec3{});
            }
            return;
          }
          const double rr = math::sqrt(rsq);
          const double mj = m(j);
          ContactState st;
          st.en = (1.0 / rr) * d;
          st.delta = radsum - rr;
          st.reff = ri * rj / radsum;
          st.meff = mi * mj / (mi + mj);
          st.ri = ri;
          st.rj = rj;
          st.vi = vi;
          st.vj = load3(v, j);
          st.wi = wi;
          st.wj = load3(w, j);
          Vec3 sh = load3(shear, s);
          Vec3 ro = with_roll ? load3(roll, s) : Vec3{};
          const ContactResult c = hertz_mindlin(coeff(mati, mat(j)), st, dt, rolling, sh, ro);
          // The overlap is the touch flag and the contact export (also at setup, so that the
          // first contact snapshot and elastic energy see the initial contacts).
          overlap(s) = st.delta;
          if (update_history) {
            store3(shear, s, sh);
            if (with_roll) store3(roll, s, ro);
          }
          // A pair's own losses are counted once over the ranks: a pair with a ghost (computed
          // on both its ranks) by the rank that owns its lower id (1.0 without ghosts: exact).
          if (half_step) {
            const double once = j < n_own_k || gid(i) < gid(j) ? 1.0 : 0.0;
            acc.v[0] += once * c.diss.normal;
            acc.v[1] += once * c.diss.sliding;
            acc.v[2] += once * c.diss.rolling;
          }
          if (exact) {
            // Rate forces to the work count (i and j sides); spring cut-backs counted here.
            const double once = j < n_own_k || gid(i) < gid(j) ? 1.0 : 0.0;
            acc.v[1] += once * c.cap.sliding;
            acc.v[2] += once * c.cap.rolling;
            const Vec3 fnd = c.fn_damp * st.en;
            const Vec3 ent = cross(st.en, c.ft_damp);
            const double dj[12] = {-fnd.x,       -fnd.y,       -fnd.z,      -c.ft_damp.x,
                                   -c.ft_damp.y, -c.ft_damp.z, -rj * ent.x, -rj * ent.y,
                                   -rj * ent.z,  -c.m_rate.x,  -c.m_rate.y, -c.m_rate.z};
            const double di[12] = {fnd.x,       fnd.y,       fnd.z,       c.ft_damp.x,
                                   c.ft_damp.y, c.ft_damp.z, -ri * ent.x, -ri * ent.y,
                                   -ri * ent.z, c.m_rate.x,  c.m_rate.y,  c.m_rate.z};
            auto da = dsc.access();
            for (int k = 0; k < 12; ++k) {
              Di[k] += di[k];
              da(j, k) += dj[k];
            }
          }
          Fi = Fi + c.F;
          Ti = Ti + c.Ti;
          fa(j, 0) -= c.F.x;
          fa(j, 1) -= c.F.y;
          fa(j, 2) -= c.F.z;
          ta(j, 0) += c.Tj.x;
          ta(j, 1) += c.Tj.y;
          ta(j, 2) += c.Tj.z;
        },
        [&](int q) HDZ_INLINE_LAMBDA {
          Vec3 en;
          const double delta = wall_overlap(walls(q), xi, ri, en);
          if (delta <= 0.0) {
            if (update_history && ((touch >> q) & 1)) {
              wh.clear(i, q);
              touch &= ~(1 << q);
            }
            return;
          }
          ContactState st;
          st.en = en;
          st.delta = delta;
          st.reff = ri;
          st.meff = mi;
          st.ri = ri;
          st.rj = 0.0;
          st.vi = vi;
          st.vj = Vec3{};
          st.wi = wi;
          st.wj = Vec3{};
          Vec3 sh = wh.shear(i, q);
          Vec3 ro = wh.roll(i, q);
          const ContactResult c = hertz_mindlin(coeff(mati, wall_mat(q)), st, dt, rolling, sh, ro);
          if (update_history) wh.store(i, q, sh, ro);
          if (half_step) {
            acc.v[0] += c.diss.normal;
            acc.v[1] += c.diss.sliding;
            acc.v[2] += c.diss.rolling;
          }
          if (exact) {
            acc.v[1] += c.cap.sliding;
            acc.v[2] += c.cap.rolling;
            const Vec3 fnd = c.fn_damp * en;
            const Vec3 ent = cross(en, c.ft_damp);
            const double di[12] = {fnd.x,       fnd.y,       fnd.z,       c.ft_damp.x,
                                   c.ft_damp.y, c.ft_damp.z, -ri * ent.x, -ri * ent.y,
                                   -ri * ent.z, c.m_rate.x,  c.m_rate.y,  c.m_rate.z};
            for (int k = 0; k < 12; ++k) Di[k] += di[k];
          }
          touch |= (1 << q);
          Fi = Fi + c.F;
          Ti = Ti + c.Ti;
        });
    wt(i) = touch;
    store3(f, i, Fi);
    store3(t, i, Ti);
    if (exact)
      for (int k = 0; k < 12; ++k) dfv(i, k) = Di[k];
  };
  // Decomposed: the interior rows (no ghost partner) while the ghosts' exchange travels, then the
  // boundary rows. Undecomposed, one launch over every row.
  const int n_own = g_.n_owned;
  const int n_int = decomp_ && n_interior_ >= 0 && n_interior_ <= n_own ? n_interior_ : n_own;
  Sum3 diss;
  if (!forward_pending_) {
    Kokkos::parallel_reduce("hdz::dem::contact_forces", Kokkos::RangePolicy<ExecSpace>(0, n_int), row,
                            Kokkos::Sum<Sum3>(diss));
  } else {
    // The interior in chunks, the messages advanced between them.
    constexpr int chunks = 4;
    for (int c = 0; c < chunks; ++c) {
      const int b = static_cast<int>(static_cast<long long>(n_int) * c / chunks);
      const int e = static_cast<int>(static_cast<long long>(n_int) * (c + 1) / chunks);
      Sum3 part;
      Kokkos::parallel_reduce("hdz::dem::contact_forces", Kokkos::RangePolicy<ExecSpace>(b, e), row,
                              Kokkos::Sum<Sum3>(part));
      for (int k = 0; k < 3; ++k) diss.v[k] += part.v[k];
      decomp_->forward_progress();
    }
  }
  if (forward_pending_) {
    decomp_->forward_end(g_);
    forward_pending_ = false;
  }
  if (n_int < n_own) {
    Sum3 rest;
    Kokkos::parallel_reduce("hdz::dem::contact_forces_boundary", Kokkos::RangePolicy<ExecSpace>(n_int, n_own),
                            row, Kokkos::Sum<Sum3>(rest));
    for (int k = 0; k < 3; ++k) diss.v[k] += rest.v[k];
  }
  // j-side contributions, summed per thread copy in a fixed order (deterministic).
  Kokkos::Experimental::contribute(f, f_scatter_);
  Kokkos::Experimental::contribute(t, t_scatter_);
  // The j sides, added to the i sides as for f and t (deterministic order).
  if (exact) Kokkos::Experimental::contribute(dfv, diss_scatter_);
  if (track && update_history) {
    for (int k = 0; k < 3; ++k) dissipated_[k] += diss.v[k];
    diss_ready_ = exact;
  }
}

ElasticEnergy DemSolver::elastic_energy() const {
  Kokkos::Profiling::pushRegion("hdz::dem::elastic_energy");
  auto x = g_.x;
  auto r = g_.r;
  auto mat = g_.mat;
  const ContactWalk walk{list_.offsets, list_.neighbors, static_cast<int>(params_.walls.size())};
  auto shear = list_.shear;
  auto roll = list_.roll;
  auto overlap = list_.overlap;
  auto coeff = coeff_;
  auto walls = walls_;
  auto wall_mat = wall_mat_;
  const WallHistory wh{wall_hist_};
  auto wt = wall_touch_;
  const std::uint32_t mask = wall_mask_;
  const RollingModel rolling = params_.rolling;
  const bool with_roll = rolling == RollingModel::epsd2;
  auto gid = g_.gid;
  const int n_owned = g_.n_owned;
  Sum3 e;
  // The overlaps, springs and touch flags are those of the last force computation, i.e. of the
  // current positions (the analysis is called between steps): the pairs in touch by their stored
  // overlap, the walls by their touch flags. Decomposed, a pair with a ghost (listed on both its
  // ranks) is counted by the rank owning its lower id.
  Kokkos::parallel_reduce(
      "hdz::dem::elastic_energy", Kokkos::RangePolicy<ExecSpace>(0, g_.n_owned),
      KOKKOS_LAMBDA(int i, Sum3& acc) {
        const double ri = r(i);
        const int mati = mat(i);
        const Vec3 xi = load3(x, i);
        walk(
            i, static_cast<std::uint32_t>(wt(i)) & mask,
            [&](int s, int j) HDZ_INLINE_LAMBDA {
              const double delta = overlap(s);
              if (!(delta > 0.0)) return;
              if (j >= n_owned && gid(i) > gid(j)) return;
              const double rj = r(j);
              const Vec3 ro = with_roll ? load3(roll, s) : Vec3{};
              const ElasticEnergy c = contact_elastic_energy(coeff(mati, mat(j)), ri * rj / (ri + rj), delta,
                                                             rolling, load3(shear, s), ro);
              acc.v[0] += c.normal;
              acc.v[1] += c.tangential;
              acc.v[2] += c.rolling;
            },
            [&](int q) HDZ_INLINE_LAMBDA {
              Vec3 en;
              const double delta = wall_overlap(walls(q), xi, ri, en);
              const ElasticEnergy c = contact_elastic_energy(coeff(mati, wall_mat(q)), ri, delta, rolling,
                                                             wh.shear(i, q), wh.roll(i, q));
              acc.v[0] += c.normal;
              acc.v[1] += c.tangential;
              acc.v[2] += c.rolling;
            });
      },
      Kokkos::Sum<Sum3>(e));
  Kokkos::Profiling::popRegion();
  return ElasticEnergy{e.v[0], e.v[1], e.v[2]};
}

double DemSolver::max_overlap_ratio() const {
  auto x = g_.x;
  auto r = g_.r;
  const ContactWalk walk{list_.offsets, list_.neighbors, static_cast<int>(params_.walls.size())};
  auto overlap = list_.overlap;
  auto walls = walls_;
  const std::uint32_t mask = wall_mask_;
  double mx = 0;
  // The pairs by their stored overlap, every active wall by its geometry now.
  Kokkos::parallel_reduce(
      "hdz::dem::max_overlap", Kokkos::RangePolicy<ExecSpace>(0, g_.n_owned),
      KOKKOS_LAMBDA(int i, double& a) {
        walk(
            i, mask,
            [&](int s, int j) HDZ_INLINE_LAMBDA {
              if (overlap(s) > 0) a = math::fmax(a, overlap(s) / math::fmin(r(i), r(j)));
            },
            [&](int q) HDZ_INLINE_LAMBDA {
              Vec3 en;
              const double d = wall_overlap(walls(q), load3(x, i), r(i), en);
              if (d > 0) a = math::fmax(a, d / r(i));
            });
      },
      Kokkos::Max<double>(mx));
  return mx;
}

int DemSolver::n_contacts() const {
  auto overlap = list_.overlap;
  int c = 0;
  if (g_.n_ghost == 0) {
    Kokkos::parallel_reduce(
        "hdz::dem::count_contacts", Kokkos::RangePolicy<ExecSpace>(0, list_.n_slots),
        KOKKOS_LAMBDA(int s, int& a) { a += overlap(s) > 0 ? 1 : 0; }, c);
    return c;
  }
  // Decomposed: a pair with a ghost is listed on both ranks; the one owning the lower id counts it,
  // so that the sum over the ranks counts every contact once.
  auto off = list_.offsets;
  auto nb = list_.neighbors;
  auto gid = g_.gid;
  const int n_owned = g_.n_owned;
  Kokkos::parallel_reduce(
      "hdz::dem::count_contacts_decomposed", Kokkos::RangePolicy<ExecSpace>(0, list_.n),
      KOKKOS_LAMBDA(int i, int& a) {
        for (int s = off(i); s < off(i + 1); ++s) {
          const int j = nb(s);
          if (overlap(s) > 0 && (j < n_owned || gid(i) < gid(j))) ++a;
        }
      },
      c);
  return c;
}

int DemSolver::n_wall_contacts() const {
  auto wt = wall_touch_;
  int c = 0;
  Kokkos::parallel_reduce(
      "hdz::dem::count_wall_contacts", Kokkos::RangePolicy<ExecSpace>(0, g_.n_owned),
      KOKKOS_LAMBDA(int i, int& a) {
        for (int b = wt(i); b; b &= b - 1) ++a;
      },
      c);
  return c;
}

ContactList DemSolver::contacts() const {
  return ContactList{list_.offsets, list_.neighbors, list_.overlap, g_.n_owned};
}

}  // namespace dem
}  // namespace hdz
