// The hdz driver: a thin main() over the library.
#include <Kokkos_Core.hpp>
#include <cstdio>

#include "hdz/config.hpp"

int main(int argc, char** argv) {
  Kokkos::ScopeGuard kokkos(argc, argv);
  std::printf("hdz %s (%s)\n", HDZ_VERSION, HDZ_GIT_VERSION);
  return 0;
}
