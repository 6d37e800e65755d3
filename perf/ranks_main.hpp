// The main() of the perf programs that decompose under mpirun: MPI initialised around run(argc,
// argv, ranks, rank) in a build with MPI; one rank otherwise.
#pragma once

#include "hdz/config.hpp"
#if HDZ_ENABLE_MPI
#include <mpi.h>
#endif

namespace hdz::perf {

inline int main_over_ranks(int argc, char** argv, int (*run)(int, char**, int, int)) {
  int ranks = 1, rank = 0;
#if HDZ_ENABLE_MPI
  MPI_Init(&argc, &argv);
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
#endif
  const int rc = run(argc, argv, ranks, rank);
#if HDZ_ENABLE_MPI
  MPI_Finalize();
#endif
  return rc;
}

}  // namespace hdz::perf
