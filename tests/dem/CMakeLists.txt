hdz_add_test_suite(test_dem LIBS hdz::dem hdz::io
  SOURCES test_contact_law.cpp test_impacts.cpp test_solver.cpp test_neighbors.cpp test_deposition.cpp
          test_liggghts_forces.cpp)
# The LIGGGHTS fixture (a write_data state and the forces LIGGGHTS printed for it) lives next to the tests.
target_compile_definitions(test_dem PRIVATE HDZ_DEM_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
