// The slab decomposition over MPI ranks: prefix-sum cuts, migration, halo, forward exchange.
#include "src/parallel/mpi_decomposition.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <unordered_map>

namespace hdz {
namespace parallel {

namespace {

// Adds the seconds of its scope to acc.
struct ScopedSeconds {
  explicit ScopedSeconds(double& a) : acc(a), t0(std::chrono::steady_clock::now()) {}
  ~ScopedSeconds() { acc += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); }
  double& acc;
  std::chrono::steady_clock::time_point t0;
};

// Every grain field, one double per component (ids and materials are exact as doubles).
int grain_row_width() {
  int w = 0;
  HostGrains probe(1, "hdz::parallel::probe");
  for_each_grain_field([&](const GrainField&, auto get) { w += grain_field_width(get(probe)); });
  return w;
}

void pack_row(const HostGrains& g, int i, double* out) {
  int o = 0;
  for_each_grain_field([&](const GrainField&, auto get) {
    const auto& v = get(g);
    using V = std::decay_t<decltype(v)>;
    if constexpr (V::rank == 1)
      out[o++] = static_cast<double>(v(i));
    else
      for (int k = 0; k < static_cast<int>(v.extent(1)); ++k) out[o++] = static_cast<double>(v(i, k));
  });
}

void unpack_row(HostGrains& g, int i, const double* in) {
  int o = 0;
  for_each_grain_field([&](const GrainField&, auto get) {
    auto& v = get(g);
    using V = std::decay_t<decltype(v)>;
    using T = typename V::non_const_value_type;
    if constexpr (V::rank == 1)
      v(i) = static_cast<T>(in[o++]);
    else
      for (int k = 0; k < static_cast<int>(v.extent(1)); ++k) v(i, k) = static_cast<T>(in[o++]);
  });
}

constexpr int kRecordWidth = 9;  // a, b, shear(3), roll(3), overlap

void pack_record(const dem::PairRecord& p, std::vector<double>& out) {
  out.push_back(static_cast<double>(p.a));
  out.push_back(static_cast<double>(p.b));
  for (int k = 0; k < 3; ++k) out.push_back(p.shear[k]);
  for (int k = 0; k < 3; ++k) out.push_back(p.roll[k]);
  out.push_back(p.overlap);
}

dem::PairRecord unpack_record(const double* in) {
  dem::PairRecord p;
  p.a = static_cast<std::int64_t>(in[0]);
  p.b = static_cast<std::int64_t>(in[1]);
  for (int k = 0; k < 3; ++k) p.shear[k] = in[2 + k];
  for (int k = 0; k < 3; ++k) p.roll[k] = in[5 + k];
  p.overlap = in[8];
  return p;
}

// Alltoallv of doubles: send[q] to rank q; returns what came, concatenated by source rank, and
// the counts per source (in doubles).
std::vector<double> alltoallv_doubles(MPI_Comm comm, const std::vector<std::vector<double>>& send,
                                      std::vector<int>* recv_counts_out = nullptr) {
  const int P = static_cast<int>(send.size());
  std::vector<int> sc(P), sd(P), rc(P), rd(P);
  std::vector<double> sbuf;
  for (int q = 0; q < P; ++q) {
    sc[q] = static_cast<int>(send[q].size());
    sd[q] = static_cast<int>(sbuf.size());
    sbuf.insert(sbuf.end(), send[q].begin(), send[q].end());
  }
  MPI_Alltoall(sc.data(), 1, MPI_INT, rc.data(), 1, MPI_INT, comm);
  int total = 0;
  for (int q = 0; q < P; ++q) {
    rd[q] = total;
    total += rc[q];
  }
  std::vector<double> rbuf(static_cast<std::size_t>(total));
  MPI_Alltoallv(sbuf.data(), sc.data(), sd.data(), MPI_DOUBLE, rbuf.data(), rc.data(), rd.data(), MPI_DOUBLE,
                comm);
  if (recv_counts_out) *recv_counts_out = rc;
  return rbuf;
}

}  // namespace

MpiDecomposition::MpiDecomposition(MPI_Comm comm, DecompositionOptions opt) : comm_(comm), opt_(opt) {
  MPI_Comm_rank(comm_, &rank_);
  MPI_Comm_size(comm_, &size_);
  cuts_.assign(size_ + 1, 0.0);
  cuts_.front() = -std::numeric_limits<double>::infinity();
  cuts_.back() = std::numeric_limits<double>::infinity();
  if (!opt_.fixed_cuts.empty()) {
    if (static_cast<int>(opt_.fixed_cuts.size()) != size_ - 1 ||
        !std::is_sorted(opt_.fixed_cuts.begin(), opt_.fixed_cuts.end()))
      throw std::runtime_error("hdz::parallel: fixed_cuts needs " + std::to_string(size_ - 1) +
                               " ascending positions (one between each two of the " + std::to_string(size_) +
                               " ranks), got " + std::to_string(opt_.fixed_cuts.size()));
    for (int k = 1; k < size_; ++k) cuts_[k] = opt_.fixed_cuts[k - 1];
  }
  send_counts_.assign(size_, 0);
  send_displs_.assign(size_, 0);
  recv_counts_.assign(size_, 0);
  recv_displs_.assign(size_, 0);
}

double MpiDecomposition::max_over_ranks(double v) const {
  double m = v;
  MPI_Allreduce(&v, &m, 1, MPI_DOUBLE, MPI_MAX, comm_);
  return m;
}

// In place: no copy of the input (a fresh 200 kB buffer per call, the analysis maps' size, cost
// 2 ms of page faults per sum on this machine's virtual cores).
void MpiDecomposition::sum_over_ranks(double* v, int n) const {
  MPI_Allreduce(MPI_IN_PLACE, v, n, MPI_DOUBLE, MPI_SUM, comm_);
}

void MpiDecomposition::max(double* v, int n) const {
  MPI_Allreduce(MPI_IN_PLACE, v, n, MPI_DOUBLE, MPI_MAX, comm_);
}

int MpiDecomposition::owner_of(double x) const {
  // The number of inner cuts at or below x.
  const auto it = std::upper_bound(cuts_.begin() + 1, cuts_.end() - 1, x);
  return static_cast<int>(it - (cuts_.begin() + 1));
}

void MpiDecomposition::balance(const HostGrains& owned, bool global) {
  const int n = owned.n_owned;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (int i = 0; i < n; ++i) {
    lo = std::min(lo, owned.x(i, 0));
    hi = std::max(hi, owned.x(i, 0));
  }
  if (global) {
    double l = lo, h = hi;
    MPI_Allreduce(&l, &lo, 1, MPI_DOUBLE, MPI_MIN, comm_);
    MPI_Allreduce(&h, &hi, 1, MPI_DOUBLE, MPI_MAX, comm_);
  }
  if (!(hi > lo)) hi = lo + 1e-9;
  const int B = std::max(opt_.histogram_bins, size_);
  const double width = (hi - lo) / B;
  std::vector<long long> hist(B, 0), tot(B, 0);
  for (int i = 0; i < n; ++i) {
    int b = static_cast<int>((owned.x(i, 0) - lo) / width);
    hist[std::min(std::max(b, 0), B - 1)]++;
  }
  if (global)
    MPI_Allreduce(hist.data(), tot.data(), B, MPI_LONG_LONG, MPI_SUM, comm_);
  else
    tot = hist;
  const long long N = std::accumulate(tot.begin(), tot.end(), 0LL);
  // Cut k at the first bin edge with at least k N / P grains below it.
  long long below = 0;
  int b = 0;
  for (int k = 1; k < size_; ++k) {
    const double target = static_cast<double>(N) * k / size_;
    while (b < B && static_cast<double>(below) < target) below += tot[b++];
    cuts_[k] = lo + b * width;
  }
}

std::vector<dem::PairRecord> MpiDecomposition::migrate(dem::HostOwned& owned,
                                                       const std::vector<dem::PairRecord>& pairs,
                                                       std::int64_t step) {
  const ScopedSeconds timer(rebuild_s_);
  ++migrate_calls_;
  HostGrains& g = owned.grains;
  const int n = g.n_owned;
  const int nc = static_cast<int>(owned.wall_hist.extent(1));
  if (!partitioned_) {
    // Every rank holds every grain: place the cuts, keep this slab's grains. No messages.
    if (opt_.fixed_cuts.empty()) balance(g, false);
    partitioned_ = true;
    last_balance_step_ = step;
    std::vector<int> keep;
    for (int i = 0; i < n; ++i)
      if (owner_of(g.x(i, 0)) == rank_) keep.push_back(i);
    const int m = static_cast<int>(keep.size());
    dem::HostOwned mine;
    mine.grains = HostGrains(std::max(m, 1), "hdz::parallel::owned");
    mine.wall_hist = Kokkos::View<double**, HostSpace>("hdz::parallel::wall_history", m, nc);
    mine.wall_touch = Kokkos::View<int*, HostSpace>("hdz::parallel::wall_touch", m);
    const int W = grain_row_width();
    std::vector<double> row(W);
    for (int q = 0; q < m; ++q) {
      pack_row(g, keep[q], row.data());
      unpack_row(mine.grains, q, row.data());
      for (int k = 0; k < nc; ++k) mine.wall_hist(q, k) = owned.wall_hist(keep[q], k);
      mine.wall_touch(q) = owned.wall_touch(keep[q]);
    }
    mine.grains.n_owned = m;
    owned = mine;
    return {};
  }

  // Rebalance when the counts drifted apart.
  {
    long long mine = n, mx = 0, sum = 0;
    MPI_Allreduce(&mine, &mx, 1, MPI_LONG_LONG, MPI_MAX, comm_);
    MPI_Allreduce(&mine, &sum, 1, MPI_LONG_LONG, MPI_SUM, comm_);
    const double mean = static_cast<double>(sum) / size_;
    if (size_ > 1 && opt_.fixed_cuts.empty() && sum >= size_ && mx > opt_.imbalance * mean &&
        step - last_balance_step_ >= opt_.rebalance_min_steps) {
      std::vector<long long> counts(size_);
      MPI_Allgather(&mine, 1, MPI_LONG_LONG, counts.data(), 1, MPI_LONG_LONG, comm_);
      balance(g, true);
      last_balance_step_ = step;
      ++n_rebalances_;
      std::string line = "hdz::parallel: step " + std::to_string(step) + ": rebalanced (largest rank " +
                         std::to_string(mx) + " grains, mean " + std::to_string(mean) + "); counts";
      for (long long c : counts) line += " " + std::to_string(c);
      line += "; cuts";
      char buf[32];
      for (int k = 1; k < size_; ++k) {
        std::snprintf(buf, sizeof buf, " %.6g", cuts_[k]);
        line += buf;
      }
      log_.push_back(line);
      if (opt_.log && rank_ == 0) std::fprintf(stderr, "%s\n", line.c_str());
    }
  }

  // Who leaves, and where to.
  const int W = grain_row_width();
  const int Wg = W + nc + 1;  // + wall springs + touch flags
  std::vector<std::vector<double>> send(size_), send_rec(size_);
  std::vector<int> stay;
  std::unordered_map<std::int64_t, int> dest_of;
  std::vector<double> row(Wg);
  for (int i = 0; i < n; ++i) {
    const int d = owner_of(g.x(i, 0));
    if (d == rank_) {
      stay.push_back(i);
      continue;
    }
    pack_row(g, i, row.data());
    for (int k = 0; k < nc; ++k) row[W + k] = owned.wall_hist(i, k);
    row[W + nc] = owned.wall_touch(i);
    send[d].insert(send[d].end(), row.begin(), row.end());
    dest_of[g.gid(i)] = d;
    ++migrated_;
  }
  // The springs of every pair of a leaving grain go with it (to both owners if both leave).
  for (const auto& p : pairs) {
    const auto ia = dest_of.find(p.a), ib = dest_of.find(p.b);
    const int da = ia == dest_of.end() ? -1 : ia->second;
    const int db = ib == dest_of.end() ? -1 : ib->second;
    if (da >= 0) pack_record(p, send_rec[da]);
    if (db >= 0 && db != da) pack_record(p, send_rec[db]);
  }
  const std::vector<double> got = alltoallv_doubles(comm_, send);
  const std::vector<double> got_rec = alltoallv_doubles(comm_, send_rec);

  // Staying grains in order, then the arrivals by id.
  const int n_in = static_cast<int>(got.size()) / Wg;
  std::vector<int> order(n_in);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    return got[static_cast<std::size_t>(a) * Wg + W - 1] < got[static_cast<std::size_t>(b) * Wg + W - 1];
  });
  const int m = static_cast<int>(stay.size()) + n_in;
  dem::HostOwned out;
  out.grains = HostGrains(std::max(m, 1), "hdz::parallel::owned");
  out.wall_hist = Kokkos::View<double**, HostSpace>("hdz::parallel::wall_history", m, nc);
  out.wall_touch = Kokkos::View<int*, HostSpace>("hdz::parallel::wall_touch", m);
  int q = 0;
  for (int i : stay) {
    pack_row(g, i, row.data());
    unpack_row(out.grains, q, row.data());
    for (int k = 0; k < nc; ++k) out.wall_hist(q, k) = owned.wall_hist(i, k);
    out.wall_touch(q) = owned.wall_touch(i);
    ++q;
  }
  for (int a : order) {
    const double* r = got.data() + static_cast<std::size_t>(a) * Wg;
    unpack_row(out.grains, q, r);
    for (int k = 0; k < nc; ++k) out.wall_hist(q, k) = r[W + k];
    out.wall_touch(q) = static_cast<int>(r[W + nc]);
    ++q;
  }
  out.grains.n_owned = m;
  owned = out;
  std::vector<dem::PairRecord> rec;
  rec.reserve(got_rec.size() / kRecordWidth);
  for (std::size_t k = 0; k + kRecordWidth <= got_rec.size(); k += kRecordWidth)
    rec.push_back(unpack_record(got_rec.data() + k));
  return rec;
}

HostGrains MpiDecomposition::borders(const HostGrains& owned, double r_max, double skin) {
  const ScopedSeconds timer(rebuild_s_);
  const double w = 2 * r_max + skin;  // every listed partner of a grain of a slab lies this close to it
  const int n = owned.n_owned;
  std::vector<std::vector<int>> to(size_);
  for (int i = 0; i < n; ++i) {
    const double x = owned.x(i, 0);
    for (int q = rank_ - 1; q >= 0 && x < cuts_[q + 1] + w; --q)
      if (x >= cuts_[q] - w) to[q].push_back(i);
    for (int q = rank_ + 1; q < size_ && x >= cuts_[q] - w; ++q)
      if (x < cuts_[q + 1] + w) to[q].push_back(i);
  }
  const int W = grain_row_width();
  std::vector<std::vector<double>> send(size_);
  send_idx_host_.clear();
  std::vector<double> row(W);
  for (int q = 0; q < size_; ++q) {
    send_displs_[q] = static_cast<int>(send_idx_host_.size()) * 9;
    send_counts_[q] = static_cast<int>(to[q].size()) * 9;
    for (int i : to[q]) {
      pack_row(owned, i, row.data());
      send[q].insert(send[q].end(), row.begin(), row.end());
      send_idx_host_.push_back(i);
    }
  }
  std::vector<int> rc;
  const std::vector<double> got = alltoallv_doubles(comm_, send, &rc);
  n_ghost_ = static_cast<int>(got.size()) / W;
  int tot = 0;
  for (int q = 0; q < size_; ++q) {
    recv_counts_[q] = rc[q] / W * 9;
    recv_displs_[q] = tot;
    tot += recv_counts_[q];
  }
  HostGrains ghosts(std::max(n_ghost_, 1), "hdz::parallel::ghosts");
  for (int k = 0; k < n_ghost_; ++k) unpack_row(ghosts, k, got.data() + static_cast<std::size_t>(k) * W);
  ghosts.n_owned = n_ghost_;
  upload_send_plan();
  return ghosts;
}

void MpiDecomposition::interior(double r_max, double skin, double& lo, double& hi) const {
  const double w = 2 * r_max + skin;
  lo = cuts_[rank_] + w;  // -inf + w = -inf
  hi = cuts_[rank_ + 1] - w;
}

// The ghosts' exchange, point to point with the ranks that send or receive any: the receives and
// sends are posted in forward_begin and completed in forward_end, so that the interior contacts
// are computed while the messages travel (as far as the MPI library progresses them without being
// called: Open MPI's shared-memory transport copies a message up to its eager limit at the send).
// With DecompositionOptions::overlap false, forward_begin completes the exchange itself.
void MpiDecomposition::forward_begin(Grains& g) {
  Kokkos::Profiling::pushRegion("hdz::parallel::forward_begin");
  const auto t0 = std::chrono::steady_clock::now();
  auto x = g.x;
  auto v = g.v;
  auto w = g.w;
  auto idx = send_idx_;
  auto sb = sbuf_;
  const int ns = static_cast<int>(send_idx_.extent(0));
  Kokkos::parallel_for(
      "hdz::parallel::pack_forward", Kokkos::RangePolicy<ExecSpace>(0, ns), KOKKOS_LAMBDA(int k) {
        const int i = idx(k);
        for (int d = 0; d < 3; ++d) {
          sb(9 * k + d) = x(i, d);
          sb(9 * k + 3 + d) = v(i, d);
          sb(9 * k + 6 + d) = w(i, d);
        }
      });
  sbuf_host_ = Kokkos::create_mirror_view_and_copy(HostSpace(), sb);
  rbuf_host_ = Kokkos::create_mirror_view(rbuf_);
  requests_.clear();
  for (int q = 0; q < size_; ++q)
    if (recv_counts_[q] > 0) {
      requests_.emplace_back();
      MPI_Irecv(rbuf_host_.data() + recv_displs_[q], recv_counts_[q], MPI_DOUBLE, q, 17, comm_,
                &requests_.back());
    }
  for (int q = 0; q < size_; ++q)
    if (send_counts_[q] > 0) {
      requests_.emplace_back();
      MPI_Isend(sbuf_host_.data() + send_displs_[q], send_counts_[q], MPI_DOUBLE, q, 17, comm_,
                &requests_.back());
    }
  in_flight_ = true;
  forward_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  Kokkos::Profiling::popRegion();
  if (!opt_.overlap) forward_end(g);
}

void MpiDecomposition::forward_progress() {
  if (requests_.empty()) return;
  const auto t0 = std::chrono::steady_clock::now();
  int done = 0;
  MPI_Testall(static_cast<int>(requests_.size()), requests_.data(), &done, MPI_STATUSES_IGNORE);
  forward_s_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void MpiDecomposition::forward_end(Grains& g) {
  if (!in_flight_) return;  // completed already (overlap off)
  in_flight_ = false;
  if (requests_.empty() && n_ghost_ == 0) {
    ++forward_calls_;
    return;
  }
  Kokkos::Profiling::pushRegion("hdz::parallel::forward_end");
  const auto t0 = std::chrono::steady_clock::now();
  MPI_Waitall(static_cast<int>(requests_.size()), requests_.data(), MPI_STATUSES_IGNORE);
  requests_.clear();
  const auto t1 = std::chrono::steady_clock::now();
  auto rb = rbuf_;
  Kokkos::deep_copy(rb, rbuf_host_);
  auto x = g.x;
  auto v = g.v;
  auto w = g.w;
  const int off = g.n_owned;
  Kokkos::parallel_for(
      "hdz::parallel::unpack_forward", Kokkos::RangePolicy<ExecSpace>(0, n_ghost_), KOKKOS_LAMBDA(int k) {
        const int i = off + k;
        for (int d = 0; d < 3; ++d) {
          x(i, d) = rb(9 * k + d);
          v(i, d) = rb(9 * k + 3 + d);
          w(i, d) = rb(9 * k + 6 + d);
        }
      });
  Kokkos::fence();
  const auto t2 = std::chrono::steady_clock::now();
  wait_s_ += std::chrono::duration<double>(t1 - t0).count();
  forward_s_ += std::chrono::duration<double>(t2 - t0).count();
  ++forward_calls_;
  Kokkos::Profiling::popRegion();
}

// The state as doubles (counts and indices are exact): size, cuts, flags and counters, the send
// plan and the receive counts.
std::vector<double> MpiDecomposition::save_state() const {
  std::vector<double> s;
  s.push_back(size_);
  s.push_back(rank_);
  for (int k = 1; k < size_; ++k) s.push_back(cuts_[k]);
  s.push_back(partitioned_ ? 1.0 : 0.0);
  s.push_back(static_cast<double>(last_balance_step_));
  s.push_back(n_rebalances_);
  s.push_back(static_cast<double>(migrated_));
  s.push_back(n_ghost_);
  for (int q = 0; q < size_; ++q) {
    s.push_back(send_counts_[q]);
    s.push_back(send_displs_[q]);
    s.push_back(recv_counts_[q]);
    s.push_back(recv_displs_[q]);
  }
  s.push_back(static_cast<double>(send_idx_host_.size()));
  for (int i : send_idx_host_) s.push_back(i);
  return s;
}

void MpiDecomposition::restore_state(const std::vector<double>& s) {
  std::size_t o = 0;
  auto next = [&]() {
    if (o >= s.size())
      throw std::runtime_error("hdz::parallel: the checkpoint's decomposition state is truncated");
    return s[o++];
  };
  const int P = static_cast<int>(next());
  const int r = static_cast<int>(next());
  if (P != size_ || r != rank_)
    throw std::runtime_error("hdz::parallel: the checkpoint was written by rank " + std::to_string(r) +
                             " of " + std::to_string(P) + "; this is rank " + std::to_string(rank_) + " of " +
                             std::to_string(size_) + " (resume on the same rank count)");
  for (int k = 1; k < size_; ++k) cuts_[k] = next();
  partitioned_ = next() != 0.0;
  last_balance_step_ = static_cast<std::int64_t>(next());
  n_rebalances_ = static_cast<int>(next());
  migrated_ = static_cast<std::int64_t>(next());
  n_ghost_ = static_cast<int>(next());
  for (int q = 0; q < size_; ++q) {
    send_counts_[q] = static_cast<int>(next());
    send_displs_[q] = static_cast<int>(next());
    recv_counts_[q] = static_cast<int>(next());
    recv_displs_[q] = static_cast<int>(next());
  }
  const int ns = static_cast<int>(next());
  send_idx_host_.resize(ns);
  for (int k = 0; k < ns; ++k) send_idx_host_[k] = static_cast<int>(next());
  upload_send_plan();
}

// The ghosts' exchange plan on the device: the owned indices to pack, and the buffers.
void MpiDecomposition::upload_send_plan() {
  const int ns = static_cast<int>(send_idx_host_.size());
  send_idx_ = IntView<>("hdz::parallel::send_index", ns);
  auto sh = Kokkos::create_mirror_view(send_idx_);
  for (int k = 0; k < ns; ++k) sh(k) = send_idx_host_[k];
  Kokkos::deep_copy(send_idx_, sh);
  sbuf_ = Kokkos::View<double*, MemSpace>("hdz::parallel::forward_send", 9 * ns);
  rbuf_ = Kokkos::View<double*, MemSpace>("hdz::parallel::forward_recv", 9 * n_ghost_);
}

}  // namespace parallel
}  // namespace hdz
