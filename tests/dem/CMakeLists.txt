hdz_add_test_suite(test_dem LIBS hdz::dem
  SOURCES test_contact_law.cpp test_impacts.cpp test_solver.cpp test_neighbors.cpp test_deposition.cpp)
