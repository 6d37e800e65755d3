// A run over MPI ranks, see simulation_impl.hpp: the sums and maxima the run's figures take over
// the ranks, the grains gathered in id order (the state hash, particle snapshots), the agreement
// at each step's start (a stop request, the checkpoint clock of rank 0), and the ranks'
// checkpoint files, replaced as one set.
//
// On one rank every function here is the rank's own value and makes no call through MPI.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <type_traits>

#include "src/run/simulation_impl.hpp"

namespace hdz {

void Simulation::Impl::sum_ranks(double* v, int n) const {
  if (ranks) ranks->sum(v, n);
}
double Simulation::Impl::sum_ranks(double v) const {
  sum_ranks(&v, 1);
  return v;
}
double Simulation::Impl::max_ranks(double v) const {
  if (ranks) ranks->max(&v, 1);
  return v;
}
long long Simulation::Impl::total_grains() const {
  return static_cast<long long>(sum_ranks(static_cast<double>(dem->n_grains())));
}

void Simulation::Impl::update_totals() {
  const dem::OutflowStats o = dem->outflow();
  double v[4] = {static_cast<double>(dem->n_grains()), static_cast<double>(o.grains_removed), o.mass_removed,
                 cpl ? cpl->fluid_work() : 0.0};
  sum_ranks(v, 4);
  fluid_work_total = v[3];
  grains_total = static_cast<long long>(v[0]);
  outflow_total = o;
  outflow_total.grains_removed = static_cast<decltype(o.grains_removed)>(v[1]);
  outflow_total.mass_removed = v[2];
}

// The exchanges' costs: the times as the largest over the ranks (the slowest rank sets the pace),
// with each time's share of this segment's wall time; the counts summed.
std::string Simulation::Impl::ranks_report() {
  const dem::Decomposition::Costs c = decomp->costs();
  double t[3] = {c.forward_s, c.forward_wait_s, c.rebuild_s};
  if (ranks) ranks->max(t, 3);
  double n[2] = {static_cast<double>(c.migrated), static_cast<double>(c.ghosts)};
  sum_ranks(n, 2);
  const double wall = std::max(elapsed_since(t_start), 1e-9);
  rank_costs = {
      {"mpi_ghost_exchange_s", t[0]}, {"mpi_ghost_wait_s", t[1]}, {"mpi_rebuild_exchange_s", t[2]},
      {"mpi_grains_migrated", n[0]},  {"mpi_ghosts", n[1]},       {"mpi_rebalances", double(c.rebalances)}};
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "hdz: ranks' exchanges (the largest over the %d ranks; inside dem.forces and "
                "dem.neighbour_update): the ghosts' every step %.3f s (%.1f %% of the wall: packing, "
                "posting, unpacking), of which waiting for messages not yet there %.3f s (%.2f %%); "
                "migration and halo at the rebuilds %.3f s (%.1f %%); %d rebalances, %.0f grains "
                "migrated, %.0f ghosts now",
                n_ranks, t[0], 100 * t[0] / wall, t[1], 100 * t[1] / wall, t[2], 100 * t[2] / wall,
                c.rebalances, n[0], n[1]);
  return buf;
}

// Each rank adds its grains' values at their ids' rows of one zeroed array per field; a row holds
// one rank's value and zeros, so the sum is that value exactly (integers below 2^53 included).
HostGrains Simulation::Impl::gather_grains() const {
  HostGrains own;
  deep_copy_grains(own, dem->grains());
  if (n_ranks == 1) return own;
  const int n = own.n_owned;
  double top = -1;
  for (int i = 0; i < n; ++i) top = std::max(top, static_cast<double>(own.gid(i)));
  const auto N = static_cast<std::size_t>(max_ranks(top) + 1);
  std::vector<double> present(N, 0.0);
  for (int i = 0; i < n; ++i) present[static_cast<std::size_t>(own.gid(i))] = 1;
  sum_ranks(present.data(), static_cast<int>(N));
  std::vector<int> row(N, -1);
  int count = 0;
  for (std::size_t k = 0; k < N; ++k)
    if (present[k] > 0) row[k] = count++;
  HostGrains all(std::max(count, 1), "hdz::run::gathered_grains");
  all.n_owned = count;
  all.n_ghost = 0;
  for_each_grain_field([&](const GrainField&, auto get) {
    const auto& src = get(own);
    auto& dst = get(all);
    using V = std::decay_t<decltype(dst)>;
    using E = typename V::non_const_value_type;
    const int c = grain_field_width(src);
    std::vector<double> buf(N * c, 0.0);
    for (int i = 0; i < n; ++i) {
      const auto at = static_cast<std::size_t>(own.gid(i)) * c;
      for (int k = 0; k < c; ++k) {
        if constexpr (V::rank == 1)
          buf[at] = static_cast<double>(src(i));
        else
          buf[at + k] = static_cast<double>(src(i, k));
      }
    }
    sum_ranks(buf.data(), static_cast<int>(buf.size()));
    for (std::size_t g = 0; g < N; ++g) {
      if (row[g] < 0) continue;
      for (int k = 0; k < c; ++k) {
        if constexpr (V::rank == 1)
          dst(row[g]) = static_cast<E>(buf[g * c]);
        else
          dst(row[g], k) = static_cast<E>(buf[g * c + k]);
      }
    }
  });
  return all;
}

bool Simulation::Impl::agree_on_stop(bool stop) {
  double f[2] = {stop ? 1.0 : 0.0, root() && checkpoint_due() ? 1.0 : 0.0};
  if (ranks) ranks->max(f, 2);
  checkpoint_agreed = f[1] > 0;
  return f[0] > 0;
}

void Simulation::Impl::write_rank_checkpoint(const RunCheckpoint& c) {
  const std::string next = chk_path + ".new";
  write_checkpoint_file(next, c);  // whole on the disk (fsync, rename) before the sum below
  // Every rank's new file is whole: now each replaces its last one.
  sum_ranks(1.0);
  std::filesystem::rename(next, chk_path);
}

namespace {
long long checkpoint_step(const std::string& path) {
  if (!std::filesystem::exists(path)) return -1;
  try {
    io::H5File f(path, io::H5File::Mode::read);
    return static_cast<long long>(f.read_attr_double("/dem", "step"));
  } catch (const std::exception&) {
    return -1;
  }
}
}  // namespace

// Each rank holds its checkpoint and perhaps the next one (".new": a kill came between the ranks'
// renames). The set to resume from is the newest step that every rank holds.
std::string Simulation::Impl::resume_path() const {
  if (n_ranks == 1) return chk_path;
  const std::string next = chk_path + ".new";
  const long long mine[2] = {checkpoint_step(chk_path), checkpoint_step(next)};
  std::vector<double> steps(2 * static_cast<std::size_t>(n_ranks), -1.0);
  steps[2 * rank] = static_cast<double>(mine[0]);
  steps[2 * rank + 1] = static_cast<double>(mine[1]);
  if (ranks) ranks->max(steps.data(), static_cast<int>(steps.size()));
  long long best = -1;
  for (int k = 0; k < 2; ++k) {
    const auto s = static_cast<long long>(steps[2 * rank + k]);
    if (s < 0 || s <= best) continue;
    bool everywhere = true;
    for (int r = 0; r < n_ranks && everywhere; ++r)
      everywhere = steps[2 * r] == static_cast<double>(s) || steps[2 * r + 1] == static_cast<double>(s);
    if (everywhere) best = s;
  }
  if (best < 0) {
    std::string missing;
    for (int r = 0; r < n_ranks; ++r)
      if (steps[2 * r] < 0 && steps[2 * r + 1] < 0)
        missing += (missing.empty() ? "" : ", ") + std::to_string(r);
    const bool one_rank = std::filesystem::exists(dir + "/checkpoint.h5");
    throw std::runtime_error("--resume on " + std::to_string(n_ranks) + " ranks: " +
                             (missing.empty() ? "the ranks' checkpoints are of different steps"
                                              : "no checkpoint for rank(s) " + missing) +
                             " in " + dir + " (a run resumes on the rank count that wrote it: " +
                             (one_rank ? "checkpoint.h5 there is a one-rank run's, resume it without mpirun)"
                                       : "checkpoint.rankRofN.h5)"));
  }
  if (mine[0] == best) {
    // A new file of a set that not every rank finished: never to be taken up again.
    std::error_code ec;
    if (mine[1] >= 0) std::filesystem::remove(next, ec);
    return chk_path;
  }
  return next;
}

}  // namespace hdz
