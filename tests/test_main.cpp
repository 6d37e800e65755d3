// gtest main that brings Kokkos up once for the whole suite. When ctest only lists the tests
// (gtest_discover_tests), Kokkos is not started: its start-up warnings would be read as test names.
#include <gtest/gtest.h>
#include <Kokkos_Core.hpp>
#include <cstring>

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  if (::testing::GTEST_FLAG(list_tests)) return RUN_ALL_TESTS();
  Kokkos::ScopeGuard kokkos(argc, argv);
  return RUN_ALL_TESTS();
}
