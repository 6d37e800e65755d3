// Sums and maxima over the ranks of a decomposed run, for components that reduce per-rank partial
// results (the in-situ analysis); src/parallel/mpi_decomposition.hpp implements it over MPI.
// Without one, a component's results are its rank's alone.
#pragma once

namespace hdz {

class RankReduction {
 public:
  virtual ~RankReduction() = default;
  /// v[k] = the sum over the ranks of v[k], in place (deterministic for a rank count).
  virtual void sum(double* v, int n) const = 0;
  /// v[k] = the largest over the ranks of v[k], in place.
  virtual void max(double* v, int n) const = 0;
};

}  // namespace hdz
