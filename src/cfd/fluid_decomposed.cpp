// FluidSolver over ranks: the decomposition's set-up, the halo exchanges and the reductions the
// stages call (src/cfd/fluid_decomposition.hpp; docs/parallel.md).
#include <stdexcept>
#include <string>

#include "src/cfd/fluid_solver.hpp"

namespace hdz::cfd {

void FluidSolver::set_decomposition(const FluidDecomposition* d) {
  auto refuse = [](const std::string& why) {
    throw std::invalid_argument("hdz::cfd::FluidSolver::set_decomposition: " + why);
  };
  if (d == nullptr || d->n_ranks() == 1) {  // one rank: the whole grid, no exchanges or sums
    dec_ = nullptr;
    xcuts_.clear();
    g_.xlo = 0;
    g_.xhi = 1 << 30;
    mg_.set_decomposition(nullptr, {});
    return;
  }
  if (coupled_ || mixture_ || implicit_drag_)
    refuse("the coupling is not decomposed yet (a coupled fluid runs on one rank)");
  if (prm_.viscous_multigrid)
    refuse("the multigrid viscous preconditioner is not decomposed (viscous_multigrid)");
  if (g_.periodic[0] && g_.n[0] < d->n_ranks() * FluidDecomposition::halo_depth)
    refuse("a periodic x axis of " + std::to_string(g_.n[0]) + " cells is too short for " +
           std::to_string(d->n_ranks()) + " ranks");
  xcuts_ = d->x_cuts(g_.n[0]);  // throws when a slab is narrower than the halo
  dec_ = d;
  g_.xlo = xcuts_[d->rank()];
  g_.xhi = d->rank() == d->n_ranks() - 1 ? (1 << 30) : xcuts_[d->rank() + 1];
  mg_.set_decomposition(d, xcuts_);
}

void FluidSolver::halo(const Field3<>& f) const {
  if (dec_) dec_->exchange_halo(f, xcuts_, g_.periodic[0]);
}

void FluidSolver::halo(const FaceSet<>& f) const {
  if (!dec_) return;
  std::vector<Field3<>> fs;
  for (int d = 0; d < 3; ++d)
    if (f.c[d].extent(0)) fs.push_back(f.c[d]);
  halos(fs);
}

void FluidSolver::halos(const std::vector<Field3<>>& fs) const {
  if (dec_) dec_->exchange_halos(fs, xcuts_, g_.periodic[0]);
}

void FluidSolver::gather(const Field3<>& f) const {
  if (dec_) dec_->allgather(f, xcuts_);
}

double FluidSolver::rank_sum(double v) const {
  if (dec_) dec_->sum(&v, 1);
  return v;
}

double FluidSolver::rank_max(double v) const {
  if (dec_) dec_->max(&v, 1);
  return v;
}

}  // namespace hdz::cfd
