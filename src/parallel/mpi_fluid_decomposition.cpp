#include "src/parallel/mpi_fluid_decomposition.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <type_traits>

namespace hdz {
namespace parallel {

namespace {

// Planes [p0, p0 + np) of f (wrapped modulo the x-extent) into a contiguous host buffer, plane
// by plane, k fastest, and back.
void pack_planes(const cfd::Field3<>& f, int p0, int np, std::vector<double>& out) {
  const int E = int(f.extent(0)), ny = int(f.extent(1)), nz = int(f.extent(2));
  Kokkos::View<double***, MemSpace> buf("hdz::parallel::fluid_planes", np, ny, nz);
  Kokkos::parallel_for(
      "hdz::parallel::pack_planes",
      Kokkos::MDRangePolicy<ExecSpace, Kokkos::Rank<3>>({0, 0, 0}, {np, ny, nz}),
      KOKKOS_LAMBDA(int q, int j, int k) { buf(q, j, k) = f(((p0 + q) % E + E) % E, j, k); });
  auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), buf);
  out.resize(std::size_t(np) * ny * nz);
  std::size_t c = 0;
  for (int q = 0; q < np; ++q)
    for (int j = 0; j < ny; ++j)
      for (int k = 0; k < nz; ++k) out[c++] = h(q, j, k);
}

void unpack_planes(const cfd::Field3<>& f, int p0, int np, const std::vector<double>& in) {
  const int E = int(f.extent(0)), ny = int(f.extent(1)), nz = int(f.extent(2));
  Kokkos::View<double***, MemSpace> buf("hdz::parallel::fluid_planes", np, ny, nz);
  auto h = Kokkos::create_mirror_view(buf);
  std::size_t c = 0;
  for (int q = 0; q < np; ++q)
    for (int j = 0; j < ny; ++j)
      for (int k = 0; k < nz; ++k) h(q, j, k) = in[c++];
  Kokkos::deep_copy(buf, h);
  Kokkos::parallel_for(
      "hdz::parallel::unpack_planes",
      Kokkos::MDRangePolicy<ExecSpace, Kokkos::Rank<3>>({0, 0, 0}, {np, ny, nz}),
      KOKKOS_LAMBDA(int q, int j, int k) { f(((p0 + q) % E + E) % E, j, k) = buf(q, j, k); });
  Kokkos::fence();
}

// On the host with the default (row-major) layout a plane of a field is contiguous: the halo
// goes from and into the field's own memory, with no packing.
constexpr bool direct_planes = Kokkos::SpaceAccessibility<Kokkos::HostSpace, MemSpace>::accessible &&
                               std::is_same<typename cfd::Field3<>::array_layout, Kokkos::LayoutRight>::value;

double* plane_ptr(const cfd::Field3<>& f, int p) {
  const int E = int(f.extent(0));
  return f.data() + std::size_t((p % E + E) % E) * f.extent(1) * f.extent(2);
}

}  // namespace

MpiFluidDecomposition::MpiFluidDecomposition(MPI_Comm comm, std::vector<int> first_cells, bool overlap)
    : comm_(comm), first_cells_(std::move(first_cells)), overlap_(overlap) {
  MPI_Comm_rank(comm_, &rank_);
  MPI_Comm_size(comm_, &size_);
  if (!first_cells_.empty() && int(first_cells_.size()) != size_ - 1)
    throw std::invalid_argument("hdz::parallel::MpiFluidDecomposition: " +
                                std::to_string(first_cells_.size()) + " first cells given for " +
                                std::to_string(size_) + " ranks (need " + std::to_string(size_ - 1) + ")");
}

std::vector<int> MpiFluidDecomposition::x_cuts(int nx) const {
  std::vector<int> c(size_ + 1, 0);
  c[size_] = nx;
  if (first_cells_.empty()) {
    for (int r = 1; r < size_; ++r) c[r] = c[r - 1] + nx / size_ + (r - 1 < nx % size_ ? 1 : 0);
  } else {
    for (int r = 1; r < size_; ++r) c[r] = first_cells_[r - 1];
  }
  for (int r = 0; r < size_; ++r)
    if (c[r + 1] - c[r] < halo_depth)
      throw std::invalid_argument("hdz::parallel::MpiFluidDecomposition: rank " + std::to_string(r) +
                                  " would hold the cells [" + std::to_string(c[r]) + ", " +
                                  std::to_string(c[r + 1]) + ") of " + std::to_string(nx) +
                                  " along x; a slab needs at least " + std::to_string(halo_depth) +
                                  " (fewer ranks, or a finer grid)");
  return c;
}

void MpiFluidDecomposition::exchange_halo(const cfd::Field3<>& f, const std::vector<int>& cuts,
                                          bool periodic) const {
  exchange_halos({f}, cuts, periodic);
}

// Per field: its planes to the left (my first; the neighbour's right halo) and to the right (my
// last). A face array's last plane (x = n_x, not periodic) belongs to the last rank, so the
// planes a rank sends to its left neighbour and those it expects from its right one both stop at
// the array's extent. The ranges never straddle the wrap of a periodic axis (a slab holds at
// least halo_depth planes).
struct MpiFluidDecomposition::Pending {
  struct Range {
    int lo, hi, to_left, to_right, from_left, from_right, plane;
  };
  std::vector<cfd::Field3<>> fs;
  std::vector<Range> rg;
  std::vector<MPI_Request> req;
  std::vector<std::vector<double>> sl, sr, rl, rr;  // packed buffers (not direct_planes)
  double t_begin = 0.0;
};

void MpiFluidDecomposition::exchange_halos(const std::vector<cfd::Field3<>>& fs, const std::vector<int>& cuts,
                                           bool periodic) const {
  begin_halos(fs, cuts, periodic);
  end_halos();
}

void MpiFluidDecomposition::begin_halos(const std::vector<cfd::Field3<>>& fs, const std::vector<int>& cuts,
                                        bool periodic) const {
  if (size_ == 1 || fs.empty()) return;
  if (pending_)
    throw std::logic_error("hdz::parallel::MpiFluidDecomposition: a halo exchange is already open");
  Kokkos::fence();
  const double t0 = MPI_Wtime();
  auto pd = std::make_shared<Pending>();
  pd->t_begin = t0;
  pd->fs = fs;
  const int D = halo_depth;
  const int left = rank_ > 0 ? rank_ - 1 : (periodic ? size_ - 1 : MPI_PROC_NULL);
  const int right = rank_ < size_ - 1 ? rank_ + 1 : (periodic ? 0 : MPI_PROC_NULL);
  const int nf = int(fs.size());
  pd->rg.resize(nf);
  for (int q = 0; q < nf; ++q) {
    const int E = int(fs[q].extent(0));
    Pending::Range& r = pd->rg[q];
    r.lo = cuts[rank_];
    r.hi = rank_ == size_ - 1 ? E : cuts[rank_ + 1];
    r.to_left = r.to_right = std::min(D, r.hi - r.lo);
    r.from_left = left == MPI_PROC_NULL ? 0 : (periodic ? D : std::min(D, r.lo));
    r.from_right = right == MPI_PROC_NULL ? 0 : (periodic ? D : std::min(D, E - r.hi));
    r.plane = int(fs[q].extent(1) * fs[q].extent(2));
  }
  auto& req = pd->req;
  req.reserve(4 * nf);
  auto post = [&](void* buf, int count, int peer, int tag, bool recv) {
    req.emplace_back();
    if (recv)
      MPI_Irecv(buf, count, MPI_DOUBLE, peer, tag, comm_, &req.back());
    else
      MPI_Isend(buf, count, MPI_DOUBLE, peer, tag, comm_, &req.back());
  };
  // Tags: 2q + 1 travelling left (the receiver's right halo), 2q + 2 travelling right.
  if (!direct_planes) {
    pd->sl.resize(nf);
    pd->sr.resize(nf);
    pd->rl.resize(nf);
    pd->rr.resize(nf);
  }
  for (int q = 0; q < nf; ++q) {
    const auto& f = fs[q];
    const Pending::Range& r = pd->rg[q];
    void *rl, *sl, *rr, *sr;
    if (direct_planes) {
      rl = plane_ptr(f, r.lo - r.from_left);
      sl = plane_ptr(f, r.lo);
      rr = plane_ptr(f, r.hi);
      sr = plane_ptr(f, r.hi - r.to_right);
    } else {
      if (left != MPI_PROC_NULL) pack_planes(f, r.lo, r.to_left, pd->sl[q]);
      if (right != MPI_PROC_NULL) pack_planes(f, r.hi - r.to_right, r.to_right, pd->sr[q]);
      pd->rl[q].resize(std::size_t(r.from_left) * r.plane);
      pd->rr[q].resize(std::size_t(r.from_right) * r.plane);
      rl = pd->rl[q].data();
      sl = pd->sl[q].data();
      rr = pd->rr[q].data();
      sr = pd->sr[q].data();
    }
    if (left != MPI_PROC_NULL) {
      post(rl, r.from_left * r.plane, left, 2 * q + 2, true);
      post(sl, r.to_left * r.plane, left, 2 * q + 1, false);
    }
    if (right != MPI_PROC_NULL) {
      post(rr, r.from_right * r.plane, right, 2 * q + 1, true);
      post(sr, r.to_right * r.plane, right, 2 * q + 2, false);
    }
  }
  pending_ = pd;
  halo_s_ += MPI_Wtime() - t0;
  if (!overlap_) end_halos();
}

void MpiFluidDecomposition::progress_halos() const {
  if (!pending_) return;
  const double t0 = MPI_Wtime();
  int done = 0;
  MPI_Testall(int(pending_->req.size()), pending_->req.data(), &done, MPI_STATUSES_IGNORE);
  halo_s_ += MPI_Wtime() - t0;
}

void MpiFluidDecomposition::end_halos() const {
  if (!pending_) return;
  const double t0 = MPI_Wtime();
  Pending& pd = *pending_;
  MPI_Waitall(int(pd.req.size()), pd.req.data(), MPI_STATUSES_IGNORE);
  wait_s_ += MPI_Wtime() - t0;
  if (!direct_planes)
    for (std::size_t q = 0; q < pd.fs.size(); ++q) {
      const Pending::Range& r = pd.rg[q];
      if (r.from_left) unpack_planes(pd.fs[q], r.lo - r.from_left, r.from_left, pd.rl[q]);
      if (r.from_right) unpack_planes(pd.fs[q], r.hi, r.from_right, pd.rr[q]);
    }
  pending_.reset();
  halo_s_ += MPI_Wtime() - t0;
}

void MpiFluidDecomposition::allgather(const cfd::Field3<>& f, const std::vector<int>& cuts) const {
  if (size_ == 1) return;
  Kokkos::fence();
  const double t0 = MPI_Wtime();
  const int E = int(f.extent(0));
  const int plane = int(f.extent(1) * f.extent(2));
  std::vector<int> counts(size_), displ(size_);
  for (int r = 0; r < size_; ++r) {
    const int a = cuts[r], b = r == size_ - 1 ? E : cuts[r + 1];
    counts[r] = (b - a) * plane;
    displ[r] = a * plane;
  }
  if (direct_planes) {  // in place: every rank's slab into the whole field
    MPI_Allgatherv(MPI_IN_PLACE, 0, MPI_DATATYPE_NULL, f.data(), counts.data(), displ.data(), MPI_DOUBLE,
                   comm_);
    gather_s_ += MPI_Wtime() - t0;
    return;
  }
  std::vector<double> mine, all(std::size_t(E) * plane);
  const int lo = cuts[rank_], hi = rank_ == size_ - 1 ? E : cuts[rank_ + 1];
  pack_planes(f, lo, hi - lo, mine);
  MPI_Allgatherv(mine.data(), int(mine.size()), MPI_DOUBLE, all.data(), counts.data(), displ.data(),
                 MPI_DOUBLE, comm_);
  unpack_planes(f, 0, E, all);
  gather_s_ += MPI_Wtime() - t0;
}

void MpiFluidDecomposition::sum(double* v, int n) const {
  std::vector<double> in(v, v + n);
  const double t0 = MPI_Wtime();
  MPI_Allreduce(in.data(), v, n, MPI_DOUBLE, MPI_SUM, comm_);
  sum_s_ += MPI_Wtime() - t0;
}

void MpiFluidDecomposition::max(double* v, int n) const {
  std::vector<double> in(v, v + n);
  const double t0 = MPI_Wtime();
  MPI_Allreduce(in.data(), v, n, MPI_DOUBLE, MPI_MAX, comm_);
  sum_s_ += MPI_Wtime() - t0;
}

std::vector<int> MpiFluidDecomposition::cells_from_positions(const std::vector<double>& x_cuts, double h,
                                                             int nx) {
  std::vector<int> c;
  int prev = 0;
  const int P = int(x_cuts.size()) + 1;
  for (int r = 1; r < P; ++r) {
    int i = static_cast<int>(std::lround(x_cuts[r - 1] / h));
    const int lo = prev + halo_depth, hi = nx - (P - r) * halo_depth;
    i = std::min(std::max(i, lo), hi);
    c.push_back(i);
    prev = i;
  }
  return c;
}

}  // namespace parallel
}  // namespace hdz
