// DemSolver on a decomposed domain (src/dem/decomposition.hpp): the rebuild that migrates grains
// between ranks, takes the halo's ghosts and carries every pair's springs by grain ids. The
// exchanges go through the host (the grain arrays are mirrored once per rebuild; between rebuilds
// only the ghosts' state moves, Decomposition::forward).
#include <algorithm>
#include <stdexcept>
#include <unordered_map>
#include <utility>

#include "src/dem/dem_solver.hpp"

namespace hdz {
namespace dem {

namespace {

// Rows [begin, begin + n) of every field of g, on the host.
HostGrains grains_to_host(const Grains& g, int begin, int n) {
  HostGrains h(n, "hdz::dem::host_grains");
  for_each_grain_field([&](const GrainField&, auto get) {
    auto m = Kokkos::create_mirror_view_and_copy(HostSpace(), get(g));
    auto& hv = get(h);
    const int c = grain_field_width(hv);
    for (int i = 0; i < n; ++i)
      for (int k = 0; k < c; ++k) {
        if constexpr (std::decay_t<decltype(hv)>::rank == 1)
          hv(i) = m(begin + i);
        else
          hv(i, k) = m(begin + i, k);
      }
  });
  h.n_owned = n;
  h.n_ghost = 0;
  return h;
}

// Rows [begin, begin + h.n_owned) of every field of g from the host grains h.
void grains_from_host(Grains& g, int begin, const HostGrains& h) {
  const int n = h.n_owned;
  for_each_grain_field([&](const GrainField&, auto get) {
    auto& dv = get(g);
    auto m = Kokkos::create_mirror_view_and_copy(HostSpace(), dv);
    const auto& hv = get(h);
    const int c = grain_field_width(hv);
    for (int i = 0; i < n; ++i)
      for (int k = 0; k < c; ++k) {
        if constexpr (std::decay_t<decltype(hv)>::rank == 1)
          m(begin + i) = hv(i);
        else
          m(begin + i, k) = hv(i, k);
      }
    Kokkos::deep_copy(dv, m);
  });
}

// A View's copy on the host (the View itself on a host backend).
template <class V>
using HostCopy = decltype(Kokkos::create_mirror_view_and_copy(HostSpace(), std::declval<const V&>()));

// A neighbour list's rows and history on the host.
struct HostList {
  explicit HostList(const NeighborList& l)
      : offsets(Kokkos::create_mirror_view_and_copy(HostSpace(), l.offsets)),
        neighbors(Kokkos::create_mirror_view_and_copy(HostSpace(), l.neighbors)),
        shear(Kokkos::create_mirror_view_and_copy(HostSpace(), l.shear)),
        roll(Kokkos::create_mirror_view_and_copy(HostSpace(), l.roll)),
        overlap(Kokkos::create_mirror_view_and_copy(HostSpace(), l.overlap)) {}
  HostCopy<IntView<>> offsets, neighbors;
  HostCopy<Vec3View<>> shear, roll;
  HostCopy<ScalarView<>> overlap;
};

struct PairKey {
  std::int64_t a, b;
  bool operator==(const PairKey& o) const { return a == o.a && b == o.b; }
};
struct PairKeyHash {
  std::size_t operator()(const PairKey& k) const { return std::hash<std::int64_t>()(k.a * 1000003 + k.b); }
};

}  // namespace

void DemSolver::ensure_capacity(int n) {
  if (n <= g_.capacity()) return;
  const int cap = n + n / 4 + 16;
  g_.reserve(cap);
  g_tmp_.reserve(cap);
  const int nc = static_cast<int>(wall_hist_.extent(1));
  Kokkos::resize(wall_hist_, cap, nc);
  Kokkos::resize(wall_hist_tmp_, cap, nc);
  Kokkos::resize(wall_touch_, cap);
  Kokkos::resize(wall_touch_tmp_, cap);
  Kokkos::resize(wall_cand_, cap);
  Kokkos::resize(x_ref_, cap);
  f_pair_ = Vec3View<>("hdz::dem::f_pair", cap);
  t_pair_ = Vec3View<>("hdz::dem::t_pair", cap);
  f_scatter_ = Scatter3(f_pair_);
  t_scatter_ = Scatter3(t_pair_);
  allocate_dissipation(cap);
}

void DemSolver::set_decomposition(std::shared_ptr<Decomposition> d) {
  if (!d) throw std::runtime_error("hdz::dem: set_decomposition needs a decomposition");
  if (kick_)
    throw std::runtime_error("hdz::dem: a decomposed domain with a half-kick hook is not supported yet");
  if (step_ != 0) throw std::runtime_error("hdz::dem: decompose the domain before the first step");
  decomp_ = std::move(d);
  rebuild_decomposed(false, true);
  // The initial forces of this rank's grains, as set_grains computed them for all.
  compute_forces_impl(false);
  for (int k = 0; k < 3; ++k) dissipated_[k] = diss_pending_[k] = 0.0;
  if (params_.track_dissipation && params_.exact_dissipation) count_dissipative_work(true);
}

// The kick's rows of the new owned grains: a grain that stayed takes its own row; one that
// arrived takes the row its old owner sent. The senders' rows go through one sum over a table
// indexed by grain id (a row is one rank's and zeros elsewhere, so the sum is exact); it is
// skipped when no grain changed rank anywhere.
void DemSolver::carry_kick_state(const std::vector<double>& rows, int nc,
                                 const std::vector<std::int64_t>& gid_old,
                                 const std::unordered_map<std::int64_t, int>& old_pos, const HostGrains& now,
                                 bool initial) {
  const int n = now.n_owned;
  const int n_own0 = static_cast<int>(gid_old.size());
  std::vector<double> out(static_cast<std::size_t>(n) * nc, 0.0);
  int arrived = 0;
  for (int q = 0; q < n; ++q) {
    auto it = old_pos.find(now.gid(q));
    const bool here = it != old_pos.end() && it->second < n_own0;
    if (!here) {
      ++arrived;
      continue;
    }
    for (int k = 0; k < nc; ++k)
      out[static_cast<std::size_t>(q) * nc + k] = rows[static_cast<std::size_t>(it->second) * nc + k];
  }
  // At the initial partition every rank held every grain: all rows are local.
  if (!initial && decomp_->max_over_ranks(static_cast<double>(arrived)) > 0) {
    std::unordered_map<std::int64_t, int> stays;
    stays.reserve(static_cast<std::size_t>(n) * 2);
    for (int q = 0; q < n; ++q) stays[now.gid(q)] = q;
    double top = -1;
    for (int i = 0; i < n_own0; ++i) top = std::max(top, static_cast<double>(gid_old[i]));
    const auto N = static_cast<std::size_t>(decomp_->max_over_ranks(top) + 1);
    std::vector<double> table(N * nc, 0.0);
    for (int i = 0; i < n_own0; ++i) {
      if (stays.count(gid_old[i])) continue;  // stayed here
      const auto at = static_cast<std::size_t>(gid_old[i]) * nc;
      for (int k = 0; k < nc; ++k) table[at + k] = rows[static_cast<std::size_t>(i) * nc + k];
    }
    decomp_->sum_over_ranks(table.data(), static_cast<int>(table.size()));
    for (int q = 0; q < n; ++q) {
      auto it = old_pos.find(now.gid(q));
      if (it != old_pos.end() && it->second < n_own0) continue;
      const auto at = static_cast<std::size_t>(now.gid(q)) * nc;
      for (int k = 0; k < nc; ++k) out[static_cast<std::size_t>(q) * nc + k] = table[at + k];
    }
  }
  kick_->set_rows(out, n, g_.capacity());
}

void DemSolver::rebuild_decomposed(bool allow_sort, bool initial) {
  Kokkos::Profiling::pushRegion("hdz::dem::rebuild_decomposed");
  Kokkos::fence();
  const int n_own0 = g_.n_owned;
  const int n_old = g_.n_owned + g_.n_ghost;
  const bool with_roll = params_.rolling == RollingModel::epsd2;

  // 1. Where every grain of the old local set was (owned and ghosts), and the springs of every
  //    listed pair (each has an owned grain) by grain ids.
  auto gid_old = Kokkos::create_mirror_view_and_copy(HostSpace(), g_.gid);
  std::unordered_map<std::int64_t, int> old_pos;
  old_pos.reserve(static_cast<std::size_t>(n_old) * 2);
  for (int i = 0; i < n_old; ++i) old_pos[gid_old(i)] = i;
  std::vector<PairRecord> pairs;
  if (!initial && list_.n_slots > 0) {
    const HostList L(list_);
    const auto& off = L.offsets;
    const auto& nb = L.neighbors;
    const auto& sh = L.shear;
    const auto& ro = L.roll;
    const auto& ov = L.overlap;
    for (int i = 0; i < list_.n; ++i)
      for (int s = off(i); s < off(i + 1); ++s) {
        PairRecord p;
        p.a = gid_old(i);
        p.b = gid_old(nb(s));
        bool any = ov(s) != 0.0;
        for (int k = 0; k < 3; ++k) {
          p.shear[k] = sh(s, k);
          p.roll[k] = with_roll ? ro(s, k) : 0.0;
          any = any || p.shear[k] != 0.0 || p.roll[k] != 0.0;
        }
        p.overlap = ov(s);
        if (any) pairs.push_back(p);
      }
  }

  // 1b. The half-kick hook's per-grain state (the coupling's drag), to follow the grains.
  const int kick_cols = kick_ ? kick_->columns() : 0;
  const std::vector<double> kick_rows = kick_cols > 0 ? kick_->rows(n_own0) : std::vector<double>();

  // 2. This rank's grains on the host, less the outflow, with their wall springs.
  HostOwned own;
  {
    HostGrains all = grains_to_host(g_, 0, n_own0);
    auto wh = Kokkos::create_mirror_view_and_copy(HostSpace(), wall_hist_);
    auto wt = Kokkos::create_mirror_view_and_copy(HostSpace(), wall_touch_);
    const double x_end = params_.x_end;
    std::vector<int> keep;
    keep.reserve(n_own0);
    for (int i = 0; i < n_own0; ++i) {
      if (!initial && all.x(i, 0) > x_end) {
        ++outflow_.grains_removed;
        outflow_.mass_removed += all.m(i);
        continue;
      }
      keep.push_back(i);
    }
    const int n = static_cast<int>(keep.size());
    own.grains = HostGrains(n, "hdz::dem::owned");
    const int nc = static_cast<int>(wall_hist_.extent(1));
    own.wall_hist = Kokkos::View<double**, HostSpace>("hdz::dem::owned_wall_history", n, nc);
    own.wall_touch = Kokkos::View<int*, HostSpace>("hdz::dem::owned_wall_touch", n);
    for_each_grain_field([&](const GrainField&, auto get) {
      const auto& src = get(all);
      auto& dst = get(own.grains);
      const int c = grain_field_width(src);
      for (int q = 0; q < n; ++q)
        for (int k = 0; k < c; ++k) {
          if constexpr (std::decay_t<decltype(src)>::rank == 1)
            dst(q) = src(keep[q]);
          else
            dst(q, k) = src(keep[q], k);
        }
    });
    for (int q = 0; q < n; ++q) {
      for (int k = 0; k < nc; ++k) own.wall_hist(q, k) = wh(keep[q], k);
      own.wall_touch(q) = wt(keep[q]);
    }
    own.grains.n_owned = n;
  }

  // 3. Migration: the grains that left the box go to their owners, with their pairs' springs.
  const std::vector<PairRecord> arrived = decomp_->migrate(own, pairs, step_);
  const int n_own = own.grains.n_owned;
  ensure_capacity(n_own);
  grains_from_host(g_, 0, own.grains);
  {
    auto wh = Kokkos::create_mirror_view_and_copy(HostSpace(), wall_hist_);
    auto wt = Kokkos::create_mirror_view_and_copy(HostSpace(), wall_touch_);
    const int nc = static_cast<int>(wall_hist_.extent(1));
    for (int q = 0; q < n_own; ++q) {
      for (int k = 0; k < nc; ++k) wh(q, k) = own.wall_hist(q, k);
      wt(q) = own.wall_touch(q);
    }
    Kokkos::deep_copy(wall_hist_, wh);
    Kokkos::deep_copy(wall_touch_, wt);
  }
  g_.n_owned = n_own;
  g_.n_ghost = 0;
  if (kick_cols > 0) {
    std::vector<std::int64_t> owned_gid(gid_old.data(), gid_old.data() + n_own0);
    carry_kick_state(kick_rows, kick_cols, owned_gid, old_pos, own.grains, initial);
  }

  double r_max = 0;
  {
    auto r = g_.r;
    Kokkos::parallel_reduce(
        "hdz::dem::rmax_owned", Kokkos::RangePolicy<ExecSpace>(0, n_own),
        KOKKOS_LAMBDA(int i, double& m) { m = math::fmax(m, r(i)); }, Kokkos::Max<double>(r_max));
    r_max = decomp_->max_over_ranks(r_max);
  }

  // 4. Periodic re-sort of the owned grains into cell order.
  if (allow_sort && params_.sort_interval > 0 && step_ - last_sort_step_ >= params_.sort_interval) {
    bin_grains(g_.x, g_.r, n_own, params_.skin, bins_);
    IntView<> perm("hdz::dem::sort_perm", n_own);
    Kokkos::deep_copy(perm, Kokkos::subview(bins_.order, std::make_pair(0, n_own)));
    apply_order(perm, n_own);
    last_sort_step_ = step_;
  }

  // 4b. The interior grains (farther than the halo width from the cuts: no ghost can be their
  //     partner) first, the boundary grains after, each in their order: the contact kernel
  //     computes the interior while the ghosts' exchange travels.
  {
    double lo = 0, hi = 0;
    decomp_->interior(r_max, params_.skin, lo, hi);
    auto x = g_.x;
    IntView<> perm("hdz::dem::interior_first", n_own);
    int n_int = 0;
    Kokkos::parallel_reduce(
        "hdz::dem::count_interior", Kokkos::RangePolicy<ExecSpace>(0, n_own),
        KOKKOS_LAMBDA(int i, int& c) { c += x(i, 0) >= lo && x(i, 0) < hi ? 1 : 0; }, n_int);
    Kokkos::parallel_scan(
        "hdz::dem::interior_first", Kokkos::RangePolicy<ExecSpace>(0, n_own),
        KOKKOS_LAMBDA(int i, int& upd, bool fin) {
          const bool in = x(i, 0) >= lo && x(i, 0) < hi;
          // upd counts the interior grains before i; i - upd the boundary ones.
          if (fin) perm(in ? upd : n_int + (i - upd)) = i;
          if (in) ++upd;
        });
    if (n_int > 0 && n_int < n_own) apply_order(perm, n_own);
    n_interior_ = n_int;
  }

  // 5. The halo: ghosts from the other ranks, appended.
  const HostGrains owned_now = grains_to_host(g_, 0, n_own);
  const HostGrains ghosts = decomp_->borders(owned_now, r_max, params_.skin);
  const int n_ghost = ghosts.n_owned;
  ensure_capacity(n_own + n_ghost);
  if (n_ghost > 0) grains_from_host(g_, n_own, ghosts);
  g_.n_ghost = n_ghost;
  const int n = n_own + n_ghost;

  // 6. The list (rows for the owned grains only) and the springs of every pair still listed:
  //    from this rank's old list where both grains were here, then from the arrivals' records.
  bin_grains(g_.x, g_.r, n, params_.skin, bins_);
  NeighborList fresh;
  build_half_list(g_.x, g_.r, n, params_.skin, bins_, fresh, with_roll, n_own);
  auto gid_new = Kokkos::create_mirror_view_and_copy(HostSpace(), g_.gid);
  {
    IntView<> old_index("hdz::dem::old_index", n);
    auto oh = Kokkos::create_mirror_view(old_index);
    for (int i = 0; i < n; ++i) {
      auto it = old_pos.find(gid_new(i));
      oh(i) = it == old_pos.end() ? -1 : it->second;
    }
    Kokkos::deep_copy(old_index, oh);
    // (At the initial partition every rank held every grain: its old list is complete.)
    carry_history(list_, old_index, fresh, with_roll);
  }
  if (!arrived.empty() && fresh.n_slots > 0) {
    std::unordered_map<PairKey, int, PairKeyHash> rec;
    rec.reserve(arrived.size() * 2);
    for (std::size_t q = 0; q < arrived.size(); ++q)
      rec[PairKey{arrived[q].a, arrived[q].b}] = static_cast<int>(q);
    HostList L(fresh);
    const auto& off = L.offsets;
    const auto& nb = L.neighbors;
    auto& sh = L.shear;
    auto& ro = L.roll;
    auto& ov = L.overlap;
    for (int i = 0; i < fresh.n; ++i)
      for (int s = off(i); s < off(i + 1); ++s) {
        const std::int64_t a = gid_new(i), b = gid_new(nb(s));
        double sign = 1.0;
        auto it = rec.find(PairKey{a, b});
        if (it == rec.end()) {
          it = rec.find(PairKey{b, a});
          sign = -1.0;
        }
        if (it == rec.end()) continue;
        const PairRecord& p = arrived[it->second];
        for (int k = 0; k < 3; ++k) {
          sh(s, k) = sign * p.shear[k];
          if (with_roll) ro(s, k) = sign * p.roll[k];
        }
        ov(s) = p.overlap;
      }
    Kokkos::deep_copy(fresh.shear, sh);
    if (with_roll) Kokkos::deep_copy(fresh.roll, ro);
    Kokkos::deep_copy(fresh.overlap, ov);
  }
  list_ = fresh;
  Kokkos::deep_copy(Kokkos::subview(x_ref_, std::make_pair(0, n), Kokkos::ALL),
                    Kokkos::subview(g_.x, std::make_pair(0, n), Kokkos::ALL));
  update_wall_candidates();
  max_disp2_ = 0;
  rebuild_requested_ = false;
  ++n_rebuilds_;
  Kokkos::Profiling::popRegion();
}

}  // namespace dem
}  // namespace hdz
