// Variable-coefficient Poisson solver of the pressure projection, -div(beta grad phi) = b on the
// fluid cells of a MacGrid: conjugate gradients preconditioned by one geometric multigrid
// V-cycle (cell-centred, 2:1 coarsening per axis where the extent allows it, coefficients
// averaged over the fine faces a coarse face covers, symmetric red–black Gauss–Seidel smoothing,
// piecewise-constant prolongation and averaging restriction, so the preconditioner is symmetric).
// Walls and solid cells are zero-flux faces (beta = 0); the open top is a Dirichlet face phi = 0.
// Without a Dirichlet face the problem is singular and the mean over the fluid cells is removed.
//
// Shifted mode (allocate(..., shifted = true), the viscous step's preconditioner): the operator
// is shift x + sum over faces of beta (x - x_nb) / h^2, where shift > 0 marks the active cells.
// A face to an inactive cell or on a non-periodic boundary is a Dirichlet face (x = 0 beyond)
// with the coefficient given (the caller folds a ghost's factor into it); the shift, averaged
// over the children, is restricted with the coefficients; the problem is regular, no mean is
// removed.
#pragma once

#include <vector>

#include "kernels/cfd/mac_grid.hpp"
#include "src/cfd/fluid_decomposition.hpp"

namespace hdz::cfd {

struct PoissonLevel {
  int n[3] = {1, 1, 1};
  double h[3] = {1, 1, 1};
  bool periodic[3] = {false, false, false};
  Field3<> beta[3];  // face coefficients, extents n[d]+1 along d (a periodic axis duplicates face 0)
  Field3<> diag, x, b, r;
  Field3<> shift;  // shifted mode only
  // Over ranks (set_decomposition): a split level computes its cells [xlo, xhi) along x (its
  // cuts: every rank's first cell and n[0]); the levels below the last split one are whole on
  // every rank.
  bool split = false;
  int xlo = 0, xhi = 1 << 30;
  std::vector<int> cuts;
};

struct PoissonStats {
  int iterations = 0;
  double residual = 0.0;  // final ||r||_2
  double rhs_norm = 0.0;
};

class PoissonMG {
 public:
  /// Allocate the hierarchy for grid g; `dirichlet_top`: the faces at z = n_z are phi = 0.
  void allocate(const MacGrid& g, bool dirichlet_top, bool shifted = false);
  /// Fine-level face coefficients to fill before update_coefficients().
  Field3<>& beta(int d) { return levels_[0].beta[d]; }
  /// Fine-level shift (shifted mode), filled with beta before update_coefficients().
  Field3<>& shift() { return levels_[0].shift; }
  /// Average the fine coefficients onto the coarse levels and form the diagonals.
  void update_coefficients();
  /// PCG with a V-cycle preconditioner; x holds the initial guess and returns the solution.
  /// Stops at ||r|| <= max(rtol ||b||, atol) or max_iter.
  PoissonStats solve(Field3<> x, Field3<> b, double rtol, double atol, int max_iter);
  /// y = A x on the fine level (for tests).
  void apply(Field3<> x, Field3<> y) const;
  /// One V-cycle as a solver: z = M^{-1} r.
  void precondition(Field3<> r, Field3<> z);
  int n_levels() const { return int(levels_.size()); }
  bool singular() const { return !dirichlet_top_ && !shifted_; }
  bool shifted() const { return shifted_; }
  /// Cut the hierarchy over the ranks (the fine level at the fluid's cuts along x): the fine
  /// level and every coarser one whose cuts fall on coarse cells (the fine cuts divisible by the
  /// coarsening) and whose slabs keep FluidDecomposition::halo_depth cells are split, the
  /// smoothing, residual, transfers and the CG's vectors computed on the rank's slab with halo
  /// exchanges and sums over the ranks; below the last split level the residual is gathered and
  /// the coarse levels are solved whole on every rank (the same sweeps, so the same correction).
  /// The caller fills the fine coefficients on its slab. nullptr: whole (the default). Not for the
  /// shifted mode.
  void set_decomposition(const FluidDecomposition* d, const std::vector<int>& fine_cuts);
  /// The number of split levels (0 without a decomposition).
  int n_split_levels() const;
  int pre_smooth = 2, post_smooth = 2, coarse_sweeps = 8;

  // Implementation steps. Public only because nvcc refuses a KOKKOS_LAMBDA inside a private or
  // protected member function; not part of the interface.
  void vcycle(int l);
  void remove_mean(Field3<> v) const;
  double dot(const Field3<>& a, const Field3<>& b) const;
  /// The halo planes of a split level's cell field x (periodic as the level), or of its x faces.
  void halo_cells(const PoissonLevel& L, const Field3<>& x) const;
  void halo_faces(const PoissonLevel& L, const Field3<>& f) const;

 private:
  std::vector<PoissonLevel> levels_;
  bool dirichlet_top_ = true;
  bool shifted_ = false;
  Field3<> r_, z_, p_, q_;
  const FluidDecomposition* dec_ = nullptr;
};

}  // namespace hdz::cfd
